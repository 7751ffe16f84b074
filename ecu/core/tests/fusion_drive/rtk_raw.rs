//! Reader of the raw rtklibexplorer drive files in `../shared/drives/rtklibexplorer-drive0708` (so the
//! ecu tests can replay a real drive without `cosim import`), with the same conventions as cosim's
//! importer (`cosim/src/drive/import_rtk.rs`, checked there on the data):
//! - IMU `imu_1934_gpst.csv` (`gps_week,gps_tow_s,ax_g,ay_g,az_g,gx_dps,gy_dps,gz_dps`): g x 9.80665,
//!   deg/s -> rad/s, time = GPS seconds of the week; sensor -> vehicle `M = R(0, -6.79, 5.35) R(180, 0, 180)`
//!   (aerospace ZYX, deg), stamps shifted by -0.2 s (the importer's `IMU_TIME_OFFSET_S`, checked there);
//! - GNSS and truth `gnss_1934_sf.pos` (RTKLIB, `% GPST` header, 4 Hz): lat, lon, height, Q, sdn, sde,
//!   vn, ve, vu; `h_acc = sqrt(sdn^2 + sde^2)`, Q 1 (fix) -> 4, Q 2/4 -> 2, Q 5 -> 1; antenna lever arm
//!   [0, 0, -0.65] m.
//!
//! Only the rows up to `until_tow_s` are read (the golden uses the first minutes).
#![allow(dead_code)]

use super::{Drive, DriveRows, Row, Rows, assemble};
use nalgebra::{Matrix3, Rotation3};
use std::collections::HashMap;
use std::path::Path;

const G0: f64 = ecu::sample::STANDARD_GRAVITY_MPS2;

fn row(pairs: &[(&str, f64)]) -> Row {
    pairs.iter().map(|(k, v)| (k.to_string(), Some(*v))).collect::<HashMap<_, _>>()
}

fn tow_ns(s: f64) -> i64 {
    (s * 1e9).round() as i64
}

/// Days from 1970-01-01 of a Gregorian date (H. Hinnant's `days_from_civil`).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * ((m + 9) % 12) + 2) / 5 + d - 1;
    era * 146_097 + yoe * 365 + yoe / 4 - yoe / 100 + doy - 719_468
}

/// GPS seconds of the week of an RTKLIB "yyyy/mm/dd hh:mm:ss.sss" GPST stamp.
fn gpst_tow_s(date: &str, time: &str) -> Option<f64> {
    let d: Vec<i64> = date.split('/').map(|x| x.parse().ok()).collect::<Option<_>>()?;
    let t: Vec<f64> = time.split(':').map(|x| x.parse().ok()).collect::<Option<_>>()?;
    let days = days_from_civil(d[0], d[1], d[2]) - days_from_civil(1980, 1, 6);
    Some((days.rem_euclid(7) * 86_400) as f64 + t[0] * 3600.0 + t[1] * 60.0 + t[2])
}

/// The drive's sensor-to-vehicle rotation.
pub fn to_vehicle() -> Matrix3<f64> {
    let r = |a: [f64; 3]| Rotation3::from_euler_angles(a[0].to_radians(), a[1].to_radians(), a[2].to_radians()).into_inner();
    r([0.0, -6.79, 5.35]) * r([180.0, 0.0, 180.0])
}

/// Reads the raw drive up to `until_tow_s` (GPS seconds of the week).
pub fn load(dir: &Path, until_tow_s: f64) -> Drive {
    let mut imu: Rows = Vec::new();
    let text = std::fs::read_to_string(dir.join("imu_1934_gpst.csv")).unwrap();
    for l in text.lines().skip(1) {
        let v: Vec<f64> = match l.split(',').map(|x| x.trim().parse::<f64>().ok()).collect::<Option<Vec<_>>>() {
            Some(v) if v.len() == 8 => v,
            _ => continue, // a partial last line
        };
        if v[1] > until_tow_s {
            break;
        }
        let r = row(&[
            ("ax", v[2] * G0),
            ("ay", v[3] * G0),
            ("az", v[4] * G0),
            ("gx", v[5].to_radians()),
            ("gy", v[6].to_radians()),
            ("gz", v[7].to_radians()),
        ]);
        imu.push((tow_ns(v[1]), r));
    }
    let mut gnss: Rows = Vec::new();
    let text = std::fs::read_to_string(dir.join("gnss_1934_sf.pos")).unwrap();
    for l in text.lines().filter(|l| !l.starts_with('%')) {
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() < 18 {
            continue;
        }
        let Some(tow) = gpst_tow_s(f[0], f[1]) else { continue };
        if tow > until_tow_s {
            break;
        }
        let n = |k: usize| f[k].parse::<f64>().unwrap();
        let fix = match n(5) as i64 {
            1 => 4.0,
            2 | 4 => 2.0,
            _ => 1.0,
        };
        let r = row(&[
            ("lat_deg", n(2)),
            ("lon_deg", n(3)),
            ("alt_m", n(4)),
            ("h_acc_m", n(7).hypot(n(8))),
            ("fix", fix),
            ("vn_mps", n(15)),
            ("ve_mps", n(16)),
            ("vu_mps", n(17)),
        ]);
        gnss.push((tow_ns(tow), r));
    }
    let truth = gnss.clone();
    let rows = DriveRows { imu, gnss, wheels: None, yaw_rate: None, mag: None, truth };
    assemble("rtklibexplorer-drive0708".into(), &to_vehicle(), -200_000_000, [0.0, 0.0, -0.65], rows)
}
