//! Imports of the two real drives in ../shared/drives: values against the sources, conventions checked
//! on the data, and the CSV write/read round trip. Loudly skipped when ../shared is absent.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use cosim::drive::csv_io::{read_drive, write_drive};
use cosim::drive::{Drive, import_comma, import_rtk};
use nalgebra::{Matrix3, Vector3};

fn shared(sub: &str) -> Option<PathBuf> {
    shared_data::path(&format!("drive {sub}"), &format!("drives/{sub}"))
}

fn round_trip(d: &Drive, tag: &str) {
    let dir = std::env::temp_dir().join(format!("cosim-imp-{tag}-{}", std::process::id()));
    write_drive(d, &dir).unwrap();
    let back = read_drive(&dir).unwrap();
    assert_eq!(back.meta, d.meta);
    assert_eq!(back.imu, d.imu);
    assert_eq!(back.truth, d.truth);
    assert_eq!(back.wheels, d.wheels);
    assert_eq!(back.yaw_rate, d.yaw_rate);
    assert_eq!(back.mag, d.mag);
    assert_eq!(back.gnss.len(), d.gnss.len());
    for (a, b) in back.gnss.iter().zip(&d.gnss) {
        assert_eq!((a.t_ns, a.lat_deg, a.lon_deg, a.alt_m, a.h_acc_m, a.fix), (b.t_ns, b.lat_deg, b.lon_deg, b.alt_m, b.h_acc_m, b.fix));
        assert_eq!(a.vel_ned_mps, b.vel_ned_mps);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Mean of the vehicle-frame IMU over `[t - h, t + h]` (IMU times shifted by `off_ns`).
fn imu_mean(d: &Drive, m: &Matrix3<f64>, off_ns: i64, t: i64, h: i64) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let lo = d.imu.partition_point(|s| s.t_ns + off_ns < t - h);
    let hi = d.imu.partition_point(|s| s.t_ns + off_ns <= t + h);
    if hi <= lo {
        return None;
    }
    let (mut a, mut g) = (Vector3::zeros(), Vector3::zeros());
    for s in &d.imu[lo..hi] {
        a += m * Vector3::from(s.accel_mps2);
        g += m * Vector3::from(s.gyro_radps);
    }
    let n = (hi - lo) as f64;
    Some((a / n, g / n))
}

/// Least squares y ~ c0 x0 + c1 x1 + c2.
fn lsq3(rows: &[([f64; 2], f64)]) -> [f64; 3] {
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (x, y) in rows {
        let r = Vector3::new(x[0], x[1], 1.0);
        ata += r * r.transpose();
        atb += r * *y;
    }
    let c = ata.try_inverse().unwrap() * atb;
    [c.x, c.y, c.z]
}

/// (rms of gyro z - course rate, coefficient of a_y on dv/dt, coefficient of a_x on v r) over moving epochs.
fn motion_checks(d: &Drive, m: &Matrix3<f64>, off_s: f64) -> (f64, f64, f64) {
    let off = (off_s * 1e9) as i64;
    let tr = &d.truth;
    let (mut e2, mut n) = (0.0, 0.0);
    let (mut ry, mut rx) = (Vec::new(), Vec::new());
    for i in 1..tr.len() - 1 {
        let (a, b) = (&tr[i - 1], &tr[i + 1]);
        // the rtk truth's last epoch has no velocity (import_rtk.rs)
        let (Some(va), Some(vb), Some(v)) = (a.vel_ned_mps, b.vel_ned_mps, tr[i].vel_ned_mps) else { continue };
        let sp = v[0].hypot(v[1]);
        if sp < 3.0 {
            continue;
        }
        let dt = (b.t_ns - a.t_ns) as f64 * 1e-9;
        let mut dpsi = vb[1].atan2(vb[0]) - va[1].atan2(va[0]);
        dpsi = (dpsi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        let r = dpsi / dt;
        let dv = (vb[0].hypot(vb[1]) - va[0].hypot(va[1])) / dt;
        let Some((acc, gyr)) = imu_mean(d, m, off, tr[i].t_ns, 125_000_000) else { continue };
        e2 += (gyr.z - r).powi(2);
        n += 1.0;
        ry.push(([dv, sp * r], acc.y));
        rx.push(([dv, sp * r], acc.x));
    }
    ((e2 / n).sqrt(), lsq3(&ry)[0], lsq3(&rx)[1])
}

/// RMS of the horizontal difference between `v` and the difference of the truth positions over epochs
/// `[i + a, i + b]`, over moving epochs (above 2 m/s).
fn vel_vs_position_difference(d: &Drive, v: &dyn Fn(usize) -> Option<[f64; 3]>, a: isize, b: isize) -> f64 {
    let tr = &d.truth;
    let ll = cosim::geo::LocalLevel::new(&cosim::geo::Lla::from_deg(tr[0].lat_deg, tr[0].lon_deg, tr[0].alt_m));
    let ned = |t: &cosim::drive::TruthSample| ll.ned(&cosim::geo::Lla::from_deg(t.lat_deg, t.lon_deg, t.alt_m));
    let (mut e2, mut n) = (0.0, 0.0);
    for i in 2..tr.len() - 2 {
        let Some(v) = v(i) else { continue };
        if v[0].hypot(v[1]) < 2.0 {
            continue;
        }
        let (p, q) = (&tr[(i as isize + a) as usize], &tr[(i as isize + b) as usize]);
        let dv = (ned(q) - ned(p)) / ((q.t_ns - p.t_ns) as f64 * 1e-9);
        e2 += (v[0] - dv.x).powi(2) + (v[1] - dv.y).powi(2);
        n += 1.0;
    }
    (e2 / n).sqrt()
}

/// The solution's velocity is the backward difference of its positions (valid 0.125 s before its stamp);
/// the truth velocity, moved there, is their central difference (import_rtk.rs module doc).
fn velocity_timing(d: &Drive) {
    let gnss = |i: usize| d.gnss[i].vel_ned_mps;
    let (back, central, fwd) =
        (vel_vs_position_difference(d, &gnss, -1, 0), vel_vs_position_difference(d, &gnss, -1, 1), vel_vs_position_difference(d, &gnss, 0, 1));
    assert!(back < 0.05 && central > 0.1 && fwd > 0.15, "reported velocity against the position differences: backward {back}, central {central}, forward {fwd} m/s");
    let truth = |i: usize| d.truth[i].vel_ned_mps;
    let t_central = vel_vs_position_difference(d, &truth, -1, 1);
    assert!(t_central < 0.04 && t_central < 0.3 * central, "truth velocity against the central difference {t_central} m/s (the reported one {central})");
    assert!(d.truth.last().unwrap().vel_ned_mps.is_none(), "the last epoch has no retimed velocity");
}

#[test]
fn rtklibexplorer_import() {
    let Some(src) = shared("rtklibexplorer-drive0708") else { return };
    let d = import_rtk::import(&src).unwrap();
    // sources: 2197 solution epochs; the IMU file's rows minus a partial last line
    assert_eq!(d.gnss.len(), 2197);
    assert_eq!(d.truth.len(), 2197);
    assert_eq!(d.imu.len(), 54_858);
    // first .pos epoch 2025/07/08 19:34:18.499 GPST = Tuesday: TOW 243258.499
    let g = &d.gnss[0];
    assert_eq!(g.t_ns, 243_258_499_000_000);
    assert_eq!((g.lat_deg, g.lon_deg, g.alt_m), (40.0966268, -105.1474483, 1601.474));
    // vn 0.01, ve -0.002, vu 0.009 (fields 16-18)
    assert_eq!(g.vel_ned_mps, Some([0.01, -0.002, -0.009]));
    assert_eq!(g.fix, Some(4));
    assert!((g.h_acc_m.unwrap() - 0.0098995f64.hypot(0.0098995)).abs() < 1e-12);
    assert_eq!(d.truth[0].lat_deg, 40.0966268);
    // first IMU row: 2374,243261.8540,0.1160,0.0310,0.9850,-0.3590,0.9460,0.1680
    let s = &d.imu[0];
    assert_eq!(s.t_ns, 243_261_854_000_000);
    assert!((s.accel_mps2[2] - 0.985 * 9.80665).abs() < 1e-12);
    assert!((s.gyro_radps[1] - 0.946f64.to_radians()).abs() < 1e-12);
    // still at the start: after to_vehicle the IMU reads ~[0, 0, -g]
    let m = d.meta.to_vehicle();
    let t_still = d.imu[0].t_ns + 3_000_000_000;
    let (a, _) = imu_mean(&d, &m, 0, t_still, 2_500_000_000).unwrap();
    assert!(a.x.abs() < 0.15 && a.y.abs() < 0.5 && (a.z + 9.92).abs() < 0.1, "still reads {a}");
    // the residual misalignment and its composition order, checked in motion
    let (rms_z, c_dv, c_vr) = motion_checks(&d, &m, d.meta.imu.time_offset_s);
    assert!(c_dv.abs() < 0.06 && c_vr.abs() < 0.03, "a_y ~ {c_dv} dv/dt, a_x ~ {c_vr} v r");
    let r = |x: [f64; 3]| cosim::geo::c_nb_from_euler(x[0].to_radians(), x[1].to_radians(), x[2].to_radians());
    let other = r([180.0, 0.0, 180.0]) * r([0.0, -6.79, 5.35]);
    let (_, c_dv_other, _) = motion_checks(&d, &other, d.meta.imu.time_offset_s);
    assert!(c_dv_other.abs() > 0.15, "{c_dv_other}");
    // the IMU time offset -0.2 s fits the truth's course rate better than upstream's -0.125 s or -0.275 s
    assert_eq!(d.meta.imu.time_offset_s, -0.2);
    let (rms_125, _, _) = motion_checks(&d, &m, -0.125);
    let (rms_275, _, _) = motion_checks(&d, &m, -0.275);
    assert!(rms_z < rms_125 && rms_z < rms_275, "{rms_z} {rms_125} {rms_275}");
    velocity_timing(&d);
    round_trip(&d, "rtk");
}

#[test]
fn comma2k19_import() {
    let Some(src) = shared("comma2k19-rav4-seg40") else { return };
    let d = import_comma::import(&src).unwrap();
    assert_eq!(d.imu.len(), 6256);
    assert_eq!(d.gnss.len(), 579);
    assert_eq!(d.wheels.len(), 4974);
    assert_eq!(d.truth.len(), 1200);
    assert_eq!(d.mag.len(), 592);
    assert_eq!(d.yaw_rate.len(), 4974);
    // first rows of the sources
    assert_eq!(d.imu[0].t_ns, 46_408_580_034_294);
    assert_eq!(d.imu[0].accel_mps2, [1.074371338, -0.129211426, -9.544967651]);
    assert_eq!(d.wheels[0].wheels_mps, Some([8.016666667, 8.016666667, 7.905555556, 7.958333333]));
    assert_eq!(d.wheels[0].speed_mps, Some(7.974305556));
    // truth row 1 against pymap3d 3.2 (ecef2geodetic, ecef2nedv): the values `cosim/scripts/expected_import_comma.py` prints
    let t = &d.truth[0];
    assert!((t.lat_deg - 37.72100000894997).abs() < 1e-10 && (t.lon_deg + 122.4722990890495).abs() < 1e-10);
    assert!((t.alt_m - 31.639247386071524).abs() < 1e-4);
    let v = t.vel_ned_mps.unwrap();
    assert!((v[0] - 7.935647823088617).abs() < 1e-9 && (v[1] - 0.29440001184750164).abs() < 1e-9);
    assert!((v[2] - 0.11692348120206697).abs() < 1e-9);
    // quaternion convention: the camera's heading follows the velocity course (within 3 deg)
    for t in &d.truth {
        let v = t.vel_ned_mps.unwrap();
        let course = v[1].atan2(v[0]).to_degrees();
        let e = cosim::geo::wrap_deg_180(t.heading_deg.unwrap() - course);
        assert!(e.abs() < 3.0, "heading {} vs course {course}", t.heading_deg.unwrap());
        assert!(t.roll_deg.unwrap().abs() < 6.0 && t.pitch_deg.unwrap().abs() < 8.0);
    }
    // yaw rate decode (first can0 0x24 frame 01FE...: raw 0x1FE = 510 -> 510 * 0.244 - 125 = -0.56 deg/s,
    // flipped to FRD) and sign: it follows the FRD gyro z
    assert!((d.yaw_rate[0].yaw_rate_radps - (125.0 - 510.0 * 0.244f64).to_radians()).abs() < 1e-12);
    // correlation with the gyro z averaged over +-0.25 s (the CAN signal's 0.244 deg/s steps are coarse)
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    let ym = d.yaw_rate.iter().map(|y| y.yaw_rate_radps).sum::<f64>() / d.yaw_rate.len() as f64;
    let gm = d.imu.iter().map(|s| s.gyro_radps[2]).sum::<f64>() / d.imu.len() as f64;
    for y in &d.yaw_rate {
        let lo = d.imu.partition_point(|s| s.t_ns < y.t_ns - 250_000_000);
        let hi = d.imu.partition_point(|s| s.t_ns <= y.t_ns + 250_000_000);
        if hi <= lo {
            continue;
        }
        let g = d.imu[lo..hi].iter().map(|s| s.gyro_radps[2]).sum::<f64>() / (hi - lo) as f64 - gm;
        let yy = y.yaw_rate_radps - ym;
        sxy += g * yy;
        sxx += g * g;
        syy += yy * yy;
    }
    let corr = sxy / (sxx * syy).sqrt();
    eprintln!("yaw rate vs gyro z correlation {corr}");
    assert!(corr > 0.8, "yaw rate does not follow the FRD gyro z: correlation {corr}");
    // wheel speeds read ~0.9 % low against the truth speed
    let (mut sw, mut st) = (0.0, 0.0);
    for w in &d.wheels {
        let k = d.truth.partition_point(|t| t.t_ns < w.t_ns).min(d.truth.len() - 1);
        let v = d.truth[k].vel_ned_mps.unwrap();
        sw += w.speed_mps.unwrap();
        st += v[0].hypot(v[1]);
    }
    let ratio = sw / st;
    assert!((ratio - 0.991).abs() < 0.006, "{ratio}");
    round_trip(&d, "comma");
}

/// The benchmark's windows on the rtklibexplorer drive travel the median distances the note reports for
/// the reference implementation (244, 499 and 659 m for 30, 60 and 90 s): the window selection and the
/// distance in the window agree with the note's own measurement.
#[test]
fn rtklibexplorer_windows_match_the_note() {
    let Some(src) = shared("rtklibexplorer-drive0708") else { return };
    let d = import_rtk::import(&src).unwrap();
    let f = cosim::bench::estimators::by_names("dr-hold").unwrap();
    let stream = cosim::bench::input_stream(&d);
    let (r, tracks) = cosim::bench::run_with_stream(&d, &stream, f[0].as_ref()).unwrap();
    for (l, want) in [(30u32, 244.0), (60, 499.0), (90, 659.0)] {
        let dist: Vec<Option<f64>> =
            tracks.per_window.iter().filter(|(o, _)| o.length_s == l).map(|(_, m)| Some(m.distance_true_m)).collect();
        let med = cosim::bench::Stat::of(dist).median.unwrap();
        eprintln!("L {l}: {} windows, median distance {med:.1} m (note: {want} m)", r.outages[&l.to_string()].windows);
        assert!((med / want - 1.0).abs() < 0.02, "L {l}: median window distance {med} m vs the note's {want} m");
    }
}
