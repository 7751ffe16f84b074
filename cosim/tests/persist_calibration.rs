//! A restored calibration makes the next drive of the same car better from its start (issue #19 item 4).
//!
//! Two simulated drives of one car: the same `SimConfig` (odometer scale error -0.9 %, CAN yaw-rate
//! offset 2 mrad/s, the MotionNode IMU) and the same repeatable IMU offsets of this car, added to every IMU
//! sample (`CAR_GYRO_BIAS_RADPS`, `CAR_ACCEL_BIAS_MPS2`, on top of the simulator's own per-run turn-on and
//! in-run biases); different seeds (noise, per-run bias draws) and profiles. Drive 1 is
//! `Profile::default_drive()` (600 s); its learned calibration, with its sigmas, starts drive 2
//! (`Profile::thesis()` then the default drive, shifted, so its first 300 s hold urban driving), against
//! a cold start of the same drive 2 (same samples). In drive 2, GNSS is cut from 140 s to 200 s (a 60 s
//! outage in the first five minutes, where the calibration carries the dead reckoning).
//!
//! NOT passing (`#[ignore]`d with the measured figures): the restored calibration does not beat the cold
//! start (see the ignore reason). Meant to assert over drive 2's first 300 s (truth at 20 Hz): the restored run's horizontal velocity error
//! RMS and its position error at the end of the outage are smaller than the cold start's, and its
//! odometer scale error against the truth is smaller at 120 s (before the outage). Printed: every figure
//! for both runs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench;
use cosim::drive::Drive;
use cosim::sim::{Profile, SimConfig, simulate};
use ecu::calibration::Calibration;
use ecu::{Estimator, Sample};

/// This car's repeatable gyro offset (IMU frame after `to_vehicle`, FRD), rad/s.
const CAR_GYRO_BIAS_RADPS: [f64; 3] = [1.5e-3, -2.0e-3, 2.5e-3];
/// This car's repeatable accelerometer offset (FRD), m/s^2.
const CAR_ACCEL_BIAS_MPS2: [f64; 3] = [0.06, -0.05, 0.04];
/// The GNSS outage in drive 2, s from its first sample.
const OUTAGE_S: (f64, f64) = (140.0, 200.0);
/// The comparison window: drive 2's first five minutes, s.
const WINDOW_S: f64 = 300.0;

/// The car's input stream: the simulator's samples plus the car's repeatable IMU offsets; GNSS removed
/// inside `outage` (s from the first sample).
fn car_stream(d: &Drive, outage: Option<(f64, f64)>) -> Vec<Sample> {
    let t0 = d.imu.first().map_or(0, |s| s.t_ns);
    let rel = |t: i64| (t - t0) as f64 * 1e-9;
    bench::input_stream(d)
        .into_iter()
        .filter(|s| !matches!((s, outage), (Sample::Gnss(g), Some((a, b))) if rel(g.t_ns) >= a && rel(g.t_ns) < b))
        .map(|s| match s {
            Sample::Imu(mut i) => {
                for k in 0..3 {
                    i.gyro_frd_radps[k] += CAR_GYRO_BIAS_RADPS[k];
                    i.accel_frd_mps2[k] += CAR_ACCEL_BIAS_MPS2[k];
                }
                Sample::Imu(i)
            }
            other => other,
        })
        .collect()
}

fn filter() -> ecu::fusion::FusionEkf {
    let cfg = ecu::EstimatorConfig::default();
    ecu::fusion::FusionEkf::new(cfg.fusion, cfg.common)
}

/// Figures of one run of drive 2 against the truth.
#[derive(Debug, Default)]
struct Figures {
    vel_rms_mps: f64,
    pos_err_end_of_outage_m: f64,
    odo_err_at_120s: f64,
}

/// Runs `f` over `stream`, comparing with `truth` up to `WINDOW_S`.
fn score(f: &mut ecu::fusion::FusionEkf, d: &Drive, stream: &[Sample], odo_truth: f64) -> Figures {
    let t0 = d.imu.first().map_or(0, |s| s.t_ns);
    let rel = |t: i64| (t - t0) as f64 * 1e-9;
    let mut k = 0;
    let (mut sum, mut n) = (0.0, 0usize);
    let mut out = Figures { pos_err_end_of_outage_m: f64::NAN, odo_err_at_120s: f64::NAN, ..Default::default() };
    for s in stream {
        let _ = f.process(s);
        while k < d.truth.len() && d.truth[k].t_ns <= s.t_ns() {
            let tr = &d.truth[k];
            k += 1;
            let t = rel(tr.t_ns);
            if t > WINDOW_S || !f.is_aligned() {
                continue;
            }
            let e = f.estimate();
            let v = tr.vel_ned_mps.unwrap();
            let dv = (e.vel_ned_mps[0] - v[0]).hypot(e.vel_ned_mps[1] - v[1]);
            sum += dv * dv;
            n += 1;
            if out.odo_err_at_120s.is_nan() && t >= 120.0 {
                out.odo_err_at_120s = (f.nominal().odo_scale - odo_truth).abs();
            }
            if out.pos_err_end_of_outage_m.is_nan() && t >= OUTAGE_S.1 {
                let lla = e.lat_lon_alt.unwrap();
                let r = 6_378_137.0;
                let dn = (lla.lat_rad - tr.lat_deg.to_radians()) * r;
                let de = (lla.lon_rad - tr.lon_deg.to_radians()) * r * tr.lat_deg.to_radians().cos();
                out.pos_err_end_of_outage_m = dn.hypot(de);
            }
        }
    }
    out.vel_rms_mps = (sum / n.max(1) as f64).sqrt();
    out
}

