//! State that must survive a restart or a power cut: the lifetime distance and the learned calibration
//! (biases, odometer scale, mounting, and the learned aiding terms: IMU white noise, GNSS floors, GNSS
//! latency; [`ecu::calibration::Calibration`]).
//!
//! The file is written atomically: the new content goes to a temporary file in the same directory, which
//! is flushed to disk (`fsync`), renamed over the old file (atomic on POSIX file systems), and the directory
//! is synced so the rename itself is durable. A crash at any moment leaves either the old or the new file,
//! never a mix. The content is JSON followed by a line `fnv1a64=<hex>` over the JSON bytes, so a file damaged
//! by anything else (a bad sector, a manual edit) is detected and reported instead of trusted.
//!
//! Nothing here destroys data. Only a file that was read and failed to parse is corrupt: it is moved to
//! `<path>.corrupt.<n>`, never over an earlier one. Anything else (a directory, FIFO, device or symbolic
//! link at the path, a file over [`MAX_FILE_BYTES`], one this user cannot read) is an error that leaves the
//! file in place, and [`save`] refuses to replace it. [`check_path`] finds these before start-up. Reads are
//! bounded and never block; the temporary file is created `O_CREAT|O_EXCL|O_NOFOLLOW`.

use crate::config::files::kind_of;
use std::io::Write;
use std::path::{Path, PathBuf};

use ecu::calibration::Calibration;
use serde::{Deserialize, Serialize};

/// The format version [`encode`] writes.
pub const VERSION: u32 = 5;

/// The persisted state, version 5. Version 4 is the same without the calibration's `squat` (the body's
/// pitch per longitudinal acceleration) and is read as a calibration without one: the filter starts from
/// its prior. Version 3 is version 4 without the calibration's `aiding` block (the
/// learned IMU noise, GNSS floors and latency) and is read as a calibration without one: the learners
/// start cold. Version 2 also lacks the calibration's `sigma`, and is read as a calibration whose sigmas
/// are unknown: restored with the configured prior sigmas.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PersistedState {
    /// Format version (5; 4, 3 and 2 are read too, 1 for its distance).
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

/// The largest state file read, bytes. A real one is under 1 KiB (JSON of a few numbers); anything larger
/// is not ours and is left alone instead of being read whole.
pub const MAX_FILE_BYTES: u64 = 64 * 1024;

/// The largest lifetime distance accepted, m (10 million km: fifty times a long vehicle life). A larger
/// value, up to 1e308, is damage that a valid checksum cannot make true.
pub const MAX_DISTANCE_M: f64 = 1e10;

/// Why a state file was not used or not written. Only [`PersistError::Corrupt`] means the file was read
/// and is damaged; every other variant leaves the file where and as it is.
#[derive(Debug, thiserror::Error)]
pub enum PersistError {
    /// An operating-system call failed (`op` says which: opening, reading, creating the temporary file...).
    #[error("{path}: {op}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What was being done.
        op: &'static str,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// It was read and is damaged or not ours.
    #[error("{path}: corrupt state file: {why}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// It is not a regular file (a directory, FIFO, device, socket or symbolic link): not read, not replaced.
    #[error("{path}: is {kind}, not a regular file; left as it is")]
    NotRegular {
        /// The path.
        path: PathBuf,
        /// What it is.
        kind: &'static str,
    },
    /// It is larger than any state file: not read, not replaced.
    #[error("{path}: {len} bytes, more than the {max} bytes a state file can have; left as it is")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size, bytes.
        len: u64,
        /// [`MAX_FILE_BYTES`].
        max: u64,
    },
    /// The state file's directory is missing, not a directory, or not writable and searchable by this user.
    #[error("{path}: state directory {why}")]
    Directory {
        /// The directory.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A state that [`save`] refuses to write because [`load`] would refuse to read it back.
    #[error("{path}: not saved: {why}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with the state.
        why: String,
    },
    /// The path names no file (it is empty or ends in `..` or `/`).
    #[error("{path}: names no file")]
    NoFileName {
        /// The path.
        path: PathBuf,
    },
}

