//! Helpers the integration tests and the service bench share (`mod common;`).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use dbc::Frame;
use dbc::candump::Reader;

/// The crate's directory.
pub fn here() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every record of a candump -L log as `(t_ns, frame)`; with `iface`, only that interface's.
pub fn read_log(log: &Path, iface: Option<&str>) -> Vec<(i64, Frame)> {
    let mut r = Reader::new(std::io::BufReader::new(std::fs::File::open(log).unwrap()), log);
    let mut v = Vec::new();
    while let Some(rec) = r.next_record() {
        let rec = rec.unwrap();
        if iface.is_none_or(|i| i == rec.iface) {
            v.push((rec.t_ns, rec.frame));
        }
    }
    v
}

/// The project's demo drive (`dbc/data/demo_drive.log`).
pub fn demo_frames() -> Vec<(i64, Frame)> {
    read_log(&here().join("../../dbc/data/demo_drive.log"), None)
}

/// Sends `frames` as cannelloni datagrams (4 frames each) from `rig` to `127.0.0.1:port`, paced at
/// `speedup` times the log's own clock from `start + delay`, until `until` has passed since `start` or the
/// frames run out. Returns how many were sent.
pub fn send_paced(rig: &UdpSocket, port: u16, frames: &[(i64, Frame)], speedup: i64, start: Instant, delay: Duration, until: Duration) -> usize {
    let t0 = frames[0].0;
    let mut buf = [0u8; 1472];
    let (mut i, mut seq) = (0, 0u8);
    while start.elapsed() < until && i < frames.len() {
        let due = Duration::from_nanos(((frames[i].0 - t0) / speedup) as u64) + delay;
        if let Some(w) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(w.min(Duration::from_millis(5)));
            continue;
        }
        let batch: Vec<Frame> = frames[i..(i + 4).min(frames.len())].iter().map(|(_, f)| *f).collect();
        let (n, k) = navd::cannelloni::encode(seq, &batch, &mut buf);
        seq = seq.wrapping_add(1);
        let _ = rig.send_to(&buf[..n], ("127.0.0.1", port));
        i += k;
    }
    i
}
