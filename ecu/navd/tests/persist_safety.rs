//! Persistence never destroys data (issue #14, item 3). Only a file that was read and failed to parse is
//! corrupt and moved aside (to `<path>.corrupt.<n>`, never over an earlier one); a directory, a FIFO, a
//! file too large to be ours or one this user cannot read is an error that leaves it in place, and saves
//! refuse to replace it. The temporary file never follows a planted symbolic link, stale ones are removed
//! at start-up, absurd values behind a valid checksum are refused, and `navd run` as an unprivileged user
//! or with a missing state directory stops at start with an error naming the path.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use navd::config::Config;
use navd::persist::{self, PersistError, PersistedState, Restored};
use navd::pipeline::Pipeline;

fn here() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("navd-persist-safety-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn pipeline() -> Pipeline {
    let cfg = Config::from_toml(&std::fs::read_to_string(here().join("config/demo.toml")).unwrap(), &here().join("config")).unwrap();
    Pipeline::new(&cfg, 10.0).unwrap()
}

fn state(d: f64) -> PersistedState {
    PersistedState { version: persist::VERSION, total_distance_m: d, calibration: None, saved_at_ns: 1_700_000_000_000_000_000 }
}

/// `restore` on something that is not a state file it could read: not corrupt, not moved, defaults, and
/// the next save refuses to replace it.
fn assert_kept(path: &Path, what: &str) {
    let mut pipe = pipeline();
    match persist::restore(path, &mut pipe) {
        Restored::Unusable { error, moved_to: None } => assert!(!error.is_corrupt() && error.to_string().contains(what), "{error}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(pipe.total_distance_base_m, 0.0);
    assert!(!persist::aside_path(path, 1).exists(), "nothing moved aside");
    let e = persist::save(path, &state(5.0)).unwrap_err();
    assert!(e.to_string().contains(what) && e.to_string().contains("left as it is"), "{e}");
}

#[test]
fn a_directory_as_the_state_file_is_kept_and_never_replaced() {
    let d = scratch("dir");
    let p = d.join("state.json");
    std::fs::create_dir(&p).unwrap();
    std::fs::write(p.join("inside"), b"precious").unwrap();
    assert_kept(&p, "is a directory");
    assert_eq!(std::fs::read(p.join("inside")).unwrap(), b"precious");
}

#[test]
fn a_fifo_as_the_state_file_does_not_block_start_up() {
    let d = scratch("fifo");
    let p = d.join("state.json");
    nix::unistd::mkfifo(&p, nix::sys::stat::Mode::S_IRWXU).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let q = p.clone();
    std::thread::spawn(move || tx.send(persist::load(&q).map(|_| ()).map_err(|e| e.to_string())).unwrap());
    let r = rx.recv_timeout(Duration::from_secs(5)).expect("load blocked on a FIFO");
    assert!(r.unwrap_err().contains("is a FIFO"));
    assert_kept(&p, "is a FIFO");
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&std::fs::symlink_metadata(&p).unwrap().file_type()), "the FIFO is still there");
}

#[test]
fn a_300_mb_state_file_is_not_read_and_not_replaced() {
    let d = scratch("large");
    let p = d.join("state.json");
    let f = std::fs::File::create(&p).unwrap();
    f.set_len(300 * 1024 * 1024).unwrap(); // sparse: no 300 MB written to the disk
    drop(f);
    let t = std::time::Instant::now();
    assert!(matches!(persist::load(&p), Err(PersistError::TooLarge { len: 314_572_800, .. })));
    assert!(t.elapsed() < Duration::from_secs(2), "it was read: {:?}", t.elapsed());
    assert_kept(&p, "314572800 bytes");
    assert_eq!(std::fs::metadata(&p).unwrap().len(), 314_572_800);
}

#[test]
fn a_symbolic_link_as_the_state_file_is_kept() {
    let d = scratch("link");
    let target = d.join("elsewhere.json");
    persist::save(&target, &state(7.0)).unwrap();
    let p = d.join("state.json");
    std::os::unix::fs::symlink(&target, &p).unwrap();
    assert_kept(&p, "is a symbolic link");
    assert_eq!(persist::load(&target).unwrap().unwrap().total_distance_m, 7.0);
}