/// The error of [`load`] and [`restore`] (the name it had before saves shared it).
pub type LoadError = PersistError;

impl PersistError {
    fn io<'a>(path: &'a Path, op: &'static str) -> impl FnOnce(std::io::Error) -> Self + 'a {
        move |source| Self::Io { path: path.to_owned(), op, source }
    }

    /// Whether the file was read and found damaged (the only case [`restore`] moves it aside).
    pub fn is_corrupt(&self) -> bool {
        matches!(self, Self::Corrupt { .. })
    }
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
pub fn decode(bytes: &[u8], path: &Path) -> Result<PersistedState, PersistError> {
    let corrupt = |why: String| PersistError::Corrupt { path: path.to_owned(), why };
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
        2..=4 => {
            let mut o: PersistedState = serde_json::from_str(body).map_err(|e| corrupt(e.to_string()))?;
            if version == 2 && o.calibration.is_some_and(|c| c.sigma.is_some()) {
                return Err(corrupt("a version-2 file has no calibration sigma".into()));
            }
            if version <= 3 && o.calibration.is_some_and(|c| c.aiding.is_some()) {
                return Err(corrupt(format!("a version-{version} file has no calibration aiding block")));
            }
            if o.calibration.is_some_and(|c| c.squat.is_some()) {
                return Err(corrupt(format!("a version-{version} file has no calibration squat")));
            }
            o.version = version as u32;
            o
        }
        v if v == u64::from(VERSION) => serde_json::from_str(body).map_err(|e| corrupt(e.to_string()))?,
        other => return Err(corrupt(format!("version {other} is not 1, 2, 3, 4 or {VERSION}"))),
    };
    check_state(&s).map_err(corrupt)?;
    Ok(s)
}

/// The bounds a state must meet to be saved or restored: a distance in [0, [`MAX_DISTANCE_M`]] m, a save
/// time not before the clock's epoch, a calibration within its plausible bounds.
fn check_state(s: &PersistedState) -> Result<(), String> {
    if !(s.total_distance_m >= 0.0 && s.total_distance_m <= MAX_DISTANCE_M) {
        let d = s.total_distance_m;
        let shown = if d.is_finite() && d.abs() >= 1e6 { format!("{d:e}") } else { format!("{d}") };
        return Err(format!("total distance {shown} m is not in [0, {MAX_DISTANCE_M:e}] m"));
    }
    if s.saved_at_ns < 0 {
        return Err(format!("save time {} ns is before the clock's epoch", s.saved_at_ns));
    }
    if let Some(part) = s.calibration.and_then(|c| c.implausible_part()) {
        return Err(format!("calibration {part} out of its plausible bounds"));
    }
    Ok(())
}

/// What [`restore`] did at start-up, for the service to report. (Its `State` variant is large since the
/// calibration holds the learned aiding terms, about 0.4 KiB: one value per start, not worth a box.)
#[derive(Debug)]
#[allow(clippy::large_enum_variant)]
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
    /// The state could not be used: the service starts from defaults. A corrupt file (read, damaged) was
    /// moved to `<path>.corrupt.<n>` (`moved_to`); any other error (unreadable, not a regular file, too
    /// large) left the file in place (`moved_to` is `None`), and [`save`] refuses to replace it, so its
    /// content survives until someone fixes the cause.
    Unusable {
        /// Why.
        error: PersistError,
        /// Where the corrupt file now is (for diagnosis), when it was moved.
        moved_to: Option<PathBuf>,
    },
}

/// Loads `path` into the pipeline at start-up: the lifetime distance always, the calibration into the
/// estimator when it takes one. Temporary files that a killed process left behind are removed first. A
/// corrupt file changes nothing (defaults) and is renamed to `<path>.corrupt.<n>`, the first `n` from 1
/// not yet taken, so neither the next save nor a later corrupt file destroys the evidence.
pub fn restore(path: &Path, pipe: &mut crate::pipeline::Pipeline) -> Restored {
    restore_at(path, pipe, None)
}

