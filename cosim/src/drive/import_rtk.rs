//! Importer of the rtklibexplorer drive (shared/drives/rtklibexplorer-drive0708) into a [`Drive`].
//!
//! - IMU: `imu_1934_gpst.csv` (header `gps_week,gps_tow_s,ax_g,...,gz_dps`): g -> m/s^2 (x 9.80665),
//!   deg/s -> rad/s; a partial last line is skipped (only the last line may be bad). `t_s` = GPS seconds
//!   of the week of the first solution epoch (GPST).
//! - Mounting: upstream's roll/pitch/yaw [180, 0, 180] deg followed by the residual [0, -6.79, 5.35] deg,
//!   each an aerospace ZYX rotation `R(r, p, y) = Rz(y) Ry(p) Rx(r)` taking sensor to vehicle, composed as
//!   `M = R(residual) R(mount)` (v_vehicle = M v_sensor). Checked on the data (tests/import_real.rs): the
//!   still IMU reads ~[0, 0, -g]; in motion the lateral specific force does not correlate with the
//!   along-track acceleration (the other composition order leaves a -0.23 coefficient, no residual -0.13).
//! - GNSS and truth: `gnss_1934_sf.pos` (RTKLIB, GPST, 4 Hz): lat, lon, ellipsoidal height, vn/ve/vu;
//!   `h_acc = sqrt(sdn^2 + sde^2)`, `v_acc = sdu`, Q 1 (fix) -> 4, Q 2 (float) -> 2, Q 4 (DGPS) -> 2,
//!   Q 5 (single) -> 1. The GNSS velocity is the solution's as it is, at its stamp (what a receiver gives).
//! - The solution's velocity is the **backward difference** of its positions: stamped `t_k`, it is
//!   `(p_k - p_(k-1)) / (t_k - t_(k-1))` to 0.035 m/s RMS (the positions' 1e-7 deg = 1.1 cm quantisation
//!   over 0.25 s), against 0.19 m/s for the forward difference and 0.15 m/s for the central one, so it is
//!   the velocity at the middle of the last interval, `t_k - 0.125 s` (tests/import_real.rs). The truth
//!   velocity is therefore moved there and interpolated linearly at the stamps (= the central difference
//!   of the positions); the last epoch has none (the benchmark then differences the positions). Before
//!   2026-12-18 the truth took it at its stamp: every truth velocity lagged the positions by 0.125 s (a
//!   filter right in time read `a x 0.125 s` of velocity error, 0.12 m/s at 1 m/s^2). The truth position
//!   is the solution's (cm class); the heading is the course of the truth velocity where the horizontal
//!   speed exceeds 1 m/s (no side slip assumed), else empty.
//! - `time_offset_s = -0.2`: the IMU stamps lag the GPST of the solution by 0.2 s: the gyro z agrees best
//!   with the course rate of the truth velocity at this shift (RMS 0.0141 rad/s, 0.0155 at -0.125 s and
//!   0.0224 at 0), as do the lateral and along-track specific forces with `v r` and `dv/dt` (best at
//!   -0.25 and -0.225 s). Upstream's -0.125 s matched the course of the RTKLIB velocity at its stamp, which
//!   lags by the 0.125 s above (against it the best shift is -0.075 s): so -0.125 s left the IMU 0.075 s
//!   late, 0.75 m along track at 10 m/s (used until 2026-12-18).

use std::path::Path;

use nalgebra::Matrix3;

use super::{Drive, GnssSample, ImuSample, TruthSample};
use crate::error::{CosimError, Result};
use crate::geo;

const G0: f64 = ecu::sample::STANDARD_GRAVITY_MPS2;
const WEEK_S: i64 = 604_800;
/// Added to the IMU stamps (module doc: the IMU lags the solution's GPST by 0.2 s).
pub const IMU_TIME_OFFSET_S: f64 = -0.2;

fn ned_of_enu(v: &[f64; 3]) -> [f64; 3] {
    [v[1], v[0], -v[2]]
}

