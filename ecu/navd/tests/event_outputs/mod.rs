//! What `tests/vss_events.rs` and `tests/nmea_events.rs` share: a drive with known events run through
//! `navd run` over cannelloni UDP, its CAN output frames caught by the rig, and the NAV_EVENT records of
//! those frames decoded by cantools (`scripts/nav_event_frames.py`), the reference both outputs must equal.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub use crate::common::Reaper;
use crate::common::{demo_frames, here, send_paced};
use dbc::Frame;

/// The `[events]` settings of the run. Trips start after 1 s above the start speed (the demo drive is
/// 10 s long). The demo accelerates at a steady 1.51-1.57 m/s^2 from rest to the end with 0.01 m/s^2 of
/// lateral noise, which no fleet threshold calls harsh (docs/events.md): the thresholds here sit inside
/// that signal (1.53 m/s^2 forward, 0.006 m/s^2 lateral, ending at 0.99 of them) so that harsh
/// acceleration and cornering records with a peak, a direction and a speed come out. How many depends on
/// the live run's timing; both outputs are compared with the NAV_EVENT records of the same run.
pub const EVENTS_TOML: &str = "[events.trip]\nstart_min_s = 1.0\n[events.harsh]\nacceleration_mps2 = 1.53\ncornering_mps2 = 0.006\nend_fraction = 0.99\nmin_duration_s = 0.05\nmin_speed_mps = 0.5\ncornering_min_speed_mps = 0.5\n";

/// The demo drive with its first 2.9 s (the vehicle at rest) played four times, so that the still
/// detector settles and a standstill (started and ended records), a trip (started) and the harsh
/// records come out (as in `tests/events_replay.rs`).
pub fn drive() -> Vec<(i64, Frame)> {
    let f = demo_frames();
    let t0 = f[0].0;
    let (still_ns, times) = (2_900_000_000_i64, 4);
    let mut out: Vec<(i64, Frame)> = Vec::new();
    for k in 0..times {
        out.extend(f.iter().filter(|(t, _)| t - t0 < still_ns).map(|(t, fr)| (t + k * still_ns, *fr)));
    }
    out.extend(f.iter().filter(|(t, _)| t - t0 >= still_ns).map(|(t, fr)| (t + (times - 1) * still_ns, *fr)));
    out
}

/// A fresh directory for one test's files: `navd-TAG-PID` in the temporary directory.
pub fn work_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("navd-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Whether a program is on the PATH.
pub fn tool(name: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {name}")]).stdout(Stdio::null()).status().is_ok_and(|s| s.success())
}

/// Whether python3 imports every module; says SKIPPED (naming `test`) when not.
pub fn python_has(test: &str, modules: &[&str]) -> bool {
    let ok = Command::new("python3").args(["-c", &format!("import {}", modules.join(", "))]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    if !ok {
        eprintln!("SKIPPED: {test}: python3 cannot import {} (pip install them)", modules.join(", "));
    }
    ok
}

/// The rig: a UDP socket navd reads cannelloni from and sends its CAN output back to, and the port navd
/// binds.
pub struct Rig {
    /// The rig's socket.
    pub sock: UdpSocket,
    /// navd's cannelloni port.
    pub navd_port: u16,
    frames: Arc<Mutex<Vec<Frame>>>,
    stop: Arc<AtomicBool>,
    rx: Option<std::thread::JoinHandle<()>>,
}

impl Rig {
    /// Binds both ports (ephemeral) and starts catching navd's output frames.
    pub fn new() -> Self {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let navd_port = UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let frames: Arc<Mutex<Vec<Frame>>> = Arc::default();
        let stop = Arc::new(AtomicBool::new(false));
        let r = sock.try_clone().unwrap();
        r.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
        let (f, st) = (frames.clone(), stop.clone());
        let rx = std::thread::spawn(move || {
            let mut buf = [0u8; 1500];
            while !st.load(Ordering::Relaxed) {
                // only navd's datagrams: it is the only peer that knows this port
                if let Ok(n) = r.recv(&mut buf) {
                    let _ = transport::cannelloni::decode(&buf[..n], |fr| f.lock().unwrap().push(fr));
                }
            }
        });
        Self { sock, navd_port, frames, stop, rx: Some(rx) }
    }

    /// The demo configuration on cannelloni from this rig, CAN output back to it at 10 Hz, the events of
    /// [`EVENTS_TOML`], then `extra`.
    pub fn config(&self, extra: &str) -> String {
        let demo = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
        let dbc = here().join("../../dbc/data/navecu_sensors.dbc");
        let transport = format!("transport = {{ kind = \"cannelloni\", bind = \"127.0.0.1:{}\", peer = \"{}\" }}", self.navd_port, self.sock.local_addr().unwrap());
        let cfg = demo.replace("[\"../../../dbc/data/navecu_sensors.dbc\"]", &format!("[{dbc:?}]")).replace("transport = { kind = \"replay\", log_iface = \"can1\" }", &transport);
        assert!(cfg.contains("cannelloni") && !cfg.contains("../../../dbc"), "the demo configuration changed shape");
        format!("{cfg}\n[output]\nbus = \"sensor\"\nrate_hz = 10.0\n\n{EVENTS_TOML}\n{extra}")
    }

    /// Sends the drive at its own pace (after 0.1 s), then waits 1.5 s for the last outputs.
    pub fn play(&self, frames: &[(i64, Frame)]) {
        let sent = send_paced(&self.sock, self.navd_port, frames, 1, Instant::now(), Duration::from_millis(100), Duration::from_secs(60));
        assert_eq!(sent, frames.len());
        std::thread::sleep(Duration::from_millis(1500));
    }

    /// Stops catching and returns every output frame navd sent.
    pub fn frames(mut self) -> Vec<Frame> {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.rx.take() {
            h.join().unwrap();
        }
        std::mem::take(&mut *self.frames.lock().unwrap())
    }
}

/// `navd check-config` then `navd run` on `dir/navd.toml` holding `cfg`, its log (RUST_LOG=info) to
/// `dir/navd.log`, bounded by `timeout`.
pub fn spawn_navd(dir: &Path, cfg: &str) -> Child {
    std::fs::write(dir.join("navd.toml"), cfg).unwrap();
    let check = Command::new(env!("CARGO_BIN_EXE_navd")).args(["check-config", "--config"]).arg(dir.join("navd.toml")).output().unwrap();
    assert!(check.status.success(), "check-config: {}", String::from_utf8_lossy(&check.stderr));
    Command::new("timeout")
        .args(["120", env!("CARGO_BIN_EXE_navd"), "run", "--config"])
        .arg(dir.join("navd.toml"))
        .env("RUST_LOG", "info")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("navd.log")).unwrap())
        .spawn()
        .unwrap()
}