#[test]
fn a_planted_temp_symlink_is_not_followed() {
    let d = scratch("planted");
    let victim = d.join("victim");
    std::fs::write(&victim, b"do not overwrite").unwrap();
    let p = d.join("state.json");
    let tmp = d.join(format!(".state.json.tmp.{}", std::process::id()));
    std::os::unix::fs::symlink(&victim, &tmp).unwrap();
    persist::save(&p, &state(42.0)).unwrap();
    assert_eq!(std::fs::read(&victim).unwrap(), b"do not overwrite");
    assert!(std::fs::symlink_metadata(&p).unwrap().file_type().is_file());
    assert_eq!(persist::load(&p).unwrap().unwrap().total_distance_m, 42.0);
    assert!(!tmp.exists() && std::fs::symlink_metadata(&tmp).is_err(), "the planted link is gone");
}

#[test]
fn corrupt_files_go_to_numbered_asides_never_over_an_earlier_one() {
    let d = scratch("aside");
    let p = d.join("state.json");
    for (n, junk) in [(1, "first bad file"), (2, "second bad file"), (3, "third")] {
        std::fs::write(&p, junk).unwrap();
        match persist::restore(&p, &mut pipeline()) {
            Restored::Unusable { error, moved_to } => {
                assert!(error.is_corrupt(), "{error}");
                assert_eq!(moved_to, Some(PathBuf::from(format!("{}.corrupt.{n}", p.display()))));
            }
            other => panic!("{other:?}"),
        }
        assert!(!p.exists());
    }
    assert_eq!(std::fs::read_to_string(persist::aside_path(&p, 1)).unwrap(), "first bad file");
    assert_eq!(std::fs::read_to_string(persist::aside_path(&p, 2)).unwrap(), "second bad file");
}

#[test]
fn absurd_values_behind_a_valid_checksum_are_refused() {
    let d = scratch("absurd");
    let p = d.join("state.json");
    for (s, why) in [
        (state(1e308), "total distance 1e308 m"),
        (state(-1.0), "total distance -1 m"),
        (PersistedState { saved_at_ns: i64::MIN, ..state(1.0) }, "save time -9223372036854775808 ns"),
    ] {
        std::fs::write(&p, persist::encode(&s)).unwrap();
        let e = persist::load(&p).unwrap_err();
        assert!(e.is_corrupt() && e.to_string().contains(why), "{e}");
        let e = persist::save(&p, &s).unwrap_err();
        assert!(matches!(e, PersistError::Invalid { .. }) && e.to_string().contains(why), "{e}");
    }
    // The largest accepted lifetime distance loads.
    std::fs::write(&p, persist::encode(&state(persist::MAX_DISTANCE_M))).unwrap();
    assert_eq!(persist::load(&p).unwrap().unwrap().total_distance_m, persist::MAX_DISTANCE_M);
}

#[test]
fn stale_temp_files_of_dead_processes_are_removed_at_start() {
    let d = scratch("stale");
    let p = d.join("state.json");
    persist::save(&p, &state(3.0)).unwrap();
    let dead = d.join(".state.json.tmp.99999999"); // above any pid_max: no such process
    let mine = d.join(format!(".state.json.tmp.{}", std::process::id()));
    let live = d.join(".state.json.tmp.1"); // init: alive, another process's save in progress
    let other = d.join(".other.json.tmp.99999999");
    for f in [&dead, &mine, &live, &other] {
        std::fs::write(f, b"partial").unwrap();
    }
    assert!(matches!(persist::restore(&p, &mut pipeline()), Restored::State { .. }));
    assert!(!dead.exists() && !mine.exists(), "stale temporary files removed");
    assert!(live.exists() && other.exists(), "a live process's and another file's temporary kept");
}

fn demo_with_persist(dir: &Path, state: &Path) -> PathBuf {
    let text = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
    let dbc = here().join("../../dbc/data/navecu_sensors.dbc").canonicalize().unwrap();
    let text = text.replace("\"../../../dbc/data/navecu_sensors.dbc\"", &format!("{dbc:?}")) + &format!("\n[persist]\npath = {state:?}\n");
    let file = dir.join("navd.toml");
    std::fs::write(&file, text).unwrap();
    file
}

