//! `cosim replay` through navd's in-memory bus, and every fault having its measurable effect on the chain,
//! in numbers: navd's own counters count corrupted frames, a dropped stream shows in the input health, a
//! GNSS outage puts the output in dead reckoning for the window's length, a clock shift moves the output by
//! exactly the shift.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::drive::recorded::Recorded;
use cosim::replay::faults::{self, Classifier, Corruption, Faults, FrameSet};
use cosim::replay::output::OutputDecoder;
use cosim::replay::{Prepared, ReplayOptions, ReplayResult, prepare, run_offline, run_virtual};
use cosim::sim::{Profile, SimConfig, simulate};
use navd::output::Health;

fn drive() -> Recorded {
    Recorded::from_drive(&simulate(&Profile::thesis(), &SimConfig::default(), 3)).unwrap()
}

fn run(r: &Recorded, f: Faults) -> (Prepared, ReplayResult) {
    let p = prepare(r, &ReplayOptions { faults: f, ..ReplayOptions::default() }).unwrap();
    let out = run_virtual(&p).unwrap();
    (p, out)
}

fn col(dec: &OutputDecoder, name: &str) -> usize {
    dec.columns().iter().position(|c| c == name).unwrap()
}

#[test]
fn in_memory_bus_equals_the_pipeline_fed_directly() {
    let r = drive();
    let (p, v) = run(&r, Faults::default());
    let o = run_offline(&p).unwrap();
    assert_eq!(v.outputs.len(), 6 * 1981, "10 Hz over 198 s, six frames per epoch");
    assert_eq!(v.outputs, o.outputs, "same frames, same epoch times");
    assert_eq!(v.counters, o.counters);
    assert_eq!((v.counters.unknown_id, v.counters.decode_errors, v.counters.short_frames), (0, 0, 0));
    let rows = OutputDecoder::new().unwrap().decode(&v.outputs);
    assert_eq!(rows.len(), 1981);
    assert!(rows.iter().all(|r| r.crc_ok));
}

#[test]
fn garbage_frames_are_counted_as_unknown_ids_and_short_frames_as_short() {
    let r = drive();
    let f = Faults {
        seed: 7,
        corrupt: vec![
            faults::Corrupt { stream: FrameSet::Imu, kind: Corruption::Garbage, rate: 0.02, start_s: 0.0, end_s: None },
            faults::Corrupt { stream: FrameSet::Mag, kind: Corruption::WrongDlc, rate: 0.1, start_s: 0.0, end_s: None },
        ],
        ..Faults::default()
    };
    let (p, out) = run(&r, f.clone());
    let c = p.faults;
    // 39,602 IMU frames at 2 %: about 790; 1,981 magnetometer frames at 10 %: about 198.
    assert!((650..950).contains(&c.garbage), "{c:?}");
    assert!((150..250).contains(&c.wrong_dlc), "{c:?}");
    assert_eq!(out.counters.unknown_id, c.garbage, "navd counts every garbage frame as an unknown id");
    assert_eq!(out.counters.short_frames, c.wrong_dlc, "and every truncated frame as short");
    assert_eq!(out.counters.frames, r.log.frames.len() as u64);
    // A lost IMU half leaves its other half unpaired, or (both halves lost) no sample at all.
    let clean = run(&r, Faults::default()).1;
    let lost = clean.counters.samples[0] - out.counters.samples[0];
    assert!(lost > 0 && lost <= c.garbage, "{lost} IMU samples lost for {} garbage frames", c.garbage);
    // Exactly, by navd's documented pairing rule (the halves of one sample within 5 ms; when two halves
    // do not pair, the older is dropped and counted as unpaired), applied to the faulted log:
    let (mut a, mut g, mut samples, mut unpaired) = (None::<i64>, None::<i64>, 0u64, 0u64);
    for x in &p.log.frames {
        match x.frame.id {
            0x110 => a = Some(x.t_ns),
            0x111 => g = Some(x.t_ns),
            _ => continue,
        }
        if let (Some(ta), Some(tg)) = (a, g) {
            if (ta - tg).abs() <= 5_000_000 {
                samples += 1;
                (a, g) = (None, None);
            } else if ta < tg {
                a = None;
                unpaired += 1;
            } else {
                g = None;
                unpaired += 1;
            }
        }
    }
    assert_eq!(out.counters.samples[0], samples);
    assert_eq!(out.map.imu_unpaired, unpaired);
    // Same seed, same faults; another seed, other frames.
    assert_eq!(run(&r, f.clone()).1.outputs, out.outputs);
    let other = run(&r, Faults { seed: 8, ..f }).0;
    assert_ne!(other.log, p.log);
}

