//! Importer of the comma2k19 segment (shared/drives/comma2k19-rav4-seg40) into a [`Drive`].
//!
//! All times are the device boot clock `t_boot_s`, kept as `t_s`.
//! - IMU: `imu_accel.csv` + `imu_gyro.csv` (FRD already, the phone's gyro bias removed), joined on equal
//!   timestamps; `to_vehicle` = identity. With [`GyroFile::Uncalibrated`] (`cosim import --comma-gyro
//!   uncal`) the rates come from `imu_gyro_uncal.csv` instead: the raw gyro with its turn-on biases.
//! - GNSS: `gnss_ublox_fix.csv` (10 Hz; the benchmark keeps 1 Hz): lat, lon, alt; velocity from speed and
//!   bearing: `vn = s cos(b)`, `ve = s sin(b)`, vertical unknown (vu empty); no accuracy, fix unknown.
//! - Wheels: `can_wheel_speed.csv` (upstream's decode, m/s) joined with `can_speed.csv` (speed_mps).
//! - Yaw rate: KINEMATICS (0x24) YAW_RATE of the powertrain bus `can0` in `vehicle_can.log`, decoded here
//!   by its toyota_2017.dbc definition `1|10@0+ (0.244,-125) deg/s` (Motorola: raw = (b0 & 3) << 8 | b1);
//!   Toyota's yaw rate is positive to the LEFT, so `yaw_rate_radps = -value` (FRD z, clockwise positive).
//! - Magnetometer: `imu_mag.csv` (uT, phone frame) as is.
//! - Truth: `gt_pose_ecef.csv`: ECEF position -> lat/lon/h, ECEF velocity -> NED with `C_ne`, attitude from
//!   the Hamilton quaternion q with `v_ecef = R(q) v_cam` (camera axes forward, right, down), checked on the
//!   data: R(q)'s forward axis is within 1 deg of the velocity course, its down axis within 2 deg of the
//!   local down, whereas R(q)^T's forward is 12 deg off and its down 46 deg off. `C_n,cam = C_ne R(q)`.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::{Drive, GnssSample, ImuSample, MagSample, TruthSample, WheelDirection, WheelSample, YawRateSample, parse_s_to_ns};
use crate::error::{CosimError, Result};
use crate::geo;

/// Reads a numeric CSV with a header: (t_ns of column 0, the other columns by name).
fn read_num(path: &Path, cols: &[&str]) -> Result<Vec<(i64, Vec<f64>)>> {
    let text = std::fs::read_to_string(path).map_err(|e| CosimError::io(path, e))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').map(str::trim).collect();
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| {
            header.iter().position(|h| h == c).ok_or_else(|| CosimError::Csv {
                path: path.into(),
                line: 1,
                msg: format!("missing column `{c}`"),
            })
        })
        .collect::<Result<_>>()?;
    let mut out = Vec::new();
    for (i, l) in lines.enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        let bad = || CosimError::Csv { path: path.into(), line: i as u64 + 2, msg: "malformed row".into() };
        let t = f.first().and_then(|x| parse_s_to_ns(x)).ok_or_else(bad)?;
        let v: Vec<f64> = idx
            .iter()
            .map(|&k| f.get(k).and_then(|x| x.parse::<f64>().ok()).ok_or_else(bad))
            .collect::<Result<_>>()?;
        out.push((t, v));
    }
    Ok(out)
}

/// Decodes KINEMATICS.YAW_RATE (deg/s, Toyota sign: left positive) from one candump `-L` line of `can0`.
pub fn decode_yaw_rate_line(line: &str) -> Option<(i64, f64)> {
    let mut it = line.split_whitespace();
    let t = it.next()?.strip_prefix('(')?.strip_suffix(')')?;
    let bus = it.next()?;
    let (id, data) = it.next()?.split_once('#')?;
    if bus != "can0" || u32::from_str_radix(id, 16).ok()? != 0x24 {
        return None;
    }
    let byte = |k: usize| data.get(2 * k..2 * k + 2).and_then(|h| u8::from_str_radix(h, 16).ok()).unwrap_or(0);
    let raw = (u32::from(byte(0) & 0x03) << 8) | u32::from(byte(1));
    Some((parse_s_to_ns(t)?, f64::from(raw) * 0.244 - 125.0))
}

