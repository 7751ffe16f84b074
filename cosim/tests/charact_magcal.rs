#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Magnetometer ellipsoid calibration: synthetic recovery of hard and soft iron and of the
//! tilt-compensated heading; on comma2k19 (a straight 60 s drive) the fit is refused as not
//! observable and the heading RMSE is reported for what can be computed.

use cosim::charact::magcal::{direction_spread, fit_ellipsoid, hard_iron_from_reference};
use ecu::attitude::{dcm_from_quat, quat_from_euler, tilt_compensated_heading};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

fn wrap_deg(d: f64) -> f64 {
    (d + 180.0).rem_euclid(360.0) - 180.0
}

#[test]
fn synthetic_ellipsoid_recovers_distortion_and_heading() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let noise = Normal::new(0.0, 0.1).unwrap();
    let m_ned = Vector3::new(22.6, 5.5, 42.3); // uT, about San Francisco
    let f = m_ned.norm();
    // symmetric positive definite soft iron and a hard-iron offset
    let s = Matrix3::new(1.08, 0.05, -0.03, 0.05, 0.93, 0.02, -0.03, 0.02, 1.01);
    let b = Vector3::new(12.0, -30.0, 5.5);
    let mut meas = Vec::new();
    let mut attitudes = Vec::new();
    for _ in 0..600 {
        let (r, p, y) = (rng.random_range(-1.2..1.2), rng.random_range(-1.2..1.2), rng.random_range(-std::f64::consts::PI..std::f64::consts::PI));
        let rot = dcm_from_quat(&quat_from_euler(r, p, y));
        let m_true = rot.transpose() * m_ned;
        let e = Vector3::new(noise.sample(&mut rng), noise.sample(&mut rng), noise.sample(&mut rng));
        meas.push(s * m_true + b + e);
        attitudes.push((r, p, y));
    }
    let cal = fit_ellipsoid(&meas, Some(f), 0.05).unwrap();
    let hard = Vector3::from(cal.hard_iron);
    eprintln!("synthetic magcal: hard iron {hard:?} (true {b:?}), rms |m| residual {:.3} uT, spread {:.3}", cal.rms_norm_residual, cal.direction_spread);
    assert!((hard - b).norm() < 0.1, "hard iron {hard:?}");
    let w = Matrix3::from_fn(|i, j| cal.soft_iron_correction[i][j]);
    let ws = w * s;
    assert!((ws - Matrix3::identity()).norm() < 0.01, "W S = {ws}");
    assert!(cal.rms_norm_residual < 0.2);
    let mut se_raw = 0.0;
    let mut se_cal = 0.0;
    for (m, (r, p, y)) in meas.iter().zip(&attitudes) {
        let h_raw = tilt_compensated_heading(m, *r, *p);
        let h_cal = tilt_compensated_heading(&cal.apply(m), *r, *p);
        let truth = tilt_compensated_heading(&(dcm_from_quat(&quat_from_euler(*r, *p, *y)).transpose() * m_ned), *r, *p);
        se_raw += wrap_deg((h_raw - truth).to_degrees()).powi(2);
        se_cal += wrap_deg((h_cal - truth).to_degrees()).powi(2);
    }
    let (rmse_raw, rmse_cal) = ((se_raw / 600.0).sqrt(), (se_cal / 600.0).sqrt());
    eprintln!("synthetic magcal: heading RMSE raw {rmse_raw:.2} deg, calibrated {rmse_cal:.3} deg");
    assert!(rmse_cal < 0.6 && rmse_raw > 20.0);
}

#[test]
fn planar_or_straight_data_is_refused() {
    // a straight drive: one direction plus noise
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let noise = Normal::new(0.0, 0.5).unwrap();
    let m: Vec<Vector3<f64>> =
        (0..300).map(|_| Vector3::new(21.0 + noise.sample(&mut rng), -26.0 + 0.1 * noise.sample(&mut rng), -25.0)).collect();
    assert!(direction_spread(&m) < 0.05);
    assert!(fit_ellipsoid(&m, None, 0.05).is_err());
}

fn read_csv(path: &str) -> Option<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(text.lines().skip(1).map(|l| l.split(',').filter_map(|s| s.parse().ok()).collect()).filter(|v: &Vec<f64>| !v.is_empty()).collect())
}