#[test]
fn bit_flips_change_exactly_one_bit_of_the_chosen_frames() {
    let r = drive();
    let f = Faults {
        seed: 1,
        corrupt: vec![faults::Corrupt { stream: FrameSet::Gnss, kind: Corruption::BitFlip, rate: 0.5, start_s: 50.0, end_s: Some(60.0) }],
        ..Faults::default()
    };
    let (p, out) = run(&r, f);
    let clean = prepare(&r, &ReplayOptions::default()).unwrap();
    let mut flipped = 0;
    for (a, b) in p.log.frames.iter().zip(&clean.log.frames) {
        assert_eq!((a.t_ns, a.frame.id, a.frame.len), (b.t_ns, b.frame.id, b.frame.len));
        let bits: u32 = a.frame.data().iter().zip(b.frame.data()).map(|(x, y)| (x ^ y).count_ones()).sum();
        assert!(bits <= 1);
        if bits == 1 {
            flipped += 1;
            let t = (a.t_ns - clean.log.frames[0].t_ns) as f64 * 1e-9;
            assert!((50.0..=60.0).contains(&t) && (0x120..=0x123).contains(&a.frame.id));
        }
    }
    // 5 Hz x 10 s x 4 GNSS frames, half of them.
    assert_eq!(flipped, p.faults.bit_flipped);
    assert!((60..=140).contains(&flipped), "{flipped}");
    // The frames still decode (same length): navd sees values, not errors.
    assert_eq!((out.counters.decode_errors, out.counters.short_frames, out.counters.unknown_id), (0, 0, 0));
    assert_ne!(out.outputs, run(&r, Faults::default()).1.outputs, "wrong values change the estimate");
}

#[test]
fn a_dropped_wheel_stream_is_reported_stopped_by_navd_health() {
    let r = drive();
    let drop = faults::Drop { stream: FrameSet::Wheels, start_s: 90.0, end_s: Some(100.0) };
    let (p, out) = run(&r, Faults { drop: vec![drop], ..Faults::default() });
    let clean = run(&r, Faults::default()).1;
    // 50 Hz wheels for 10 s (both ends inclusive).
    assert_eq!(p.faults.dropped, 501);
    assert_eq!(clean.counters.samples[1] - out.counters.samples[1], 501);
    let wheels = ecu::sample::Stream::WheelSpeed as usize;
    assert_eq!(out.health_transitions[wheels], 1, "wheels went bad once");
    assert_eq!(clean.health_transitions[wheels], 0);
    assert_eq!(out.health.unwrap()[wheels], Health::Ok, "and recovered");
    // NAV_STATUS says so during the gap: HEALTH_WHEELS = 2 (stopped) from 100 ms after the last frame.
    let dec = OutputDecoder::new().unwrap();
    let rows = dec.decode(&out.outputs);
    let k = col(&dec, "NAV_STATUS.HEALTH_WHEELS");
    let stopped: Vec<f64> = rows.iter().filter(|r| r.values[k] == 2.0).map(|r| r.t_ns as f64 * 1e-9).collect();
    // (the first epoch, at 0 s, comes before the first wheel frame: stopped too)
    let gap: Vec<f64> = stopped.into_iter().filter(|t| *t > 1.0).collect();
    // the last wheel frame before the gap is at 89.98 s: stopped from 90.1 s to 100.0 s (the next is at 100.02 s)
    assert_eq!(gap.len(), 100, "{gap:?}");
    assert!((gap[0] - 90.1).abs() < 1e-9 && (gap[99] - 100.0).abs() < 1e-9, "{gap:?}");
}

