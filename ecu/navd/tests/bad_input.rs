//! Bad input at the service's edge: unknown ids, short frames, out-of-range signals, time going back, remote
//! and error frames, and a flood. Each is counted by reason, the service keeps running, and no output is
//! ever non-finite.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use dbc::candump::Reader;
use dbc::codec::{EncodeOptions, OutOfRange};
use dbc::{Frame, FrameKind};
use ecu::estimator::Rejection;
use navd::config::Config;
use navd::pipeline::{Epoch, Pipeline};
use navd::service::{Options, run};
use navd::transport::Transport;
use navd::transport::memory::MemoryBus;

fn here() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cfg() -> Config {
    Config::load(&here().join("config/demo.toml")).unwrap()
}

fn demo() -> Vec<(i64, Frame)> {
    let log = here().join("../../dbc/data/demo_drive.log");
    let mut r = Reader::new(std::io::BufReader::new(std::fs::File::open(&log).unwrap()), &log);
    let mut v = Vec::new();
    while let Some(rec) = r.next_record() {
        let rec = rec.unwrap();
        v.push((rec.t_ns, rec.frame));
    }
    v
}

fn check_epoch(e: &Epoch) {
    let est = &e.estimate;
    for v in [est.speed_mps, est.distance_m, est.heading_rad, est.vel_ned_mps[0], est.vel_ned_mps[1], e.yaw_rate_radps, e.total_distance_m] {
        assert!(v.is_finite(), "non-finite output {est:?}");
    }
    for f in &e.frames {
        assert!(navd::output::check_crc(f));
    }
}

#[test]
fn each_kind_of_bad_frame_is_counted_and_output_stays_finite() {
    let cfg = cfg();
    let dbs = cfg.load_databases().unwrap();
    let db = &dbs[0];
    let mut pipe = Pipeline::with_databases(&cfg, dbs.clone(), 10.0).unwrap();
    let mut epochs = 0;
    let mut out = |e: &Epoch| {
        check_epoch(e);
        epochs += 1;
    };
    let frames = demo();
    let (mut unknown, mut short, mut remote, mut backwards, mut bad_lat) = (0u64, 0u64, 0u64, 0u64, 0u64);
    let gnss_lat = db.message_by_name("GNSS_LAT_LON").unwrap();
    for (i, (t, f)) in frames.iter().enumerate() {
        pipe.on_frame(0, *t, f, &mut out);
        match i % 97 {
            // An id no DBC defines.
            3 => {
                pipe.on_frame(0, *t, &Frame::new(0x7AB, false, &[1, 2, 3], false).unwrap(), &mut out);
                unknown += 1;
            }
            // A frame cut short on the wire (decoded zero-padded, counted).
            11 if f.data().len() == 8 => {
                pipe.on_frame(0, *t, &Frame::new(f.id, false, &f.data()[..3], false).unwrap(), &mut out);
                short += 1;
            }
            // Remote and error frames.
            23 => {
                pipe.on_frame(0, *t, &Frame::remote(f.id, false, 8).unwrap(), &mut out);
                pipe.on_frame(0, *t, &Frame::from_parts(0x4, true, FrameKind::Error, &[0; 8], None).unwrap(), &mut out);
                remote += 2;
            }
            // The same frame again, a second earlier.
            41 => {
                pipe.on_frame(0, t - 1_000_000_000, f, &mut out);
                backwards += 1;
            }
            _ => {}
        }
        // A GNSS latitude of 200 deg (raw value far outside the signal's range) right before the real one.
        if f.id == gnss_lat.id && i % 2 == 0 {
            let opts = EncodeOptions { out_of_range: OutOfRange::Clamp, ..Default::default() };
            let mut values = vec![None; gnss_lat.signals.len()];
            values[gnss_lat.signal_index("LATITUDE").unwrap()] = Some(90.0);
            values[gnss_lat.signal_index("LONGITUDE").unwrap()] = Some(24.0);
            let mut bad = gnss_lat.encode(&values, opts).unwrap();
            let mut d = [0u8; 8];
            d.copy_from_slice(bad.data());
            d[0..4].copy_from_slice(&2_000_000_000i32.to_le_bytes()); // 200 deg
            bad = Frame::new(bad.id, false, &d, false).unwrap();
            pipe.on_frame(0, *t, &bad, &mut out);
            bad_lat += 1;
        }
    }
    let c = pipe.counters;
    assert_eq!(c.unknown_id, unknown);
    assert_eq!(c.short_frames, short);
    assert_eq!(c.not_data, remote);
    let rej = |r: Rejection| c.rejected[Rejection::ALL.iter().position(|x| *x == r).unwrap()];
    // Going back in time is rejected per stream as out-of-order or duplicate.
    assert!(rej(Rejection::OutOfOrder) + rej(Rejection::Duplicate) >= backwards / 2, "{c:?}");
    assert!(bad_lat > 0);
    assert!(epochs >= 100);
    let e = pipe.estimator().estimate();
    assert!(e.speed_mps.is_finite() && e.distance_m.is_finite());
    eprintln!("bad input: {c:?}");
}

#[tokio::test]
async fn a_flood_of_100000_frames_is_absorbed() {
    let cfg = cfg();
    let mut pipe = Pipeline::new(&cfg, 10.0).unwrap();
    let (mut feeder, navd_in) = MemoryBus::pair(1024);
    let (navd_out, mut sink) = MemoryBus::pair(1024);
    let drain = tokio::spawn(async move {
        let mut n = 0u64;
        while let Ok(Some(_)) = sink.recv().await {
            n += 1;
        }
        n
    });
    // One second of bus time with 100,000 frames: the demo drive's first second interleaved with junk ids.
    let demo: Vec<(i64, Frame)> = demo().into_iter().take_while(|(t, _)| *t < 1_700_000_001_000_000_000).collect();
    let feed = tokio::spawn(async move {
        let t0 = 1_700_000_000_000_000_000i64;
        let mut k = 0usize;
        for i in 0..100_000i64 {
            let t = t0 + i * 10_000;
            if k < demo.len() && demo[k].0 <= t {
                feeder.send_at(demo[k].0, &demo[k].1).await.unwrap();
                k += 1;
            } else {
                let f = Frame::new(0x500 + (i % 200) as u32, false, &[i as u8; 8], false).unwrap();
                feeder.send_at(t, &f).await.unwrap();
            }
        }
    });
    let mut epochs = 0u64;
    let report = run(&mut pipe, vec![(0, navd_in)], Some(navd_out), std::future::pending(), |e| {
        check_epoch(e);
        epochs += 1;
    }, Options::default(), |_, _| {})
    .await
    .unwrap();
    feed.await.unwrap();
    drop(pipe);
    let out_frames = drain.await.unwrap();
    assert_eq!(report.send_errors, 0);
    assert_eq!(out_frames, report.frames_sent);
    assert!(epochs >= 9, "output went on through the flood: {epochs} epochs");
}
