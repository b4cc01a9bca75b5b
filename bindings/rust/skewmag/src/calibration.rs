//! The calibration file (`include/skewmag/calibration.h`): per-sensor
//! hard/soft iron and misalignment as UTF-8 text, read and written by the
//! library, and loaded straight into a [`Fusion`].
//!
//! Errors carry the library's reason ("line N: ...") beside the code.

use core::fmt;
use std::ffi::CString;

use crate::{sys, Calibration, Error, Fusion, MAX_SENSORS};

/// A calibration-file call failed: the code and the library's message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileError {
    /// The status (`Parse`, `Io`, `SensorCount`, ...).
    pub error: Error,
    /// The library's reason, e.g. "line 4: soft_iron is not symmetric ...".
    pub message: String,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.message.is_empty() {
            self.error.fmt(f)
        } else {
            write!(f, "{}: {}", self.error, self.message)
        }
    }
}

impl std::error::Error for FileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

const MESSAGE: usize = 512;

fn finish(status: sys::skewmag_status, message: &[u8; MESSAGE]) -> Result<(), FileError> {
    match Error::from_code(status) {
        None => Ok(()),
        Some(error) => {
            let end = message.iter().position(|&b| b == 0).unwrap_or(MESSAGE);
            Err(FileError { error, message: String::from_utf8_lossy(&message[..end]).into_owned() })
        }
    }
}

fn c_path(path: &std::path::Path) -> Result<CString, FileError> {
    let s = path.to_str().ok_or(FileError { error: Error::InvalidArgument, message: "path is not UTF-8".into() })?;
    CString::new(s).map_err(|_| FileError { error: Error::InvalidArgument, message: "path contains NUL".into() })
}

fn array() -> [Calibration; MAX_SENSORS] {
    [Calibration::default(); MAX_SENSORS]
}

/// Parses a calibration file's text into one calibration per sensor.
pub fn parse(text: &str) -> Result<Vec<Calibration>, FileError> {
    let mut cal = array();
    let (mut n, mut msg) = (0u32, [0u8; MESSAGE]);
    let st = unsafe {
        sys::skewmag_calibration_file_parse(
            text.as_ptr().cast(),
            text.len(),
            cal.as_mut_ptr().cast(),
            MAX_SENSORS as u32,
            &mut n,
            msg.as_mut_ptr().cast(),
            MESSAGE,
        )
    };
    finish(st, &msg)?;
    Ok(cal[..n as usize].to_vec())
}

/// Reads a calibration file.
pub fn load(path: impl AsRef<std::path::Path>) -> Result<Vec<Calibration>, FileError> {
    let p = c_path(path.as_ref())?;
    let mut cal = array();
    let (mut n, mut msg) = (0u32, [0u8; MESSAGE]);
    let st = unsafe {
        sys::skewmag_calibration_file_load(p.as_ptr(), cal.as_mut_ptr().cast(), MAX_SENSORS as u32, &mut n, msg.as_mut_ptr().cast(), MESSAGE)
    };
    finish(st, &msg)?;
    Ok(cal[..n as usize].to_vec())
}

/// Writes one calibration per sensor (1..=8) to a file.
pub fn save(path: impl AsRef<std::path::Path>, calibrations: &[Calibration]) -> Result<(), FileError> {
    let p = c_path(path.as_ref())?;
    let mut msg = [0u8; MESSAGE];
    let st = unsafe {
        sys::skewmag_calibration_file_save(
            p.as_ptr(),
            calibrations.as_ptr().cast(),
            u32::try_from(calibrations.len()).unwrap_or(u32::MAX),
            msg.as_mut_ptr().cast(),
            MESSAGE,
        )
    };
    finish(st, &msg)
}

impl Fusion<'_> {
    /// Loads a calibration file and sets every sensor's calibration, all or
    /// nothing (`skewmag_fusion_load_calibration_file`).
    pub fn load_calibration_file(&mut self, path: impl AsRef<std::path::Path>) -> Result<(), FileError> {
        let p = c_path(path.as_ref())?;
        let mut msg = [0u8; MESSAGE];
        let st = unsafe { sys::skewmag_fusion_load_calibration_file(self.as_ptr(), p.as_ptr(), msg.as_mut_ptr().cast(), MESSAGE) };
        finish(st, &msg)
    }
}