#[test]
fn a_gnss_outage_makes_the_output_dead_reckon_for_its_length() {
    let r = drive();
    let o = faults::Drop { stream: FrameSet::Gnss, start_s: 120.0, end_s: Some(150.0) };
    let (p, out) = run(&r, Faults { gnss_outage: vec![o], ..Faults::default() });
    // 5 Hz: 151 epochs of 4 frames.
    assert_eq!(p.faults.dropped, 151 * 4);
    let dec = OutputDecoder::new().unwrap();
    let rows = dec.decode(&out.outputs);
    let (mode, since) = (col(&dec, "NAV_STATUS.MODE"), col(&dec, "NAV_STATUS.SINCE_GNSS"));
    let dr: Vec<&cosim::replay::output::OutputRow> = rows.iter().filter(|r| r.values[mode] == 2.0).collect();
    let max_since = dr.iter().map(|r| r.values[since]).fold(0.0, f64::max);
    let t = |r: &cosim::replay::output::OutputRow| r.t_ns as f64 * 1e-9;
    assert!(!dr.is_empty());
    let outside: Vec<f64> = dr.iter().map(|r| t(r)).filter(|t| !(119.8..=150.25).contains(t)).collect();
    // (up to the epoch at 150.2 s: the first frame at that instant, which emits it, is an IMU frame that
    // comes before the GNSS epoch of the same instant)
    assert!(outside.is_empty(), "dead reckoning only in the outage: {outside:?}");
    // the last fix before the window is at 119.8 s, the last dead-reckoned epoch at 150.2 s
    assert!((max_since - 30.4).abs() < 0.051, "{max_since}");
    assert_eq!(rows.iter().filter(|r| r.values[mode] == 2.0 && t(r) < 119.0).count(), 0);
}

#[test]
fn a_clock_shift_of_every_stream_shifts_the_output_by_exactly_that() {
    let r = drive();
    let shift = |s: FrameSet| faults::Clock { stream: s, offset_s: 1.5, drift_ppm: 0.0 };
    let (_, out) = run(&r, Faults { clock: vec![shift(FrameSet::All)], ..Faults::default() });
    let clean = run(&r, Faults::default()).1;
    assert_eq!(out.outputs.len(), clean.outputs.len());
    for ((ta, fa), (tb, fb)) in out.outputs.iter().zip(&clean.outputs) {
        assert_eq!(*ta - *tb, 1_500_000_000);
        // SINCE_GNSS and the frames' CRCs depend on the time only through differences: bit-identical.
        assert_eq!(fa, fb);
    }
}

#[test]
fn clock_offset_and_drift_move_frame_times_as_specified() {
    let r = drive();
    let mut log = r.log.clone();
    let cls = Classifier::new(&r.dbs, None);
    let f = Faults { clock: vec![faults::Clock { stream: FrameSet::Mag, offset_s: 0.25, drift_ppm: 100.0 }], ..Faults::default() };
    let c = faults::apply(&f, &mut log, &cls);
    assert_eq!(c.clock_shifted, 1981);
    let mag = |l: &cosim::drive::frames::FrameLog| -> Vec<i64> { l.frames.iter().filter(|x| x.frame.id == 0x140).map(|x| x.t_ns).collect() };
    let (a, b) = (mag(&log), mag(&r.log));
    for (x, y) in a.iter().zip(&b) {
        // t' = t + 0.25 s + 100e-6 (t - t0), t0 = 0
        assert_eq!(*x, y + 250_000_000 + (*y as f64 * 1e-4).round() as i64);
    }
    assert_eq!(*a.last().unwrap() - *b.last().unwrap(), 250_000_000 + 19_800_000, "at 198 s: 0.25 s + 19.8 ms");
    assert!(log.frames.windows(2).all(|w| w[0].t_ns <= w[1].t_ns), "re-sorted");
}