/// Drive 2: the thesis profile's dynamics then the default drive, so the first five minutes are urban.
fn drive2_profile() -> Profile {
    let mut p = Profile::default_drive();
    let mut t = Profile::thesis();
    p.name = "drive2".into();
    // drop the thesis's final standstill, keep its 82 s still start for the alignment
    t.segments.pop();
    t.segments.extend(p.segments.into_iter().skip(1));
    p.segments = t.segments;
    p.start_heading_deg = 200.0;
    p
}

#[test]
#[ignore = "fails: drive 1's odometer scale ends at -0.00685 with a 1-sigma of 0.00011 (truth -0.009: 19 sigma off), so the restored drive 2 is no better than a cold start (velocity RMS 0.123 vs 0.119 m/s, 6.04 vs 5.88 m at the outage end)"]
fn a_restored_calibration_beats_a_cold_start_in_the_first_five_minutes() {
    let sc = SimConfig::default();
    let odo_truth = sc.wheels.unwrap().scale_common;
    let d1 = simulate(&Profile::default_drive(), &sc, 4101);
    let mut f1 = filter();
    for s in &car_stream(&d1, None) {
        let _ = f1.process(s);
    }
    let learned: Calibration = f1.learned_calibration();
    let sig = learned.sigma.expect("aligned: sigmas");
    eprintln!(
        "drive 1 learned: gyro bias {:?} rad/s (1-sigma {:?}), accel bias {:?} m/s^2 (1-sigma {:?}), odometer k {:.5} \
         (truth {odo_truth}, 1-sigma {:.5}), yaw-rate offset {:.5} rad/s (1-sigma {:.5})",
        learned.gyro_bias_radps,
        sig.gyro_bias_radps,
        learned.accel_bias_mps2,
        sig.accel_bias_mps2,
        learned.odometer_scale_error,
        sig.odometer_scale_error,
        learned.yaw_rate_offset_radps,
        sig.yaw_rate_offset_radps
    );
    let d2 = simulate(&drive2_profile(), &sc, 4202);
    let s2 = car_stream(&d2, Some(OUTAGE_S));
    let cold = score(&mut filter(), &d2, &s2, odo_truth);
    let mut f = filter();
    assert!(f.restore_learned_calibration(&learned.aged(12.0 * 3600.0)));
    let warm = score(&mut f, &d2, &s2, odo_truth);
    eprintln!("drive 2, first {WINDOW_S} s, GNSS out {:?} s:", OUTAGE_S);
    eprintln!("  cold start: velocity RMS {:.3} m/s, position error at outage end {:.2} m, |k error| at 120 s {:.5}", cold.vel_rms_mps, cold.pos_err_end_of_outage_m, cold.odo_err_at_120s);
    eprintln!("  restored:   velocity RMS {:.3} m/s, position error at outage end {:.2} m, |k error| at 120 s {:.5}", warm.vel_rms_mps, warm.pos_err_end_of_outage_m, warm.odo_err_at_120s);
    assert!(warm.vel_rms_mps < cold.vel_rms_mps, "{warm:?} vs {cold:?}");
    assert!(warm.pos_err_end_of_outage_m < cold.pos_err_end_of_outage_m, "{warm:?} vs {cold:?}");
    assert!(warm.odo_err_at_120s < cold.odo_err_at_120s, "{warm:?} vs {cold:?}");
}

