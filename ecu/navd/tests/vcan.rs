//! Real SocketCAN tests with can-utils as the peers. They need vcan0 and vcan1 up, so they are ignored by
//! default; `tests/vcan/suite.sh` runs them natively on a kernel with vcan or in a QEMU guest otherwise.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use dbc::candump::{Reader, parse_line};
use dbc::frame::{Frame, FrameKind};
use navd::transport::Transport;
use navd::transport::socketcan::SocketCan;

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
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as i64;
    assert!((now - last_t).abs() < 120_000_000_000, "receive timestamps are on the host's clock");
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
