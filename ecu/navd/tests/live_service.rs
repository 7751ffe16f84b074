//! `navd run` as a process, fed over cannelloni UDP on 127.0.0.1 (ephemeral ports), its output frames read
//! back from the same socket (issue #14):
//! - a wall-clock step back or forward (libfaketime, monotonic clock left alone) does not silence the output
//!   nor reject samples: the filter runs on the monotonic clock;
//! - with no frame since start, then with only other traffic on the bus (unknown, remote, error and
//!   extended frames), the epochs go on at the output rate and report the inputs stopped;
//! - datagrams from another port of the peer's address are refused and counted, and the counts are in the
//!   health log line and NAV_STATUS `INPUT_FAULTS`;
//! - SIGHUP is ignored, SIGUSR1 saves the state and stops navd with exit code 138 (128 + 10);
//! - a state save that keeps failing is logged once, not at every attempt, and shows as `SAVE_FAILING`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

mod common;

use common::{demo_frames, here, send_paced};
use dbc::Frame;

/// Debian's libfaketime (package faketime), under the machine's multiarch directory.
fn libfaketime() -> Option<PathBuf> {
    std::fs::read_dir("/usr/lib").ok()?.flatten().map(|d| d.path().join("faketime/libfaketime.so.1")).find(|p| p.exists())
}

/// The navd under test: this build's, or `NAVD_UNDER_TEST` (to show an older build fails these checks).
fn navd_bin() -> String {
    std::env::var("NAVD_UNDER_TEST").unwrap_or_else(|_| env!("CARGO_BIN_EXE_navd").to_owned())
}

/// A rig socket and a navd configuration that reads it and writes its output back to it.
struct Rig {
    sock: UdpSocket,
    navd_port: u16,
    dir: PathBuf,
}

impl Rig {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("navd-live-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let navd_port = UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        Self { sock, navd_port, dir }
    }

    /// Writes `navd.toml`: the demo inputs on one cannelloni bus, the output on the same bus, `extra` appended.
    fn config(&self, extra: &str) -> PathBuf {
        let demo = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
        let body = &demo[demo.find("[inputs.imu]").unwrap()..];
        let sensors = here().join("../../dbc/data/navecu_sensors.dbc");
        let cfg = format!(
            "[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}]\n\
             transport = {{ kind = \"cannelloni\", bind = \"127.0.0.1:{}\", peer = \"{}\" }}\n\n\
             [output]\nbus = \"sensor\"\nrate_hz = 10.0\n\n{extra}\n{body}",
            self.navd_port,
            self.sock.local_addr().unwrap()
        );
        let p = self.dir.join("navd.toml");
        std::fs::write(&p, cfg).unwrap();
        p
    }

    /// Starts `navd run` with `env` and waits until it says it is running.
    fn spawn(&self, cfg: &Path, env: &[(&str, String)]) -> Child {
        let err = std::fs::File::create(self.stderr()).unwrap();
        let mut cmd = Command::new(navd_bin());
        cmd.args(["run", "--config"]).arg(cfg).stdout(Stdio::null()).stderr(err).env("RUST_LOG", "info");
        for (k, v) in env {
            cmd.env(k, v);
        }
        let child = cmd.spawn().unwrap();
        let t0 = Instant::now();
        while !self.log().contains("navd running") {
            assert!(t0.elapsed() < Duration::from_secs(60), "navd did not start: {}", self.log());
            std::thread::sleep(Duration::from_millis(20));
        }
        child
    }

    fn stderr(&self) -> PathBuf {
        self.dir.join("navd.stderr")
    }

    fn log(&self) -> String {
        std::fs::read_to_string(self.stderr()).unwrap_or_default()
    }

