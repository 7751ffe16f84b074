//! navd as a VSS provider to the real Eclipse Kuksa databroker, read back by an independent client.
//!
//! The broker (built from ../shared/vendor/kuksa-databroker by `.ci/run`, binary cached outside the clone)
//! loads VSS 6.0, the newest release it ships, and checks JWT access tokens as deployed (its own dev key
//! pair and tokens in the vendor folder: navd publishes with `jwt/provide-all.token` from its `token_file`,
//! the reader reads with `jwt/read-all.token`). A second run gives navd the read-only token: the broker
//! refuses every publication, navd says so once per signal and keeps navigating. `navd run` gets the demo drive over cannelloni UDP at its own
//! pace, sends its CAN output frames back to the rig, and publishes to the broker. While the rig pauses
//! (the estimate then holds still), `scripts/vss_read.py` reads the signals with kuksa-client's own
//! kuksa.val.v2 stubs; they must equal what navd's CAN output frames (decoded with navecu_output.dbc) say,
//! within the frames' resolution, and the broker's metadata must give the datatypes and units navd's table
//! names. Then the broker is killed (SIGKILL) mid-drive: navd keeps sending CAN output frames; the broker
//! is started again on the same port; after the next pause the values have resumed and equal the newer
//! estimate. navd's log must report the link lost and up again.
//!
//! The same run goes against `scripts/vss_stub_broker.py` (a small kuksa.val.v2 server on kuksa-client's
//! generated stubs, with the catalogue of the same JSON) with a bearer token that navd reads from its
//! `token_file`: it runs where the broker is not built, and covers the token.
//!
//! Needs the broker binary (`NAVD_KUKSA_DATABROKER`, else the cache path below), ../shared (the VSS JSON)
//! and python3 with kuksa-client 0.6.0; says SKIPPED loudly when one is missing (fails under
//! NAVECU_REQUIRE_SHARED=1). About 25 s of wall time per run.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::io::BufRead;
use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

mod common;

use common::{Reaper, broker_bin, demo_frames, here, send_paced};
use dbc::Frame;
use navd::vss::{Signal, VssRelease};

const RELEASE: VssRelease = VssRelease::V6_0;