#[test]
fn fault_files_are_strict_toml() {
    let p = std::path::Path::new("faults.toml");
    let f = Faults::from_toml(
        "seed = 3\n[[drop]]\nstream = \"wheels\"\nstart_s = 1\nend_s = 2\n[[corrupt]]\nstream = \"imu\"\nkind = \"bit-flip\"\nrate = 0.1\n\
         [[clock]]\nstream = \"gnss\"\noffset_s = 0.2\ndrift_ppm = 5\n[[gnss_outage]]\nstart_s = 100\nend_s = 130\n",
        p,
    )
    .unwrap();
    assert_eq!((f.seed, f.drop.len(), f.corrupt.len(), f.clock.len(), f.gnss_outage.len()), (3, 1, 1, 1, 1));
    assert!(Faults::from_toml("sed = 3\n", p).is_err(), "unknown key");
    assert!(Faults::from_toml("[[corrupt]]\nkind = \"bit-flip\"\nrate = 1.5\n", p).is_err(), "rate above 1");
    assert!(Faults::from_toml("[[drop]]\nstream = \"radar\"\n", p).is_err(), "unknown stream");
    assert_eq!(faults::parse_corrupt("gnss:wrong-dlc:0.5").unwrap().kind, Corruption::WrongDlc);
    assert_eq!(faults::parse_clock("imu:0.1:20").unwrap().drift_ppm, 20.0);
    assert_eq!(faults::parse_drop("wheels:10:").unwrap().end_s, None);
}

/// Mean along-track position error (m, estimate ahead of truth positive) of the output between `a` and `b`
/// seconds, against the drive's truth at the same instants.
fn along_track_m(r: &Recorded, out: &ReplayResult, a: f64, b: f64) -> f64 {
    use cosim::geo::{Lla, LocalLevel};
    let dec = OutputDecoder::new().unwrap();
    let (lat, lon) = (col(&dec, "NAV_POS_LAT.LATITUDE"), col(&dec, "NAV_POS_LON.LONGITUDE"));
    let mut sum = (0.0, 0);
    for row in dec.decode(&out.outputs) {
        let t = row.t_ns as f64 * 1e-9;
        if !(a..=b).contains(&t) {
            continue;
        }
        let Some(tr) = r.truth.iter().find(|x| x.t_ns == row.t_ns) else { continue };
        let truth = Lla::from_deg(tr.lat_deg, tr.lon_deg, tr.alt_m);
        let e = LocalLevel::new(&truth).ned(&Lla::from_deg(row.values[lat], row.values[lon], tr.alt_m));
        let v = nalgebra::Vector3::from(tr.vel_ned_mps.unwrap());
        sum = (sum.0 + e.dot(&v) / v.norm(), sum.1 + 1);
    }
    assert!(sum.1 > 50);
    sum.0 / f64::from(sum.1)
}

#[test]
fn a_late_gnss_clock_shows_up_as_the_along_track_error_of_speed_times_offset() {
    // At the thesis profile's near-constant 60 km/h (115-137 s), GNSS fixes stamped 0.3 s late tell the
    // filter it was at p(t) at t + 0.3 s: the output trails truth by v x 0.3 s = 16.7 m/s x 0.3 s = 5.0 m.
    let r = drive();
    let late = faults::Clock { stream: FrameSet::Gnss, offset_s: 0.3, drift_ppm: 0.0 };
    let shifted = run(&r, Faults { clock: vec![late], ..Faults::default() }).1;
    let clean = run(&r, Faults::default()).1;
    let (e_shift, e_clean) = (along_track_m(&r, &shifted, 125.0, 137.0), along_track_m(&r, &clean, 125.0, 137.0));
    let v = 60.0 / 3.6;
    eprintln!("along-track error: clean {e_clean:.2} m, GNSS 0.3 s late {e_shift:.2} m (expected {:.2} m less)", v * 0.3);
    assert!(((e_clean - e_shift) - v * 0.3).abs() < 0.2 * v * 0.3, "{e_clean} {e_shift}");
}
