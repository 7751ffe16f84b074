//! Real SocketCAN tests with can-utils as the peers. They need vcan0 and vcan1 up, so they are ignored by
//! default; `tests/vcan/suite.sh` runs them natively on a kernel with vcan or in a QEMU guest otherwise.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use dbc::candump::{Reader, parse_line};
use dbc::frame::{Frame, FrameKind};
use transport::Transport;
use transport::socketcan::SocketCan;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn open(iface: &str) -> SocketCan {
    SocketCan::open(iface).unwrap_or_else(|e| {
        panic!("{e}: these tests need vcan0/vcan1 (run them through tests/vcan/suite.sh)");
    })
}

fn log_frames(path: &std::path::Path) -> Vec<Frame> {
    let file = std::fs::File::open(path).unwrap();
    let mut r = Reader::new(std::io::BufReader::new(file), path);
    let mut v = Vec::new();
    while let Some(rec) = r.next_record() {
        v.push(rec.unwrap().frame);
    }
    v
}

/// canplayer replays the project's demo drive into vcan0; the SocketCAN transport receives every frame, in
/// order, identical, with kernel receive timestamps that never go back.
#[tokio::test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
async fn canplayer_replay_arrives_through_socketcan() {
    let log = repo().join("dbc/data/demo_drive.log");
    let expected = log_frames(&log);
    let mut bus = open("vcan0");
    let mut player = Command::new("canplayer")
        .args(["-I"])
        .arg(&log)
        .arg("vcan0=can1")
        .stdout(Stdio::null())
        .spawn()
        .expect("canplayer (can-utils) is installed");
    let mut got = Vec::with_capacity(expected.len());
    let mut last_t = i64::MIN;
    while got.len() < expected.len() {
        let r = tokio::time::timeout(Duration::from_secs(60), bus.recv()).await.expect("frames keep coming").unwrap().unwrap();
        assert!(r.t_ns >= last_t, "kernel timestamps went back");
        last_t = r.t_ns;
        got.push(r.frame);
    }
    assert!(player.wait().unwrap().success());
    assert_eq!(got.len(), expected.len());
    for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(g, e, "frame {i} differs");
    }
    // Kernel stamps are moved onto navd's monotonic clock (a wall-clock step never reaches the filter).
    let now = transport::clock::monotonic_ns();
    assert!(last_t <= now && now - last_t < 120_000_000_000, "receive timestamps are on the monotonic clock");
    eprintln!("vcan ({}): {} frames from canplayer received identically", std::env::var("VCAN_KERNEL").unwrap_or_default(), got.len());
}

/// Frames of every kind sent through the transport are what candump -L records.
#[tokio::test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
async fn socketcan_sends_what_candump_records() {
    let frames = [
        Frame::new(0x123, false, &[0xDE, 0xAD, 0xBE, 0xEF], false).unwrap(),
        Frame::new(0x1ABC_DEF0, true, &[1, 2, 3, 4, 5, 6, 7, 8], false).unwrap(),
        Frame::new(0x7FF, false, &[], false).unwrap(),
        Frame::remote(0x321, false, 4).unwrap(),
        Frame::from_parts(0x42, false, FrameKind::Fd { brs: true, esi: false }, &[9; 24], None).unwrap(),
        Frame::from_parts(0x43, true, FrameKind::Fd { brs: false, esi: false }, &[7; 64], None).unwrap(),
    ];
    let dump = Command::new("candump")
        .args(["-L", "-n", &frames.len().to_string(), "vcan1"])
        .stdout(Stdio::piped())
        .spawn()
        .expect("candump (can-utils) is installed");
    tokio::time::sleep(Duration::from_millis(500)).await;
    let mut bus = open("vcan1");
    for f in &frames {
        bus.send(f).await.unwrap();
    }
    let out = tokio::task::spawn_blocking(move || dump.wait_with_output().unwrap()).await.unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let recorded: Vec<Frame> = text.lines().filter_map(|l| parse_line(l).unwrap().map(|r| r.frame)).collect();
    // candump prints FD flags as it received them; our FD frames carry no ESI and BRS as sent.
    assert_eq!(recorded, frames, "candump recorded:\n{text}");
}

