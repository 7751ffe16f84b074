//! State that must survive a restart or a power cut: the lifetime distance and the learned calibration
//! (biases, odometer scale, mounting; [`ecu::calibration::Calibration`]).
//!
//! The file is written atomically: the new content goes to a temporary file in the same directory, which
//! is flushed to disk (`fsync`), renamed over the old file (atomic on POSIX file systems), and the directory
//! is synced so the rename itself is durable. A crash at any moment leaves either the old or the new file,
//! never a mix. The content is JSON followed by a line `fnv1a64=<hex>` over the JSON bytes, so a file damaged
//! by anything else (a bad sector, a manual edit) is detected and reported instead of trusted.

use std::io::Write;
use std::path::{Path, PathBuf};

use ecu::calibration::Calibration;
use serde::{Deserialize, Serialize};

/// The format version [`encode`] writes.
pub const VERSION: u32 = 2;

/// The persisted state, version 2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PersistedState {
    /// Format version (2).
    pub version: u32,
    /// Lifetime distance travelled, m.
    pub total_distance_m: f64,
    /// The estimator's learned calibration, when it learns one (see [`ecu::calibration`]).
    pub calibration: Option<Calibration>,
    /// Frame-clock time of the estimate saved, ns.
    pub saved_at_ns: i64,
}

/// Version 1 (read, never written): the lifetime distance and the last bias estimates. Its biases were
/// never restored and it lacks the odometer scale and mounting, so a version-1 file gives its distance
/// and no calibration.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct StateV1 {
    version: u32,
    total_distance_m: f64,
    #[allow(dead_code)]
    accel_bias_frd_mps2: [f64; 3],
    #[allow(dead_code)]
    gyro_bias_frd_radps: [f64; 3],
    #[allow(dead_code)]
    accel_scale_x: Option<f64>,
    saved_at_ns: i64,
}

/// Why a state file was not used.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// It could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// It is damaged or not ours.
    #[error("{path}: corrupt state file: {why}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The file's bytes for a state.
pub fn encode(state: &PersistedState) -> Vec<u8> {
    let mut body = serde_json::to_vec_pretty(state).unwrap_or_default();
    let sum = fnv1a64(&body);
    body.extend_from_slice(format!("\nfnv1a64={sum:016x}\n").as_bytes());
    body
}

/// Parses a file's bytes.
pub fn decode(bytes: &[u8], path: &Path) -> Result<PersistedState, LoadError> {
    let corrupt = |why: String| LoadError::Corrupt { path: path.to_owned(), why };
    let text = std::str::from_utf8(bytes).map_err(|_| corrupt("not UTF-8".into()))?;
    let (body, tail) = text.rsplit_once("\nfnv1a64=").ok_or_else(|| corrupt("no checksum line".into()))?;
    let want = u64::from_str_radix(tail.trim(), 16).map_err(|_| corrupt("bad checksum line".into()))?;
    if fnv1a64(body.as_bytes()) != want {
        return Err(corrupt("checksum mismatch".into()));
    }
    let json: serde_json::Value = serde_json::from_str(body).map_err(|e| corrupt(e.to_string()))?;
    let version = json.get("version").and_then(serde_json::Value::as_u64).ok_or_else(|| corrupt("no version".into()))?;
    let s = match version {
        1 => {
            let o: StateV1 = serde_json::from_str(body).map_err(|e| corrupt(e.to_string()))?;
            PersistedState { version: o.version, total_distance_m: o.total_distance_m, calibration: None, saved_at_ns: o.saved_at_ns }
        }
        v if v == u64::from(VERSION) => serde_json::from_str(body).map_err(|e| corrupt(e.to_string()))?,
        other => return Err(corrupt(format!("version {other} is neither 1 nor {VERSION}"))),
    };
    if !(s.total_distance_m.is_finite() && s.total_distance_m >= 0.0) {
        return Err(corrupt("total distance is not a finite non-negative number".into()));
    }
    if s.calibration.is_some_and(|c| !c.is_plausible()) {
        return Err(corrupt("calibration is out of its plausible bounds".into()));
    }
    Ok(s)
}

/// What [`restore`] did at start-up, for the service to report.
#[derive(Debug)]
pub enum Restored {
    /// No state file yet: a first start, from defaults.
    Fresh,
    /// The state was restored.
    State {
        /// What was loaded.
        state: PersistedState,
        /// Whether the estimator took the calibration (`false`: there was none, or this estimator
        /// learns none).
        calibration_taken: bool,
    },
    /// The file was unusable: the service starts from defaults; the file was moved aside.
    Unusable {
        /// Why.
        error: LoadError,
        /// Where the bad file now is (for diagnosis), when the move worked.
        moved_to: Option<PathBuf>,
    },
}