/// The truth velocity at each epoch's stamp (module doc): the reported velocity of epoch `k` is valid at
/// the middle of the interval before it, `(t_(k-1) + t_k) / 2` (the first one half the next interval
/// earlier); interpolated linearly between the two validity times around each stamp. None for an epoch
/// after the last validity time (the last one) or across a gap of more than 1 s.
fn retimed_velocities(pos: &[PosEpoch]) -> Vec<Option<[f64; 3]>> {
    let n = pos.len();
    let valid_ns: Vec<i64> = (0..n)
        .map(|k| match (k.checked_sub(1).map(|j| pos[j].gpst_ns), pos.get(1)) {
            (Some(prev), _) => prev + (pos[k].gpst_ns - prev) / 2,
            (None, Some(next)) => pos[0].gpst_ns - (next.gpst_ns - pos[0].gpst_ns) / 2,
            (None, None) => pos[0].gpst_ns,
        })
        .collect();
    pos.iter()
        .map(|p| {
            let j = valid_ns.partition_point(|&v| v <= p.gpst_ns);
            let (Some(&a), Some(&b)) = (j.checked_sub(1).and_then(|i| valid_ns.get(i)), valid_ns.get(j)) else {
                return None;
            };
            if b - a > ecu::time::NS_PER_S {
                return None;
            }
            let w = (p.gpst_ns - a) as f64 / (b - a) as f64;
            let (va, vb) = (ned_of_enu(&pos[j - 1].v_enu), ned_of_enu(&pos[j].v_enu));
            Some([0, 1, 2].map(|i| va[i] + w * (vb[i] - va[i])))
        })
        .collect()
}

/// Days from 1970-01-01 of a proleptic Gregorian date (H. Hinnant's `days_from_civil`).
pub fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// GPS time (ns since 1980-01-06 00:00:00 GPST) of an RTKLIB "yyyy/mm/dd hh:mm:ss.sss" GPST stamp.
pub fn gpst_ns(date: &str, time: &str) -> Option<i64> {
    let mut dp = date.split('/').map(|x| x.parse::<i64>().ok());
    let (y, mo, d) = (dp.next()??, dp.next()??, dp.next()??);
    let mut tp = time.split(':');
    let h: i64 = tp.next()?.parse().ok()?;
    let mi: i64 = tp.next()?.parse().ok()?;
    let s_ns = super::parse_s_to_ns(tp.next()?)?;
    let days = days_from_civil(y, mo, d) - days_from_civil(1980, 1, 6);
    Some((days * 86_400 + h * 3600 + mi * 60) * ecu::time::NS_PER_S + s_ns)
}

/// The mounting rotation of this drive (see the module doc).
pub fn to_vehicle() -> Matrix3<f64> {
    let r = |a: [f64; 3]| geo::c_nb_from_euler(a[0].to_radians(), a[1].to_radians(), a[2].to_radians());
    r([0.0, -6.79, 5.35]) * r([180.0, 0.0, 180.0])
}

/// One parsed solution epoch.
#[derive(Debug, Clone, Copy)]
struct PosEpoch {
    gpst_ns: i64,
    lat: f64,
    lon: f64,
    h: f64,
    q: u8,
    sd: [f64; 3],
    v_enu: [f64; 3],
}

