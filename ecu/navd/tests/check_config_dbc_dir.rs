//! `navd check-config --dbc-dir` checks the packaged configuration (packaging/navd.toml, written for the
//! installed paths /usr/share/navd/dbc and /var/lib/navd) on a machine where navd is not installed, and the
//! field guide's `navd replay --drive problem-*/sensors.log --config problem-*/navd.toml` works on a
//! recording folder as hil record writes it (the ECU's configuration as it is, socketcan transports and
//! [persist] included), with `--dbc-dir` where the package's DBC folder is absent.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn navd(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_navd")).current_dir(cwd).args(args).env("RUST_BACKTRACE", "0").output().unwrap()
}

/// A fresh folder of this test under the system temp dir.
fn fresh(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("navd_check_config_dbc_dir_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn packaged_config_checks_before_installing_with_dbc_dir() {
    let cwd = fresh("check");
    let cfg = format!("{ROOT}/packaging/navd.toml");
    let dbc = format!("{ROOT}/dbc/data");
    let ok = navd(&cwd, &["check-config", "--config", &cfg, "--dbc-dir", &dbc]);
    assert!(ok.status.success(), "{}", text(&ok));
    let out = text(&ok);
    assert!(out.contains(": ok (") && out.contains("DBC files taken from") && out.contains("not checked (before installing)"), "{out}");
    if !Path::new("/usr/share/navd/dbc/navecu_sensors.dbc").exists() {
        // without the option, the installed paths are required: the error names the key and the file
        let bad = navd(&cwd, &["check-config", "--config", &cfg]);
        assert_eq!(bad.status.code(), Some(1), "{}", text(&bad));
        let msg = text(&bad);
        assert!(msg.contains("navd.toml:") && (msg.contains("persist.path") || msg.contains("bus[0].dbc[0]")), "{msg}");
    }
    // a DBC folder without the file: the error names the key and the looked-up path
    let empty = fresh("empty");
    let bad = navd(&cwd, &["check-config", "--config", &cfg, "--dbc-dir", empty.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(text(&bad).contains("bus[0].dbc[0]") && text(&bad).contains("navecu_sensors.dbc"), "{}", text(&bad));
}

#[test]
fn field_guide_replay_of_a_recording_folder_works_as_written() {
    // a recording folder as hil record leaves it: sensors.log on the ECU's interface (can0 in the packaged
    // configuration) and the ECU's navd.toml as it is
    let cwd = fresh("replay");
    let dir = cwd.join("problem-2026-12-17-0200");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(format!("{ROOT}/packaging/navd.toml"), dir.join("navd.toml")).unwrap();
    let log = std::fs::read_to_string(format!("{ROOT}/dbc/data/demo_drive.log")).unwrap().replace(") can1 ", ") can0 ");
    std::fs::write(dir.join("sensors.log"), log).unwrap();
    let dbc_dir = if Path::new("/usr/share/navd/dbc/navecu_sensors.dbc").exists() {
        String::new()
    } else {
        format!(" --dbc-dir {ROOT}/dbc/data")
    };
    // the command of docs/field-guide.md, through a shell for the globs
    let cmd = format!("{} replay --drive problem-*/sensors.log --config problem-*/navd.toml{dbc_dir}", env!("CARGO_BIN_EXE_navd"));
    let out = Command::new("sh").arg("-c").arg(&cmd).current_dir(&cwd).env("RUST_BACKTRACE", "0").output().unwrap();
    assert!(out.status.success(), "{cmd}: {}", text(&out));
    let summary = text(&out);
    assert!(summary.contains("sensors.log"), "{summary}");
    let field_guide = std::fs::read_to_string(format!("{ROOT}/docs/field-guide.md")).unwrap();
    assert!(field_guide.contains("navd replay --drive problem-*/sensors.log --config problem-*/navd.toml"));
}