    /// Collects the NAV_STATUS frames navd sends back, with their arrival time, until `stop` is set.
    fn collect(&self, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<Vec<(Instant, Frame)>> {
        let s = self.sock.try_clone().unwrap();
        s.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
        std::thread::spawn(move || {
            let mut got = Vec::new();
            let mut buf = [0u8; 2048];
            while !stop.load(Ordering::Relaxed) {
                let Ok(n) = s.recv(&mut buf) else { continue };
                let t = Instant::now();
                let _ = transport::cannelloni::decode(&buf[..n], |f| {
                    if f.id == 0x405 {
                        got.push((t, f));
                    }
                });
            }
            got
        })
    }

    /// Sends single frames as one-frame datagrams.
    fn send(&self, seq: &mut u8, frames: &[Frame]) {
        let mut buf = [0u8; 1472];
        let (n, _) = transport::cannelloni::encode(*seq, frames, &mut buf);
        *seq = seq.wrapping_add(1);
        self.sock.send_to(&buf[..n], ("127.0.0.1", self.navd_port)).unwrap();
    }
}

/// A NAV_STATUS signal's value.
fn status(f: &Frame, name: &str) -> f64 {
    let db = dbc::load::load_str(navd::output::OUTPUT_DBC, "out").unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let m = db.decode(f, &mut buf).unwrap().unwrap();
    buf.value(db.messages[m].signal_index(name).unwrap()).unwrap()
}

/// The longest time between two consecutive frames arriving within `[from, to]`.
fn max_gap(frames: &[(Instant, Frame)], from: Instant, to: Instant) -> Duration {
    let ts: Vec<Instant> = frames.iter().map(|(t, _)| *t).filter(|t| *t >= from && *t <= to).collect();
    let mut gap = ts.first().map_or(to - from, |t| *t - from);
    for w in ts.windows(2) {
        gap = gap.max(w[1] - w[0]);
    }
    ts.last().map_or(gap, |t| gap.max(to - *t))
}

fn stop(child: &mut Child, sig: &str) -> std::process::ExitStatus {
    assert!(Command::new("kill").args([sig, &child.id().to_string()]).status().unwrap().success());
    child.wait().unwrap()
}

/// The last `health` log line.
fn last_health_line(log: &str) -> String {
    log.lines().rev().find(|l| l.contains("navd::service: health ")).map(str::to_owned).unwrap_or_default()
}

/// A `key=value` field of a text log line.
fn field(line: &str, key: &str) -> Option<String> {
    let at = line.find(&format!(" {key}="))? + key.len() + 2;
    Some(line[at..].split_whitespace().next()?.trim_matches('"').to_owned())
}

#[test]
fn wall_clock_steps_back_and_forward_do_not_reach_the_filter() {
    let Some(lib) = libfaketime() else {
        eprintln!("SKIPPED: /usr/lib/*/faketime/libfaketime.so.1 not found (Debian package faketime): the wall-clock step test did not run");
        return;
    };
    let rig = Rig::new("clock");
    let state = rig.dir.join("state.json");
    let cfg = rig.config(&format!("[persist]\npath = {state:?}\ninterval_s = 0.2\n"));
    let offset = rig.dir.join("faketime.rc");
    std::fs::write(&offset, "+0\n").unwrap();
    let env = [
        ("LD_PRELOAD", lib.display().to_string()),
        ("FAKETIME_TIMESTAMP_FILE", offset.display().to_string()),
        ("FAKETIME_DONT_FAKE_MONOTONIC", "1".to_owned()),
        ("FAKETIME_NO_CACHE", "1".to_owned()),
    ];
    let mut child = rig.spawn(&cfg, &env);
    let done = Arc::new(AtomicBool::new(false));
    let collector = rig.collect(done.clone());
    // The demo drive at its own pace for 7.5 s; the wall clock steps 30 s back at 2.5 s, 60 s forward at 5 s.
    let frames = demo_frames();
    let start = Instant::now();
    let wall_seen = Arc::new(Mutex::new(Vec::new()));
    let stepper = {
        let (offset, state, seen) = (offset.clone(), state.clone(), wall_seen.clone());
        std::thread::spawn(move || {
            for (at, off) in [(2.5, "-30"), (5.0, "+30")] {
                std::thread::sleep(Duration::from_secs_f64(at).saturating_sub(start.elapsed()));
                std::fs::write(&offset, format!("{off}\n")).unwrap();
                // The step reached navd: the saved state's wall-clock label moves with it.
                std::thread::sleep(Duration::from_millis(700));
                let label = navd::persist::load(&state).unwrap().unwrap().saved_at_ns;
                let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as i64;
                seen.lock().unwrap().push((label - now) as f64 * 1e-9);
            }
        })
    };
    let sent = send_paced(&rig.sock, rig.navd_port, &frames, 1, start, Duration::ZERO, Duration::from_millis(7500));
    stepper.join().unwrap();
    let end = Instant::now();
    let st = stop(&mut child, "-TERM");
    done.store(true, Ordering::Relaxed);
    let got = collector.join().unwrap();
    let log = rig.log();
    assert!(st.success(), "navd exited with {st}: {log}");
    let offsets = wall_seen.lock().unwrap().clone();
    assert!((offsets[0] + 30.0).abs() < 2.0 && (offsets[1] - 30.0).abs() < 2.0, "libfaketime stepped navd's wall clock: {offsets:?} s");

    let gap = max_gap(&got, start + Duration::from_millis(500), end - Duration::from_millis(200));
    let window: Vec<&(Instant, Frame)> = got.iter().filter(|(t, _)| *t > start + Duration::from_secs(1) && *t < end - Duration::from_millis(300)).collect();
    let not_ok = window.iter().filter(|(_, f)| status(f, "HEALTH_IMU") != 0.0 || status(f, "HEALTH_WHEELS") != 0.0).count();
    // A step back makes wall-clock stamps go back (out of order), a step forward makes a time gap. (The
    // rig's 4-frame datagrams give some duplicate stamps, with or without steps: not counted here.)
    let h = last_health_line(&log);
    let count = |k: &str| field(&h, k).unwrap_or_else(|| panic!("{k} in {h}")).parse::<u64>().unwrap();
    let (out_of_order, time_gap, duplicate) = (count("rejected_out_of_order"), count("rejected_time_gap"), count("rejected_duplicate"));
    eprintln!(
        "wall clock stepped {offsets:?} s: {sent} frames sent, {} NAV_STATUS received, longest gap {gap:?}, {not_ok} of {} with IMU or wheels not ok; rejected out of order {out_of_order}, time gap {time_gap} (duplicate stamps {duplicate})",
        got.len(),
        window.len()
    );
    assert!(gap < Duration::from_millis(600), "output went silent for {gap:?}");
    assert!(got.len() >= 55, "{} NAV_STATUS in 7.5 s at 10 Hz", got.len());
    // (The IMU's timeout is 0.1 s: a loaded host that delays the rig's sender can flag a single epoch.)
    assert!(not_ok * 10 <= window.len(), "inputs stayed healthy across the steps: {not_ok} of {} not", window.len());
    assert_eq!((out_of_order, time_gap), (0, 0), "no sample rejected because of the steps: {h}");
}

#[test]
fn silence_and_other_traffic_keep_the_epochs_going_with_inputs_stopped() {
    let rig = Rig::new("silent");
    let cfg = rig.config("");
    let mut child = rig.spawn(&cfg, &[]);
    let done = Arc::new(AtomicBool::new(false));
    let collector = rig.collect(done.clone());
    let t_start = Instant::now();
    // 1.5 s with no frame at all since start.
    std::thread::sleep(Duration::from_millis(1500));
    // 2 s of the demo drive.
    let t_sensors = Instant::now();
    send_paced(&rig.sock, rig.navd_port, &demo_frames(), 1, t_sensors, Duration::ZERO, Duration::from_secs(2));
    // 3 s of other traffic only: unknown ids at 50 Hz, remote, error and extended frames at 30 Hz.
    let t_other = Instant::now();
    let mut seq = 200u8;
    let (mut k, mut sent_other) = (0u32, 0u64);
    while t_other.elapsed() < Duration::from_secs(3) {
        rig.send(&mut seq, &[Frame::new(0x7AB, false, &[1, 2, 3, 4], false).unwrap()]);
        sent_other += 1;
        if k % 5 < 3 {
            rig.send(&mut seq, &[Frame::remote(0x100, false, 8).unwrap()]);
            rig.send(&mut seq, &[Frame::from_parts(0x4, true, dbc::FrameKind::Error, &[0; 8], None).unwrap()]);
            rig.send(&mut seq, &[Frame::new(0x1234_5678, true, &[9; 8], false).unwrap()]);
            sent_other += 3;
        }
        k += 1;
        std::thread::sleep(Duration::from_millis(20));
    }
    // One well-formed datagram from another port of the peer's address: refused, counted.
    let intruder = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut buf = [0u8; 64];
    let (n, _) = transport::cannelloni::encode(0, &[Frame::new(0x7AB, false, &[6; 8], false).unwrap()], &mut buf);
    intruder.send_to(&buf[..n], ("127.0.0.1", rig.navd_port)).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let end = Instant::now();
    let st = stop(&mut child, "-TERM");
    done.store(true, Ordering::Relaxed);
    let got = collector.join().unwrap();
    let log = rig.log();
    assert!(st.success(), "navd exited with {st}: {log}");

    // No frame since start: epochs on navd's own clock, every configured input stopped.
    let first: Vec<&(Instant, Frame)> = got.iter().filter(|(t, _)| *t < t_sensors).collect();
    let gap0 = max_gap(&got, t_start + Duration::from_millis(400), t_sensors);
    assert!(gap0 < Duration::from_millis(600), "nothing sent for {gap0:?} before the first frame");
    assert!(first.len() >= 7, "{} NAV_STATUS before any input", first.len());
    assert!(first.iter().all(|(_, f)| status(f, "HEALTH_IMU") == 2.0 && status(f, "HEALTH_WHEELS") == 2.0), "inputs reported stopped");
    // Sensors flowing: healthy.
    let flowing = got.iter().filter(|(t, _)| *t > t_sensors + Duration::from_millis(500) && *t < t_other).filter(|(_, f)| status(f, "HEALTH_IMU") == 0.0).count();
    assert!(flowing >= 10, "{flowing} NAV_STATUS with the IMU ok while it was sent");
    // Only other traffic: the epochs go on and, 0.8 s after the last sensor frame (timeouts 0.1 s for the IMU,
    // 0.5 s for the wheels), say the inputs stopped.
    let gap = max_gap(&got, t_other, end);
    let late: Vec<&(Instant, Frame)> = got.iter().filter(|(t, _)| *t > t_other + Duration::from_millis(800)).collect();
    let stopped = late.iter().filter(|(_, f)| status(f, "HEALTH_IMU") == 2.0 && status(f, "HEALTH_WHEELS") == 2.0).count();
    eprintln!(
        "{} NAV_STATUS before any frame (longest gap {gap0:?}); {sent_other} other frames over 3 s: longest gap {gap:?}, {stopped} of {} later NAV_STATUS report IMU and wheels stopped",
        first.len(),
        late.len()
    );
    assert!(gap < Duration::from_millis(600), "other traffic silenced the output for {gap:?}");
    assert!(late.len() >= 15 && stopped == late.len(), "{stopped} of {} said stopped", late.len());
    // The counts: in the last health line and summed up in NAV_STATUS.
    let h = last_health_line(&log);
    assert_eq!(field(&h, "udp_foreign_datagrams").as_deref(), Some("1"), "{h}");
    let not_data: u64 = field(&h, "not_data").unwrap().parse().unwrap();
    let unknown: u64 = field(&h, "unknown_id").unwrap().parse().unwrap();
    assert!(not_data >= 150 && unknown >= 200, "{h}");
    let faults: u64 = field(&h, "input_faults").unwrap().parse().unwrap();
    assert!(faults > not_data, "{h}");
    let last = got.last().unwrap();
    assert!(last.0 > end - Duration::from_millis(300));
    let mut changes = 0;
    for w in late.windows(2) {
        changes += u32::from(status(&w[0].1, "INPUT_FAULTS") != status(&w[1].1, "INPUT_FAULTS"));
    }
    assert!(changes >= 5, "NAV_STATUS INPUT_FAULTS moved {changes} times while faults came in");
}

#[test]
fn sighup_is_ignored_and_sigusr1_saves_before_stopping() {
    let rig = Rig::new("signals");
    let state = rig.dir.join("state.json");
    // A long interval: only the stop's own save can hold the distance of this run.
    let cfg = rig.config(&format!("[persist]\npath = {state:?}\ninterval_s = 3600.0\n"));
    let mut child = rig.spawn(&cfg, &[]);
    let done = Arc::new(AtomicBool::new(false));
    let collector = rig.collect(done.clone());
    // The moving part of the demo drive at 3x.
    let frames: Vec<(i64, Frame)> = demo_frames().into_iter().skip_while(|(t, _)| *t < 1_700_000_002_900_000_000).collect();
    let start = Instant::now();
    send_paced(&rig.sock, rig.navd_port, &frames, 3, start, Duration::ZERO, Duration::from_millis(1200));
    assert!(Command::new("kill").args(["-HUP", &child.id().to_string()]).status().unwrap().success());
    send_paced(&rig.sock, rig.navd_port, &frames, 3, start, Duration::ZERO, Duration::from_millis(2200));
    assert!(child.try_wait().unwrap().is_none(), "SIGHUP ended navd: {}", rig.log());
    let st = stop(&mut child, "-USR1");
    done.store(true, Ordering::Relaxed);
    let got = collector.join().unwrap();
    let log = rig.log();
    assert_eq!(st.code(), Some(138), "exit code 128 + SIGUSR1: {log}");
    assert!(log.contains("SIGHUP") && log.contains("ignored"), "{log}");
    assert!(got.iter().any(|(t, _)| *t > start + Duration::from_millis(1500)), "output went on after SIGHUP");
    let saved = navd::persist::load(&state).unwrap().expect("SIGUSR1 saved the state");
    eprintln!("SIGHUP ignored, SIGUSR1: exit 138, state saved with {:.2} m", saved.total_distance_m);
    assert!(saved.total_distance_m > 5.0, "the run's distance was saved: {} m", saved.total_distance_m);
}

#[test]
fn a_failing_save_is_logged_once_and_shows_in_nav_status() {
    let rig = Rig::new("savefail");
    // The state directory exists at start (the configuration check requires it), then is replaced by a
    // regular file: every save fails (ENOTDIR) and keeps failing. (Permissions would not stop root.)
    let blocker = rig.dir.join("state-dir");
    std::fs::create_dir_all(&blocker).unwrap();
    let state = blocker.join("state.json");
    let cfg = rig.config(&format!("[persist]\npath = {state:?}\ninterval_s = 0.05\n"));
    let mut child = rig.spawn(&cfg, &[]);
    std::fs::remove_dir_all(&blocker).unwrap();
    std::fs::write(&blocker, b"x").unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let collector = rig.collect(done.clone());
    let start = Instant::now();
    send_paced(&rig.sock, rig.navd_port, &demo_frames(), 1, start, Duration::ZERO, Duration::from_secs(3));
    let st = stop(&mut child, "-TERM");
    done.store(true, Ordering::Relaxed);
    let got = collector.join().unwrap();
    let log = rig.log();
    assert!(st.success(), "{log}");
    let failed_lines = log.lines().filter(|l| l.contains("saving state") && l.contains("ERROR")).count();
    let h = last_health_line(&log);
    let failures: u64 = field(&h, "save_failures").unwrap().parse().unwrap();
    // Nothing was restored (the state file cannot be written): the health line says a cold start, as NAV_CALIB.
    assert!(h.contains(" calibration_source=\"cold start\"") && field(&h, "calibration_relearns").as_deref() == Some("0"), "{h}");
    let flagged = got.iter().filter(|(t, _)| *t > start + Duration::from_millis(500)).filter(|(_, f)| status(f, "SAVE_FAILING") == 1.0).count();
    let later = got.iter().filter(|(t, _)| *t > start + Duration::from_millis(500)).count();
    eprintln!("{failures} failed saves in 3 s: {failed_lines} ERROR lines (the periodic one and the one at the stop); SAVE_FAILING in {flagged} of {later} NAV_STATUS");
    assert!(failures >= 20, "{h}");
    // The first failure, then nothing within the minute; the stop's own failure is one more line.
    assert!(failed_lines <= 2, "{failed_lines} lines:\n{log}");
    assert!(later >= 20 && flagged == later, "SAVE_FAILING set in {flagged} of {later}");
}

#[test]
fn a_non_loopback_bind_needs_allow_remote() {
    let rig = Rig::new("remote");
    let cfg = rig.config("");
    let text = std::fs::read_to_string(&cfg).unwrap();
    let wide = text.replace("bind = \"127.0.0.1:", "bind = \"0.0.0.0:");
    std::fs::write(&cfg, &wide).unwrap();
    let out = Command::new(navd_bin()).args(["check-config", "--config"]).arg(&cfg).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("bus[0].transport.bind") && err.contains("allow_remote"), "{err}");
    let no_port = text.replace(&format!("peer = \"{}\"", rig.sock.local_addr().unwrap()), "peer = \"127.0.0.1:0\"");
    std::fs::write(&cfg, &no_port).unwrap();
    let out = Command::new(navd_bin()).args(["check-config", "--config"]).arg(&cfg).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("bus[0].transport.peer"));
    std::fs::write(&cfg, wide.replace("kind = \"cannelloni\",", "kind = \"cannelloni\", allow_remote = true,")).unwrap();
    let out = Command::new(navd_bin()).args(["check-config", "--config"]).arg(&cfg).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut child = rig.spawn(&cfg, &[]);
    let st = stop(&mut child, "-TERM");
    let log = rig.log();
    assert!(st.success() && log.contains("WARN") && log.contains("reachable from other hosts"), "{log}");
}