/// Which of the phone's gyro files the IMU takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GyroFile {
    /// `imu_gyro.csv`: the phone's bias-corrected gyro (the default).
    #[default]
    Calibrated,
    /// `imu_gyro_uncal.csv`: the raw gyro with its turn-on biases (about 0.6 / 2.0 / 3.9 deg/s on x / y /
    /// z on this segment), the sensor as a filter without the phone's calibration sees it.
    Uncalibrated,
}

impl GyroFile {
    fn file_name(self) -> &'static str {
        match self {
            GyroFile::Calibrated => "imu_gyro.csv",
            GyroFile::Uncalibrated => "imu_gyro_uncal.csv",
        }
    }
}

/// Imports the segment from its folder `src` with the calibrated gyro.
pub fn import(src: &Path) -> Result<Drive> {
    import_with(src, GyroFile::Calibrated)
}

/// Imports the segment from its folder `src`, the IMU rates from `gyro`'s file (same columns and time
/// stamps in both files).
pub fn import_with(src: &Path, gyro: GyroFile) -> Result<Drive> {
    let mut d = Drive::empty("comma2k19-rav4-seg40");
    let acc = read_num(&src.join("imu_accel.csv"), &["ax_fwd_mps2", "ay_right_mps2", "az_down_mps2"])?;
    let gyr = read_num(&src.join(gyro.file_name()), &["gx_radps", "gy_radps", "gz_radps"])?;
    let gmap: HashMap<i64, &Vec<f64>> = gyr.iter().map(|(t, v)| (*t, v)).collect();
    for (t, a) in &acc {
        if let Some(g) = gmap.get(t) {
            d.imu.push(ImuSample { t_ns: *t, accel_mps2: [a[0], a[1], a[2]], gyro_radps: [g[0], g[1], g[2]] });
        }
    }
    for (t, v) in read_num(&src.join("gnss_ublox_fix.csv"), &["lat_deg", "lon_deg", "alt_m", "speed_mps", "bearing_deg"])? {
        let b = v[4].to_radians();
        d.gnss.push(GnssSample {
            t_ns: t,
            lat_deg: v[0],
            lon_deg: v[1],
            alt_m: v[2],
            vel_ned_mps: Some([v[3] * b.cos(), v[3] * b.sin(), 0.0]),
            h_acc_m: None,
            v_acc_m: None,
            fix: None,
        });
    }
    let ws = read_num(&src.join("can_wheel_speed.csv"), &["fl_mps", "fr_mps", "rl_mps", "rr_mps"])?;
    let sp: HashMap<i64, f64> = read_num(&src.join("can_speed.csv"), &["speed_mps"])?.into_iter().map(|(t, v)| (t, v[0])).collect();
    for (t, w) in ws {
        d.wheels.push(WheelSample { t_ns: t, wheels_mps: Some([w[0], w[1], w[2], w[3]]), speed_mps: sp.get(&t).copied(), direction: WheelDirection::Unknown });
    }
    let log = src.join("vehicle_can.log");
    let text = std::fs::read_to_string(&log).map_err(|e| CosimError::io(&log, e))?;
    d.yaw_rate = text
        .lines()
        .filter_map(decode_yaw_rate_line)
        .map(|(t, deg)| YawRateSample { t_ns: t, yaw_rate_radps: -deg.to_radians() })
        .collect();
    d.yaw_rate.sort_by_key(|s| s.t_ns);
    d.mag = read_num(&src.join("imu_mag.csv"), &["mx", "my", "mz"])?
        .into_iter()
        .map(|(t, v)| MagSample { t_ns: t, mag_ut: [v[0], v[1], v[2]] })
        .collect();
    let gt = read_num(
        &src.join("gt_pose_ecef.csv"),
        &["x_ecef_m", "y_ecef_m", "z_ecef_m", "vx_ecef_mps", "vy_ecef_mps", "vz_ecef_mps", "qw", "qx", "qy", "qz"],
    )?;
    for (t, v) in gt {
        let p = geo::ecef_to_lla(&Vector3::new(v[0], v[1], v[2]));
        let c_ne = geo::c_ne(p.lat_rad, p.lon_rad);
        let vel = c_ne * Vector3::new(v[3], v[4], v[5]);
        let q = UnitQuaternion::from_quaternion(Quaternion::new(v[6], v[7], v[8], v[9]));
        let c_n_cam = c_ne * q.to_rotation_matrix().into_inner();
        let (roll, pitch, yaw) = geo::euler_from_c_nb(&c_n_cam);
        d.truth.push(TruthSample {
            t_ns: t,
            lat_deg: p.lat_rad.to_degrees(),
            lon_deg: p.lon_rad.to_degrees(),
            alt_m: p.alt_m,
            vel_ned_mps: Some([vel.x, vel.y, vel.z]),
            roll_deg: Some(roll.to_degrees()),
            pitch_deg: Some(pitch.to_degrees()),
            heading_deg: Some(geo::wrap_deg_360(yaw.to_degrees())),
        });
    }
    d.meta.notes.text = "Imported from commaai/comma2k19 Example_1 segment 40 of 2018-08-02--08-34-47 (MIT). t_s = \
        device boot clock. IMU FRD (phone; gyro bias removed by the phone unless imported from imu_gyro_uncal.csv). GNSS: u-blox 10 Hz, velocity from \
        speed and bearing. Wheels: upstream decode of WHEEL_SPEEDS/SPEED (reads ~0.9 % low). Yaw rate: \
        KINEMATICS.YAW_RATE of can0 decoded by toyota_2017.dbc, sign flipped to FRD. Mag: phone frame, uT. \
        Truth: gt_pose_ecef (camera frame attitude; decimetre-to-metre class)."
        .to_string();
    Ok(d)
}

