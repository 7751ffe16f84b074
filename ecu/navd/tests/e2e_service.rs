//! The running service end to end: frames in through a transport, output frames out through another, equal
//! to the offline replay of the same inputs, frame for frame: the demo drive, and the real RAV4 CAN log with
//! the drive's IMU and GNSS as sensor frames (from ../shared).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

mod common;

use common::{demo_frames, here};
use dbc::Frame;
use navd::config::Config;
use navd::pipeline::Pipeline;
use navd::service::{Options, Stopped, run};
use transport::memory::MemoryBus;
use transport::udp::Cannelloni;
use transport::{Received, Transport};

fn demo() -> (Config, Vec<(i64, Frame)>) {
    (Config::load(&here().join("config/demo.toml")).unwrap(), demo_frames())
}

/// The offline replay: the pipeline fed directly, every output frame in order (an epoch's six frames, its
/// vehicle event frames, then NAV_CALIB when due, as the service sends them).
fn offline(cfg: &Config, input: &[(i64, Frame)]) -> Vec<Frame> {
    let mut p = Pipeline::new(cfg, 10.0).unwrap();
    let mut out = Vec::new();
    for (t, f) in input {
        p.on_frame(0, *t, f, &mut |e| {
            out.extend(e.all_frames().copied());
        });
    }
    out
}

#[tokio::test]
async fn in_memory_bus_output_equals_offline_replay() {
    let (cfg, input) = demo();
    let expected = offline(&cfg, &input);
    assert_eq!(expected.len(), 610, "10 Hz x 10 s x 6 frames, and NAV_CALIB at 1 Hz");

    let (got, report, epochs) = through_memory_bus(&cfg, input).await;
    assert_eq!((report.frames_sent, report.send_errors, epochs), (610, 0, 100));
    assert_eq!(got, expected);
}

/// Busy polling changes when the loop looks at its bus, never what it reads: the same frames as the offline
/// replay. On this test's single-threaded runtime the feeder cannot run while the loop spins, so every spin
/// runs out and the loop then parks: a frame that arrives between the last spin and the park must still wake
/// it (else the run would hang), which is the property that matters.
#[tokio::test]
async fn busy_polling_output_equals_offline_replay() {
    let (cfg, input) = demo();
    let expected = offline(&cfg, &input);
    let opts = Options { busy_poll: std::time::Duration::from_micros(200), ..Options::default() };
    let (got, report, epochs) = through_memory_bus_with(&cfg, input, opts).await;
    assert_eq!((report.frames_sent, report.send_errors, epochs), (610, 0, 100));
    assert_eq!(got, expected);
}

/// Runs the service with `input` fed through an in-memory bus until it ends; its output frames (from the
/// output in-memory bus), its report and the number of epochs.
async fn through_memory_bus(cfg: &Config, input: Vec<(i64, Frame)>) -> (Vec<Frame>, navd::service::RunReport, u64) {
    through_memory_bus_with(cfg, input, Options::default()).await
}

/// As [`through_memory_bus`], with the service's options.
async fn through_memory_bus_with(cfg: &Config, input: Vec<(i64, Frame)>, opts: Options) -> (Vec<Frame>, navd::service::RunReport, u64) {
    let (mut feeder, navd_in) = MemoryBus::pair(64);
    let (navd_out, mut sink) = MemoryBus::pair(64);
    let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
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
    let report = run(&mut pipe, vec![(0, navd_in)], Some(navd_out), std::future::pending(), |_| epochs += 1, opts, |_, _| {}).await.unwrap();
    feed.await.unwrap();
    assert_eq!(report.stopped, Stopped::InputsEnded);
    drop(pipe);
    (collector.await.unwrap(), report, epochs)
}

/// Wraps a transport and records every frame it delivers, with its receive time.
struct Tap<T> {
    inner: T,
    seen: Arc<Mutex<Vec<(i64, Frame)>>>,
}

impl<T: Transport + Send> Transport for Tap<T> {
    async fn recv(&mut self) -> Result<Option<Received>, transport::Error> {
        let r = self.inner.recv().await?;
        if let Some(x) = &r {
            self.seen.lock().unwrap().push((x.t_ns, x.frame));
        }
        Ok(r)
    }
    async fn send(&mut self, frame: &Frame) -> Result<(), transport::Error> {
        self.inner.send(frame).await
    }
}

