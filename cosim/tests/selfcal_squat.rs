//! Online squat and dive (issue #19 item 3, `nhc.pitch_per_accel_std_deg_per_mps2`, on by default): on the
//! simulator with a suspension that pitches the body against its velocity by `kappa a`
//! (`cosim::sim::SimConfig::squat_rad_per_mps2`: nose up accelerating, down braking), the fusion filter with
//! its default configuration learns `kappa` from the vertical non-holonomic constraint
//! (`v_z,body = v_x kappa a_x`), and a rigid car's stays at zero.
//!
//! Asserted on `Profile::default_drive()` (600 s: still, urban, hill, highway, stop), five cars (0.6 and
//! 0.3 deg per m/s^2 without wheels, as the rtk drive; 0.3 with wheels and CAN yaw rate; a rigid one of
//! each): the learned gain within 3 of its own 1-sigma plus 0.02 deg per m/s^2 of the truth at the end,
//! the 1-sigma below 0.05 deg per m/s^2, converged (within 0.1 deg per m/s^2 from then on) within 200 s of
//! the start; the outage benchmark's 60 s median vector RMSE learning below 0.8 x the one with the gain
//! taken as zero (`= 0`) on the cars without wheels that squat, and no worse than 5 % + 0.05 km/h on the
//! others (the odometer holds the speed, or there is nothing to learn). Printed: the convergence time, the
//! final sigma and the medians.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench::{self, NavFactory, ecu_adapter::EcuFactory};
use cosim::sim::{Profile, SimConfig, simulate};
use ecu::Estimator;

fn config(std_deg_per_mps2: f64) -> ecu::EstimatorConfig {
    let mut cfg = ecu::EstimatorConfig::default();
    cfg.fusion.nhc.pitch_per_accel_std_deg_per_mps2 = std_deg_per_mps2;
    cfg
}

/// Runs the drive with the default configuration (from `restore` when given); returns the filter and the
/// time (s from start) from which the learned gain stays within 0.1 deg per m/s^2 of `truth_deg`.
fn learn(d: &cosim::drive::Drive, truth_deg: f64, restore: Option<&ecu::calibration::Calibration>) -> (ecu::fusion::FusionEkf, Option<f64>) {
    let cfg = ecu::EstimatorConfig::default();
    let mut f = ecu::fusion::FusionEkf::new(cfg.fusion, cfg.common);
    if let Some(c) = restore {
        assert!(f.restore_learned_calibration(c));
    }
    let t0 = d.imu.first().map_or(0, |s| s.t_ns);
    let mut converged = None;
    for s in &bench::input_stream(d) {
        let _ = f.process(s);
        if !f.is_aligned() {
            continue;
        }
        let (k, _) = f.learned_squat().unwrap();
        let inside = (k.to_degrees() - truth_deg).abs() <= 0.1;
        match (inside, converged) {
            (true, None) => converged = Some((s.t_ns() - t0) as f64 * 1e-9),
            (false, Some(_)) => converged = None,
            _ => {}
        }
    }
    (f, converged)
}

/// The outage benchmark's median 60 s vector velocity RMSE, km/h.
fn median_60s(d: &cosim::drive::Drive, cfg: ecu::EstimatorConfig) -> f64 {
    let fac = EcuFactory::new(ecu::EstimatorKind::FusionEkf, cfg).unwrap();
    let (r, _) = bench::run_with_stream(d, &bench::input_stream(d), &fac as &dyn NavFactory).unwrap();
    r.outages["60"].vel_rmse_vector_kmh.median.unwrap()
}

