// Gyroscope aiding and the 1.1 output fields through the safe crate.
use skewmag::{Config, Error, Fusion, HeadingSource, Method, Output, SampleSet};

fn sensor_fields(mounting: &[[f64; 9]], heading_deg: f64) -> Vec<[f64; 3]> {
    let psi = heading_deg.to_radians();
    let b = [20.0 * psi.cos(), -20.0 * psi.sin(), 45.0];
    mounting
        .iter()
        .map(|r| {
            [
                r[0] * b[0] + r[3] * b[1] + r[6] * b[2],
                r[1] * b[0] + r[4] * b[1] + r[7] * b[2],
                r[2] * b[0] + r[5] * b[1] + r[8] * b[2],
            ]
        })
        .collect()
}

fn angle_diff(a: f64, b: f64) -> f64 {
    (a - b + 540.0).rem_euclid(360.0) - 180.0
}

#[test]
fn gyro_aided_output_reports_source_and_sigma() {
    // Detection off: a noise-free synthetic field is not what the detector is
    // tuned for, and this tests the gyro's plumbing.
    let mut config = Config::new();
    config.as_raw_mut().detection = 0;
    assert!(config.gyro_aiding());
    let mut fusion = Fusion::new(&config).unwrap();
    let rate = 12.0_f64;
    let mut out = Output::default();
    for i in 0..400 {
        let t = i as f64 * 0.01;
        let s = SampleSet::new(t, &sensor_fields(config.mounting(), rate * t))
            .unwrap()
            .with_gyro([0.0, 0.0, rate.to_radians()]);
        assert_eq!(s.gyro_rad_s(), Some([0.0, 0.0, rate.to_radians()]));
        out = fusion.update(&s).unwrap();
    }
    assert!(out.is_gyro_aided());
    assert!(out.status() & Output::GYRO_AIDED != 0);
    assert!(out.heading_sigma_deg() > 0.0 && out.heading_sigma_deg() < 2.0);
    assert!(angle_diff(out.magnetic_heading_deg(), rate * 3.99).abs() < 0.5);
    // The clean field corrected the gyro on this update.
    assert_eq!(out.heading_source(), Some(HeadingSource::Fusion));
    assert!(!out.is_disturbed());
    assert_eq!(out.source(), None);
    assert_eq!(out.evidence().len(), 4);
    assert!(out.disturbance_score().is_finite());
    let _ = out.evidence_mask();
}

#[test]
fn aiding_off_ignores_the_rate() {
    let on = Config::new();
    let off = Config::new().with_gyro_aiding(false);
    assert!(!off.gyro_aiding());
    let mut a = Fusion::new(&off).unwrap();
    let mut b = Fusion::new(&on).unwrap();
    for i in 0..100 {
        let t = i as f64 * 0.01;
        let fields = sensor_fields(on.mounting(), 5.0 * t);
        let with_gyro = SampleSet::new(t, &fields).unwrap().with_gyro([0.0, 0.0, 0.1]);
        let without = SampleSet::new(t, &fields).unwrap();
        let oa = a.update(&with_gyro).unwrap();
        let ob = b.update(&without).unwrap();
        assert!(!oa.is_gyro_aided() && !ob.is_gyro_aided());
        assert_eq!(oa.magnetic_heading_deg(), ob.magnetic_heading_deg());
    }
}

#[test]
fn gyro_settings_are_validated() {
    assert_eq!(Config::new().with_gyro_mag_sigma_deg(0.0).check(), Err(Error::OutOfRange));
    assert_eq!(Config::new().with_gyro_noise(0.01, 0.002, 100.0).check(), Err(Error::OutOfRange));
    assert_eq!(Config::new().with_gyro_noise(0.02, 0.001, 2.0).with_gyro_mag_sigma_deg(5.0).check(), Ok(()));
    let mut fusion = Fusion::new(&Config::new()).unwrap();
    let s = SampleSet::new(0.0, &sensor_fields(Config::new().mounting(), 0.0))
        .unwrap()
        .with_gyro([f64::NAN, 0.0, 0.0]);
    assert_eq!(fusion.update(&s).err(), Some(Error::NotFinite));
}

#[test]
fn dipole_method_and_heading_sources_map_both_ways() {
    let c = Config::new().with_method(Method::Dipole);
    assert_eq!(c.method(), Some(Method::Dipole));
    assert_eq!(c.as_raw().method, skewmag::sys::SKEWMAG_METHOD_DIPOLE);
    let mut raw = *Output::default().as_raw();
    for (v, want) in [
        (skewmag::sys::SKEWMAG_HEADING_FUSION, Some(HeadingSource::Fusion)),
        (skewmag::sys::SKEWMAG_HEADING_DIPOLE, Some(HeadingSource::Dipole)),
        (skewmag::sys::SKEWMAG_HEADING_GYRO, Some(HeadingSource::Gyro)),
        (skewmag::sys::SKEWMAG_HEADING_HELD, Some(HeadingSource::Held)),
        (77, None),
    ] {
        raw.heading_source = v;
        let o: Output = unsafe { std::mem::transmute(raw) };
        assert_eq!(o.heading_source(), want);
    }
}
