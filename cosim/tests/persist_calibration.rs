//! A restored calibration makes the next drive of the same car better from its start (issue #19 item 4).
//!
//! Two simulated drives of one car: the same `SimConfig` (odometer scale error -0.9 %, the same four
//! tyres `CAR_WHEEL_SCALES`, CAN yaw-rate offset 2 mrad/s, the MotionNode IMU) and the same repeatable IMU
//! offsets of this car, added to every IMU sample (`CAR_GYRO_BIAS_RADPS`, `CAR_ACCEL_BIAS_MPS2`, on top of
//! the simulator's own per-run turn-on and in-run biases: a power cycle moves a MEMS bias); different
//! seeds (noise, per-run bias draws) and profiles. Drive 1 is `Profile::default_drive()` (600 s); its
//! learned calibration, with its sigmas and aged for 12 h off, starts drive 2 (`Profile::thesis()` then
//! the default drive, shifted, so its first 300 s hold an 82 s standstill and urban driving), against a
//! cold start of the same drive 2 (same samples). In drive 2, GNSS is cut from 140 s to 200 s (a 60 s
//! outage in the first five minutes, where the calibration carries the dead reckoning). Six pairs of
//! seeds (`PAIRS`).
//!
//! Asserted over drive 2's first 300 s (truth at 20 Hz): the odometer scale error against the truth at
//! 120 s (before the outage) is smaller restored than cold on every pair (the calibration converges
//! faster), and the mean over the pairs of the horizontal velocity error RMS and of the position error at
//! the end of the outage is no larger restored than cold. Not asserted, because it does not hold: that
//! restored is better in velocity and position on every pair. Those are dominated by what a restore cannot
//! carry: the per-run turn-on biases, which the 82 s standstill measures anyway, and the CAN yaw-rate
//! offset, whose sigma has grown after 12 h off (`Calibration::aged`) to about its own size, so that the
//! standstill's measurement of it decides. Printed: every figure for both runs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench;
use cosim::drive::Drive;
use cosim::sim::{Profile, SimConfig, simulate};
use ecu::calibration::{Calibration, CalibrationSource, CalibrationStatus};
use ecu::{Estimator, Sample};

/// This car's repeatable gyro offset (IMU frame after `to_vehicle`, FRD), rad/s.
const CAR_GYRO_BIAS_RADPS: [f64; 3] = [1.5e-3, -2.0e-3, 2.5e-3];
/// This car's repeatable accelerometer offset (FRD), m/s^2.
const CAR_ACCEL_BIAS_MPS2: [f64; 3] = [0.06, -0.05, 0.04];
/// This car's four wheels' own scale errors (FL, FR, RL, RR; fraction, on top of the common -0.9 %):
/// the same tyres on both drives (the simulator otherwise draws them per seed, which makes two seeds two
/// cars). Each axle's pair averages to zero, so the odometer scale the filter can learn is the common
/// -0.9 % whichever wheels it uses.
const CAR_WHEEL_SCALES: [f64; 4] = [0.002, -0.002, 0.001, -0.001];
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