/// [`restore`], with the calibration's sigmas grown for the time since the save
/// ([`Calibration::aged`] with `now_ns - saved_at_ns`, both on the wall clock) when `now_ns` is given.
pub fn restore_at(path: &Path, pipe: &mut crate::pipeline::Pipeline, now_ns: Option<i64>) -> Restored {
    remove_stale_temps(path);
    match load(path) {
        Ok(None) => Restored::Fresh,
        Ok(Some(state)) => {
            pipe.total_distance_base_m = state.total_distance_m;
            let age_s = now_ns.map_or(0.0, |n| ecu::time::ns_to_s(n.saturating_sub(state.saved_at_ns)));
            let calibration_taken = state.calibration.is_some_and(|c| pipe.restore_calibration(&c.aged(age_s)));
            Restored::State { state, calibration_taken }
        }
        Err(error) if error.is_corrupt() => {
            let moved_to = match move_aside(path) {
                Ok(to) => Some(to),
                Err(e) => {
                    tracing::error!(path = %path.display(), error = %e, "cannot move the corrupt state file aside");
                    None
                }
            };
            Restored::Unusable { error, moved_to }
        }
        Err(error) => Restored::Unusable { error, moved_to: None },
    }
}

/// `<path>.corrupt.<n>`.
pub fn aside_path(path: &Path, n: u32) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(format!(".corrupt.{n}"));
    PathBuf::from(s)
}

/// Moves `path` to the first free `<path>.corrupt.<n>`: a hard link that fails rather than replace an
/// existing name, then the unlink of `path`.
fn move_aside(path: &Path) -> Result<PathBuf, PersistError> {
    for n in 1..=10_000 {
        let to = aside_path(path, n);
        match std::fs::hard_link(path, &to) {
            Ok(()) => {
                std::fs::remove_file(path).map_err(PersistError::io(path, "removing the corrupt file after linking it aside"))?;
                return Ok(to);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(source) => return Err(PersistError::Io { path: to, op: "linking the corrupt file aside", source }),
        }
    }
    Err(PersistError::Directory { path: path.to_owned(), why: "holds 10000 corrupt files already".into() })
}

/// Loads the state: `Ok(None)` when there is no file yet. The file is opened without following a
/// symbolic link and without blocking (a FIFO does not hang start-up), must be a regular file of at most
/// [`MAX_FILE_BYTES`], and is read at most that far.
pub fn load(path: &Path) -> Result<Option<PersistedState>, PersistError> {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    let flags = (nix::fcntl::OFlag::O_NOFOLLOW | nix::fcntl::OFlag::O_NONBLOCK).bits();
    let file = match std::fs::OpenOptions::new().read(true).custom_flags(flags).open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) if e.raw_os_error() == Some(nix::libc::ELOOP) => {
            return Err(PersistError::NotRegular { path: path.to_owned(), kind: "a symbolic link" });
        }
        Err(source) => return Err(PersistError::Io { path: path.to_owned(), op: "opening", source }),
    };
    let meta = file.metadata().map_err(PersistError::io(path, "reading the metadata"))?;
    if !meta.file_type().is_file() {
        return Err(PersistError::NotRegular { path: path.to_owned(), kind: kind_of(meta.file_type()) });
    }
    let too_large = |len| PersistError::TooLarge { path: path.to_owned(), len, max: MAX_FILE_BYTES };
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(PersistError::io(path, "reading"))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(bytes.len() as u64));
    }
    decode(&bytes, path).map(Some)
}

/// The state file's directory and file name.
fn split(path: &Path) -> Result<(&Path, &std::ffi::OsStr), PersistError> {
    let name = path.file_name().ok_or_else(|| PersistError::NoFileName { path: path.to_owned() })?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    Ok((dir, name))
}

/// Whether this user may do `mode` (`R_OK`, `W_OK`, `X_OK`) on `path`.
fn may(path: &Path, mode: nix::unistd::AccessFlags) -> bool {
    nix::unistd::access(path, mode).is_ok()
}

