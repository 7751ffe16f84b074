//! The hil tools on real SocketCAN (vcan0, vcan1) with can-utils and navd as the peers. Ignored by default;
//! tests/vcan/suite.sh runs them natively on a kernel with vcan, or in a QEMU guest otherwise.
//!
//! - `hil busload` counts the same frames and bits as can-utils' `canbusload` (exact and worst-case
//!   stuffing) on the same traffic;
//! - `hil record` of canplayer's replay is the drive, frame for frame; `hil replay` of that recording is
//!   what candump sees, in order, on the recording's schedule;
//! - `hil latency` through a running `navd run`: every output epoch is answered, figures written to
//!   $VCAN_OUT (the figure in docs/hil/ comes from there);
//! - the cannelloni bridge: vcan0 -> `hil bridge` -> UDP -> navd's cannelloni transport (on the host, or
//!   started here when natively on one machine) -> UDP -> vcan0.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use dbc::candump::parse_line;
use dbc::frame::Frame;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn hil() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hil"))
}

/// navd's binary, built beside this test's target directory (tests/vcan/suite.sh builds it).
fn navd_bin() -> PathBuf {
    if let Ok(p) = std::env::var("NAVD_BIN") {
        return p.into();
    }
    let exe = std::env::current_exe().unwrap();
    let p = exe.parent().unwrap().parent().unwrap().join("navd");
    assert!(p.exists(), "{} not built: cargo build -p navd (tests/vcan/suite.sh does)", p.display());
    p
}