/// Waits until navd's log says it is running (its sockets are open), at most 60 s: a slow start (an
/// emulated guest, a loaded host) must not make it miss the first frames.
fn wait_running(stderr_file: &std::path::Path) {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < Duration::from_secs(60) {
        if std::fs::read_to_string(stderr_file).is_ok_and(|l| l.contains("navd running")) {
            std::thread::sleep(Duration::from_millis(200));
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("navd did not start within 60 s: {}", std::fs::read_to_string(stderr_file).unwrap_or_default());
}

/// The demo configuration with the sensor bus and the output bus on the given transports, and the
/// `[output]` section (10 Hz) when `output`.
fn demo_config(sensor_transport: &str, out_transport: &str, output: bool) -> String {
    let sensors = repo().join("dbc/data/navecu_sensors.dbc");
    let output_dbc = repo().join("dbc/data/navecu_output.dbc");
    let demo = std::fs::read_to_string(repo().join("ecu/navd/config/demo.toml")).unwrap();
    let body = &demo[demo.find("[inputs.imu]").unwrap()..];
    let out = if output { "[output]\nbus = \"out\"\nrate_hz = 10.0\n\n" } else { "" };
    format!(
        "[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}]\ntransport = {sensor_transport}\n\n\
         [[bus]]\nname = \"out\"\ndbc = [{output_dbc:?}]\ntransport = {out_transport}\n\n{out}{body}"
    )
}

/// `dir/live.toml`: the demo inputs read from vcan0 through SocketCAN, the output frames written to vcan1.
fn write_live_config(dir: &std::path::Path) {
    let cfg = demo_config("{ kind = \"socketcan\", iface = \"vcan0\" }", "{ kind = \"socketcan\", iface = \"vcan1\" }", true);
    std::fs::write(dir.join("live.toml"), cfg).unwrap();
}

/// `navd run` on `dir/live.toml`, its log in `dir/navd.stderr`, once it is running.
fn start_navd(dir: &std::path::Path) -> std::process::Child {
    let navd = Command::new(env!("CARGO_BIN_EXE_navd"))
        .args(["run", "--config"])
        .arg(dir.join("live.toml"))
        .stderr(std::fs::File::create(dir.join("navd.stderr")).unwrap())
        .spawn()
        .unwrap();
    wait_running(&dir.join("navd.stderr"));
    navd
}

fn sh(cmd: &str) -> std::process::Child {
    Command::new("sh").args(["-c", cmd]).spawn().expect("sh")
}

fn frames_of(path: &std::path::Path) -> Vec<(i64, Frame)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().filter_map(|l| parse_line(l).unwrap().map(|r| (r.t_ns, r.frame))).collect()
}

/// A test's working directory (candump writes there: a temporary directory, since a 9p share is too slow for
/// candump to keep up with the bus). When the test fails, its files are copied to `$VCAN_OUT` (the guest's
/// share with the host, kept with `VCAN_OUT_DIR`) so the failure can be looked at.
struct KeepOnFailure(PathBuf);

impl KeepOnFailure {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl Drop for KeepOnFailure {
    fn drop(&mut self) {
        if let (true, Ok(out)) = (std::thread::panicking(), std::env::var("VCAN_OUT")) {
            let dest = PathBuf::from(out).join(self.0.file_name().unwrap_or_default());
            let _ = std::fs::create_dir_all(&dest);
            for e in std::fs::read_dir(&self.0).into_iter().flatten().flatten() {
                let _ = std::fs::copy(e.path(), dest.join(e.file_name()));
            }
            eprintln!("the failed run's files are in $VCAN_OUT/{}", dest.file_name().unwrap_or_default().to_string_lossy());
        }
    }
}

/// The output period of the test's configuration (10 Hz).
const PERIOD_NS: i64 = 100_000_000;

/// The whole chain on real SocketCAN: canplayer plays the demo drive into vcan0, `navd run` reads it and
/// writes its output frames to vcan1, candump records both buses. The output recording equals, frame for
/// frame (counters and CRCs included), the offline replay of the input recording through the same
/// configuration.
///
/// navd's clock tick also sends status-only epochs while its inputs are silent for more than two output
/// periods (before canplayer starts, after it ends, and wherever it stalls); the offline replay has no
/// clock, so it is given a tick at each such epoch's time as candump recorded it (an epoch that starts more
/// than two periods after the last input frame is the tick's). Everything else, the instants of the
/// frame-driven epochs included, comes from the input stamps alone (`Pipeline` sets the output phase anew
/// at the first input after a silence).
#[test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
fn navd_run_on_vcan_equals_offline_replay_of_the_recording() {
    let keep = KeepOnFailure::new("navd-vcan-replay");
    let dir = keep.0.clone();
    write_live_config(&dir);
    let in_log = dir.join("in.log");
    let out_log = dir.join("out.log");
    let mut dump_in = sh(&format!("exec candump -L vcan0 > {}", in_log.display()));
    let mut dump_out = sh(&format!("exec candump -L vcan1 > {}", out_log.display()));
    let mut navd = start_navd(&dir);
    let status = Command::new("canplayer").arg("-I").arg(repo().join("dbc/data/demo_drive.log")).arg("vcan0=can1").status().unwrap();
    assert!(status.success());
    std::thread::sleep(Duration::from_millis(500));
    Command::new("kill").args(["-TERM", &navd.id().to_string()]).status().unwrap();
    let st = navd.wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    for c in [&mut dump_in, &mut dump_out] {
        Command::new("kill").args(["-INT", &c.id().to_string()]).status().unwrap();
        c.wait().unwrap();
    }
    let log = std::fs::read_to_string(dir.join("navd.stderr")).unwrap();
    assert!(st.success(), "navd exited with {st}: {log}");
    assert!(log.contains("SIGTERM") && log.contains("navd stopped"), "{log}");

    let input = frames_of(&in_log);
    let output_t = frames_of(&out_log);
    let output: Vec<Frame> = output_t.iter().map(|(_, f)| *f).collect();
    // What candump recorded on vcan0 is the drive itself: the same frames, the same count, in order.
    let drive = log_frames(&repo().join("dbc/data/demo_drive.log"));
    assert_eq!(input.len(), drive.len(), "candump saw every input frame");
    for (i, ((_, g), e)) in input.iter().zip(&drive).enumerate() {
        assert_eq!(g, e, "input frame {i} on vcan0 differs from the drive");
    }
    let stall_ns = input.windows(2).map(|w| w[1].0 - w[0].0).max().unwrap_or(0);
    assert!(!output_t.is_empty(), "navd sent nothing: {log}");

    // The live epochs the tick sent after the first input: each epoch starts with the encoder's first
    // message (the recording's first frame is one); it is the tick's when no input frame came in the two
    // periods before it.
    let first_id = output_t[0].1.id;
    let tick_at: Vec<i64> = output_t
        .iter()
        .filter(|(t, f)| f.id == first_id && *t > input[0].0)
        .map(|(t, _)| *t)
        .filter(|t| input.iter().rev().find(|(ti, _)| ti <= t).is_none_or(|(ti, _)| t - ti > 2 * PERIOD_NS))
        .collect();
    // Before the first input the tick's epochs cannot be told by their stamps: navd's first sends are slow
    // (its code runs for the first time; in an emulated guest a status-only epoch computed before the first
    // frame was read reached the bus 65 ms after that frame). Their number is the one for which the
    // rolling counters of the rest agree: at most ten (a second of start-up).
    let replay_cfg = demo_config("{ kind = \"replay\", log_iface = \"vcan0\" }", "{ kind = \"replay\", log_iface = \"vcan1\" }", false);
    let cfg = navd::config::Config::from_toml(&replay_cfg, &dir).unwrap();
    let replay = |leading: i64| -> Vec<Frame> {
        let mut pipe = navd::pipeline::Pipeline::new(&cfg, 10.0).unwrap();
        let mut expected = Vec::new();
        // navd's first tick comes when it starts, before any frame (the silence counts from it); the
        // leading status-only epochs come once that silence is longer than two periods.
        let start = input[0].0 - (leading + 3) * PERIOD_NS;
        pipe.tick(start, &mut |e| expected.extend(e.all_frames().copied()));
        for k in 0..leading {
            pipe.tick(start + (3 + k) * PERIOD_NS, &mut |e| expected.extend(e.all_frames().copied()));
        }
        let mut ticks = tick_at.iter().peekable();
        for (t, f) in &input {
            while let Some(tk) = ticks.next_if(|tk| **tk < *t) {
                pipe.tick(*tk, &mut |e| expected.extend(e.all_frames().copied()));
            }
            pipe.on_frame(0, *t, f, &mut |e| expected.extend(e.all_frames().copied()));
        }
        for tk in ticks {
            pipe.tick(*tk, &mut |e| expected.extend(e.all_frames().copied()));
        }
        expected
    };
    let first_differs = |expected: &[Frame]| output.iter().zip(expected).position(|(g, e)| g != e);
    let leading = (0..=10).find(|k| first_differs(&replay(*k)).is_none()).unwrap_or(0);
    let expected = replay(leading);
    assert!(expected.len() >= 500, "{} output frames", expected.len());
    let where_ = format!(
        "{leading} status-only epochs before the first input, {} after it, largest gap between input frames {:.1} ms, input from {} to {}, recordings in {}",
        tick_at.len(),
        stall_ns as f64 / 1e6,
        input[0].0,
        input[input.len() - 1].0,
        keep.0.display()
    );
    if let Some(i) = first_differs(&expected) {
        panic!("output frame {i} (at {}) differs: live {:?}, replay {:?} ({where_})", output_t[i].0, output[i], expected[i]);
    }
    assert_eq!(output.len(), expected.len(), "output frame count ({where_})");
    // The recording decodes with the repo's output DBC: every frame is one of its messages.
    let out_db = dbc::load::load_file(repo().join("dbc/data/navecu_output.dbc")).unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(out_db.max_signals());
    assert!(output.iter().all(|f| matches!(out_db.decode(f, &mut buf), Some(Ok(_)))), "an output frame does not decode");
    eprintln!("vcan ({}): navd run produced {} output frames equal to the offline replay ({where_})", std::env::var("VCAN_KERNEL").unwrap_or_default(), output.len());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `ip link set vcan0 down` during a run: navd logs the loss, keeps sending NAV_STATUS with the inputs
/// reported stopped, and is back to healthy within a second of `ip link set vcan0 up`.
#[test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
fn link_down_and_up_is_reported_and_survived() {
    let dir = std::env::temp_dir().join(format!("navd-vcan-link-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_live_config(&dir);
    let out_log = dir.join("out.log");
    let mut dump_out = sh(&format!("exec candump -L vcan1 > {}", out_log.display()));
    let mut navd = start_navd(&dir);

    // A sensor module: the demo drive's frames at their own pace, on and on; send errors while the link is
    // down are expected and ignored.
    let frames: Vec<(i64, Frame)> = frames_of(&repo().join("dbc/data/demo_drive.log"));
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let sender = std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
        rt.block_on(async move {
            let mut bus = open("vcan0");
            let t0 = std::time::Instant::now();
            let (first, mut lap) = (frames[0].0, 0i64);
            let mut errors = 0u64;
            while !stop2.load(std::sync::atomic::Ordering::Relaxed) {
                for (t, f) in &frames {
                    let due = Duration::from_nanos((t - first + lap) as u64);
                    if let Some(wait) = due.checked_sub(t0.elapsed()) {
                        tokio::time::sleep(wait).await;
                    }
                    if bus.send(f).await.is_err() {
                        errors += 1;
                    }
                    if stop2.load(std::sync::atomic::Ordering::Relaxed) {
                        break;
                    }
                }
                lap += 10_010_000_000;
            }
            errors
        })
    });
    let now = || std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as i64;
    std::thread::sleep(Duration::from_secs(3));
    let t_down = now();
    assert!(Command::new("ip").args(["link", "set", "vcan0", "down"]).status().unwrap().success());
    std::thread::sleep(Duration::from_secs(2));
    assert!(Command::new("ip").args(["link", "set", "vcan0", "up"]).status().unwrap().success());
    // The interface is back once `ip` has returned (spawning `ip` itself is slow in an emulated guest).
    let t_up = now();
    std::thread::sleep(Duration::from_secs(3));
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let send_errors = sender.join().unwrap();
    Command::new("kill").args(["-TERM", &navd.id().to_string()]).status().unwrap();
    let st = navd.wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    Command::new("kill").args(["-INT", &dump_out.id().to_string()]).status().unwrap();
    dump_out.wait().unwrap();
    let log = std::fs::read_to_string(dir.join("navd.stderr")).unwrap();
    assert!(st.success(), "navd exited with {st}: {log}");

    // NAV_STATUS over time, decoded with the repo's output DBC.
    let db = dbc::load::load_file(repo().join("dbc/data/navecu_output.dbc")).unwrap();
    let status = db.message_index("NAV_STATUS").unwrap();
    let imu_sig = db.messages[status].signal_index("HEALTH_IMU").unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let states: Vec<(i64, f64)> = frames_of(&out_log)
        .into_iter()
        .filter_map(|(t, f)| match db.decode(&f, &mut buf) {
            Some(Ok(m)) if m == status => Some((t, buf.value(imu_sig).unwrap())),
            _ => None,
        })
        .collect();
    let ok_before = states.iter().filter(|(t, h)| *t < t_down && *h == 0.0).count();
    let stopped_during = states.iter().filter(|(t, h)| *t > t_down && *t < t_up && *h == 2.0).count();
    let first_after_up = states.iter().find(|(t, _)| *t > t_up).map(|(t, _)| t - t_up);
    let back = states.iter().find(|(t, h)| *t > t_up && *h == 0.0).map(|(t, _)| t - t_up);
    assert!(ok_before > 5, "healthy before: {ok_before} ({states:?})");
    assert!(stopped_during >= 5, "status kept coming and said STOPPED while down: {stopped_during}");
    let back = back.expect("IMU healthy again after the link came back");
    assert!(back < 1_000_000_000, "healthy again {:.3} s after up (first status frame after up at {first_after_up:?} ns)", back as f64 * 1e-9);
    assert!(log.contains("input transport error"), "the loss is logged: {log}");
    assert!(log.contains("input health changed") && log.contains("Stopped"), "{log}");
    eprintln!(
        "vcan ({}): link down {:.1} s, {stopped_during} NAV_STATUS frames said STOPPED, healthy {:.3} s after up; {send_errors} sends refused while down",
        std::env::var("VCAN_KERNEL").unwrap_or_default(),
        (t_up - t_down) as f64 * 1e-9,
        back as f64 * 1e-9
    );
}

/// cangen at full rate for 10 s (random ids, lengths and data) plus malformed cansend frames (remote
/// frames, 29-bit ids, CAN FD, lengths that do not fit the DBC): navd keeps running, counts them, stops
/// cleanly, and its output keeps passing its CRC.
#[test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
fn cangen_flood_and_malformed_frames_are_survived_and_counted() {
    let dir = std::env::temp_dir().join(format!("navd-vcan-flood-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_live_config(&dir);
    let out_log = dir.join("out.log");
    let mut dump_out = sh(&format!("exec candump -L vcan1 > {}", out_log.display()));
    let mut navd = start_navd(&dir);
    let mut player = Command::new("canplayer").arg("-I").arg(repo().join("dbc/data/demo_drive.log")).arg("vcan0=can1").spawn().unwrap();
    let flood = Command::new("timeout").args(["10", "cangen", "vcan0", "-g", "0", "-I", "r", "-L", "r", "-D", "r", "-i"]).status().unwrap();
    for f in ["110#01", "111#R", "12345678#DEADBEEF", "120##1000102030405060708090A0B0C0D0E0F", "7FF#", "121#FFFFFFFFFFFFFFFF"] {
        let _ = Command::new("cansend").args(["vcan0", f]).status();
    }
    let _ = player.wait();
    assert!(navd.try_wait().unwrap().is_none(), "navd died during the flood");
    Command::new("kill").args(["-TERM", &navd.id().to_string()]).status().unwrap();
    let st = navd.wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    Command::new("kill").args(["-INT", &dump_out.id().to_string()]).status().unwrap();
    dump_out.wait().unwrap();
    let log = std::fs::read_to_string(dir.join("navd.stderr")).unwrap();
    assert!(st.success(), "navd exited with {st}: {log}");
    // timeout(1) ends cangen with status 124 after 10 s: it ran the whole time.
    assert_eq!(flood.code(), Some(124), "cangen did not run for 10 s");
    let stopped = log.lines().find(|l| l.contains("navd stopped")).expect("final counters logged");
    let field = |name: &str| -> u64 {
        let at = stopped.find(&format!("{name}=")).unwrap_or_else(|| panic!("{name} in {stopped}")) + name.len() + 1;
        stopped[at..].split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
    };
    let (frames, unknown) = (field("frames"), field("unknown_id"));
    assert!(frames > 10_000 && unknown > 5_000, "{stopped}");
    // The malformed cansend frames: the remote frame (cangen sends none without -R) and the 1-byte
    // IMU_ACCEL (its DBC length is 8) are counted as such.
    let (not_data, short) = (field("not_data"), field("short_frames"));
    assert!(not_data >= 1 && short >= 1, "remote frame or short frame not counted: {stopped}");
    let out = frames_of(&out_log);
    assert!(out.len() > 50, "output went on: {} frames", out.len());
    assert!(out.iter().all(|(_, f)| navd::output::check_crc(f)));
    eprintln!("vcan ({}): flood: {frames} frames in, {unknown} unknown ids, {not_data} not data, {short} short, {} output frames, all CRCs good", std::env::var("VCAN_KERNEL").unwrap_or_default(), out.len());
}