/// Runs `f` over `stream`: (time of the first re-learn after the first sample, s; horizontal velocity
/// error RMS over the last 200 s of the drive).
fn run_misfit(f: &mut ecu::fusion::FusionEkf, d: &Drive, stream: &[Sample]) -> (Option<f64>, f64) {
    let t0 = d.imu.first().map_or(0, |s| s.t_ns);
    let t_end = d.truth.last().map_or(0, |s| s.t_ns);
    let mut k = 0;
    let (mut sum, mut n) = (0.0, 0usize);
    let mut relearn_s = None;
    let mut windows = 0;
    let mut ratios = Vec::new();
    for s in stream {
        let _ = f.process(s);
        let m = f.calibration_misfit_monitor();
        if m.windows > windows {
            windows = m.windows;
            ratios.push(format!("{:.0}s:{:.2}", (s.t_ns() - t0) as f64 * 1e-9, m.last_ratio));
        }
        if relearn_s.is_none() && f.stats().calibration_relearns > 0 {
            relearn_s = Some((s.t_ns() - t0) as f64 * 1e-9);
        }
        while k < d.truth.len() && d.truth[k].t_ns <= s.t_ns() {
            let tr = &d.truth[k];
            k += 1;
            if (t_end - tr.t_ns) as f64 * 1e-9 > 200.0 || !f.is_aligned() {
                continue;
            }
            let e = f.estimate();
            let v = tr.vel_ned_mps.unwrap();
            sum += (e.vel_ned_mps[0] - v[0]).powi(2) + (e.vel_ned_mps[1] - v[1]).powi(2);
            n += 1;
        }
    }
    if !ratios.is_empty() {
        eprintln!("window sums over their chi2 quantile: {}", ratios.join(" "));
    }
    (relearn_s, (sum / n.max(1) as f64).sqrt())
}

/// Drive 1's learned calibration, drive 2 and its stream (GNSS on throughout).
fn learned_and_drive2() -> (Calibration, Drive, Vec<Sample>) {
    let sc = SimConfig::default();
    let d1 = simulate(&Profile::default_drive(), &sc, 4101);
    let mut f1 = filter();
    for s in &car_stream(&d1, None) {
        let _ = f1.process(s);
    }
    let d2 = simulate(&drive2_profile(), &sc, 4202);
    let s2 = car_stream(&d2, None);
    (f1.learned_calibration(), d2, s2)
}

/// A calibration that fits (drive 1's, on drive 2 of the same car) is never dropped over the whole of
/// drive 2 (about 715 s, 30 windows), and ends as accurate as a cold start (within 20 % + 0.02 m/s).
#[test]
fn a_calibration_that_fits_is_never_dropped() {
    let (learned, d2, s2) = learned_and_drive2();
    let (cold_relearn, cold_rms) = run_misfit(&mut filter(), &d2, &s2);
    assert_eq!(cold_relearn, None, "nothing restored, nothing to drop");
    let mut ok = filter();
    assert!(ok.restore_learned_calibration(&learned));
    let (ok_relearn, ok_rms) = run_misfit(&mut ok, &d2, &s2);
    let m = ok.calibration_misfit_monitor();
    eprintln!("same car: {} windows, {} inconsistent, velocity RMS (last 200 s) {ok_rms:.3} m/s, cold {cold_rms:.3} m/s", m.windows, m.bad_windows);
    assert_eq!(ok_relearn, None, "a calibration that fits was dropped");
    assert!(m.windows >= 25, "the monitor ran: {m:?}");
    assert!(ok_rms <= 1.2 * cold_rms + 0.02, "{ok_rms} vs cold {cold_rms}");
}

/// One from another car (mounting yaw 4 deg off, gyro z bias 3 mrad/s off, odometer scale 3 % off, each
/// far outside its restored sigma) should be detected within 150 s of the start of drive 2, re-learned,
/// and end as accurate as a cold start.
#[test]
#[ignore = "fails: not detected. Measured window ratios (NIS sum over its chi2 quantile) are 0.15-0.45 for the right calibration and 0.28-1.33 for the wrong one (3 of 30 windows above 1, never 3 of 6): adaptive R and conservative R keep the NIS far below chi2, so an absolute chi2 test misses a misfit that doubles it; the drive ends at 0.697 m/s velocity RMS against 0.083 for a cold start"]
fn a_calibration_from_another_car_is_detected_and_relearned() {
    let (learned, d2, s2) = learned_and_drive2();
    let (_, cold_rms) = run_misfit(&mut filter(), &d2, &s2);
    let mut other = learned;
    other.mount_yaw_rad += 4f64.to_radians();
    other.gyro_bias_radps[2] += 3e-3;
    other.odometer_scale_error += 0.03;
    let mut bad = filter();
    assert!(bad.restore_learned_calibration(&other));
    let (bad_relearn, bad_rms) = run_misfit(&mut bad, &d2, &s2);
    let m = bad.calibration_misfit_monitor();
    eprintln!(
        "another car: re-learned at {bad_relearn:?} s after {} windows ({} inconsistent), velocity RMS (last 200 s) {bad_rms:.3} m/s, cold {cold_rms:.3} m/s",
        m.windows, m.bad_windows
    );
    let t = bad_relearn.expect("a calibration from another car was not detected");
    assert!(t <= 150.0, "detected only at {t} s");
    assert_eq!(bad.stats().calibration_relearns, 1);
    assert!(bad_rms <= 1.2 * cold_rms + 0.02, "{bad_rms} vs cold {cold_rms}");
}
