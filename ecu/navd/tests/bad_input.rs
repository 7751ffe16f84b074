//! Bad input at the service's edge: unknown ids, short frames, out-of-range signals, NaN and infinity, rolling
//! counters that jump or repeat, time going back, remote and error frames, and a flood. (Truncated UDP
//! datagrams: `transport::udp` tests; garbage NMEA: `tests/nmea_gnss.rs` and `nmea` unit tests.) Each is counted by reason, the service keeps running, and no output is
//! ever non-finite.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{demo_frames, here};
use dbc::codec::{EncodeOptions, OutOfRange};
use dbc::{Frame, FrameKind};
use ecu::estimator::Rejection;
use ecu::sample::Stream;
use navd::config::Config;
use navd::output::Health;
use navd::pipeline::{Epoch, Pipeline};
use navd::service::{Options, run};
use transport::Transport;
use transport::memory::MemoryBus;

fn cfg() -> Config {
    Config::load(&here().join("config/demo.toml")).unwrap()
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
    let frames = demo_frames();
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
    // Going back in time is rejected per stream as out-of-order or duplicate (or, for messages with a
    // rolling counter, already refused as a repeated counter: stale).
    assert!(rej(Rejection::OutOfOrder) + rej(Rejection::Duplicate) + c.stale_samples >= backwards / 2, "{c:?}");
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
    let demo: Vec<(i64, Frame)> = demo_frames().into_iter().take_while(|(t, _)| *t < 1_700_000_001_000_000_000).collect();
    // Every demo frame of that second fits in the 100,000 slots (one per 10 us).
    let demo_len = demo.len();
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
    let c = pipe.counters;
    assert_eq!(c.frames, 100_000);
    let junk = 100_000 - demo_len as u64;
    assert_eq!(c.unknown_id, junk, "every junk frame counted as an unknown id: {c:?}");
    drop(pipe);
    let out_frames = drain.await.unwrap();
    assert_eq!(report.send_errors, 0);
    assert_eq!(out_frames, report.frames_sent);
    assert!(epochs >= 9, "output went on through the flood: {epochs} epochs");
}

#[test]
fn rolling_counters_that_jump_or_repeat_are_counted_and_reported() {
    let cfg = cfg();
    let dbs = cfg.load_databases().unwrap();
    let motion = dbs[0].message_by_name("VEHICLE_MOTION").unwrap().id;
    let frames = demo_frames();
    // The recorded drive steps its counters cleanly.
    let mut clean = Pipeline::with_databases(&cfg, dbs.clone(), 10.0).unwrap();
    for (t, f) in &frames {
        clean.on_frame(0, *t, f, &mut check_epoch);
    }
    let c = clean.counters;
    assert_eq!((c.counter_jumps, c.counter_repeats, c.stale_samples), (0, 0, 0), "{c:?}");
    // Drop every tenth VEHICLE_MOTION (a jump of one) and send another one twice (a repeat).
    let mut pipe = Pipeline::with_databases(&cfg, dbs, 10.0).unwrap();
    let (mut n, mut dropped, mut repeated) = (0u64, 0u64, 0u64);
    for (t, f) in &frames {
        if f.id == motion {
            n += 1;
            if n % 10 == 5 {
                dropped += 1;
                continue;
            }
        }
        pipe.on_frame(0, *t, f, &mut check_epoch);
        if f.id == motion && n % 10 == 7 {
            pipe.on_frame(0, t + 1_000_000, f, &mut check_epoch);
            repeated += 1;
            let h = pipe.health(t + 1_000_000);
            let (yaw, speed) = (h[Stream::YawRate as usize], h[Stream::VehicleSpeed as usize]);
            assert_eq!((yaw, speed), (Health::Implausible, Health::Implausible), "yaw rate and speed reported stale");
        }
    }
    let c = pipe.counters;
    assert!(dropped >= 40 && repeated >= 40, "{dropped} {repeated}");
    assert_eq!(c.counter_jumps, dropped, "{c:?}");
    assert_eq!(c.counter_lost, dropped);
    assert_eq!(c.counter_repeats, repeated);
    assert_eq!(c.stale_samples, 2 * repeated, "speed and yaw rate of each repeated frame, kept from the filter");
    let end = frames.last().unwrap().0;
    assert_eq!(pipe.health(end)[Stream::YawRate as usize], Health::Ok, "recovered with the next good frame");
}

/// NaN and infinity in IEEE-float signals (a DBC with `SIG_VALTYPE_`): the input goes implausible, the
/// estimator refuses the samples as non-finite, the output stays finite.
#[test]
fn nan_and_infinite_float_signals_are_counted_and_never_reach_the_output() {
    let dir = std::env::temp_dir().join(format!("navd-nan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dbc_text = "VERSION \"\"\n\nBS_:\n\nBU_: V\n\nBO_ 512 SPEED_F: 8 V\n SG_ SPEED : 0|32@1- (1,0) [0|0] \"m/s\" V\n SG_ YAW : 32|32@1- (1,0) [0|0] \"rad/s\" V\n\n\
                    SIG_VALTYPE_ 512 SPEED : 1;\nSIG_VALTYPE_ 512 YAW : 1;\n";
    std::fs::write(dir.join("float.dbc"), dbc_text).unwrap();
    let text = "estimator = \"lkf\"\n[[bus]]\nname = \"v\"\ndbc = [\"float.dbc\"]\ntransport = { kind = \"replay\", log_iface = \"can0\" }\n\
                [inputs.vehicle_speed]\nbus = \"v\"\nsignal = { message = \"SPEED_F\", signal = \"SPEED\", unit = \"m/s\" }\n\
                [inputs.yaw_rate]\nbus = \"v\"\nsignal = { message = \"SPEED_F\", signal = \"YAW\", unit = \"rad/s\" }\n";
    let cfg = Config::from_toml(text, &dir).unwrap();
    let mut pipe = Pipeline::new(&cfg, 10.0).unwrap();
    let t0 = 1_000_000_000i64;
    let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    let mut epochs = 0;
    let mut out = |e: &Epoch| {
        check_epoch(e);
        epochs += 1;
    };
    for k in 0..300i64 {
        let (v, w) = if k % 10 == 3 { (bad[(k / 10 % 3) as usize], 0.0f32) } else if k % 10 == 6 { (5.0, bad[(k / 10 % 3) as usize]) } else { (5.0f32, 0.01f32) };
        let mut d = [0u8; 8];
        d[..4].copy_from_slice(&v.to_le_bytes());
        d[4..].copy_from_slice(&w.to_le_bytes());
        let t = t0 + k * 20_000_000;
        pipe.on_frame(0, t, &Frame::new(512, false, &d, false).unwrap(), &mut out);
        if k % 10 == 3 {
            assert_eq!(pipe.health(t)[Stream::VehicleSpeed as usize], Health::Implausible, "speed NaN/Inf reported");
        }
    }
    let c = pipe.counters;
    let nonfinite = c.rejected[Rejection::ALL.iter().position(|x| *x == Rejection::NonFinite).unwrap()];
    assert_eq!(nonfinite, 60, "30 bad speeds and 30 bad yaw rates refused as non-finite: {c:?}");
    assert!(epochs >= 50);
    let e = pipe.estimator().estimate();
    assert!(e.speed_mps.is_finite() && e.distance_m.is_finite() && e.heading_rad.is_finite(), "{e:?}");
}
