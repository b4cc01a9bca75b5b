// The generated Error enum against the library actually loaded: every code
// the library names maps to a known variant with the same name, and back.
use super::*;

fn lib_name(code: i32) -> &'static str {
    static_str(unsafe { sys::skewmag_status_name(code) })
}

#[test]
fn every_library_code_has_a_variant() {
    let mut seen = 0;
    for code in -1000..0 {
        let name = lib_name(code);
        let e = Error::from_code(code).expect("negative codes are errors");
        if name == "UNKNOWN" {
            assert_eq!(e, Error::Unknown(code));
            continue;
        }
        seen += 1;
        assert_ne!(e, Error::Unknown(code), "library code {code} ({name}) has no variant");
        assert_eq!(e.name(), name);
        assert_eq!(e.code(), code);
    }
    assert!(seen >= 24, "the header has at least 24 error codes, saw {seen}");
    assert_eq!(Error::from_code(0), None);
    assert_eq!(lib_name(0), "OK");
}

#[test]
fn display_uses_the_library_message() {
    let text = Error::SensorCount.to_string();
    assert_eq!(text, "the sensor count does not match the handle's (SKEWMAG_ERR_SENSOR_COUNT)");
    let boxed: Box<dyn std::error::Error> = Box::new(Error::Bus);
    assert!(boxed.to_string().starts_with("the bus transfer failed"));
    assert_eq!(Error::Unknown(-9999).to_string(), "unknown status (SKEWMAG_UNKNOWN)");
}
