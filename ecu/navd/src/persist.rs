//! State that must survive a restart or a power cut: the lifetime distance and the learned calibration.
//!
//! The file is written atomically: the new content goes to a temporary file in the same directory, which
//! is flushed to disk (`fsync`), renamed over the old file (atomic on POSIX file systems), and the directory
//! is synced so the rename itself is durable. A crash at any moment leaves either the old or the new file,
//! never a mix. The content is JSON followed by a line `fnv1a64=<hex>` over the JSON bytes, so a file damaged
//! by anything else (a bad sector, a manual edit) is detected and reported instead of trusted.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The persisted state, version 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PersistedState {
    /// Format version (1).
    pub version: u32,
    /// Lifetime distance travelled, m.
    pub total_distance_m: f64,
    /// Last accelerometer bias estimate in FRD, m/s^2.
    pub accel_bias_frd_mps2: [f64; 3],
    /// Last gyro bias estimate in FRD, rad/s.
    pub gyro_bias_frd_radps: [f64; 3],
    /// Last forward accelerometer scale factor error, when the estimator learns it.
    pub accel_scale_x: Option<f64>,
    /// Frame-clock time of the estimate saved, ns.
    pub saved_at_ns: i64,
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
    let s: PersistedState = serde_json::from_str(body).map_err(|e| corrupt(e.to_string()))?;
    if s.version != 1 {
        return Err(corrupt(format!("version {} is not 1", s.version)));
    }
    if !(s.total_distance_m.is_finite() && s.total_distance_m >= 0.0) {
        return Err(corrupt("total distance is not a finite non-negative number".into()));
    }
    Ok(s)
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
        let s = PersistedState { version: 1, total_distance_m: 12_345.678, accel_bias_frd_mps2: [0.01, -0.02, 0.03], ..Default::default() };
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
}