fn kernel() -> String {
    std::env::var("VCAN_KERNEL").unwrap_or_else(|_| "unknown".into())
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hil-vcan-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sh(cmd: &str) -> Child {
    Command::new("sh").args(["-c", cmd]).spawn().expect("sh")
}

/// Sends `sig` and waits at most 20 s for the process to end (then SIGKILL and fail: no hung suite).
fn stop(c: &mut Child, sig: &str) {
    Command::new("kill").args([sig, &c.id().to_string()]).status().unwrap();
    for _ in 0..200 {
        if c.try_wait().unwrap().is_some() {
            return;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = c.kill();
    let _ = c.wait();
    panic!("process {} did not end on {sig}", c.id());
}

/// Waits at most 60 s until `path` holds `needle` (a listener is up: spawning is slow in an emulated guest).
fn wait_for(path: &Path, needle: &str) {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < Duration::from_secs(60) {
        if std::fs::read_to_string(path).is_ok_and(|t| t.contains(needle)) {
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("{} never showed {needle:?}", path.display());
}

fn frames_of(path: &Path) -> Vec<(i64, String, Frame)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().filter_map(|l| parse_line(l).unwrap().map(|r| (r.t_ns, r.iface.to_owned(), r.frame))).collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Sums canbusload's per-second lines `iface@rate frames bits payload load%` (frames, bits).
fn canbusload_totals(path: &Path) -> (u64, u64) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut t = (0u64, 0u64);
    for l in text.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() >= 5 && w[0].contains('@') {
            t.0 += w[1].parse::<u64>().unwrap();
            t.1 += w[2].parse::<u64>().unwrap();
        }
    }
    t
}

/// A fixed set of classic frames (11- and 29-bit ids, every length, all-zero, all-one and mixed data, remote
/// frames) sent one by one with cansend, seen by canbusload and hil busload at once: the same frame count and
/// the same bit total, with exact and with worst-case stuffing; and both equal the totals the hil library
/// computes for the frames sent.
#[test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
fn busload_counts_what_canbusload_counts() {
    let dir = tmp("busload");
    let mut frames: Vec<String> = Vec::new();
    for n in 0..=8usize {
        frames.push(format!("{:03X}#{}", 0x100 + n, "00".repeat(n)));
        frames.push(format!("{:03X}#{}", 0x7F0 + n, "FF".repeat(n)));
        frames.push(format!("{:08X}#{}", 0x1ABC_DE00 + n as u32, "A5".repeat(n)));
        frames.push(format!("{:08X}#{}", n as u32, (0..n).map(|k| format!("{:02X}", (k * 37 + 11) % 256)).collect::<String>()));
    }
    frames.push("321#R".into());
    frames.push("1234567F#R".into());
    let parsed: Vec<Frame> = frames.iter().map(|f| dbc::candump::parse_frame(f).unwrap()).collect();
    let lib_bits = |st: hil::bits::Stuffing| -> u64 { parsed.iter().map(|f| u64::from(hil::bits::wire_bits(f, st).unwrap().total())).sum() };
    let cbl = |mode: &str, out: &str| sh(&format!("exec stdbuf -oL canbusload {mode} vcan0@500000 > {}", dir.join(out).display()));
    let mut cb_exact = cbl("-e", "cb_exact.txt");
    let mut cb_worst = cbl("", "cb_worst.txt");
    // canbusload 2020.11 prints an interval when the first frame after its 1 s alarm arrives, and counts
    // that frame in the next interval (measured in the guest): the last interval is printed only by a later
    // frame, and frames sent before its socket is open are lost (a guest on a loaded host once missed the
    // first two). So: primers (empty 0x7FF frames) 1.2 s apart until both have printed an interval holding
    // exactly one primer (canbusload's own bits for it), then the totals so far plus that one primer in the
    // open interval are what came before the test frames; after them a flush primer prints the rest.
    let single = |f: &str| -> Option<(u64, u64)> {
        std::fs::read_to_string(dir.join(f)).ok()?.lines().find_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            (w.len() >= 5 && w[0].contains('@') && w[1] == "1").then(|| (1, w[2].parse().unwrap()))
        })
    };
    let t0 = std::time::Instant::now();
    let primer = || assert!(Command::new("cansend").args(["vcan0", "7FF#"]).status().unwrap().success());
    let (p_exact, p_worst) = loop {
        assert!(t0.elapsed() < Duration::from_secs(90), "canbusload never printed a primer");
        primer();
        std::thread::sleep(Duration::from_millis(1200));
        if let (Some(e), Some(w)) = (single("cb_exact.txt"), single("cb_worst.txt")) {
            break (e, w);
        }
    };
    let add = |a: (u64, u64), b: (u64, u64)| (a.0 + b.0, a.1 + b.1);
    let before = (add(canbusload_totals(&dir.join("cb_exact.txt")), p_exact), add(canbusload_totals(&dir.join("cb_worst.txt")), p_worst));
    // Long enough for every cansend (each a process start, slow in a guest) and the tail.
    let secs = 10 + frames.len() / 2;
    let busload = |stuffing: &str, out: &str| {
        hil()
            .args(["busload", "--iface", "vcan0", "--bitrate", "500000", "--stuffing", stuffing, "--duration-s", &secs.to_string(), "--json"])
            .arg(dir.join(out))
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(dir.join(format!("{out}.stderr"))).unwrap())
            .spawn()
            .unwrap()
    };
    let mut h_exact = busload("exact", "hil_exact.json");
    let mut h_worst = busload("worst-case", "hil_worst.json");
    wait_for(&dir.join("hil_exact.json.stderr"), "listening on vcan0");
    wait_for(&dir.join("hil_worst.json.stderr"), "listening on vcan0");
    std::thread::sleep(Duration::from_millis(500));
    let t_frames = std::time::Instant::now();
    for f in &frames {
        assert!(Command::new("cansend").args(["vcan0", f]).status().unwrap().success(), "cansend {f}");
        std::thread::sleep(Duration::from_millis(100));
    }
    let sent_in = t_frames.elapsed();
    assert!(h_exact.wait().unwrap().success());
    assert!(h_worst.wait().unwrap().success());
    // hil has stopped listening: the flush primer prints canbusload's last interval.
    std::thread::sleep(Duration::from_millis(1200));
    primer();
    std::thread::sleep(Duration::from_millis(500));
    // canbusload (2020.11) ignores SIGINT and SIGTERM here (the dispositions it inherits in the guest);
    // its output is line-buffered (stdbuf -oL), so SIGKILL loses nothing.
    stop(&mut cb_exact, "-KILL");
    stop(&mut cb_worst, "-KILL");
    let minus = |a: (u64, u64), b: (u64, u64)| (a.0 - b.0, a.1 - b.1);
    let (cf, cb) = minus(canbusload_totals(&dir.join("cb_exact.txt")), before.0);
    let (wf, wb) = minus(canbusload_totals(&dir.join("cb_worst.txt")), before.1);
    let he = json(&dir.join("hil_exact.json"));
    let hw = json(&dir.join("hil_worst.json"));
    let n = frames.len() as u64;
    assert_eq!(
        (cf, wf),
        (n, n),
        "canbusload saw every frame (sent in {sent_in:?}, hil listened {secs} s):\n{}",
        std::fs::read_to_string(dir.join("cb_exact.txt")).unwrap().lines().filter(|l| l.contains('@') && !l.contains(" 0 ")).collect::<Vec<_>>().join("\n")
    );
    assert_eq!(he["frames"].as_u64(), Some(n));
    assert_eq!(cb, lib_bits(hil::bits::Stuffing::Exact), "exact stuffing: hil's arithmetic and canbusload -e disagree");
    assert_eq!(he["bits"].as_u64(), Some(cb), "exact stuffing: hil busload and canbusload -e disagree");
    assert_eq!(wb, lib_bits(hil::bits::Stuffing::WorstCase), "worst case: hil's arithmetic and canbusload disagree");
    assert_eq!(hw["bits"].as_u64(), Some(wb), "worst case: hil busload and canbusload disagree");
    assert!(cb < wb);
    eprintln!(
        "vcan ({}): busload: {n} frames, exact {cb} bits = canbusload -e, worst case {wb} bits = canbusload; hil load {:.3} % of 500 kbit/s over {:.1} s",
        kernel(),
        he["load_pct"].as_f64().unwrap(),
        he["window_s"].as_f64().unwrap()
    );
}