/// `navd CMD --config FILE`, as `prefix` (e.g. setpriv to another user) when given: exit code and stderr.
/// `None` (reported SKIPPED) when this machine cannot execute the binary (an aarch64 build under qemu user
/// emulation without binfmt_misc).
fn navd(prefix: &[&str], cmd: &str, config: &Path) -> Option<(Option<i32>, String)> {
    let exe = env!("CARGO_BIN_EXE_navd");
    let mut c = if prefix.is_empty() { Command::new(exe) } else { Command::new(prefix[0]) };
    if !prefix.is_empty() {
        c.args(&prefix[1..]).arg(exe);
    }
    let out = match c.args([cmd, "--config"]).arg(config).env("RUST_BACKTRACE", "0").output() {
        Ok(o) => o,
        Err(e) if e.raw_os_error() == Some(nix::libc::ENOEXEC) => {
            eprintln!("SKIPPED: cannot execute {exe} here: {e}");
            return None;
        }
        Err(e) => panic!("{exe}: {e}"),
    };
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    if err.contains("Exec format error") {
        eprintln!("SKIPPED: cannot execute {exe} here: {err}");
        return None;
    }
    Some((out.status.code(), err))
}

#[test]
fn run_with_a_missing_state_directory_stops_at_start_naming_it() {
    let d = scratch("missing");
    let cfg = demo_with_persist(&d, &d.join("gone/state.json"));
    for cmd in ["check-config", "run"] {
        let Some((code, err)) = navd(&[], cmd, &cfg) else { return };
        assert_eq!(code, Some(1), "{cmd}: {err}");
        assert!(err.contains(&format!("{}: state directory does not exist", d.join("gone").display())), "{cmd}: {err}");
        assert!(err.contains("navd.toml:") && err.contains("config key persist.path"), "{cmd}: {err}");
    }
}

/// As an unprivileged user (nobody, through setpriv), an unreadable state file and an unwritable state
/// directory stop check-config and run at start, naming the path; the file is kept as it was.
#[test]
fn run_as_an_unprivileged_user_stops_at_start_and_keeps_the_file() {
    let setpriv = Path::new("/usr/bin/setpriv");
    if !setpriv.exists() || std::os::unix::fs::MetadataExt::uid(&std::fs::metadata("/proc/self").unwrap()) != 0 {
        eprintln!("SKIPPED: needs root and /usr/bin/setpriv to run navd as another user");
        return;
    }
    let d = scratch("unprivileged");
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755)).unwrap();
    let as_nobody = ["/usr/bin/setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"];
    // The state directory belongs to root: nobody cannot write it.
    let p = d.join("state.json");
    persist::save(&p, &state(1234.5)).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o644)).unwrap();
    let cfg = demo_with_persist(&d, &p);
    std::fs::set_permissions(&cfg, std::fs::Permissions::from_mode(0o644)).unwrap();
    let Some((code, err)) = navd(&as_nobody, "run", &cfg) else { return };
    if err.contains("Permission denied") && err.contains("navd.toml") && !err.contains("persist.path") {
        eprintln!("SKIPPED: user nobody cannot reach {} ({err})", d.display());
        return;
    }
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains(&format!("{}: state directory is not writable by this user (uid 65534)", d.display())), "{err}");
    // A directory nobody may write, but a state file it may not read (mode 000, root's).
    std::os::unix::fs::chown(&d, Some(65534), None).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o000)).unwrap();
    for cmd in ["check-config", "run"] {
        let Some((code, err)) = navd(&as_nobody, cmd, &cfg) else { return };
        assert_eq!(code, Some(1), "{cmd}: {err}");
        assert!(err.contains(&format!("{}: checking it is readable", p.display())) && err.contains("persist.path"), "{cmd}: {err}");
    }
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o644)).unwrap();
    assert_eq!(persist::load(&p).unwrap().unwrap().total_distance_m, 1234.5, "the state file is unchanged");
    assert!(!persist::aside_path(&p, 1).exists());
}