/// SIGTERM to navd, its exit checked; its log.
pub fn stop_navd(mut navd: Child, dir: &Path) -> String {
    let _ = Command::new("kill").args(["-TERM", &navd.id().to_string()]).status();
    let status = navd.wait().unwrap();
    let log = std::fs::read_to_string(dir.join("navd.log")).unwrap();
    assert!(status.success(), "navd exit {status}:\n{log}");
    log
}

/// One event record as NAV_EVENT and NAV_EVENT_DETAIL carry it, decoded by cantools.
#[derive(Debug, Clone, serde::Deserialize)]
pub struct NavEvent {
    /// COUNTER (mod 16).
    pub counter: u8,
    /// EVENT_TYPE.
    pub event_type: u8,
    /// START_TIME, s (navd's clock, low 32 bits of its ms).
    pub start_time_s: f64,
    /// SPEED_AT_START, m/s.
    pub speed_at_start_mps: f64,
    /// PHASE: 1 started, 0 ended.
    pub phase: u8,
    /// DURATION, s.
    pub duration_s: f64,
    /// PEAK, m/s^2 (`None`: raw "none").
    pub peak_mps2: Option<f64>,
    /// DIRECTION, deg (`None`: raw "none").
    pub direction_deg: Option<f64>,
    /// Both CRCs right.
    pub crc_ok: bool,
}

/// The event records among navd's output frames, decoded by cantools; `None` (SKIPPED said) without it.
pub fn nav_events(frames: &[Frame]) -> Option<Vec<NavEvent>> {
    if !python_has("NAV_EVENT by cantools", &["cantools"]) {
        return None;
    }
    let mut child = Command::new("python3")
        .arg(here().join("scripts/nav_event_frames.py"))
        .arg(here().join("../../dbc/data/navecu_output.dbc"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut w = child.stdin.take().unwrap();
        for f in frames {
            let hex: String = f.data().iter().map(|b| format!("{b:02X}")).collect();
            writeln!(w, "{:03X}#{hex}", f.id).unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "nav_event_frames.py: {}", String::from_utf8_lossy(&out.stderr));
    let recs: Vec<NavEvent> = serde_json::from_slice(&out.stdout).unwrap();
    for (k, r) in recs.iter().enumerate() {
        assert!(r.crc_ok, "record {k}: CRC wrong: {r:?}");
        assert_eq!(usize::from(r.counter), k % 16, "record {k}: the counter steps once per record: {recs:?}");
    }
    Some(recs)
}

/// Two directions in degrees are the same within `tol` (180 and -180 are one direction).
pub fn same_direction(a: f64, b: f64, tol: f64) -> bool {
    ((a - b + 540.0).rem_euclid(360.0) - 180.0).abs() <= tol
}

/// The wall clock now, Unix ms.
pub fn wall_ms() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs_f64() * 1e3
}
