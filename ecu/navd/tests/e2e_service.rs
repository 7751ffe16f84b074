//! The running service end to end: frames in through a transport, output frames out through another, equal
//! to the offline replay of the same inputs, frame for frame.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use dbc::Frame;
use dbc::candump::Reader;
use navd::config::Config;
use navd::pipeline::Pipeline;
use navd::service::{Options, Stopped, run};
use navd::transport::memory::MemoryBus;
use navd::transport::udp::Cannelloni;
use navd::transport::{Received, Transport};

fn here() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn demo() -> (Config, Vec<(i64, Frame)>) {
    let cfg = Config::load(&here().join("config/demo.toml")).unwrap();
    let log = here().join("../../dbc/data/demo_drive.log");
    let mut r = Reader::new(std::io::BufReader::new(std::fs::File::open(&log).unwrap()), &log);
    let mut v = Vec::new();
    while let Some(rec) = r.next_record() {
        let rec = rec.unwrap();
        v.push((rec.t_ns, rec.frame));
    }
    (cfg, v)
}

/// The offline replay: the pipeline fed directly, every output frame in order.
fn offline(cfg: &Config, input: &[(i64, Frame)]) -> Vec<Frame> {
    let mut p = Pipeline::new(cfg, 10.0).unwrap();
    let mut out = Vec::new();
    for (t, f) in input {
        p.on_frame(0, *t, f, &mut |e| out.extend_from_slice(&e.frames));
    }
    out
}

#[tokio::test]
async fn in_memory_bus_output_equals_offline_replay() {
    let (cfg, input) = demo();
    let expected = offline(&cfg, &input);
    assert_eq!(expected.len(), 600, "10 Hz x 10 s x 6 frames");

    let (mut feeder, navd_in) = MemoryBus::pair(64);
    let (navd_out, mut sink) = MemoryBus::pair(64);
    let mut pipe = Pipeline::new(&cfg, 10.0).unwrap();
    let collector = tokio::spawn(async move {
        let mut got = Vec::new();
        while let Some(r) = sink.recv().await.unwrap() {
            got.push(r.frame);
        }
        got
    });
    let feed = tokio::spawn(async move {
        for (t, f) in input {
            feeder.send_at(t, &f).await.unwrap();
        }
    });
    let mut epochs = 0;
    let report = run(&mut pipe, vec![(0, navd_in)], Some(navd_out), std::future::pending(), |_| epochs += 1, Options::default(), |_, _| {}).await.unwrap();
    feed.await.unwrap();
    assert_eq!(report.stopped, Stopped::InputsEnded);
    assert_eq!((report.frames_sent, report.send_errors, epochs), (600, 0, 100));
    drop(pipe);
    let got = collector.await.unwrap();
    assert_eq!(got, expected);
}

/// Wraps a transport and records every frame it delivers, with its receive time.
struct Tap<T> {
    inner: T,
    seen: Arc<Mutex<Vec<(i64, Frame)>>>,
}

impl<T: Transport + Send> Transport for Tap<T> {
    async fn recv(&mut self) -> Result<Option<Received>, navd::Error> {
        let r = self.inner.recv().await?;
        if let Some(x) = &r {
            self.seen.lock().unwrap().push((x.t_ns, x.frame));
        }
        Ok(r)
    }
    async fn send(&mut self, frame: &Frame) -> Result<(), navd::Error> {
        self.inner.send(frame).await
    }
}

#[tokio::test]
async fn cannelloni_udp_output_equals_offline_replay_of_what_arrived() {
    let (cfg, input) = demo();
    let lo: SocketAddr = "127.0.0.1:0".parse().unwrap();
    // Rig -> navd on one UDP pair, navd -> rig on another.
    let mut navd_in = Cannelloni::bind(lo, lo).await.unwrap();
    let mut rig_tx = Cannelloni::bind(lo, navd_in.local_addr().unwrap()).await.unwrap();
    let mut rig_rx = Cannelloni::bind(lo, lo).await.unwrap();
    let navd_out = Cannelloni::bind(lo, rig_rx.local_addr().unwrap()).await.unwrap();
    let _ = (&mut navd_in, &mut rig_tx);
    let seen = Arc::new(Mutex::new(Vec::new()));
    let tap = Tap { inner: navd_in, seen: seen.clone() };
    let n_in = input.len();
    let feed = tokio::spawn(async move {
        for (i, (_, f)) in input.iter().enumerate() {
            rig_tx.send(f).await.unwrap();
            // Pace the rig a little so loopback buffers never overflow.
            if i % 64 == 0 {
                tokio::task::yield_now().await;
                tokio::time::sleep(std::time::Duration::from_millis(1)).await;
            }
        }
    });
    let mut pipe = Pipeline::new(&cfg, 10.0).unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let seen2 = seen.clone();
    let watcher = tokio::spawn(async move {
        // Stop once every frame has arrived (or after 30 s).
        for _ in 0..3000 {
            if seen2.lock().unwrap().len() >= n_in {
                break;
            }
            tokio::time::sleep(std::time::Duration::from_millis(10)).await;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        let _ = stop_tx.send(());
    });
    let collector = tokio::spawn(async move {
        let mut got = Vec::new();
        while let Ok(Ok(Some(r))) = tokio::time::timeout(std::time::Duration::from_secs(2), rig_rx.recv()).await {
            got.push(r.frame);
        }
        got
    });
    let report = run(&mut pipe, vec![(0, tap)], Some(navd_out), async { let _ = stop_rx.await; }, |_| {}, Options::default(), |_, _| {}).await.unwrap();
    feed.await.unwrap();
    watcher.await.unwrap();
    assert_eq!(report.stopped, Stopped::Shutdown);
    let arrived = seen.lock().unwrap().clone();
    assert_eq!(arrived.len(), n_in, "every frame crossed UDP");
    let expected = offline(&cfg, &arrived);
    let got = collector.await.unwrap();
    assert!(!expected.is_empty());
    assert_eq!(got.len() as u64, report.frames_sent);
    assert_eq!(got, expected);
}