/// Loads `path` into the pipeline at start-up: the lifetime distance always, the calibration into the
/// estimator when it takes one. A corrupt or unreadable file changes nothing (defaults) and is renamed to
/// `<path>.corrupt` so the next save does not destroy the evidence.
pub fn restore(path: &Path, pipe: &mut crate::pipeline::Pipeline) -> Restored {
    match load(path) {
        Ok(None) => Restored::Fresh,
        Ok(Some(state)) => {
            pipe.total_distance_base_m = state.total_distance_m;
            let calibration_taken = state.calibration.is_some_and(|c| pipe.restore_calibration(&c));
            Restored::State { state, calibration_taken }
        }
        Err(error) => {
            let aside = path.with_extension("corrupt");
            let moved_to = std::fs::rename(path, &aside).ok().map(|()| aside);
            Restored::Unusable { error, moved_to }
        }
    }
}

/// Loads the state: `Ok(None)` when there is no file yet.
pub fn load(path: &Path) -> Result<Option<PersistedState>, LoadError> {
    match std::fs::read(path) {
        Ok(b) => decode(&b, path).map(Some),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(LoadError::Io { path: path.to_owned(), source }),
    }
}

/// Saves atomically (temp file, fsync, rename, fsync of the directory).
pub fn save(path: &Path, state: &PersistedState) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("state");
    let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&encode(state))?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    std::fs::File::open(dir)?.sync_all()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_damage_is_detected() {
        let dir = std::env::temp_dir().join(format!("navd-persist-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("state.json");
        assert!(load(&p).unwrap().is_none(), "no file yet");
        let cal = Calibration { accel_bias_mps2: [0.01, -0.02, 0.03], odometer_scale_error: 0.015, mount_yaw_rad: 0.02, ..Default::default() };
        let s = PersistedState { version: VERSION, total_distance_m: 12_345.678, calibration: Some(cal), saved_at_ns: 7 };
        save(&p, &s).unwrap();
        assert_eq!(load(&p).unwrap(), Some(s));
        let mut bytes = std::fs::read(&p).unwrap();
        // Any single flipped bit before the final newline is caught (body or checksum line).
        for i in 0..bytes.len() - 1 {
            bytes[i] ^= 0x01;
            assert!(decode(&bytes, &p).is_err(), "flip at {i} not detected");
            bytes[i] ^= 0x01;
        }
        // Any truncation that loses more than the final newline is caught.
        for cut in 0..bytes.len() - 1 {
            assert!(decode(&bytes[..cut], &p).is_err(), "truncation at {cut} not detected");
        }
        std::fs::write(&p, b"garbage").unwrap();
        assert!(matches!(load(&p), Err(LoadError::Corrupt { .. })));
    }

    /// A file as version 1 wrote it (fields and checksum line): its distance is read, no calibration.
    #[test]
    fn version_1_files_are_still_read() {
        let body = "{\n  \"version\": 1,\n  \"total_distance_m\": 5000.5,\n  \"accel_bias_frd_mps2\": [0.01, 0.0, 0.0],\n  \
                    \"gyro_bias_frd_radps\": [0.0, 0.0, 0.001],\n  \"accel_scale_x\": null,\n  \"saved_at_ns\": 42\n}";
        let file = format!("{body}\nfnv1a64={:016x}\n", fnv1a64(body.as_bytes()));
        let s = decode(file.as_bytes(), Path::new("v1.json")).unwrap();
        assert_eq!(s, PersistedState { version: 1, total_distance_m: 5000.5, calibration: None, saved_at_ns: 42 });
        // Version 3, or a calibration out of bounds behind a valid checksum, is refused.
        for bad in [body.replace("\"version\": 1", "\"version\": 3"), "{\"version\": 2, \"total_distance_m\": 1.0, \"calibration\": {\"accel_bias_mps2\": [9.0, 0.0, 0.0], \"gyro_bias_radps\": [0.0, 0.0, 0.0], \"odometer_scale_error\": 0.0, \"mount_pitch_rad\": 0.0, \"mount_yaw_rad\": 0.0, \"yaw_rate_offset_radps\": 0.0}, \"saved_at_ns\": 0}".to_owned()] {
            let file = format!("{bad}\nfnv1a64={:016x}\n", fnv1a64(bad.as_bytes()));
            assert!(matches!(decode(file.as_bytes(), Path::new("x")), Err(LoadError::Corrupt { .. })), "{bad}");
        }
    }
}
