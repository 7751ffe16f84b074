//! The `dbc` binary end to end on the project's own DBC and demo log (no ../shared needed).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_dbc");
const DBC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/navecu_sensors.dbc");
const LOG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/demo_drive.log");
const LAYOUTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/dbc/layouts.dbc");

fn run(args: &[&str]) -> (String, String) {
    let o = Command::new(BIN).args(args).output().unwrap();
    assert!(o.status.success(), "dbc {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    (String::from_utf8(o.stdout).unwrap(), String::from_utf8(o.stderr).unwrap())
}

#[test]
fn decode_demo_drive_to_json_lines() {
    let (out, err) = run(&["decode", "--dbc", DBC, LOG]);
    let lines: Vec<serde_json::Value> = out.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let log_frames = std::fs::read_to_string(LOG).unwrap().lines().filter(|l| l.starts_with('(')).count();
    assert_eq!(lines.len(), log_frames, "{err}");
    for v in &lines {
        assert!(v["t"].is_f64() && v["iface"].is_string() && v["id"].is_u64() && v["name"].is_string());
        assert!(v["signals"].as_object().is_some_and(|s| !s.is_empty()));
    }
    // --filter keeps only that message.
    let name = lines[0]["name"].as_str().unwrap().to_string();
    let (out, _) = run(&["decode", "--dbc", DBC, "--filter", &name, LOG]);
    assert!(out.lines().all(|l| l.contains(&format!("\"name\":\"{name}\""))));
}

#[test]
fn encode_then_decode_through_stdin() {
    let (line, _) = run(&["encode", "--dbc", LAYOUTS, "MOTO", "CROSS12=1475", "NEG10=-2.5", "INTEL_SIGNED=-0.1", "MAG=0.37", "MAG_SIGN=negative"]);
    assert_eq!(line.trim(), "(0000000000.000000) can0 064#05C3FF4000FF1F65");
    let mut child = Command::new(BIN)
        .args(["decode", "--dbc", LAYOUTS, "--choices", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child.stdin.take().unwrap().write_all(line.as_bytes()).unwrap();
    let o = child.wait_with_output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["name"], "MOTO");
    assert_eq!(v["signals"]["CROSS12"], 1475.0);
    assert_eq!(v["signals"]["MAG_SIGN"], "negative");
    // Out of range fails unless --clamp.
    let o = Command::new(BIN).args(["encode", "--dbc", LAYOUTS, "MOTO", "CROSS12=5000"]).output().unwrap();
    assert!(!o.status.success());
    run(&["encode", "--dbc", LAYOUTS, "--clamp", "MOTO", "CROSS12=5000"]);
}

#[test]
fn csv_per_message_and_dump() {
    let dir = std::env::temp_dir().join(format!("dbc-cli-csv-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    run(&["decode", "--dbc", DBC, "--csv", dir.to_str().unwrap(), LOG]);
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    assert!(!files.is_empty());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let mut lines = text.lines();
        assert!(lines.next().unwrap().starts_with("t_s,iface,"));
        assert!(lines.next().is_some(), "{} has no rows", f.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
    let (out, _) = run(&["dump", LAYOUTS]);
    assert!(out.contains("MOTO 0x64 8 bytes, cycle 20 ms"));
    assert!(out.contains("   byte  0  . . . . a a a a"), "{out}");
}

#[test]
fn several_dbc_files_merge() {
    let first_demo = std::fs::read_to_string(LOG).unwrap().lines().find(|l| l.starts_with('(')).unwrap().to_string();
    let input = format!("{first_demo}\n(0000000001.000000) can0 064#05C3FF4000FF1F65\n(0000000002.000000) can0 7FF#00\n");
    let path = std::env::temp_dir().join(format!("dbc-cli-merge-{}.log", std::process::id()));
    std::fs::write(&path, input).unwrap();
    let (out, err) = run(&["decode", "--dbc", DBC, "--dbc", LAYOUTS, path.to_str().unwrap()]);
    std::fs::remove_file(&path).unwrap();
    let names: Vec<String> =
        out.lines().map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["name"].as_str().unwrap().to_string()).collect();
    assert_eq!(names.len(), 2, "{out}");
    assert_eq!(names[1], "MOTO");
    assert!(err.contains("1 with ids not in the DBC"), "{err}");
}