fn python_client() -> bool {
    let ok = Command::new("python3").args(["-c", "import kuksa.val.v2.val_pb2_grpc"]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    assert!(ok || !shared_data::required(), "python3 cannot import kuksa-client's kuksa.val.v2 stubs (pip install kuksa-client==0.6.0)");
    if !ok {
        eprintln!("SKIPPED: vss_broker: python3 has no kuksa-client (pip install kuksa-client==0.6.0)");
    }
    ok
}

fn strip_ansi(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut esc = false;
    for ch in s.chars() {
        match (esc, ch) {
            (false, '\x1b') => esc = true,
            (true, c) if c.is_ascii_alphabetic() => esc = false,
            (true, _) => {}
            (false, c) => out.push(c),
        }
    }
    out
}

/// What the test talks to: the real broker, or the kuksa-client stub server (`scripts/vss_stub_broker.py`,
/// which checks the bearer token when it has one).
#[derive(Clone)]
enum Server {
    /// The real broker with JWT authorization (`--jwt-public-key`): navd's token file is `jwt/<token>`.
    Broker { bin: PathBuf, token: &'static str },
    Stub { token: Option<String> },
}

/// Starts the server on `port` (0: an ephemeral one) and returns it with the port it listens on.
fn start(server: &Server, vss: &PathBuf, port: u16) -> (Child, u16) {
    match try_start(server, vss, port) {
        Ok(x) => x,
        Err(said) => panic!("the VSS server did not report its address within 20 s; it said:\n{said}"),
    }
}

/// Starts the server again on the port it had: the real broker does not set SO_REUSEADDR, so while the
/// connections of the killed one sit in TIME_WAIT (60 s on Linux) its bind fails with "Address already in
/// use"; a supervisor (systemd's Restart=) retries the same way. Returns the server and how long it took.
fn restart(server: &Server, vss: &PathBuf, port: u16) -> (Child, Duration) {
    let t0 = Instant::now();
    loop {
        match try_start(server, vss, port) {
            Ok((c, p)) => {
                assert_eq!(p, port);
                return (c, t0.elapsed());
            }
            Err(said) if said.contains("Address already in use") && t0.elapsed() < Duration::from_secs(90) => {
                std::thread::sleep(Duration::from_secs(2));
            }
            Err(said) => panic!("the VSS server did not start again on port {port}; it said:\n{said}"),
        }
    }
}

/// [`start`], or what the server said when it did not report its address (it exited, or 20 s passed).
fn try_start(server: &Server, vss: &PathBuf, port: u16) -> Result<(Child, u16), String> {
    let mut cmd = match server {
        Server::Broker { bin, .. } => {
            let mut c = Command::new(bin);
            // Its "Listening on ADDR" line is at info level, whatever RUST_LOG the test runs under.
            c.env("RUST_LOG", "info").args(["--insecure", "--address", "127.0.0.1", "--port", &port.to_string(), "--vss"]).arg(vss);
            c.arg("--jwt-public-key").arg(jwt("../certificates/jwt/jwt.key.pub"));
            c
        }
        Server::Stub { token } => {
            let mut c = Command::new("python3");
            c.arg(here().join("scripts/vss_stub_broker.py")).arg(vss).args(["--port", &port.to_string()]);
            if let Some(t) = token {
                c.args(["--token", t]);
            }
            c
        }
    };
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let (tx, rx) = mpsc::channel();
    for out in [Box::new(child.stdout.take().unwrap()) as Box<dyn std::io::Read + Send>, Box::new(child.stderr.take().unwrap())] {
        let tx = tx.clone();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(out).lines().map_while(Result::ok) {
                let _ = tx.send(strip_ansi(&line));
            }
        });
    }
    // only the readers hold senders now: a server that exits ends the wait at once
    drop(tx);
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut said = Vec::new();
    while let Ok(line) = rx.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
        said.push(line.clone());
        if let Some(rest) = line.split("istening on ").nth(1) {
            let addr = rest.split_whitespace().next().unwrap();
            let p: u16 = addr.rsplit(':').next().unwrap().parse().unwrap();
            // Keep draining its output so the server never blocks on a full pipe.
            std::thread::spawn(move || while rx.recv().is_ok() {});
            return Ok((child, p));
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    Err(said.join("\n"))
}

/// A file of the vendored broker's `jwt/` folder (its development tokens and key pair).
fn jwt(name: &str) -> PathBuf {
    shared_data::root().join("vendor/kuksa-databroker/jwt").join(name)
}

/// The broker's view of every signal: (value as f64 or string, VSS datatype name, unit); the real broker
/// is read with its read-all token.
fn read_back(server: &Server, port: u16) -> serde_json::Value {
    let paths: Vec<&str> = Signal::ALL.iter().map(|s| s.path()).collect();
    let mut cmd = Command::new("python3");
    cmd.arg(here().join("scripts/vss_read.py"));
    if let Server::Broker { .. } = server {
        cmd.arg("--token-file").arg(jwt("read-all.token"));
    }
    let out = cmd.arg(port.to_string()).args(&paths).output().unwrap();
    assert!(out.status.success(), "vss_read.py: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The last value of each output signal navd sent on CAN, decoded with the output DBC.
fn last_can(frames: &[Frame]) -> HashMap<&'static str, f64> {
    let db = dbc::load::load_file(here().join("../../dbc/data/navecu_output.dbc")).unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let mut out = HashMap::new();
    let want = [("NAV_POS_LAT", "LATITUDE"), ("NAV_POS_LAT", "POS_STD_N"), ("NAV_POS_LON", "LONGITUDE"), ("NAV_POS_LON", "POS_STD_E"), ("NAV_VELOCITY", "SPEED"), ("NAV_HEADING", "HEADING"), ("NAV_DISTANCE", "TRIP_DISTANCE"), ("NAV_STATUS", "MODE")];
    for (msg, sig) in want {
        let m = db.message_by_name(msg).unwrap();
        let Some(f) = frames.iter().rev().find(|f| f.id == m.id) else { continue };
        m.decode_into(f.data(), &mut buf).unwrap();
        out.insert(sig, buf.value(m.signal_index(sig).unwrap()).unwrap());
    }
    out
}

fn num(v: &serde_json::Value, s: Signal) -> f64 {
    let e = &v["values"][s.path()];
    e["value"].as_f64().unwrap_or_else(|| panic!("{} has no value at the broker: {e}", s.path()))
}

/// Broker values equal the CAN output's, each within the frame's resolution (plus the VSS float's).
fn assert_equal(v: &serde_json::Value, can: &HashMap<&str, f64>, what: &str) {
    let check = |s: Signal, want: f64, tol: f64| {
        let got = num(v, s);
        assert!((got - want).abs() <= tol, "{what}: {} is {got} at the broker, navd's CAN output says {want} (tolerance {tol})", s.path());
    };
    check(Signal::Latitude, can["LATITUDE"], 1.01e-7);
    check(Signal::Longitude, can["LONGITUDE"], 1.01e-7);
    check(Signal::Speed, can["SPEED"] * 3.6, 0.002 * 3.6 + 1e-3);
    let h = num(v, Signal::Heading);
    let dh = ((h - can["HEADING"] + 540.0) % 360.0 - 180.0).abs();
    assert!(dh <= 0.011, "{what}: heading {h} at the broker, {} on CAN", can["HEADING"]);
    // VSS 6.0: whole metres (floor); the frame has 0.1 m.
    check(Signal::TraveledDistance, can["TRIP_DISTANCE"], 1.05);
    check(Signal::HorizontalAccuracy, can["POS_STD_N"].hypot(can["POS_STD_E"]), 0.015);
    assert_eq!(v["values"][Signal::Timestamp.path()]["type"], "string");
    // Acceleration and roll/pitch rates are not in the CAN output: published once aligned, finite and of
    // a car's size.
    for s in [Signal::AccelLongitudinal, Signal::AccelLateral, Signal::AccelVertical] {
        let a = num(v, s);
        assert!(a.abs() <= 15.0, "{what}: {} is {a} m/s^2 at the broker", s.path());
    }
    for s in [Signal::Roll, Signal::Pitch] {
        let r = num(v, s);
        assert!(r.abs() <= 90.0, "{what}: {} is {r} deg/s at the broker", s.path());
    }
    // The receiver's fix type, a string the broker checks against the release's allowed values: the demo
    // receiver's 3-D fix, or NONE once the drive's frames ended and the GNSS input stopped.
    let fix = &v["values"][Signal::FixType.path()]["value"];
    assert!(fix == "THREE_D" || fix == "NONE", "{what}: FixType {fix} at the broker");
}

/// The server's metadata: every signal navd publishes, with navd's datatype and unit.
fn assert_metadata(md: &serde_json::Value) {
    for s in Signal::ALL {
        let m = &md["metadata"][s.path()];
        let dt = format!("DATA_TYPE_{:?}", s.datatype(RELEASE)).to_uppercase();
        assert_eq!(m["data_type"].as_str(), Some(dt.as_str()), "{}: {m}", s.path());
        assert_eq!(m["entry_type"], "ENTRY_TYPE_SENSOR");
        assert_eq!(m["unit"].as_str().filter(|u| !u.is_empty()), s.unit(RELEASE), "{}", s.path());
    }
}

/// navd.toml in `dir`: the demo configuration on cannelloni from the rig, CAN output back to it at 10 Hz,
/// and `[vss]` to the server on `port` (with the stub's token in a file when it has one).
fn write_config(dir: &std::path::Path, server: &Server, port: u16, navd_port: u16, rig: std::net::SocketAddr) {
    let demo = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
    let dbc = here().join("../../dbc/data/navecu_sensors.dbc");
    let cfg = demo.replace("[\"../../../dbc/data/navecu_sensors.dbc\"]", &format!("[{dbc:?}]")).replace(
        "transport = { kind = \"replay\", log_iface = \"can1\" }",
        &format!("transport = {{ kind = \"cannelloni\", bind = \"127.0.0.1:{navd_port}\", peer = \"{rig}\" }}"),
    );
    assert!(cfg.contains("cannelloni") && !cfg.contains("../../../dbc"), "the demo configuration changed shape");
    let mut cfg = format!("{cfg}\n[output]\nbus = \"sensor\"\nrate_hz = 10.0\n\n[vss]\nbroker = \"http://127.0.0.1:{port}\"\nrelease = \"6.0\"\nrate_hz = 10.0\n");
    match server {
        Server::Stub { token: Some(t) } => {
            std::fs::write(dir.join("token"), format!("{t}\n")).unwrap();
            cfg.push_str(&format!("token_file = {:?}\n", dir.join("token")));
        }
        Server::Broker { token, .. } => cfg.push_str(&format!("token_file = {:?}\n", jwt(token))),
        Server::Stub { token: None } => {}
    }
    std::fs::write(dir.join("navd.toml"), &cfg).unwrap();
}

/// `navd run` on `dir/navd.toml`, its log to `log`; with `notify`, its sd_notify messages to
/// `dir/notify.sock`.
fn spawn_navd(dir: &std::path::Path, log: &std::path::Path, notify: bool) -> Child {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_navd"));
    cmd.args(["run", "--config"]).arg(dir.join("navd.toml")).env("RUST_LOG", "info").stderr(std::fs::File::create(log).unwrap());
    if notify {
        cmd.env("NOTIFY_SOCKET", dir.join("notify.sock"));
    }
    cmd.spawn().unwrap()
}

type Received = (Arc<Mutex<Vec<Frame>>>, Arc<AtomicBool>, std::thread::JoinHandle<()>);

/// The rig's receiver: navd's CAN output frames, until the flag is set.
fn receive_frames(rig: &UdpSocket) -> Received {
    let got: Arc<Mutex<Vec<Frame>>> = Arc::default();
    let stop = Arc::new(AtomicBool::new(false));
    let sock = rig.try_clone().unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
    let (g, st) = (got.clone(), stop.clone());
    let h = std::thread::spawn(move || {
        let mut buf = [0u8; 1500];
        while !st.load(Ordering::Relaxed) {
            if let Ok(n) = sock.recv(&mut buf) {
                let _ = transport::cannelloni::decode(&buf[..n], |f| g.lock().unwrap().push(f));
            }
        }
    });
    (got, stop, h)
}

#[test]
fn navd_publishes_to_the_real_broker_and_resumes_after_a_broker_restart() {
    let Some(bin) = broker_bin("vss_broker") else { return };
    scenario(&Server::Broker { bin, token: "provide-all.token" });
}

/// The same run against the kuksa-client stub server, with a bearer token navd reads from its file: runs
/// where the broker is not built, and covers the token.
#[test]
fn navd_publishes_with_a_token_to_the_kuksa_client_stub_and_resumes_after_a_restart() {
    scenario(&Server::Stub { token: Some("navd-test-token-1".into()) });
}

fn scenario(server: &Server) {
    if !python_client() {
        return;
    }
    let Some(vss) = shared_data::path("VSS 6.0 of the Kuksa databroker", "vendor/kuksa-databroker/data/vss-core/vss_release_6.0.json") else { return };
    let (child, port) = start(server, &vss, 0);
    let mut reaper = Reaper(vec![child]);

    assert_metadata(&read_back(server, port));

    let tag = if matches!(server, Server::Broker { .. }) { "broker" } else { "stub" };
    let dir = std::env::temp_dir().join(format!("navd-vss-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rig = UdpSocket::bind("127.0.0.1:0").unwrap();
    let navd_port = UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    write_config(&dir, server, port, navd_port, rig.local_addr().unwrap());
    let log = dir.join("navd.log");
    // A service manager's notification socket: the link's changes come as STATUS= lines.
    let notify = std::os::unix::net::UnixDatagram::bind(dir.join("notify.sock")).unwrap();
    notify.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
    let notes: Arc<Mutex<Vec<String>>> = Arc::default();
    let notes_stop = Arc::new(AtomicBool::new(false));
    let notes_rx = {
        let (notes, stop) = (notes.clone(), notes_stop.clone());
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while !stop.load(Ordering::Relaxed) {
                if let Ok(n) = notify.recv(&mut buf) {
                    notes.lock().unwrap().push(String::from_utf8_lossy(&buf[..n]).into_owned());
                }
            }
        })
    };
    reaper.0.push(spawn_navd(&dir, &log, true));

    let (got, stop, rx) = receive_frames(&rig);
    std::thread::sleep(Duration::from_millis(500));
    let frames = demo_frames();
    let t0 = frames[0].0;
    let upto = |s: f64| frames.iter().position(|(t, _)| (t - t0) as f64 * 1e-9 >= s).unwrap_or(frames.len());
    let pause = || std::thread::sleep(Duration::from_millis(1500));
    let sent = |from: usize, to: usize| send_paced(&rig, navd_port, &frames[from..to], 1, Instant::now(), Duration::ZERO, Duration::from_secs(30));

    // Part 1: 0-6.5 s of the drive (the filter aligns at 5 s), then a pause: the broker holds the estimate.
    let a = upto(6.5);
    assert_eq!(sent(0, a), a);
    pause();
    let v1 = read_back(server, port);
    let can1 = last_can(&got.lock().unwrap());
    assert!(can1.contains_key("MODE"), "navd sent no CAN output");
    assert_equal(&v1, &can1, "after 6.5 s");

    // Part 2: the broker dies; navd keeps navigating (CAN output goes on) through 6.5-8.5 s.
    let b = upto(8.5);
    reaper.0[0].kill().unwrap();
    reaper.0[0].wait().unwrap();
    let before = got.lock().unwrap().len();
    assert_eq!(sent(a, b), b - a);
    let during = got.lock().unwrap().len() - before;
    assert!(during >= 6 * 15, "navd's CAN output stalled while the broker was down: {during} frames in 2 s");

    // Part 3: the broker is back on the same port (empty: it keeps no values); 8.5 s to the end, a pause.
    let (broker, waited) = restart(server, &vss, port);
    eprintln!("the server listened again on port {port} after {:.1} s", waited.as_secs_f64());
    reaper.0[0] = broker;
    assert_eq!(sent(b, frames.len()), frames.len() - b);
    // navd reconnects on its own backoff (at most 10 s between tries once the broker was gone a while)
    let t1 = v1["values"][Signal::Speed.path()]["t_ns"].as_i64().unwrap();
    let speed_t = |v: &serde_json::Value| v["values"][Signal::Speed.path()]["t_ns"].as_i64().unwrap_or(0);
    let resumed = Instant::now();
    let mut v2 = read_back(server, port);
    while speed_t(&v2) <= t1 + 3_000_000_000 && resumed.elapsed() < Duration::from_secs(25) {
        pause();
        v2 = read_back(server, port);
    }
    eprintln!("values resumed {:.1} s after the drive's last frame", resumed.elapsed().as_secs_f64());
    // The link is up again, but navd may still be working through the last frames of the drive and the
    // broker holds the publication of up to 100 ms before: compare once both have settled (as in part 1).
    pause();
    let v2 = read_back(server, port);
    let can2 = last_can(&got.lock().unwrap());
    assert_equal(&v2, &can2, "after the broker restart");
    assert!(num(&v2, Signal::TraveledDistance) > num(&v1, Signal::TraveledDistance), "the odometer moved on");
    let t2 = speed_t(&v2);
    assert!(t2 > t1 + 3_000_000_000, "the values after the restart are newer ({t1} -> {t2} ns)");

    stop.store(true, Ordering::Relaxed);
    rx.join().unwrap();
    let navd = reaper.0.pop().unwrap();
    let _ = Command::new("kill").args(["-TERM", &navd.id().to_string()]).status();
    let mut navd = navd;
    let status = navd.wait().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "navd exit {status}: {text}");
    assert!(text.matches("VSS databroker link up").count() >= 2, "{text}");
    assert!(text.contains("VSS databroker link lost") || text.contains("VSS databroker unreachable"), "{text}");
    assert!(text.contains("VSS provider stopped"), "{text}");
    notes_stop.store(true, Ordering::Relaxed);
    notes_rx.join().unwrap();
    let status: Vec<String> = notes.lock().unwrap().iter().filter(|n| n.contains("VSS databroker link")).cloned().collect();
    let seq: Vec<&str> = status.iter().map(|n| if n.ends_with("link up") { "up" } else { "down" }).collect();
    assert!(seq.starts_with(&["up", "down"]) && seq.last() == Some(&"up"), "systemd STATUS lines of the link: {status:?}");
    assert!(status[0].starts_with("STATUS=running, estimator "), "{status:?}");
    eprintln!("vss_broker ({tag}): the server's values equal navd's CAN output before and after a restart on port {port}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The real broker with navd holding the read-only token: every publication is refused
/// (PERMISSION_DENIED), navd says so once per signal with the broker's reason, counts the refusals in its
/// stop line, never takes the link for lost, and keeps sending its CAN output.
#[test]
fn navd_with_a_read_only_token_is_refused_by_the_real_broker_and_says_so() {
    let Some(bin) = broker_bin("vss_broker") else { return };
    if !python_client() {
        return;
    }
    let Some(vss) = shared_data::path("VSS 6.0 of the Kuksa databroker", "vendor/kuksa-databroker/data/vss-core/vss_release_6.0.json") else { return };
    let server = Server::Broker { bin, token: "read-all.token" };
    let (child, port) = start(&server, &vss, 0);
    let mut reaper = Reaper(vec![child]);
    let dir = std::env::temp_dir().join(format!("navd-vss-readonly-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rig = UdpSocket::bind("127.0.0.1:0").unwrap();
    let navd_port = UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    write_config(&dir, &server, port, navd_port, rig.local_addr().unwrap());
    let log = dir.join("navd.log");
    reaper.0.push(spawn_navd(&dir, &log, false));
    let (got, stop, rx) = receive_frames(&rig);
    std::thread::sleep(Duration::from_millis(500));
    let frames = demo_frames();
    let t0 = frames[0].0;
    let n = frames.iter().position(|(t, _)| (t - t0) as f64 * 1e-9 >= 6.5).unwrap_or(frames.len());
    assert_eq!(send_paced(&rig, navd_port, &frames[..n], 1, Instant::now(), Duration::ZERO, Duration::from_secs(30)), n);
    std::thread::sleep(Duration::from_millis(1500));
    let v = read_back(&server, port);
    stop.store(true, Ordering::Relaxed);
    rx.join().unwrap();
    assert!(last_can(&got.lock().unwrap()).contains_key("MODE"), "navd sent no CAN output while its publications were refused");
    for s in Signal::ALL {
        assert!(v["values"][s.path()].is_null(), "{} has a value at the broker although navd's token may only read: {}", s.path(), v["values"][s.path()]);
    }
    let mut navd = reaper.0.pop().unwrap();
    let _ = Command::new("kill").args(["-TERM", &navd.id().to_string()]).status();
    let status = navd.wait().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "navd exit {status}: {text}");
    let refusals: Vec<&str> = text.lines().filter(|l| l.contains("the databroker refused a VSS signal")).collect();
    // Once per signal that had a value to publish (the timestamp string included), never once per epoch.
    assert!(!refusals.is_empty() && refusals.len() <= Signal::ALL.len(), "{} refusal lines for {} signals:\n{text}", refusals.len(), Signal::ALL.len());
    assert!(refusals.iter().all(|l| l.contains("PermissionDenied")), "{text}");
    assert!(text.contains("VSS databroker link up") && !text.contains("VSS databroker link lost"), "{text}");
    let stopped = text.lines().find(|l| l.contains("VSS provider stopped")).unwrap_or_else(|| panic!("{text}"));
    let refused: u64 = stopped.split("refused=").nth(1).and_then(|r| r.split_whitespace().next()).and_then(|r| r.parse().ok()).unwrap_or_else(|| panic!("no refused= count in {stopped:?}"));
    assert!(refused > 10 * refusals.len() as u64, "refused={refused}: every refused publication is counted, not only the logged ones");
    let _ = std::fs::remove_dir_all(&dir);
}
