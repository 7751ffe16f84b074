#![allow(clippy::unwrap_used, clippy::expect_used)]
//! The quaternion attitude KF with the driving-mode rules on the comma2k19 drive (phone IMU in FRD,
//! CAN speed for the rules) against the reference attitude (gt_pose_ecef quaternions): roll and
//! pitch errors of the KF and of the raw accelerometer angles (which see the car's acceleration).

use ecu::attitude::{AttitudeKf, AttitudeKfConfig, MotionMode, dcm_from_quat, euler_from_quat};
use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector4};

fn read_csv(path: &str) -> Option<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(
        text.lines()
            .skip(1)
            .map(|l| l.split(',').filter_map(|s| s.parse().ok()).collect())
            .filter(|v: &Vec<f64>| !v.is_empty())
            .collect(),
    )
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn comma2k19_roll_pitch_against_reference() {
    let Some(dir) = shared_data::path("comma2k19_roll_pitch_against_reference", "drives/comma2k19-rav4-seg40") else {
        return;
    };
    let dir = format!("{}/", dir.display());
    let file = |name: &str| read_csv(&format!("{dir}{name}")).unwrap_or_else(|| panic!("{name} of the comma2k19 drive"));
    let (acc, gyr, spd, gt) = (file("imu_accel.csv"), file("imu_gyro.csv"), file("can_speed.csv"), file("gt_pose_ecef.csv"));
    let (x, y, z) = (gt[0][3], gt[0][4], gt[0][5]);
    let lon = y.atan2(x);
    let lat = (z / ((x * x + y * y).sqrt() * (1.0 - 6.694_379_990_14e-3))).atan();
    let (sl, cl, so, co) = (lat.sin(), lat.cos(), lon.sin(), lon.cos());
    let r_ne = Matrix3::new(-sl * co, -sl * so, cl, -so, co, 0.0, -cl * co, -cl * so, -sl);
    let reference: Vec<(f64, (f64, f64, f64))> = gt
        .iter()
        .map(|r| {
            let rot = r_ne * dcm_from_quat(&Vector4::new(r[9], r[10], r[11], r[12]));
            let q = UnitQuaternion::from_matrix(&rot);
            (r[0], euler_from_quat(&Vector4::new(q.w, q.i, q.j, q.k)))
        })
        .collect();
    let ref_at = |t: f64| reference.iter().min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs())).map(|r| r.1).unwrap();
    let t0 = acc[0][0];
    let ns = |t: f64| ((t - t0) * 1e9).round() as i64;
    let (r0, p0, y0) = ref_at(t0);
    let cfg = AttitudeKfConfig { meas_var_quat: 0.01, ..Default::default() };
    let mut kf = AttitudeKf::new(cfg, ecu::attitude::quat_from_euler(r0, p0, y0));
    let mut si = 0;
    let (mut e_kf_r, mut e_kf_p, mut e_raw_r, mut e_raw_p) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut dynamic = 0usize;
    for (a, g) in acc.iter().zip(&gyr) {
        let t = a[0];
        while si < spd.len() && spd[si][0] <= t {
            kf.push_speed(ns(spd[si][0]), spd[si][1]);
            si += 1;
        }
        kf.propagate(ns(t), &Vector3::new(g[1], g[2], g[3]));
        let f = Vector3::new(a[1], a[2], a[3]);
        if kf.mode() == MotionMode::Dynamic {
            dynamic += 1;
        }
        kf.update_accel(&f, None);
        if t - t0 < 5.0 {
            continue;
        }
        let (rr, pr, _) = ref_at(t);
        let (rk, pk, _) = kf.euler_rad();
        let (ra, pa) = ecu::attitude::roll_pitch_from_accel(&f);
        e_kf_r.push((rk - rr).to_degrees());
        e_kf_p.push((pk - pr).to_degrees());
        e_raw_r.push((ra - rr).to_degrees());
        e_raw_p.push((pa - pr).to_degrees());
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!(
        "comma2k19 (after 5 s, {} samples, {:.0} % in Dynamic mode): roll error RMS KF {:.2} deg (mean {:.2}) vs raw accel {:.2} deg; \
         pitch error RMS KF {:.2} deg (mean {:.2}) vs raw accel {:.2} deg",
        e_kf_r.len(),
        100.0 * dynamic as f64 / acc.len() as f64,
        rms(&e_kf_r),
        mean(&e_kf_r),
        rms(&e_raw_r),
        rms(&e_kf_p),
        mean(&e_kf_p),
        rms(&e_raw_p)
    );
    assert!(rms(&e_kf_r) < rms(&e_raw_r) && rms(&e_kf_p) < rms(&e_raw_p));
}
