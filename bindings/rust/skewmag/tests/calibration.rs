// The calibration file from Rust: exact round trip, errors with the
// library's line-numbered reason, and loading into a fusion.
use skewmag::{calibration, rotation_from_euler, Calibration, Config, Error, Fusion, SampleSet};

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("skewmag-rs-{}-{}", std::process::id(), name))
}

fn sample_calibrations() -> Vec<Calibration> {
    (0..3)
        .map(|k| {
            let s = 1.0 + 0.01 * k as f64;
            Calibration::new(
                [1.5 * k as f64, -2.25, 0.1 / 3.0],
                [s, 0.02, 0.0, 0.02, 1.0 / s, 0.0, 0.0, 0.0, 1.0],
                rotation_from_euler(0.5 * k as f64, -0.25, 1.0 / 7.0).unwrap(),
            )
        })
        .collect()
}

#[test]
fn save_then_load_is_exact() {
    let path = temp("roundtrip.cal");
    let cals = sample_calibrations();
    calibration::save(&path, &cals).unwrap();
    let back = calibration::load(&path).unwrap();
    assert_eq!(back.len(), 3);
    for (a, b) in cals.iter().zip(&back) {
        assert_eq!(a.hard_iron_ut(), b.hard_iron_ut());
        assert_eq!(a.soft_iron(), b.soft_iron());
        assert_eq!(a.misalignment(), b.misalignment());
    }
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(calibration::parse(&text).unwrap().len(), 3);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn errors_carry_the_reason() {
    let bad = "skewmag-calibration 1\nsensors = 1\n[sensor 0]\nhard_iron_ut = 1 2\n";
    let e = calibration::parse(bad).unwrap_err();
    assert_eq!(e.error, Error::Parse);
    assert!(e.message.contains("line 4"), "{}", e.message);
    assert!(e.to_string().contains("line 4"));
    let e = calibration::load(temp("does-not-exist.cal")).unwrap_err();
    assert_eq!(e.error, Error::Io);
    let singular = Calibration::new([0.0; 3], [0.0; 9], rotation_from_euler(0.0, 0.0, 0.0).unwrap());
    assert_eq!(calibration::save(temp("never.cal"), &[singular]).unwrap_err().error, Error::Singular);
}

#[test]
fn a_file_calibrates_the_fusion() {
    let config = Config::new();
    let path = temp("fusion.cal");
    // Sensor 1 reads 30 µT too high on its own x axis; the file removes it.
    let mut cals = vec![Calibration::default(); 3];
    cals[1] = Calibration::new([30.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], rotation_from_euler(0.0, 0.0, 0.0).unwrap());
    calibration::save(&path, &cals).unwrap();
    let truth = |r: &[f64; 9]| {
        let b = [20.0, 0.0, 45.0];
        [r[0] * b[0] + r[3] * b[1] + r[6] * b[2], r[1] * b[0] + r[4] * b[1] + r[7] * b[2], r[2] * b[0] + r[5] * b[1] + r[8] * b[2]]
    };
    let mut fields: Vec<[f64; 3]> = config.mounting().iter().map(truth).collect();
    fields[1][0] += 30.0;
    let set = SampleSet::new(0.0, &fields).unwrap();

    let mut raw = Fusion::new(&config).unwrap();
    let off = raw.update(&set).unwrap().heading_deg();
    let mut fusion = Fusion::new(&config).unwrap();
    fusion.load_calibration_file(&path).unwrap();
    let h = fusion.update(&set).unwrap().heading_deg();
    assert!(h.min(360.0 - h) < 1e-6, "calibrated heading {h}");
    assert!(off.min(360.0 - off) > 1.0, "the uncalibrated heading is off ({off})");

    let mut four = Fusion::new(&Config::for_sensors(4).unwrap()).unwrap();
    let e = four.load_calibration_file(&path).unwrap_err();
    assert_eq!(e.error, Error::SensorCount);
    std::fs::remove_file(&path).unwrap();
}