/// Checks what start-up and every save need, without changing anything: the directory exists, is a
/// directory and this user may create and rename files in it; the state file is absent or a regular,
/// readable file of at most [`MAX_FILE_BYTES`] (never a directory, FIFO, device or symbolic link).
/// `navd check-config` and `navd run` refuse a `persist.path` that fails this.
pub fn check_path(path: &Path) -> Result<(), PersistError> {
    use nix::unistd::AccessFlags;
    let (dir, _) = split(path)?;
    let dir_err = |why: String| PersistError::Directory { path: dir.to_owned(), why };
    match std::fs::metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(dir_err("does not exist".into())),
        Err(source) => return Err(PersistError::Io { path: dir.to_owned(), op: "reading the directory's metadata", source }),
        Ok(m) if !m.is_dir() => return Err(dir_err(format!("is {}", kind_of(m.file_type())))),
        Ok(_) => {}
    }
    if !may(dir, AccessFlags::W_OK | AccessFlags::X_OK) {
        use std::os::unix::fs::MetadataExt;
        let uid = std::fs::metadata("/proc/self").map_or_else(|_| "unknown".to_owned(), |m| m.uid().to_string());
        return Err(dir_err(format!("is not writable by this user (uid {uid})")));
    }
    check_replaceable(path)
}

/// The file at `path` may be replaced: it is absent, or a regular file that [`load`] can read. Anything
/// else holds data that a save would destroy.
fn check_replaceable(path: &Path) -> Result<(), PersistError> {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(source) => return Err(PersistError::Io { path: path.to_owned(), op: "reading the metadata", source }),
    };
    if !meta.file_type().is_file() {
        return Err(PersistError::NotRegular { path: path.to_owned(), kind: kind_of(meta.file_type()) });
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(PersistError::TooLarge { path: path.to_owned(), len: meta.len(), max: MAX_FILE_BYTES });
    }
    if !may(path, nix::unistd::AccessFlags::R_OK) {
        let source = std::io::Error::from(std::io::ErrorKind::PermissionDenied);
        return Err(PersistError::Io { path: path.to_owned(), op: "checking it is readable (it is kept, not replaced)", source });
    }
    Ok(())
}

fn temp_prefix(name: &std::ffi::OsStr) -> String {
    format!(".{}.tmp.", name.to_string_lossy())
}

/// Removes `.<name>.tmp.<pid>` files in the state directory whose process is gone (a save cut by SIGKILL
/// or a power cut) or is this one. A symbolic link of that name is removed itself, never its target.
pub fn remove_stale_temps(path: &Path) -> usize {
    let Ok((dir, name)) = split(path) else { return 0 };
    let prefix = temp_prefix(name);
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    let mut removed = 0;
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(pid) = file.to_str().and_then(|f| f.strip_prefix(&prefix)).and_then(|p| p.parse::<u32>().ok()) else { continue };
        let alive = pid != std::process::id() && Path::new("/proc").join(pid.to_string()).exists();
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if alive || is_dir {
            continue;
        }
        match std::fs::remove_file(entry.path()) {
            Ok(()) => {
                tracing::warn!(path = %entry.path().display(), "removed a stale temporary state file");
                removed += 1;
            }
            Err(e) => tracing::error!(path = %entry.path().display(), error = %e, "cannot remove a stale temporary state file"),
        }
    }
    removed
}

/// Creates the temporary file with `O_CREAT | O_EXCL | O_NOFOLLOW`: never opens an existing file or follows
/// a planted symbolic link. One of our pid's name already there is stale (an earlier process with the same
/// pid, or planted): it is unlinked (a link itself, never its target) and creation is tried once more.
fn create_temp(tmp: &Path) -> Result<std::fs::File, PersistError> {
    use std::os::unix::fs::OpenOptionsExt;
    let open = || {
        std::fs::OpenOptions::new().write(true).create_new(true).mode(0o644).custom_flags(nix::fcntl::OFlag::O_NOFOLLOW.bits()).open(tmp)
    };
    match open() {
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            std::fs::remove_file(tmp).map_err(PersistError::io(tmp, "removing a stale temporary file"))?;
            open().map_err(PersistError::io(tmp, "creating the temporary file"))
        }
        other => other.map_err(PersistError::io(tmp, "creating the temporary file")),
    }
}