/// canplayer plays the demo drive onto vcan1 while `hil record` records it: the recording is the drive,
/// frame for frame; `hil replay` of the recording onto vcan0 is what candump records there, frame for frame,
/// and on the recording's schedule.
#[test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
fn record_then_replay_is_the_drive() {
    let dir = tmp("record");
    let drive = dir.join("drive");
    let demo = repo().join("dbc/data/demo_drive.log");
    let expected: Vec<Frame> = frames_of(&demo).into_iter().map(|(_, _, f)| f).collect();
    let cfg = repo().join("ecu/navd/config/demo.toml");
    let mut rec = hil()
        .args(["record", "--iface", "vcan1", "--duration-s", "60", "--notes", "vcan test"])
        .arg("--max-frames")
        .arg(expected.len().to_string())
        .arg("--out")
        .arg(&drive)
        .arg("--config")
        .arg(&cfg)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(2));
    assert!(Command::new("canplayer").arg("-I").arg(&demo).arg("vcan1=can1").status().unwrap().success());
    assert!(rec.wait().unwrap().success(), "hil record ended with the last frame");
    let recorded = frames_of(&drive.join("sensors.log"));
    assert_eq!(recorded.len(), expected.len());
    assert!(recorded.iter().map(|(_, _, f)| f).eq(expected.iter()), "recording differs from the drive");
    assert!(recorded.iter().all(|(_, i, _)| i == "vcan1"));
    let meta = std::fs::read_to_string(drive.join("drive.toml")).unwrap();
    assert!(meta.contains("bus = \"vcan1\"") && meta.contains("vcan test"), "{meta}");
    assert_eq!(std::fs::read(drive.join("navd.toml")).unwrap(), std::fs::read(&cfg).unwrap());

    let out = dir.join("replayed.log");
    let mut dump = sh(&format!("exec candump -L vcan0 > {}", out.display()));
    std::thread::sleep(Duration::from_secs(1));
    let st = hil().args(["replay", "--iface", "vcan0", "--drive"]).arg(&drive).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    std::thread::sleep(Duration::from_millis(500));
    stop(&mut dump, "-INT");
    let replayed = frames_of(&out);
    assert_eq!(replayed.len(), expected.len());
    assert!(replayed.iter().map(|(_, _, f)| f).eq(expected.iter()), "replay differs from the drive");
    // On schedule: every frame's offset from the first is the recording's, within a tolerance that an
    // emulated guest meets (natively it is well under a millisecond).
    let (r0, p0) = (recorded[0].0, replayed[0].0);
    let dev: Vec<i64> = recorded.iter().zip(&replayed).map(|(r, p)| ((p.0 - p0) - (r.0 - r0)).abs()).collect();
    let mut sorted = dev.clone();
    sorted.sort_unstable();
    let p99 = sorted[sorted.len() * 99 / 100];
    let p90 = sorted[sorted.len() * 9 / 10];
    let max = *sorted.last().unwrap();
    let span_rec = recorded.last().unwrap().0 - r0;
    let span_rep = replayed.last().unwrap().0 - p0;
    assert!((span_rep - span_rec).abs() < span_rec / 50, "replay took {span_rep} ns for a {span_rec} ns drive");
    // Natively a replay keeps to its schedule within a few milliseconds (p99). An emulated guest on a loaded
    // host is late by tens of milliseconds at times (measured: p99 21-39 ms, QEMU TCG on 2 busy cores) and
    // once stalled for about 200 ms (p99 197 ms): every frame due during a stall goes out late in a burst
    // after it, 63 frames for 200 ms of this drive, 2 % of it. So in a guest the bound is on the p90 (a
    // stall shorter than a tenth of the drive passes, a replay that lags throughout does not; the span check
    // above catches a drift).
    let (q, dev_q, limit) = if kernel().starts_with("native") { ("p99", p99, 5_000_000) } else { ("p90", p90, 150_000_000) };
    assert!(dev_q < limit, "{q} schedule deviation {dev_q} ns (limit {limit}); p99 {p99} ns");
    eprintln!(
        "vcan ({}): record/replay: {} frames identical; replay schedule deviation p90 {:.3} ms, p99 {:.3} ms, max {:.3} ms over {:.2} s ({})",
        kernel(),
        replayed.len(),
        p90 as f64 * 1e-6,
        p99 as f64 * 1e-6,
        max as f64 * 1e-6,
        span_rec as f64 * 1e-9,
        String::from_utf8_lossy(&st.stdout).trim()
    );
}

