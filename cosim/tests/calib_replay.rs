//! NAV_CALIB through navd's own chain (issue #19 item 4: a restored calibration that no longer fits "is
//! detected from its innovations and re-learned, counted and reported in the status frame").
//!
//! A simulated drive (`Profile::thesis_then_default()`, about 715 s, seed 4202) is encoded into sensor
//! frames and fed to navd's pipeline (`navd::pipeline::Pipeline`, the fusion filter), which starts from
//! navd's state file through navd's own restore (`navd::persist::restore`), as `navd run` does. The
//! NAV_CALIB frames that come out are decoded with the output DBC:
//! - no state file: `SOURCE` 1 (cold start), `RELEARNS` 0 throughout;
//! - a state file holding another car's calibration (this drive's own learned one with the mounting yaw
//!   4 deg off, the gyro z bias 3 mrad/s off and the odometer scale 3 % off, as
//!   `persist_calibration.rs`'s `a_calibration_from_another_car_is_detected_and_relearned`): `SOURCE` 2
//!   (restored) with `RELEARNS` 0, then, once the misfit tests drop it (`ecu::fusion::misfit`, within
//!   150 s there), `SOURCE` 3 (re-learned) with `RELEARNS` 1, and nothing else.
//!
//! On both runs the rate rule of docs/output-frames.md is checked over every epoch: a NAV_CALIB with the
//! first epoch, in every epoch where `SOURCE` or `RELEARNS` changed, and otherwise exactly 1 s after the
//! previous one; each is the last frame of its epoch, with a good CRC and a COUNTER one step on from the
//! previous NAV_CALIB's.
//!
//! Here and not in navd's tests because the drive comes from cosim's simulator (navd's tests have only the
//! 10 s demo drive and the 60 s RAV4 segment, both too short for the misfit tests), and through the
//! pipeline rather than `navd run` because `navd run` paces its input in real time (the ~150 s to the
//! detection would be minutes of test).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use cosim::drive::recorded::Recorded;
use cosim::replay::{Prepared, ReplayOptions, prepare_owned};
use cosim::sim::{Profile, SimConfig, simulate};
use dbc::Frame;
use ecu::calibration::{Calibration, CalibrationSource, CalibrationStatus};
use navd::persist::{self, PersistedState, Restored};
use navd::pipeline::{Epoch, Pipeline};

/// One NAV_CALIB frame as decoded: output time, COUNTER, SOURCE, RELEARNS.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Calib {
    t_ns: i64,
    counter: f64,
    source: f64,
    relearns: f64,
}

/// What a run gave: every NAV_CALIB decoded, each epoch's (time, COUNTER of its NAV_STATUS, calibration
/// status), the last epoch's learned calibration, and the restore's outcome.
struct Run {
    calib: Vec<Calib>,
    epochs: Vec<(i64, f64, Option<CalibrationStatus>)>,
    last_calibration: Option<Calibration>,
    restored: Restored,
}

fn prepared() -> Prepared {
    let d = simulate(&Profile::thesis_then_default(), &SimConfig::default(), 4202);
    let rec = Recorded::from_drive(&d).unwrap();
    prepare_owned(rec, &ReplayOptions { estimator: "fusion-ekf".into(), ..ReplayOptions::default() }).unwrap()
}

/// navd's pipeline from the state file `state` over the drive's first `until_s` seconds.
fn run(p: &Prepared, state: &Path, until_s: f64) -> Run {
    let mut pipe = Pipeline::with_databases(&p.cfg, p.dbs.clone(), p.output_hz).unwrap();
    let restored = persist::restore(state, &mut pipe);
    let db = dbc::load::load_str(frames::dbc_text::OUTPUT_DBC, "navecu_output.dbc").unwrap();
    let (calib_msg, status_msg) = (db.message_index("NAV_CALIB").unwrap(), db.message_index("NAV_STATUS").unwrap());
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let mut out = Run { calib: Vec::new(), epochs: Vec::new(), last_calibration: None, restored };
    let t0 = p.log.frames.first().map_or(0, |f| f.t_ns);
    for f in p.log.frames.iter().take_while(|f| (f.t_ns - t0) as f64 * 1e-9 < until_s) {
        pipe.on_frame(f.bus, f.t_ns, &f.frame, &mut |e: &Epoch| {
            let mut sig = |fr: &Frame, m: usize, name: &str| -> f64 {
                assert_eq!(db.decode(fr, &mut buf).unwrap().unwrap(), m);
                buf.value(db.messages[m].signal_index(name).unwrap()).unwrap()
            };
            let status_counter = sig(&e.frames[5], status_msg, "COUNTER");
            out.epochs.push((e.t_ns, status_counter, e.calibration_status));
            // NAV_CALIB is the epoch's last frame, the only one of its id.
            let sent: Vec<&Frame> = e.all_frames().filter(|fr| fr.id == navd::calib::MESSAGE_ID).collect();
            assert_eq!(sent.len(), usize::from(e.calibration_frame.is_some()));
            assert_eq!(e.all_frames().last().map(|fr| fr.id == navd::calib::MESSAGE_ID), Some(e.calibration_frame.is_some()));
            if let Some(fr) = e.calibration_frame {
                assert!(frames::output::check_crc(&fr), "NAV_CALIB CRC");
                let c = Calib { t_ns: e.t_ns, counter: sig(&fr, calib_msg, "COUNTER"), source: sig(&fr, calib_msg, "SOURCE"), relearns: sig(&fr, calib_msg, "RELEARNS") };
                let want = out.calib.last().map_or(0.0, |p| (p.counter + 1.0) % 16.0);
                assert_eq!(c.counter, want, "NAV_CALIB's own COUNTER steps by one");
                out.calib.push(c);
            }
            out.last_calibration = e.calibration;
        });
    }
    out
}