#[tokio::test]
async fn cannelloni_udp_output_equals_offline_replay_of_what_arrived() {
    let (cfg, input) = demo();
    udp_output_equals_offline(&cfg, input).await;
}

/// Sends `input` from a rig over cannelloni UDP to the service, collects its output frames over UDP, and
/// checks they equal the offline replay of exactly what arrived (with the receive times navd stamped).
async fn udp_output_equals_offline(cfg: &Config, input: Vec<(i64, Frame)>) {
    let lo: SocketAddr = "127.0.0.1:0".parse().unwrap();
    // Rig -> navd on one UDP pair, navd -> rig on another.
    let mut navd_in = Cannelloni::bind(lo, lo).await.unwrap();
    let mut rig_tx = Cannelloni::bind(lo, navd_in.local_addr().unwrap()).await.unwrap();
    // navd reads only the rig's socket: its address and port.
    navd_in.set_peer(rig_tx.local_addr().unwrap());
    let mut rig_rx = Cannelloni::bind(lo, lo).await.unwrap();
    let navd_out = Cannelloni::bind(lo, rig_rx.local_addr().unwrap()).await.unwrap();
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
    let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let seen2 = seen.clone();
    let watcher = tokio::spawn(async move {
        // Stop once every frame has arrived (or after 60 s).
        for _ in 0..6000 {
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
    let expected = offline(cfg, &arrived);
    let got = collector.await.unwrap();
    assert!(!expected.is_empty());
    assert_eq!(got.len() as u64, report.frames_sent);
    assert_eq!(got, expected);
}

/// The RAV4 drive (`common::rav4`, all of its GNSS) on the replay transport; `None` when ../shared is absent.
fn rav4() -> Option<(Config, Vec<(i64, Frame)>)> {
    let r = common::rav4(|_| true)?;
    let text = format!("[[bus]]\nname = \"car\"\n{}", r.inputs.replace("@TRANSPORT@", "transport = { kind = \"replay\", log_iface = \"can0\" }\n"));
    Some((Config::from_toml(&text, &here()).unwrap(), r.frames))
}

#[tokio::test]
async fn rav4_can_log_with_imu_and_gnss_through_memory_and_udp_equals_offline_replay() {
    let Some((cfg, input)) = rav4() else { return };
    // Offline: every input reaches the filter, every output frame decodes with the output DBC.
    let mut p = Pipeline::new(&cfg, 10.0).unwrap();
    let mut expected = Vec::new();
    for (t, f) in &input {
        p.on_frame(0, *t, f, &mut |e| {
            expected.extend(e.all_frames().copied());
        });
    }
    let c = p.counters;
    for (k, name) in navd::pipeline::SAMPLE_NAMES.iter().enumerate() {
        if *name != "mag" {
            assert!(c.samples[k] > 100, "{name}: {} samples", c.samples[k]);
        }
    }
    assert_eq!((c.decode_errors, c.counter_jumps, c.counter_repeats), (0, 0, 0), "{c:?}");
    let out_db = dbc::load::load_str(navd::output::OUTPUT_DBC, "out").unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(out_db.max_signals());
    for f in &expected {
        assert!(navd::output::check_crc(f));
        assert!(matches!(out_db.decode(f, &mut buf), Some(Ok(_))));
    }
    assert!(expected.len() > 6 * 500, "{} output frames", expected.len());
    eprintln!("RAV4: {} input frames, {} output frames, counters {c:?}", input.len(), expected.len());

    // In-memory bus: exactly the offline frames.
    let (got, report, _) = through_memory_bus(&cfg, input.clone()).await;
    assert_eq!(report.send_errors, 0);
    assert_eq!(got, expected);

    // cannelloni UDP: the first 20 s (the loopback rig is paced), equal to the offline replay of what arrived.
    let t0 = input[0].0;
    let head: Vec<(i64, Frame)> = input.into_iter().take_while(|(t, _)| t - t0 < 20_000_000_000).collect();
    udp_output_equals_offline(&cfg, head).await;
}
