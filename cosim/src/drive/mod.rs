//! In-memory drives: timestamped sensor samples and the truth, as read from or written to the generic CSV
//! drive format (docs/contracts/drive-format.md), produced by the simulator or by the importers.
//!
//! Timestamps are integer nanoseconds on the drive's one clock (`t_ns`); the CSV edge writes them as
//! seconds with exactly nine decimals, so a write/read round trip is lossless.

pub mod csv_io;
pub mod dbc_ref;
pub mod frames;
pub mod import_comma;
pub mod import_rtk;
pub mod navd_path;
pub mod recorded;

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// One IMU sample in the SENSOR frame: specific force (m/s^2) and angular rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    pub t_ns: i64,
    pub accel_mps2: [f64; 3],
    pub gyro_radps: [f64; 3],
}

/// One GNSS epoch. `vel_ned_mps` is NED (the CSV stores vn, ve, vu: the sign of the vertical flips at the
/// edge); accuracies are 1-sigma in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssSample {
    pub t_ns: i64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_m: f64,
    pub vel_ned_mps: Option<[f64; 3]>,
    pub h_acc_m: Option<f64>,
    pub v_acc_m: Option<f64>,
    /// The CSV `fix` code (docs/contracts/drive-format.md: 0 none, 1 single, 2 differential or float, 4
    /// RTK fixed; read by [`csv_fix`]).
    pub fix: Option<u8>,
}

/// Direction of travel of a wheel sample, from the car's gear or direction signal (wheels.csv `direction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WheelDirection {
    /// 1: the speeds are magnitudes, driving forward.
    Forward,
    /// -1: the speeds are magnitudes, reversing.
    Reverse,
    /// 0 or empty: no signal (a signed source, or magnitudes of unknown sign).
    #[default]
    Unknown,
}

/// Wheel speeds (m/s): the four wheels FL, FR, RL, RR and/or one vehicle speed; magnitudes where
/// `direction` is Forward or Reverse, else as the source gives them (signed or magnitudes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSample {
    pub t_ns: i64,
    pub wheels_mps: Option<[f64; 4]>,
    pub speed_mps: Option<f64>,
    pub direction: WheelDirection,
}

/// Yaw rate of the vehicle (rad/s), positive clockwise seen from above (FRD z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawRateSample {
    pub t_ns: i64,
    pub yaw_rate_radps: f64,
}

/// Magnetic field (uT) in the sensor frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagSample {
    pub t_ns: i64,
    pub mag_ut: [f64; 3],
}

/// One truth epoch: position, and optionally NED velocity and attitude (degrees, heading clockwise from
/// true north in [0, 360)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthSample {
    pub t_ns: i64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_m: f64,
    pub vel_ned_mps: Option<[f64; 3]>,
    pub roll_deg: Option<f64>,
    pub pitch_deg: Option<f64>,
    pub heading_deg: Option<f64>,
}

/// `drive.toml`: the drive's metadata, exactly the keys of the generic CSV drive note.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveToml {
    pub name: String,
    pub imu: ImuMeta,
    #[serde(default)]
    pub gnss: GnssMeta,
    #[serde(default)]
    pub notes: NotesMeta,
}

/// `[imu]`, `[gnss]` and `[notes]` of drive.toml: one definition with the recorded drive's and hil's.
pub use ::frames::drive_toml::{GnssMeta, ImuMeta, NotesMeta};

impl DriveToml {
    /// A default header with an identity mounting.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            imu: ImuMeta {
                to_vehicle: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                time_offset_s: 0.0,
                accel_noise_psd: None,
                gyro_noise_psd: None,
            },
            gnss: GnssMeta::default(),
            notes: NotesMeta::default(),
        }
    }
    /// The mounting rotation as a matrix (v_vehicle = M v_sensor).
    pub fn to_vehicle(&self) -> Matrix3<f64> {
        let r = &self.imu.to_vehicle;
        Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2])
    }
    /// Sets the mounting rotation from a matrix.
    pub fn set_to_vehicle(&mut self, m: &Matrix3<f64>) {
        for i in 0..3 {
            for j in 0..3 {
                self.imu.to_vehicle[i][j] = m[(i, j)];
            }
        }
    }
}

/// A whole drive in memory. Every sample list is sorted by time.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    pub meta: DriveToml,
    pub imu: Vec<ImuSample>,
    pub gnss: Vec<GnssSample>,
    pub wheels: Vec<WheelSample>,
    pub yaw_rate: Vec<YawRateSample>,
    pub mag: Vec<MagSample>,
    pub truth: Vec<TruthSample>,
}