/// What a recorded drive of the segment takes from the source besides the imported [`Drive`].
#[derive(Debug, Clone)]
pub struct VehicleSource {
    /// The car's own frames of the powertrain bus `can0` in `vehicle_can.log`, as recorded (the logger's
    /// other channels are left out).
    pub frames: Vec<(i64, dbc::Frame)>,
    /// Each u-blox fix's GPS time (`utc_ms` + 18 leap seconds), s since the GPS epoch, in import order.
    pub gnss_gps_time_s: Vec<f64>,
    /// Median of GPS time minus the boot clock over the fixes (None without fixes).
    pub gps_time_offset_s: Option<f64>,
}

/// Reads [`VehicleSource`] from the segment folder `src`.
pub fn vehicle_source(src: &Path) -> Result<VehicleSource> {
    let log = src.join("vehicle_can.log");
    let f = std::fs::File::open(&log).map_err(|e| CosimError::io(&log, e))?;
    let mut rdr = dbc::candump::Reader::new(std::io::BufReader::new(f), &log);
    let mut frames = Vec::new();
    while let Some(rec) = rdr.next_record() {
        let rec = rec.map_err(|e| CosimError::Invalid(format!("{}: {e}", log.display())))?;
        if rec.iface == "can0" {
            frames.push((rec.t_ns, rec.frame));
        }
    }
    frames.sort_by_key(|(t, _)| *t);
    const GPS_EPOCH_UNIX_S: f64 = 315_964_800.0;
    const LEAP_S: f64 = 18.0;
    let fixes = read_num(&src.join("gnss_ublox_fix.csv"), &["utc_ms"])?;
    let gps: Vec<f64> = fixes.iter().map(|(_, v)| v[0] * 1e-3 - GPS_EPOCH_UNIX_S + LEAP_S).collect();
    let mut off: Vec<f64> = fixes.iter().zip(&gps).map(|((t, _), g)| g - ecu::time::ns_to_s(*t)).collect();
    off.sort_by(f64::total_cmp);
    Ok(VehicleSource { frames, gnss_gps_time_s: gps, gps_time_offset_s: off.get(off.len() / 2).copied() })
}
