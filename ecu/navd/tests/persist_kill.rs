//! Persistence under SIGKILL: `navd run` (fed over cannelloni UDP, so no CAN hardware is needed) is killed
//! at pseudo-random moments 50 times and restarted; the state file is always a valid earlier state (it
//! loads, its checksum holds) and the lifetime distance never goes back.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::{demo_frames, here, send_paced};
use dbc::Frame;
use navd::persist;

/// xorshift64*: a fixed sequence of kill moments, the same on every run of the test.
fn next(seed: &mut u64) -> u64 {
    *seed ^= *seed >> 12;
    *seed ^= *seed << 25;
    *seed ^= *seed >> 27;
    seed.wrapping_mul(0x2545_F491_4F6C_DD1D)
}

#[test]
fn sigkill_at_random_moments_never_corrupts_the_state() {
    let dir = std::env::temp_dir().join(format!("navd-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rig = UdpSocket::bind("127.0.0.1:0").unwrap();
    let navd_port = {
        let probe = UdpSocket::bind("127.0.0.1:0").unwrap();
        probe.local_addr().unwrap().port()
    };
    let state = dir.join("state.json");
    let demo = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
    let body = &demo[demo.find("[inputs.imu]").unwrap()..];
    let sensors = here().join("../../dbc/data/navecu_sensors.dbc");
    let cfg = format!(
        "[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}]\n\
         transport = {{ kind = \"cannelloni\", bind = \"127.0.0.1:{navd_port}\", peer = \"{}\" }}\n\n\
         [persist]\npath = {state:?}\ninterval_s = 0.05\n\n{body}",
        rig.local_addr().unwrap()
    );
    std::fs::write(dir.join("navd.toml"), cfg).unwrap();
    // The moving part of the demo drive (from 3 s), sent at 5x its own pace.
    let frames: Vec<(i64, Frame)> = demo_frames().into_iter().skip_while(|(t, _)| *t < 1_700_000_002_900_000_000).collect();
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let (mut last_total, mut saves_seen, mut restored_increases) = (0.0f64, 0u32, 0u32);
    for run in 0..50 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_navd"))
            .args(["run", "--config"])
            .arg(dir.join("navd.toml"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let life = Duration::from_millis(300 + next(&mut seed) % 700);
        let start = Instant::now();
        std::thread::sleep(Duration::from_millis(100));
        send_paced(&rig, navd_port, &frames, 5, start, Duration::from_millis(100), life);
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        match persist::load(&state) {
            Ok(Some(s)) => {
                assert!(s.total_distance_m >= last_total, "run {run}: total distance went back: {} < {last_total}", s.total_distance_m);
                if s.total_distance_m > last_total {
                    restored_increases += 1;
                }
                last_total = s.total_distance_m;
                saves_seen += 1;
            }
            Ok(None) => assert_eq!(saves_seen, 0, "run {run}: the state file vanished after it had existed"),
            Err(e) => panic!("run {run}: {e}"),
        }
    }
    // Each kill can leave one temporary file; each start removes the dead ones, so at most the last is left.
    let temps = std::fs::read_dir(&dir).unwrap().filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(".state.json.tmp.")).count();
    assert!(temps <= 1, "{temps} temporary files left after 50 kills");
    assert!(saves_seen >= 45, "state saved in only {saves_seen} of 50 runs");
    assert!(restored_increases >= 10 && last_total > 10.0, "the distance accumulated across restarts: {last_total} m, {restored_increases} increases");
    eprintln!("50 SIGKILLs: state valid every time, lifetime distance {last_total:.1} m over {restored_increases} increasing runs");
}