#[test]
fn comma2k19_heading_rmse() {
    let Some(dir) = shared_data::path("comma2k19_heading_rmse", "drives/comma2k19-rav4-seg40") else {
        return;
    };
    let dir = format!("{}/", dir.display());
    let mag = read_csv(&format!("{dir}imu_mag.csv")).expect("imu_mag.csv of the comma2k19 drive");
    let gt = read_csv(&format!("{dir}gt_pose_ecef.csv")).expect("gt_pose_ecef.csv of the comma2k19 drive");
    // reference: ECEF->camera quaternion; R_ned_from_cam = R_ned_from_ecef * R(q) (q gives ECEF-from-camera
    // as a rotation matrix; checked against the u-blox course, ~2 deg)
    let (x, y, z) = (gt[0][3], gt[0][4], gt[0][5]);
    let lon = y.atan2(x);
    let p = (x * x + y * y).sqrt();
    let lat = (z / (p * (1.0 - 6.694_379_990_14e-3))).atan(); // geodetic latitude, good to 1e-3 deg here
    let (sl, cl, so, co) = (lat.sin(), lat.cos(), lon.sin(), lon.cos());
    let r_ne = Matrix3::new(-sl * co, -sl * so, cl, -so, co, 0.0, -cl * co, -cl * so, -sl);
    let refs: Vec<(f64, Matrix3<f64>)> = gt
        .iter()
        .map(|r| (r[0], r_ne * dcm_from_quat(&nalgebra::Vector4::new(r[9], r[10], r[11], r[12]))))
        .collect();
    let nearest = |t: f64| refs.iter().min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs())).map(|r| r.1);
    let headings: Vec<f64> = refs.iter().map(|(_, r)| r[(1, 0)].atan2(r[(0, 0)]).to_degrees()).collect();
    let span = headings.iter().cloned().fold(f64::MIN, f64::max) - headings.iter().cloned().fold(f64::MAX, f64::min);
    let m_phone: Vec<Vector3<f64>> = mag.iter().map(|v| Vector3::new(v[1], v[2], v[3])).collect();
    let spread = direction_spread(&m_phone);
    let refused = fit_ellipsoid(&m_phone, None, 0.05).is_err();
    eprintln!("comma2k19: reference heading span {span:.2} deg over the segment; mag direction spread {spread:.2e}; ellipsoid fit refused: {refused}");
    assert!(refused, "a 60 s straight drive must not pass as a calibration");
    // Field at 37.72 N, 122.47 W, Aug 2018 (approximate WMM2015: D 13.6 deg E, I 61.2 deg, F 48.3 uT)
    let (d, i, f) = (13.6f64.to_radians(), 61.2f64.to_radians(), 48.3);
    let m_ned = Vector3::new(f * i.cos() * d.cos(), f * i.cos() * d.sin(), f * i.sin());
    // The phone axes are taken as FRD (no mounting information in the data; not verifiable here).
    let samples: Vec<(Vector3<f64>, Matrix3<f64>)> =
        mag.iter().zip(&m_phone).filter_map(|(v, m)| nearest(v[0]).map(|r| (*m, r))).collect();
    let heading_err = |m: &Vector3<f64>, r: &Matrix3<f64>| {
        let (roll, pitch, yaw) = ecu::attitude::euler_from_quat(&quat_from_dcm(r));
        let h = tilt_compensated_heading(m, roll, pitch) + d;
        wrap_deg((h - yaw).to_degrees())
    };
    let rmse = |set: &[(Vector3<f64>, Matrix3<f64>)], off: Vector3<f64>| {
        (set.iter().map(|(m, r)| heading_err(&(m - off), r).powi(2)).sum::<f64>() / set.len() as f64).sqrt()
    };
    let raw = rmse(&samples, Vector3::zeros());
    let half = samples.len() / 2;
    let (first, second) = samples.split_at(half);
    let ms: Vec<Vector3<f64>> = first.iter().map(|s| s.0).collect();
    let rs: Vec<Matrix3<f64>> = first.iter().map(|s| s.1).collect();
    let b = hard_iron_from_reference(&ms, &rs, &m_ned);
    let aided = rmse(second, b);
    eprintln!(
        "comma2k19: heading RMSE uncalibrated {raw:.1} deg; reference-aided hard iron {b:?} uT from the first 30 s, \
         RMSE on the last 30 s {aided:.2} deg (a noise/disturbance floor, not a calibration check)"
    );
    assert!(aided < raw);
}

fn quat_from_dcm(r: &Matrix3<f64>) -> nalgebra::Vector4<f64> {
    let q = nalgebra::UnitQuaternion::from_matrix(r);
    nalgebra::Vector4::new(q.w, q.i, q.j, q.k)
}
