//! Persistence under SIGKILL: `navd run` (fed over cannelloni UDP, so no CAN hardware is needed) is killed
//! at pseudo-random moments 50 times and restarted; the state file is always a valid earlier state (it
//! loads, its checksum holds) and the lifetime distance never goes back.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use dbc::Frame;
use dbc::candump::Reader;
use navd::persist;

fn here() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn demo_frames() -> Vec<(i64, Frame)> {
    let log = here().join("../../dbc/data/demo_drive.log");
    let mut r = Reader::new(std::io::BufReader::new(std::fs::File::open(&log).unwrap()), &log);
    let mut v = Vec::new();
    while let Some(rec) = r.next_record() {
        let rec = rec.unwrap();
        v.push((rec.t_ns, rec.frame));
    }
    v
}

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
        let t0 = frames[0].0;
        let mut buf = [0u8; 1472];
        let mut i = 0;
        let mut seq = 0u8;
        while start.elapsed() < life && i < frames.len() {
            let due = Duration::from_nanos(((frames[i].0 - t0) / 5) as u64) + Duration::from_millis(100);
            if let Some(w) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(w.min(Duration::from_millis(5)));
                continue;
            }
            let batch: Vec<Frame> = frames[i..(i + 4).min(frames.len())].iter().map(|(_, f)| *f).collect();
            let (n, k) = navd::cannelloni::encode(seq, &batch, &mut buf);
            seq = seq.wrapping_add(1);
            let _ = rig.send_to(&buf[..n], ("127.0.0.1", navd_port));
            i += k;
        }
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
    assert!(saves_seen >= 45, "state saved in only {saves_seen} of 50 runs");
    assert!(restored_increases >= 10 && last_total > 10.0, "the distance accumulated across restarts: {last_total} m, {restored_increases} increases");
    eprintln!("50 SIGKILLs: state valid every time, lifetime distance {last_total:.1} m over {restored_increases} increasing runs");
}
