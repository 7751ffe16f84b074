//! The benchmark of the trivial estimator (the core's `dr-hold`: dead reckoning holding the last GNSS
//! velocity) on a small synthetic drive, against a hand computation.
//!
//! Drive: 100 s due north from (45 N, 10 E) with p(t) = 10 t + 0.05 t^2 m, v(t) = 10 + 0.1 t m/s; truth
//! at 10 Hz, GNSS exact at 1 Hz with velocity, and an IMU at 100 Hz reading the drive's true specific
//! force in FRD, (0.1, 0, -g0) m/s^2 (level, straight, constant acceleration 0.1 m/s^2; g0 standard
//! gravity), with zero angular rates. `dr-hold` reads no IMU value: the IMU samples only advance the
//! sans-IO core's clock, which moves only with its input, so during an outage its estimate is at the last
//! IMU sample (at every truth epoch, since 100 Hz includes the 10 Hz epochs) and the hand computation
//! holds exactly. The drive is under 3 minutes, so windows start at
//! first GNSS + 15 s = 15 s: L = 30 gives [15, 45] (the next, [75, 105], ends after the last truth epoch
//! 100 s), L = 60 gives [15, 75], L = 90 none. In a window starting at 15 s the last fix reaching the
//! estimator is at 14 s, so at truth epoch t: velocity error 0.1 (t - 14), position error 0.05 (t - 14)^2.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench::{self, estimators};
use cosim::drive::{Drive, GnssSample, ImuSample, TruthSample};
use cosim::geo::{Lla, displace};
use nalgebra::Vector3;

fn drive() -> Drive {
    let o = Lla::from_deg(45.0, 10.0, 100.0);
    let mut d = Drive::empty("hand");
    for k in 0..=1000i64 {
        let t = k as f64 * 0.1;
        let p = displace(&o, &Vector3::new(10.0 * t + 0.05 * t * t, 0.0, 0.0));
        let v = 10.0 + 0.1 * t;
        d.truth.push(TruthSample {
            t_ns: k * 100_000_000,
            lat_deg: p.lat_rad.to_degrees(),
            lon_deg: p.lon_rad.to_degrees(),
            alt_m: p.alt_m,
            vel_ned_mps: Some([v, 0.0, 0.0]),
            roll_deg: None,
            pitch_deg: None,
            heading_deg: Some(0.0),
        });
        if k % 10 == 0 {
            d.gnss.push(GnssSample {
                t_ns: k * 100_000_000,
                lat_deg: p.lat_rad.to_degrees(),
                lon_deg: p.lon_rad.to_degrees(),
                alt_m: p.alt_m,
                vel_ned_mps: Some([v, 0.0, 0.0]),
                h_acc_m: Some(0.01),
                v_acc_m: Some(0.01),
                fix: Some(4),
            });
        }
    }
    for k in 0..=10_000i64 {
        d.imu.push(ImuSample { t_ns: k * 10_000_000, accel_mps2: [0.1, 0.0, -ecu::sample::STANDARD_GRAVITY_MPS2], gyro_radps: [0.0; 3] });
    }
    d
}

fn close(a: Option<f64>, b: f64, rel: f64) {
    let a = a.expect("metric defined");
    assert!((a - b).abs() <= rel * b.abs().max(1e-9), "{a} vs {b}");
}

#[test]
fn dr_hold_matches_hand_computation() {
    let d = drive();
    let f = estimators::by_names("dr-hold").unwrap();
    let r = bench::run(&d, f[0].as_ref()).unwrap();
    assert_eq!(r.outages.keys().collect::<Vec<_>>(), vec!["30", "60"]);
    for (l, end) in [("30", 45.0), ("60", 75.0)] {
        let st = &r.outages[l];
        assert_eq!(st.windows, 1);
        // truth epochs 15.0, 15.1, ..., end: velocity error 0.1 (t - 14) m/s
        let ts: Vec<f64> = (150..=(end as i64 * 10)).map(|k| k as f64 * 0.1).collect();
        let rmse = (ts.iter().map(|t| (0.1 * (t - 14.0)).powi(2)).sum::<f64>() / ts.len() as f64).sqrt() * 3.6;
        close(st.vel_rmse_vector_kmh.median, rmse, 1e-6);
        close(st.vel_rmse_speed_kmh.median, rmse, 1e-6);
        close(st.max_dv_kmh.max, 0.1 * (end - 14.0) * 3.6, 1e-6);
        let e_end = 0.05 * (end - 14.0) * (end - 14.0);
        close(st.end_error_m.median, e_end, 1e-4);
        let dist = (10.0 * end + 0.05 * end * end) - (10.0 * 15.0 + 0.05 * 15.0 * 15.0);
        close(st.end_error_pct.median, 100.0 * e_end / dist, 1e-4);
        assert!(st.heading_rmse_deg.median.unwrap().abs() < 1e-9);
    }
    // 30 s: end error 0.05 * 31^2 = 48.05 m over 390 m
    close(r.outages["30"].end_error_m.median, 48.05, 1e-4);
    close(r.outages["30"].end_error_pct.median, 100.0 * 48.05 / 390.0, 1e-4);
    // no outage: between fixes the error is 0.05 tau^2 for tau = 0, 0.1, ..., 0.9 (and 0 at t = 100)
    let n = 1001.0;
    let s2: f64 = (0..10).map(|j| (0.05 * (j as f64 * 0.1).powi(2)).powi(2)).sum::<f64>() * 100.0;
    // (absolute 1e-4 m: the fixes and the truth are laid out with first-order geodesy from different
    // points, a few 1e-5 m apart over the 1.5 km)
    let rmse = r.no_outage.pos_rmse_m.unwrap();
    assert!((rmse - (s2 / n).sqrt()).abs() < 1e-4, "{rmse}");
    close(r.no_outage.distance_true_m, 1500.0, 1e-5);
    close(r.no_outage.distance_m, 1500.0, 1e-5);
    assert!(r.no_outage.distance_error_pct.unwrap().abs() < 1e-4);
    let j = serde_json::to_string(&r).unwrap();
    assert!(j.starts_with("{\"drive\":\"hand\",\"estimator\":\"dr-hold\",\"no_outage\":{\"pos_rmse_m\":"));
}

/// A factory whose estimator does not build stops the benchmark with an error naming it (it used to run
/// an estimator that never estimates and report empty cells).
#[test]
fn an_estimator_that_does_not_build_is_an_error_not_empty_cells() {
    struct Failing;
    impl bench::NavFactory for Failing {
        fn name(&self) -> &str {
            "failing"
        }
        fn build(&self, meta: &cosim::drive::DriveToml) -> cosim::error::Result<Box<dyn bench::Nav>> {
            Err(cosim::error::CosimError::Invalid(format!("failing on drive {}: no such configuration", meta.name)))
        }
    }
    let e = bench::run(&drive(), &Failing).unwrap_err().to_string();
    assert!(e.contains("failing on drive hand"), "{e}");
}