/// The rate rule over every epoch of `r`: a NAV_CALIB with the first epoch, with every epoch whose status
/// changed, else exactly 1 s after the previous one; and its SOURCE / RELEARNS those of the epoch's status.
fn check_rate(r: &Run) {
    let key = |s: Option<CalibrationStatus>| s.map_or((0.0, 0.0), |s| (f64::from(s.source as u8), s.relearns.min(255) as f64));
    let mut k = 0;
    let mut last: Option<(i64, (f64, f64))> = None;
    for (t, _, status) in &r.epochs {
        let now = key(*status);
        let due = last.is_none_or(|(lt, lk)| t - lt >= 1_000_000_000 || lk != now);
        let sent = r.calib.get(k).is_some_and(|c| c.t_ns == *t);
        assert_eq!(sent, due, "NAV_CALIB at {} s: sent {sent}, due {due}", *t as f64 * 1e-9);
        if sent {
            let c = r.calib[k];
            assert_eq!((c.source, c.relearns), now, "at {} s", *t as f64 * 1e-9);
            if let Some((lt, lk)) = last
                && lk == now
            {
                assert_eq!(t - lt, 1_000_000_000, "1 Hz while nothing changes (10 Hz epochs without gaps)");
            }
            last = Some((*t, now));
            k += 1;
        }
    }
    assert_eq!(k, r.calib.len(), "every NAV_CALIB belongs to an epoch");
}

#[test]
fn nav_calib_shows_a_cold_start_and_a_restored_calibration_dropped_and_relearned() {
    let p = prepared();
    let dir = std::env::temp_dir().join(format!("cosim-calib-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let state = dir.join("state.json");

    // No state file: a cold start, SOURCE 1 and RELEARNS 0 in every NAV_CALIB, one per second.
    let cold = run(&p, &state, f64::INFINITY);
    assert!(matches!(cold.restored, Restored::Fresh));
    check_rate(&cold);
    let drive_s = (cold.epochs.last().unwrap().0 - cold.epochs[0].0) as f64 * 1e-9;
    assert!(drive_s > 600.0, "{drive_s} s");
    assert_eq!(cold.calib.len(), cold.epochs.len().div_ceil(10), "1 Hz at 10 Hz epochs, nothing changing");
    assert!(cold.calib.iter().all(|c| (c.source, c.relearns) == (1.0, 0.0)), "cold start throughout");

    // Another car's calibration in the state file: restored (SOURCE 2), dropped, re-learned (SOURCE 3, RELEARNS 1).
    let mut other = cold.last_calibration.expect("the fusion filter learns a calibration");
    other.mount_yaw_rad += 4f64.to_radians();
    other.gyro_bias_radps[2] += 3e-3;
    other.odometer_scale_error += 0.03;
    assert!(other.is_plausible());
    persist::save(&state, &PersistedState { version: persist::VERSION, total_distance_m: 1000.0, calibration: Some(other), saved_at_ns: 0 }).unwrap();
    let bad = run(&p, &state, 200.0);
    assert!(matches!(bad.restored, Restored::State { calibration_taken: true, .. }), "{:?}", bad.restored);
    check_rate(&bad);
    let seen: Vec<(f64, f64)> = bad.calib.iter().map(|c| (c.source, c.relearns)).fold(Vec::new(), |mut v, x| {
        if v.last() != Some(&x) {
            v.push(x);
        }
        v
    });
    assert_eq!(seen, [(2.0, 0.0), (3.0, 1.0)], "restored, then re-learned once: {:?}", bad.calib);
    let t0 = bad.epochs[0].0;
    let dropped = bad.calib.iter().find(|c| c.source == 3.0).unwrap();
    let dropped_s = (dropped.t_ns - t0) as f64 * 1e-9;
    eprintln!("another car's calibration: NAV_CALIB says re-learned at {dropped_s:.1} s, {} NAV_CALIB in {} epochs", bad.calib.len(), bad.epochs.len());
    assert!(dropped_s <= 150.0, "dropped only at {dropped_s} s");
    // The change is sent in the epoch it happened, not up to a second later.
    let first_relearned = bad.epochs.iter().find(|(_, _, s)| s.is_some_and(|s| s.source == CalibrationSource::Relearned)).unwrap();
    assert_eq!(first_relearned.0, dropped.t_ns);
    let _ = std::fs::remove_dir_all(&dir);
}