/// The simulator's configuration of this car.
fn car() -> SimConfig {
    let mut sc = SimConfig::default();
    if let Some(w) = sc.wheels.as_mut() {
        w.scale_per_wheel = Some(CAR_WHEEL_SCALES);
    }
    sc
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
    /// Largest ratio of the drift test's statistic over its quantile (`misfit::DriftTest`).
    max_drift_ratio: f64,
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
        out.max_drift_ratio = out.max_drift_ratio.max(f.calibration_drift_test().last_ratio);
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

/// Seeds of drive 1 and drive 2.
const PAIRS: [(u64, u64); 6] = [(4101, 4202), (11, 12), (21, 22), (31, 32), (41, 42), (51, 52)];

#[test]
fn a_restored_calibration_beats_a_cold_start_in_the_first_five_minutes() {
    let sc = car();
    let odo_truth = sc.wheels.unwrap().scale_common;
    let (mut cold_sum, mut warm_sum) = (Figures::default(), Figures::default());
    for (seed1, seed2) in PAIRS {
        let d1 = simulate(&Profile::default_drive(), &sc, seed1);
        let mut f1 = filter();
        for s in &car_stream(&d1, None) {
            let _ = f1.process(s);
        }
        let learned: Calibration = f1.learned_calibration();
        let sig = learned.sigma.expect("aligned: sigmas");
        eprintln!(
            "seeds {seed1}/{seed2}: drive 1 learned gyro bias {:?} rad/s (1-sigma {:?}), accel bias {:?} m/s^2 (1-sigma {:?}), \
             odometer k {:.5} (truth {odo_truth}, 1-sigma {:.5}), yaw-rate offset {:.5} rad/s (1-sigma {:.5})",
            learned.gyro_bias_radps,
            sig.gyro_bias_radps,
            learned.accel_bias_mps2,
            sig.accel_bias_mps2,
            learned.odometer_scale_error,
            sig.odometer_scale_error,
            learned.yaw_rate_offset_radps,
            sig.yaw_rate_offset_radps
        );
        let d2 = simulate(&Profile::thesis_then_default(), &sc, seed2);
        let s2 = car_stream(&d2, Some(OUTAGE_S));
        let cold = score(&mut filter(), &d2, &s2, odo_truth);
        let mut f = filter();
        assert!(f.restore_learned_calibration(&learned.aged(12.0 * 3600.0)));
        let warm = score(&mut f, &d2, &s2, odo_truth);
        eprintln!("  drive 2, first {WINDOW_S} s, GNSS out {:?} s:", OUTAGE_S);
        eprintln!("    cold start: velocity RMS {:.4} m/s, position error at outage end {:.2} m, |k error| at 120 s {:.5}", cold.vel_rms_mps, cold.pos_err_end_of_outage_m, cold.odo_err_at_120s);
        eprintln!(
            "    restored:   velocity RMS {:.4} m/s, position error at outage end {:.2} m, |k error| at 120 s {:.5}, drift test at most {:.2} of its quantile",
            warm.vel_rms_mps, warm.pos_err_end_of_outage_m, warm.odo_err_at_120s, warm.max_drift_ratio
        );
        assert_eq!(f.stats().calibration_relearns, 0, "seeds {seed1}/{seed2}: this car's calibration was dropped");
        assert!(warm.odo_err_at_120s < cold.odo_err_at_120s, "seeds {seed1}/{seed2}: {warm:?} vs {cold:?}");
        for (sum, x) in [(&mut cold_sum, &cold), (&mut warm_sum, &warm)] {
            sum.vel_rms_mps += x.vel_rms_mps / PAIRS.len() as f64;
            sum.pos_err_end_of_outage_m += x.pos_err_end_of_outage_m / PAIRS.len() as f64;
        }
    }
    eprintln!(
        "mean over {} pairs: velocity RMS {:.4} restored vs {:.4} m/s cold, position error at outage end {:.2} vs {:.2} m",
        PAIRS.len(),
        warm_sum.vel_rms_mps,
        cold_sum.vel_rms_mps,
        warm_sum.pos_err_end_of_outage_m,
        cold_sum.pos_err_end_of_outage_m
    );
    assert!(warm_sum.vel_rms_mps <= cold_sum.vel_rms_mps, "{warm_sum:?} vs {cold_sum:?}");
    assert!(warm_sum.pos_err_end_of_outage_m <= cold_sum.pos_err_end_of_outage_m, "{warm_sum:?} vs {cold_sum:?}");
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
    let mut max_drift = 0.0f64;
    for s in stream {
        let _ = f.process(s);
        let m = f.calibration_misfit_monitor();
        if m.windows > windows {
            windows = m.windows;
            ratios.push(format!("{:.0}s:{:.2}", (s.t_ns() - t0) as f64 * 1e-9, m.last_ratio));
        }
        max_drift = max_drift.max(f.calibration_drift_test().last_ratio);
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
    eprintln!("drift test: at most {max_drift:.2} of its quantile");
    (relearn_s, (sum / n.max(1) as f64).sqrt())
}

/// Drive 1's learned calibration, drive 2 and its stream (GNSS on throughout).
fn learned_and_drive2() -> (Calibration, Drive, Vec<Sample>) {
    let sc = car();
    let d1 = simulate(&Profile::default_drive(), &sc, 4101);
    let mut f1 = filter();
    for s in &car_stream(&d1, None) {
        let _ = f1.process(s);
    }
    let d2 = simulate(&Profile::thesis_then_default(), &sc, 4202);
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
    assert_eq!(filter().calibration_status(), Some(CalibrationStatus { source: CalibrationSource::Cold, relearns: 0 }));
    let mut ok = filter();
    assert!(ok.restore_learned_calibration(&learned));
    let (ok_relearn, ok_rms) = run_misfit(&mut ok, &d2, &s2);
    let m = ok.calibration_misfit_monitor();
    let dt = ok.calibration_drift_test();
    eprintln!(
        "same car: {} windows, {} inconsistent, {} drift checks (last {:.2} of its quantile, {} dof), velocity RMS (last 200 s) {ok_rms:.3} m/s, cold {cold_rms:.3} m/s",
        m.windows, m.bad_windows, dt.checks, dt.last_ratio, dt.last_dof
    );
    assert_eq!(ok_relearn, None, "a calibration that fits was dropped");
    assert_eq!(ok.calibration_status(), Some(CalibrationStatus { source: CalibrationSource::Restored, relearns: 0 }));
    assert!(m.windows >= 25, "the monitor ran: {m:?}");
    assert!(dt.checks >= 100 && dt.last_dof > 0, "the drift test ran: {dt:?}");
    assert!(ok_rms <= 1.2 * cold_rms + 0.02, "{ok_rms} vs cold {cold_rms}");
}

/// One from another car (mounting yaw 4 deg off, gyro z bias 3 mrad/s off, odometer scale 3 % off, each
/// far outside its restored sigma) is detected within 150 s of the start of drive 2, re-learned once, and
/// the drive ends as accurate as a cold start. The NIS windows do not see it (their sums stay at 0.2-1.3
/// of the quantile: the adaptive and conservative R keep every NIS far below its law); the drift test of
/// the car constants does (`ecu::fusion::misfit`, "A second test").
#[test]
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
    let dt = bad.calibration_drift_test();
    eprintln!(
        "another car: re-learned at {bad_relearn:?} s after {} windows ({} inconsistent) and {} drift checks (last {:.2} of its quantile, {} dof), velocity RMS (last 200 s) {bad_rms:.3} m/s, cold {cold_rms:.3} m/s",
        m.windows, m.bad_windows, dt.checks, dt.last_ratio, dt.last_dof
    );
    let t = bad_relearn.expect("a calibration from another car was not detected");
    assert!(t <= 150.0, "detected only at {t} s");
    assert_eq!(bad.stats().calibration_relearns, 1);
    assert_eq!(bad.calibration_status(), Some(CalibrationStatus { source: CalibrationSource::Relearned, relearns: 1 }));
    assert!(bad_rms <= 1.2 * cold_rms + 0.02, "{bad_rms} vs cold {cold_rms}");
}

/// Each change alone: the IMU remounted 4 deg in yaw, new tyres 3 % larger. Each is detected within
/// 150 s of the start of drive 2 and re-learned once. (A gyro bias alone is not tested: it is not a car
/// constant of the drift test, and the standstill at the start measures it again.)
#[test]
fn a_remount_or_a_tyre_change_alone_is_detected() {
    let (learned, d2, s2) = learned_and_drive2();
    for (what, change) in [("IMU remounted 4 deg in yaw", (4f64.to_radians(), 0.0)), ("tyres 3 % larger", (0.0, 0.03))] {
        let mut other = learned;
        other.mount_yaw_rad += change.0;
        other.odometer_scale_error += change.1;
        let mut f = filter();
        assert!(f.restore_learned_calibration(&other));
        let (relearn, rms) = run_misfit(&mut f, &d2, &s2);
        eprintln!("{what}: re-learned at {relearn:?} s, velocity RMS (last 200 s) {rms:.3} m/s");
        let t = relearn.unwrap_or_else(|| panic!("{what}: not detected"));
        assert!(t <= 150.0, "{what}: detected only at {t} s");
        assert_eq!(f.stats().calibration_relearns, 1, "{what}");
    }
}