#[test]
fn squat_and_dive_learned_converge_to_the_simulated_truth() {
    let default_std = ecu::EstimatorConfig::default().fusion.nhc.pitch_per_accel_std_deg_per_mps2;
    assert!(default_std > 0.0, "learned by default");
    for (truth_deg, seed, wheels) in [(0.6, 1911, false), (0.3, 1912, false), (0.3, 1915, true), (0.0, 1913, false), (0.0, 1916, true)] {
        let mut sc = SimConfig { squat_rad_per_mps2: f64::to_radians(truth_deg), ..SimConfig::default() };
        if !wheels {
            // the car of the rtk drive: IMU and GNSS only
            sc.wheels = None;
            sc.yaw_rate = None;
        }
        let d = simulate(&Profile::default_drive(), &sc, seed);
        let (f, converged) = learn(&d, truth_deg, None);
        let (k, s) = f.learned_squat().unwrap();
        let (k, s) = (k.to_degrees(), s.to_degrees());
        let (on, off) = (median_60s(&d, config(default_std)), median_60s(&d, config(0.0)));
        eprintln!(
            "squat {truth_deg:.2} deg per m/s^2, wheels {wheels}: learned {k:.3} +- {s:.3}, within 0.1 from {} s; 60 s median vector RMSE {on:.3} km/h learning, {off:.3} km/h taken as zero",
            converged.map_or("never".into(), |t| format!("{t:.0}"))
        );
        assert!((k - truth_deg).abs() <= 3.0 * s + 0.02, "learned {k} vs {truth_deg} (sigma {s})");
        assert!(s < 0.05, "sigma {s} deg per m/s^2");
        assert!(converged.is_some_and(|t| t <= 200.0), "converged at {converged:?} s");
        if truth_deg > 0.0 && !wheels {
            // without wheels the along-track speed in an outage is the integral of g x the pitch error
            // that a rigid-body NHC puts in at every acceleration
            assert!(on < 0.8 * off, "a squatting car without wheels: {on} km/h learning against {off} taken as zero");
        } else {
            // the odometer holds the speed, or there is nothing to learn: no cost
            assert!(on <= 1.05 * off + 0.05, "{on} km/h learning against {off} taken as zero");
        }
    }
}

/// Persisted (navd's state file, `Calibration::squat`): a second drive of the same car restored from the
/// first one's learned calibration has the gain within 0.1 deg per m/s^2 from its alignment on, before the
/// cold start of the same drive gets there.
#[test]
fn a_restored_gain_is_right_from_the_start() {
    let sc = SimConfig { squat_rad_per_mps2: f64::to_radians(0.6), wheels: None, yaw_rate: None, ..SimConfig::default() };
    let (first, _) = learn(&simulate(&Profile::default_drive(), &sc, 1921), 0.6, None);
    let saved = first.learned_calibration();
    assert!(saved.squat.is_some_and(|q| (q.rad_per_mps2.to_degrees() - 0.6).abs() < 0.05), "{:?}", saved.squat);
    let second = simulate(&Profile::default_drive(), &sc, 1922);
    let (_, cold) = learn(&second, 0.6, None);
    let (_, warm) = learn(&second, 0.6, Some(&saved));
    eprintln!("second drive: within 0.1 deg per m/s^2 from {warm:?} s restored, {cold:?} s cold");
    let (Some(w), Some(c)) = (warm, cold) else { panic!("not converged: restored {warm:?}, cold {cold:?}") };
    assert!(w + 10.0 < c, "restored {w} s, cold {c} s");
}

/// `= 0` keeps the body rigid: nothing is learned, the gain stays zero.
#[test]
fn a_zero_prior_learns_nothing() {
    let sc = SimConfig { squat_rad_per_mps2: f64::to_radians(0.6), ..SimConfig::default() };
    let d = simulate(&Profile::default_drive(), &sc, 1914);
    let cfg = config(0.0);
    let mut f = ecu::fusion::FusionEkf::new(cfg.fusion, cfg.common);
    for s in &bench::input_stream(&d) {
        let _ = f.process(s);
    }
    assert!(f.learned_squat().is_none());
    assert_eq!(f.nominal().squat_rad_per_mps2, 0.0);
}