/// Saves atomically: a new temporary file (see [`create_temp`]), fsync, rename over `path`, fsync of the
/// directory. Refuses (and changes nothing) when `path` is something a save would destroy: a directory, a
/// FIFO, a symbolic link, a file too large or unreadable (see [`check_path`]). The error says which step
/// failed on which path.
pub fn save(path: &Path, state: &PersistedState) -> Result<(), PersistError> {
    let (dir, name) = split(path)?;
    check_state(state).map_err(|why| PersistError::Invalid { path: path.to_owned(), why })?;
    check_replaceable(path)?;
    let tmp = dir.join(format!("{}{}", temp_prefix(name), std::process::id()));
    let written = create_temp(&tmp).and_then(|mut f| {
        f.write_all(&encode(state)).map_err(PersistError::io(&tmp, "writing the temporary file"))?;
        f.sync_all().map_err(PersistError::io(&tmp, "syncing the temporary file"))
    });
    let renamed = written.and_then(|()| std::fs::rename(&tmp, path).map_err(PersistError::io(path, "renaming the temporary file over it")));
    if let Err(e) = renamed {
        // Best effort: the temporary file may not exist (creation failed); the error reported is `e`.
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::File::open(dir).and_then(|d| d.sync_all()).map_err(PersistError::io(dir, "syncing the directory"))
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
        // Version 5, or a calibration out of bounds behind a valid checksum, is refused.
        for bad in [body.replace("\"version\": 1", "\"version\": 5"), "{\"version\": 2, \"total_distance_m\": 1.0, \"calibration\": {\"accel_bias_mps2\": [9.0, 0.0, 0.0], \"gyro_bias_radps\": [0.0, 0.0, 0.0], \"odometer_scale_error\": 0.0, \"mount_pitch_rad\": 0.0, \"mount_yaw_rad\": 0.0, \"yaw_rate_offset_radps\": 0.0}, \"saved_at_ns\": 0}".to_owned()] {
            let file = format!("{bad}\nfnv1a64={:016x}\n", fnv1a64(bad.as_bytes()));
            assert!(matches!(decode(file.as_bytes(), Path::new("x")), Err(LoadError::Corrupt { .. })), "{bad}");
        }
    }

    /// A file as version 2 wrote it (a calibration without sigmas): its distance and calibration are read,
    /// the sigmas unknown; a version-2 file that has sigmas is not one version 2 wrote.
    #[test]
    fn version_2_files_are_still_read() {
        let cal = "{\"accel_bias_mps2\": [0.01, 0.0, 0.0], \"gyro_bias_radps\": [0.0, 0.0, 0.001], \"odometer_scale_error\": 0.012, \"mount_pitch_rad\": 0.0, \"mount_yaw_rad\": 0.02, \"yaw_rate_offset_radps\": 0.0}";
        let body = format!("{{\"version\": 2, \"total_distance_m\": 81234.5, \"calibration\": {cal}, \"saved_at_ns\": 42}}");
        let file = format!("{body}\nfnv1a64={:016x}\n", fnv1a64(body.as_bytes()));
        let s = decode(file.as_bytes(), Path::new("v2.json")).unwrap();
        assert_eq!(s.version, 2);
        assert_eq!(s.total_distance_m, 81234.5);
        let c = s.calibration.unwrap();
        assert_eq!((c.odometer_scale_error, c.mount_yaw_rad, c.sigma), (0.012, 0.02, None));
        let with_sigma = Calibration { sigma: Some(ecu::calibration::CalibrationSigma { accel_bias_mps2: [0.01; 3], gyro_bias_radps: [1e-4; 3], odometer_scale_error: 1e-3, mount_pitch_rad: 1e-3, mount_yaw_rad: 1e-3, yaw_rate_offset_radps: 1e-4 }), ..c };
        let v3 = PersistedState { version: 3, calibration: Some(with_sigma), ..s };
        let dir = std::env::temp_dir().join(format!("navd-persist-v2-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("state.json");
        save(&p, &v3).unwrap();
        assert_eq!(load(&p).unwrap(), Some(v3), "version 3 keeps the sigmas");
        let forged = String::from_utf8(encode(&v3)).unwrap().replace("\"version\": 3", "\"version\": 2");
        let forged_body = forged.rsplit_once("\nfnv1a64=").unwrap().0;
        let forged = format!("{forged_body}\nfnv1a64={:016x}\n", fnv1a64(forged_body.as_bytes()));
        assert!(decode(forged.as_bytes(), &p).is_err());
    }

    fn learned_aiding() -> ecu::calibration::LearnedAiding {
        use ecu::calibration::{LearnedAiding, LearnedGnssLatency, LearnedImuNoise};
        LearnedAiding {
            imu_noise: Some(LearnedImuNoise { gyro_arw_radps_per_sqrt_hz: [1.2e-3, 1.1e-3, 8e-4], accel_vrw_mps2_per_sqrt_hz: [0.011, 0.012, 0.018], allan_differences: 57.0 }),
            gnss_pos_std_floor_m: 0.42,
            gnss_vel_std_floor_mps: 0.07,
            gnss_latency: Some(LearnedGnssLatency { latency_s: 0.148, latency_std_s: 0.011 }),
        }
    }

    /// The current version keeps the aiding block to the bit; a version-3 file (as version 3 wrote it: a
    /// calibration with sigmas and no aiding block) reads as one without; a version-3 file with an aiding
    /// block is not one version 3 wrote.
    #[test]
    fn version_4_keeps_the_aiding_block_and_version_3_files_are_still_read() {
        let cal = Calibration { odometer_scale_error: 0.012, aiding: Some(learned_aiding()), ..Default::default() };
        let s = PersistedState { version: VERSION, total_distance_m: 9.5, calibration: Some(cal), saved_at_ns: 3 };
        assert_eq!(VERSION, 5);
        let bytes = encode(&s);
        assert_eq!(decode(&bytes, Path::new("v4.json")).unwrap(), s);
        let text = String::from_utf8(bytes).unwrap();
        assert!(text.contains("\"gyro_arw_radps_per_sqrt_hz\"") && text.contains("\"latency_std_s\": 0.011"), "{text}");
        let sigma = "{\"accel_bias_mps2\": [0.01, 0.01, 0.01], \"gyro_bias_radps\": [1e-4, 1e-4, 1e-4], \"odometer_scale_error\": 0.001, \"mount_pitch_rad\": 0.001, \"mount_yaw_rad\": 0.001, \"yaw_rate_offset_radps\": 0.0001}";
        let cal3 = format!("{{\"accel_bias_mps2\": [0.01, 0.0, 0.0], \"gyro_bias_radps\": [0.0, 0.0, 0.001], \"odometer_scale_error\": 0.012, \"mount_pitch_rad\": 0.0, \"mount_yaw_rad\": 0.02, \"yaw_rate_offset_radps\": 0.0, \"sigma\": {sigma}}}");
        let body = format!("{{\"version\": 3, \"total_distance_m\": 777.0, \"calibration\": {cal3}, \"saved_at_ns\": 42}}");
        let file = format!("{body}\nfnv1a64={:016x}\n", fnv1a64(body.as_bytes()));
        let v3 = decode(file.as_bytes(), Path::new("v3.json")).unwrap();
        assert_eq!(v3.version, 3);
        let c = v3.calibration.unwrap();
        assert!(c.sigma.is_some() && c.aiding.is_none(), "{c:?}");
        let forged = String::from_utf8(encode(&s)).unwrap().replace("\"version\": 5", "\"version\": 3");
        let forged_body = forged.rsplit_once("\nfnv1a64=").unwrap().0;
        let forged = format!("{forged_body}\nfnv1a64={:016x}\n", fnv1a64(forged_body.as_bytes()));
        let e = decode(forged.as_bytes(), Path::new("x")).unwrap_err();
        assert!(e.to_string().contains("a version-3 file has no calibration aiding block"), "{e}");
    }

    /// Re-signs `body` (the checksum line of [`encode`]).
    fn signed(body: &str) -> String {
        format!("{body}\nfnv1a64={:016x}\n", fnv1a64(body.as_bytes()))
    }

    /// Version 5 keeps the squat gain to the bit; a version-4 file (the same without it) reads as a
    /// calibration without one; a version-4 file with one is not one version 4 wrote; an implausible gain
    /// is refused by name.
    #[test]
    fn version_5_keeps_the_squat_and_version_4_files_are_still_read() {
        use ecu::calibration::LearnedSquat;
        let squat = LearnedSquat { rad_per_mps2: 5.8e-3, std_rad_per_mps2: 2.6e-4 };
        let cal = Calibration { odometer_scale_error: 0.012, aiding: Some(learned_aiding()), squat: Some(squat), ..Default::default() };
        let s = PersistedState { version: VERSION, total_distance_m: 9.5, calibration: Some(cal), saved_at_ns: 3 };
        let text = String::from_utf8(encode(&s)).unwrap();
        assert_eq!(decode(text.as_bytes(), Path::new("v5.json")).unwrap(), s);
        assert!(text.contains("\"rad_per_mps2\": 0.0058"), "{text}");
        let body = text.rsplit_once("\nfnv1a64=").unwrap().0;
        let v4 = signed(&body.replace("\"version\": 5", "\"version\": 4"));
        let e = decode(v4.as_bytes(), Path::new("x")).unwrap_err();
        assert!(e.to_string().contains("a version-4 file has no calibration squat"), "{e}");
        let plain = Calibration { squat: None, ..cal };
        let v4_body = String::from_utf8(encode(&PersistedState { calibration: Some(plain), ..s })).unwrap();
        let v4_body = v4_body.rsplit_once("\nfnv1a64=").unwrap().0.replace("\"version\": 5", "\"version\": 4");
        assert!(!v4_body.contains("squat\": {"), "{v4_body}");
        let back = decode(signed(&v4_body).as_bytes(), Path::new("v4.json")).unwrap();
        assert_eq!((back.version, back.calibration), (4, Some(plain)));
        // (a NaN is written as null by JSON and refused by the parser: the implausible case is a number)
        for bad in [LearnedSquat { rad_per_mps2: 0.2, ..squat }, LearnedSquat { std_rad_per_mps2: 0.0, ..squat }, LearnedSquat { std_rad_per_mps2: 1.0, ..squat }] {
            let s = PersistedState { calibration: Some(Calibration { squat: Some(bad), ..cal }), ..s };
            let e = decode(&encode(&s), Path::new("x")).unwrap_err();
            assert!(e.is_corrupt() && e.to_string().contains("calibration squat out of its plausible bounds"), "{e}");
        }
    }

    /// An implausible aiding term behind a valid checksum is refused on reading, and a save refuses to
    /// write it, each naming the term.
    #[test]
    fn implausible_aiding_terms_are_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("navd-persist-v4-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("state.json");
        type Damage = fn(&mut ecu::calibration::LearnedAiding);
        let cases: [(Damage, &str); 4] = [
            (|a| a.imu_noise.as_mut().map_or((), |n| n.gyro_arw_radps_per_sqrt_hz[1] = 1.0), "aiding.imu_noise.gyro_arw_radps_per_sqrt_hz"),
            (|a| a.imu_noise.as_mut().map_or((), |n| n.allan_differences = 0.0), "aiding.imu_noise.allan_differences"),
            (|a| a.gnss_vel_std_floor_mps = -0.1, "aiding.gnss_vel_std_floor_mps"),
            (|a| a.gnss_latency.as_mut().map_or((), |l| l.latency_s = 3.0), "aiding.gnss_latency.latency_s"),
        ];
        for (damage, name) in cases {
            let mut a = learned_aiding();
            damage(&mut a);
            let s = PersistedState { version: VERSION, total_distance_m: 1.0, calibration: Some(Calibration { aiding: Some(a), ..Default::default() }), saved_at_ns: 0 };
            let e = decode(&encode(&s), &p).unwrap_err();
            assert!(e.is_corrupt(), "{e}");
            assert!(e.to_string().contains(&format!("calibration {name} out of its plausible bounds")), "{e}");
            let e = save(&p, &s).unwrap_err();
            assert!(matches!(e, PersistError::Invalid { .. }) && e.to_string().contains(name), "{e}");
        }
        assert!(!p.exists(), "nothing written");
    }
}