fn read_pos(path: &Path) -> Result<Vec<PosEpoch>> {
    let text = std::fs::read_to_string(path).map_err(|e| CosimError::io(path, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('%') {
            continue;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        let bad = |msg: &str| CosimError::Csv { path: path.into(), line: i as u64 + 1, msg: msg.to_string() };
        if f.len() < 18 {
            return Err(bad("fewer than 18 fields"));
        }
        let num = |k: usize| f[k].parse::<f64>().map_err(|_| bad(&format!("bad number in field {}", k + 1)));
        out.push(PosEpoch {
            gpst_ns: gpst_ns(f[0], f[1]).ok_or_else(|| bad("bad GPST date/time"))?,
            lat: num(2)?,
            lon: num(3)?,
            h: num(4)?,
            q: num(5)? as u8,
            sd: [num(7)?, num(8)?, num(9)?],
            v_enu: [num(16)?, num(15)?, num(17)?],
        });
    }
    Ok(out)
}

fn fix_of_q(q: u8) -> u8 {
    match q {
        1 => 4,
        2 | 4 => 2,
        5 => 1,
        _ => 0,
    }
}

/// Imports the drive from its folder `src`.
pub fn import(src: &Path) -> Result<Drive> {
    let pos = read_pos(&src.join("gnss_1934_sf.pos"))?;
    let first = pos.first().ok_or_else(|| CosimError::Invalid("gnss_1934_sf.pos has no epoch".into()))?;
    let week0 = first.gpst_ns.div_euclid(WEEK_S * ecu::time::NS_PER_S);
    let base_ns = week0 * WEEK_S * ecu::time::NS_PER_S;
    let mut d = Drive::empty("rtklibexplorer-drive0708");
    let truth_vel = retimed_velocities(&pos);
    for (p, tv) in pos.iter().zip(truth_vel) {
        let t_ns = p.gpst_ns - base_ns;
        let vel_ned = ned_of_enu(&p.v_enu);
        d.gnss.push(GnssSample {
            t_ns,
            lat_deg: p.lat,
            lon_deg: p.lon,
            alt_m: p.h,
            vel_ned_mps: Some(vel_ned),
            h_acc_m: Some(p.sd[0].hypot(p.sd[1])),
            v_acc_m: Some(p.sd[2]),
            fix: Some(fix_of_q(p.q)),
        });
        d.truth.push(TruthSample {
            t_ns,
            lat_deg: p.lat,
            lon_deg: p.lon,
            alt_m: p.h,
            vel_ned_mps: tv,
            roll_deg: None,
            pitch_deg: None,
            heading_deg: tv
                .filter(|v| v[0].hypot(v[1]) > 1.0)
                .map(|v| geo::wrap_deg_360(v[1].atan2(v[0]).to_degrees())),
        });
    }
    // IMU
    let ipath = src.join("imu_1934_gpst.csv");
    let text = std::fs::read_to_string(&ipath).map_err(|e| CosimError::io(&ipath, e))?;
    let lines: Vec<&str> = text.lines().collect();
    for (i, line) in lines.iter().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let vals: Option<Vec<f64>> =
            if f.len() == 8 { f.iter().map(|x| x.parse::<f64>().ok()).collect() } else { None };
        let tow = f.get(1).and_then(|x| super::parse_s_to_ns(x));
        let (Some(v), Some(tow_ns)) = (vals, tow) else {
            if i + 1 == lines.len() {
                break; // the partial last line upstream warns about
            }
            return Err(CosimError::Csv { path: ipath, line: i as u64 + 1, msg: "malformed IMU row".into() });
        };
        let week = v[0] as i64;
        d.imu.push(ImuSample {
            t_ns: (week - week0) * WEEK_S * ecu::time::NS_PER_S + tow_ns,
            accel_mps2: [v[2] * G0, v[3] * G0, v[4] * G0],
            gyro_radps: [v[5].to_radians(), v[6].to_radians(), v[7].to_radians()],
        });
    }
    d.meta.set_to_vehicle(&to_vehicle());
    d.meta.imu.time_offset_s = IMU_TIME_OFFSET_S;
    d.meta.imu.accel_noise_psd = Some(70e-6 * G0);
    d.meta.imu.gyro_noise_psd = Some(0.0038f64.to_radians());
    d.meta.gnss.lever_arm_m = [0.0, 0.0, -0.65];
    d.meta.notes.text = format!(
        "Imported from rtklibexplorer/GNSS_IMU data/drive_0708 (BSD-3-Clause). t_s = GPST seconds of GPS week \
         {week0}. IMU: imu_1934_gpst.csv (g, deg/s converted), to_vehicle = R(0,-6.79,5.35) R(180,0,180) \
         (aerospace ZYX, deg), IMU stamps lag 0.2 s. GNSS and truth: gnss_1934_sf.pos (RTKLIB RTK \
         solution, 4 Hz); the solution's velocity is the backward difference of its positions, so the truth \
         velocity is it moved 0.125 s back (the central difference); truth heading = its course above 1 m/s. \
         No wheel speed, no magnetometer."
    );
    Ok(d)
}