/// The demo inputs read from `sensor`, output frames to `out`, output at `rate_hz`.
fn navd_config(sensor_transport: &str, out_bus: Option<&str>, rate_hz: f64) -> String {
    let sensors = repo().join("dbc/data/navecu_sensors.dbc");
    let output = repo().join("dbc/data/navecu_output.dbc");
    let demo = std::fs::read_to_string(repo().join("ecu/navd/config/demo.toml")).unwrap();
    let body = &demo[demo.find("[inputs.imu]").unwrap()..];
    match out_bus {
        Some(out) => format!(
            "[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}]\ntransport = {sensor_transport}\n\n\
             [[bus]]\nname = \"out\"\ndbc = [{output:?}]\ntransport = {out}\n\n[output]\nbus = \"out\"\nrate_hz = {rate_hz:.1}\n\n{body}"
        ),
        None => format!(
            "[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}, {output:?}]\ntransport = {sensor_transport}\n\n\
             [output]\nbus = \"sensor\"\nrate_hz = {rate_hz:.1}\n\n{body}"
        ),
    }
}

/// `navd run` on `dir/navd.toml`, its log in `dir/navd.stderr`, once it says it is running.
fn start_navd(dir: &Path, cfg: &str) -> Child {
    std::fs::write(dir.join("navd.toml"), cfg).unwrap();
    let c = Command::new(navd_bin())
        .args(["run", "--config"])
        .arg(dir.join("navd.toml"))
        .stderr(std::fs::File::create(dir.join("navd.stderr")).unwrap())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while t0.elapsed() < Duration::from_secs(60) {
        if std::fs::read_to_string(dir.join("navd.stderr")).is_ok_and(|l| l.contains("navd running")) {
            std::thread::sleep(Duration::from_millis(300));
            return c;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("navd did not start: {}", std::fs::read_to_string(dir.join("navd.stderr")).unwrap_or_default());
}

/// `hil latency` into a running `navd run` (sensors on vcan0, output on vcan1, 10 Hz output, 20 Hz IMU with
/// IMU_GYRO 4 ms after IMU_ACCEL, so stimuli are at least 4 ms apart: a guest's tail of several ms stays
/// attributable): nearly every output instant is answered, the figures are real and plausible, and they
/// are written to $VCAN_OUT for docs/hil/.
#[test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
fn latency_through_navd_on_vcan() {
    let dir = tmp("latency");
    let mut navd = start_navd(
        &dir,
        &navd_config("{ kind = \"socketcan\", iface = \"vcan0\" }", Some("{ kind = \"socketcan\", iface = \"vcan1\" }"), 10.0),
    );
    let out = std::env::var("VCAN_OUT").map_or_else(|_| dir.clone(), PathBuf::from);
    let label = if kernel().starts_with("qemu-tcg") { "QEMU TCG guest (software emulation)" } else { "native" };
    let duration_s = 40.0;
    let st = hil()
        .args(["latency", "--iface", "vcan0", "--out-iface", "vcan1", "--rate-hz", "20", "--gyro-delay-ms", "4"])
        .args(["--duration-s", &duration_s.to_string(), "--min-answered", "100", "--label", label])
        .arg("--json")
        .arg(out.join("latency.json"))
        .arg("--svg")
        .arg(out.join("latency.svg"))
        .output()
        .unwrap();
    stop(&mut navd, "-TERM");
    let text = String::from_utf8_lossy(&st.stdout).into_owned();
    assert!(st.status.success(), "{text}{}", String::from_utf8_lossy(&st.stderr));
    std::fs::write(out.join("latency.txt"), &text).unwrap();
    let r = json(&out.join("latency.json"));
    let answered = r["answered"].as_u64().unwrap();
    let stimuli = r["stimuli"].as_u64().unwrap();
    // 2 frames per sample at 20 Hz for 40 s, every one seen by the listener.
    assert_eq!(stimuli, 1600, "{text}");
    assert_eq!(r["frames_sent"].as_u64(), Some(1600));
    // 10 Hz output for 40 s: 400 output instants, six frames each (measured: exactly 2400 response frames).
    let responses = r["responses"].as_u64().unwrap();
    assert!(responses >= 6 * 399, "output epochs missing: {responses} frames\n{text}");
    // An epoch whose first frame comes after the next stimulus (a guest's stall) is counted against that
    // one, so a few instants show as unanswered; a stimulus inside an epoch (the guest once took over 4 ms
    // to send one) takes none of it (split_epochs, a few in a guest). At least 80 % answered, never more
    // than the epochs.
    // (navd's own 10 Hz tick can fit 401 epochs into the 40 s: the bound is the epochs it sent)
    assert!(answered >= 320 && answered <= responses / 6, "answered {answered} of {} epochs\n{text}", responses / 6);
    // A split epoch is one whose last frame came after the next stimulus (at least the 4 ms gyro delay
    // later): their count is the guest's speed (30-36 of 400 in a TCG guest on the development machine, 1
    // before the filter grew; more on a loaded CI machine), so the test checks what the matcher promises:
    // split epochs are the ones that outlasted their window (each counted once per stimulus it spans, so
    // at least as many splits as such epochs, and none without one), and at most half (it still sees epochs).
    let split = r["split_epochs"].as_u64().unwrap();
    let ns = |k: &str| -> Vec<Option<i64>> { r[k].as_array().unwrap().iter().map(serde_json::Value::as_i64).collect() };
    let (epoch_ns, next_ns) = (ns("latencies_epoch_ns"), ns("next_stimulus_ns"));
    assert_eq!((epoch_ns.len() as u64, next_ns.len() as u64), (answered, answered), "{text}");
    let outlasted = epoch_ns.iter().zip(&next_ns).filter(|(e, n)| matches!((e, n), (Some(e), Some(n)) if e > n)).count() as u64;
    assert!(outlasted <= split && (split > 0) == (outlasted > 0) && split <= answered / 2, "{split} split epochs, {outlasted} outlasted their window\n{text}");
    let f = &r["first"];
    let (p50, p99, max) = (f["p50_ns"].as_i64().unwrap(), f["p99_ns"].as_i64().unwrap(), f["max_ns"].as_i64().unwrap());
    assert!(0 < p50 && p50 <= p99 && p99 <= max, "{f}");
    assert!(max < 2_000_000_000, "a latency over 2 s: {f}");
    assert!(r["epoch"]["p50_ns"].as_i64().unwrap() >= p50);
    eprintln!(
        "vcan ({}): hil latency through navd: {answered} epochs, first frame p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        kernel(),
        p50 as f64 / 1e3,
        p99 as f64 / 1e3,
        max as f64 / 1e3
    );
}

/// vcan0 bridged over UDP to navd's cannelloni transport and back: canplayer plays the demo drive into
/// vcan0, `hil bridge` carries it to navd (on the host side of a QEMU guest, at $VCAN_CANNELLONI's peer;
/// natively, a navd started here on loopback), navd's output comes back the same way onto vcan0, and
/// candump records it. Every sensor frame crosses (navd's frame count, checked by the suite on the host,
/// or here), the output frames pass their CRC, and the trip distance and epoch count agree with the
/// offline replay of what candump recorded (UDP arrival times differ from the kernel's by the transport's
/// jitter, so agreement is within a tolerance, not bit for bit).
#[test]
#[ignore = "needs vcan: run tests/vcan/suite.sh"]
fn cannelloni_bridge_to_navd_and_back() {
    let dir = tmp("cannelloni");
    let demo = repo().join("dbc/data/demo_drive.log");
    let n_demo = frames_of(&demo).len();
    // "bridge_bind,bridge_peer" from the runner when navd runs on the host; otherwise navd runs here.
    let env = std::env::var("VCAN_CANNELLONI").ok();
    let (bind, peer, mut local_navd) = match &env {
        Some(v) => {
            let (b, p) = v.split_once(',').expect("VCAN_CANNELLONI=bind,peer");
            (b.to_owned(), p.to_owned(), None)
        }
        None => {
            let cfg = navd_config("{ kind = \"cannelloni\", bind = \"127.0.0.1:20400\", peer = \"127.0.0.1:20401\" }", None, 10.0);
            ("127.0.0.1:20401".to_owned(), "127.0.0.1:20400".to_owned(), Some(start_navd(&dir, &cfg)))
        }
    };
    let all = dir.join("vcan0.log");
    let mut dump = sh(&format!("exec candump -L vcan0 > {}", all.display()));
    let mut bridge = hil()
        .args(["bridge", "--iface", "vcan0", "--bind", &bind, "--peer", &peer])
        .stdout(std::fs::File::create(dir.join("bridge.out")).unwrap())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(2));
    assert!(Command::new("canplayer").arg("-I").arg(&demo).arg("vcan0=can1").status().unwrap().success());
    std::thread::sleep(Duration::from_secs(2));
    stop(&mut bridge, "-INT");
    stop(&mut dump, "-INT");
    let bridge_out = std::fs::read_to_string(dir.join("bridge.out")).unwrap();
    if let Some(n) = local_navd.as_mut() {
        stop(n, "-TERM");
        let log = std::fs::read_to_string(dir.join("navd.stderr")).unwrap();
        assert!(log.contains(&format!("frames={n_demo}")), "navd received every frame: {log}");
    }
    let frames = frames_of(&all);
    // navd's output ids (navecu_output.dbc): NAV_POS_LAT 0x400 .. NAV_STATUS 0x405, the vehicle-event frames
    // NAV_EVENT 0x406 and NAV_EVENT_DETAIL 0x407 (the demo drive has an event: with 0x405 as the end, its two
    // frames were counted as input, 3142 instead of the drive's 3140), and NAV_CALIB 0x408 (1 Hz).
    let output_ids = 0x400..=0x408u32;
    let input: Vec<(i64, Frame)> = frames.iter().filter(|(_, _, f)| !output_ids.contains(&f.id)).map(|(t, _, f)| (*t, *f)).collect();
    let output: Vec<(i64, Frame)> = frames.iter().filter(|(_, _, f)| output_ids.contains(&f.id)).map(|(t, _, f)| (*t, *f)).collect();
    assert_eq!(input.len(), n_demo);
    assert!(bridge_out.contains(&format!("{n_demo} frames vcan0 -> udp")), "{bridge_out}");
    assert!(output.iter().all(|(_, f)| frames::output::check_crc(f)), "an output frame failed its CRC");

    // The offline replay of the input as candump recorded it.
    let cfg_text = navd_config("{ kind = \"replay\", log_iface = \"vcan0\" }", None, 10.0);
    let cfg = navd::config::Config::from_toml(&cfg_text, &dir).unwrap();
    let mut pipe = frames::pipeline::Pipeline::new(&cfg, 10.0).unwrap();
    let mut expected = Vec::new();
    for (t, f) in &input {
        pipe.on_frame(0, *t, f, &mut |e| expected.extend(e.all_frames().copied()));
    }
    let db = dbc::load::load_file(repo().join("dbc/data/navecu_output.dbc")).unwrap();
    check_nav_calib(&db, &output.iter().map(|(_, f)| *f).collect::<Vec<_>>(), &expected);
    let dist = db.message_index("NAV_DISTANCE").unwrap();
    let trip = db.messages[dist].signal_index("TRIP_DISTANCE").unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let last_trip = |frames: &mut dyn Iterator<Item = Frame>, buf: &mut dbc::codec::DecodeBuf| -> (usize, f64) {
        let mut n = 0;
        let mut v = f64::NAN;
        for f in frames {
            if let Some(Ok(m)) = db.decode(&f, buf)
                && m == dist
            {
                n += 1;
                v = buf.value(trip).unwrap();
            }
        }
        (n, v)
    };
    let (first_in, last_in) = (input[0].0, input.last().unwrap().0);
    // Live epochs while the inputs flowed, against offline ones: navd's tick also sends status-only epochs
    // before the first frame and after the last (its inputs reported stopped), which a replay has not.
    let mut live = output.iter().filter(|(t, _)| *t >= first_in && *t <= last_in + 200_000_000).map(|(_, f)| *f);
    let (n_live, trip_live) = last_trip(&mut live, &mut buf);
    let (n_off, trip_off) = last_trip(&mut expected.iter().copied(), &mut buf);
    assert!(n_off >= 90, "offline epochs {n_off}");
    assert!(n_live.abs_diff(n_off) <= 3, "epochs live {n_live} vs offline {n_off}");
    // The filter integrates on arrival times: over UDP from an emulated guest they jitter by milliseconds
    // (measured 2 % on the trip here, 36.4 m against 35.7 m); natively the two agree far closer.
    assert!(trip_off > 10.0 && (trip_live - trip_off).abs() <= 0.05 * trip_off, "trip {trip_live} m live vs {trip_off} m offline");
    eprintln!(
        "vcan ({}): cannelloni: {n_demo} frames vcan0 -> hil bridge -> UDP -> navd ({}) -> UDP -> vcan0; {} output frames, CRCs good; {n_live} epochs ({n_off} offline), trip {trip_live:.1} m ({trip_off:.1} m offline); {}",
        kernel(),
        if env.is_some() { "on the host" } else { "local" },
        output.len(),
        bridge_out.trim()
    );
}

/// NAV_CALIB on the wire (docs/output-frames.md): about one per ten epochs (1 Hz at 10 Hz output) live as
/// offline, each right after its epoch's NAV_STATUS (or that epoch's event frames), its own COUNTER
/// stepping by one, SOURCE 1 (navd runs without a state file: a cold start) and RELEARNS 0, as navd's own
/// offline replay has them.
fn check_nav_calib(db: &dbc::model::Database, live: &[Frame], offline: &[Frame]) {
    let calib = db.message_index("NAV_CALIB").unwrap();
    let status = db.message_index("NAV_STATUS").unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let mut sig = |f: &Frame, m: usize, name: &str| -> f64 {
        assert_eq!(db.decode(f, &mut buf).unwrap().unwrap(), m);
        buf.value(db.messages[m].signal_index(name).unwrap()).unwrap()
    };
    let count = |frames: &[Frame], id: u32| frames.iter().filter(|f| f.id == id).count();
    let (calib_id, status_id) = (db.messages[calib].id, db.messages[status].id);
    for (what, frames) in [("live", live), ("offline", offline)] {
        let (n_calib, n_status) = (count(frames, calib_id), count(frames, status_id));
        assert!(n_calib >= 9 && n_calib.abs_diff(n_status.div_ceil(10)) <= 1, "{what}: {n_calib} NAV_CALIB for {n_status} epochs");
        let mut last_counter: Option<f64> = None;
        for (k, f) in frames.iter().enumerate().filter(|(_, f)| f.id == calib_id) {
            assert!(frames::output::check_crc(f), "{what}: NAV_CALIB CRC");
            let prev = frames[..k].iter().rev().find(|p| p.id < 0x406).map(|p| p.id);
            assert_eq!(prev, Some(status_id), "{what}: NAV_CALIB ends an epoch");
            let c = sig(f, calib, "COUNTER");
            assert!(last_counter.is_none_or(|l| c == (l + 1.0) % 16.0), "{what}: NAV_CALIB COUNTER {c} after {last_counter:?}");
            last_counter = Some(c);
            assert_eq!((sig(f, calib, "SOURCE"), sig(f, calib, "RELEARNS")), (1.0, 0.0), "{what}: a cold start");
        }
    }
}