impl Drive {
    /// An empty drive with default metadata.
    pub fn empty(name: &str) -> Self {
        Self {
            meta: DriveToml::new(name),
            imu: Vec::new(),
            gnss: Vec::new(),
            wheels: Vec::new(),
            yaw_rate: Vec::new(),
            mag: Vec::new(),
            truth: Vec::new(),
        }
    }
    /// Sorts every sample list by time (stable: samples with equal times keep their order).
    pub fn sort_by_time(&mut self) {
        self.imu.sort_by_key(|s| s.t_ns);
        self.gnss.sort_by_key(|s| s.t_ns);
        self.wheels.sort_by_key(|s| s.t_ns);
        self.yaw_rate.sort_by_key(|s| s.t_ns);
        self.mag.sort_by_key(|s| s.t_ns);
        self.truth.sort_by_key(|s| s.t_ns);
    }
    /// Duration of the truth (s), 0 without truth.
    pub fn truth_duration_s(&self) -> f64 {
        match (self.truth.first(), self.truth.last()) {
            (Some(a), Some(b)) => ecu::time::ns_to_s(b.t_ns - a.t_ns),
            _ => 0.0,
        }
    }
}

/// The generic CSV drive's `fix` code as the core's fix type. The CSV contract (docs/contracts/drive-format.md,
/// written by the converters of other people) has 0 none, 1 single, 2 differential or float, 4 RTK
/// fixed; these are the frames layer's one table ([`frames::gnss_fix`], the GGA quality numbering) where
/// they overlap, so the table reads them, with one difference the contract decides: its 2 also covers an
/// RTK float fix, which the table reads as DGNSS (the converter did not say which). Codes outside the
/// contract read as the table says: 3 PPS (a 3-D fix), 5 RTK float; 6 and up (estimated, manual,
/// simulation, unknown) are no measurement: no fix. An empty column (fix unknown) is a 3-D fix.
pub fn csv_fix(code: Option<u8>) -> ecu::GnssFix {
    match code {
        None => ecu::GnssFix::Fix3d,
        Some(c) => ::frames::gnss_fix::fix_from_code(i64::from(c)).unwrap_or(ecu::GnssFix::None),
    }
}

/// The core's fix type as the generic CSV drive's `fix` code: the frames table's code, except RTK float,
/// which the CSV contract writes as 2 (differential or float); a 2-D fix is 1 (single).
pub fn csv_fix_code(f: ecu::GnssFix) -> u8 {
    match f {
        ecu::GnssFix::RtkFloat => 2,
        other => ::frames::gnss_fix::fix_code(other),
    }
}

/// Integer nanoseconds -> the exact decimal seconds text with nine decimals (lossless at the CSV edge).
pub fn ns_to_s_text(t_ns: i64) -> String {
    let sign = if t_ns < 0 { "-" } else { "" };
    let (a, per_s) = (t_ns.unsigned_abs(), ecu::time::NS_PER_S.unsigned_abs());
    format!("{sign}{}.{:09}", a / per_s, a % per_s)
}

/// Parses decimal seconds text exactly into ns (no f64 rounding for up to nine decimals).
pub fn parse_s_to_ns(text: &str) -> Option<i64> {
    let t = text.trim();
    let (neg, t) = match t.strip_prefix('-') {
        Some(r) => (true, r),
        None => (false, t.strip_prefix('+').unwrap_or(t)),
    };
    if t.contains(['e', 'E']) {
        let v: f64 = t.parse().ok()?;
        let ns = ecu::time::s_to_ns(v);
        return Some(if neg { -ns } else { ns });
    }
    let (int, frac) = t.split_once('.').unwrap_or((t, ""));
    if int.is_empty() && frac.is_empty() {
        return None;
    }
    let i: i64 = if int.is_empty() { 0 } else { int.parse().ok()? };
    let mut ns_frac: i64 = 0;
    let digits: Vec<u8> = frac.bytes().collect();
    if !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    for k in 0..9 {
        ns_frac = ns_frac * 10 + digits.get(k).map_or(0, |d| i64::from(d - b'0'));
    }
    // round half up on the 10th digit
    if digits.get(9).is_some_and(|d| *d >= b'5') {
        ns_frac += 1;
    }
    let ns = i.checked_mul(ecu::time::NS_PER_S)?.checked_add(ns_frac)?;
    Some(if neg { -ns } else { ns })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn time_text_round_trip(t in -1_000_000_000_000_000i64..1_000_000_000_000_000i64) {
            prop_assert_eq!(parse_s_to_ns(&ns_to_s_text(t)), Some(t));
        }
    }

    #[test]
    fn time_parse_forms() {
        assert_eq!(parse_s_to_ns("46408.589502843"), Some(46_408_589_502_843));
        assert_eq!(parse_s_to_ns("243261.8540"), Some(243_261_854_000_000));
        assert_eq!(parse_s_to_ns(" 1 "), Some(1_000_000_000));
        assert_eq!(parse_s_to_ns("1e-3"), Some(1_000_000));
        assert_eq!(parse_s_to_ns("x"), None);
        assert_eq!(parse_s_to_ns(""), None);
    }
}
