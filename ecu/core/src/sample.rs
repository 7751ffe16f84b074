//! Typed, timestamped sensor samples: what the codecs/adapters feed the core.
//!
//! Frames and units follow `docs/contracts/conventions.md`: vehicle frame FRD (x forward, y right, z down),
//! navigation frame NED, SI units, timestamps as integer nanoseconds (`t_ns`) on the recording's clock.
//! IMU samples are *after* the mounting rotation (`to_vehicle`), i.e. already in the vehicle FRD frame.

use serde::{Deserialize, Serialize};

/// Standard gravity g0, m/s^2 (the CGPM's conventional value, exact by definition): the unit of
/// accelerometers that report in g, and the magnitude a still, level IMU reads nominally. The filters'
/// own gravity is the WGS-84 normal gravity at the position (`fusion::earth::gravity_mps2`), not this.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// IMU sample in the vehicle frame: specific force (a still, level IMU reads `[0, 0, -9.81]`) and
/// angular rate (positive right-handed about FRD axes; `z` positive = turning right, seen from above).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuSample {
    /// Timestamp, ns.
    pub t_ns: i64,
    /// Specific force in FRD, m/s^2.
    pub accel_frd_mps2: [f64; 3],
    /// Angular rate in FRD, rad/s.
    pub gyro_frd_radps: [f64; 3],
}

/// Direction of travel along the vehicle x axis (FRD forward), from the car's gear or direction signal.
///
/// Many cars put wheel speeds on CAN as magnitudes and the direction in a separate gear or direction
/// signal; the direction turns a magnitude into the signed along-track speed the odometer compares with
/// the state (`v_x < 0` when reversing).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Direction {
    /// Driving forward: the speeds are magnitudes, the signed speed is `+|v|`.
    Forward,
    /// Reversing: the speeds are magnitudes, the signed speed is `-|v|`.
    Reverse,
    /// No direction signal: a negative speed is a signed source reversing; a speed >= 0 is forward or a
    /// magnitude, and the filter infers the direction (docs/fusion.md, "Reversing").
    #[default]
    Unknown,
}

impl Direction {
    /// `+1` forward, `-1` reverse, `None` unknown.
    pub fn sign(self) -> Option<f64> {
        match self {
            Direction::Forward => Some(1.0),
            Direction::Reverse => Some(-1.0),
            Direction::Unknown => None,
        }
    }

    /// The signed along-track value of a speed reading `v`: a negative `v` is a signed source's reading
    /// and kept as it is whatever the gear (a car rolling back in D on a hill start reads `v < 0`); a
    /// `v >= 0` is `+v` forward, `-v` reverse, `v` when the direction is unknown.
    pub fn signed(self, v: f64) -> f64 {
        if v < 0.0 {
            return v;
        }
        self.sign().map_or(v, |s| s * v)
    }
}

/// Wheel speeds, m/s: magnitudes with `direction` Forward or Reverse; with `direction` Unknown either
/// signed (negative = reversing) or magnitudes of unknown sign.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelSpeedSample {
    /// Timestamp, ns.
    pub t_ns: i64,
    /// Front-left, front-right, rear-left, rear-right wheel speed, m/s.
    pub wheels_mps: [f64; 4],
    /// Direction of travel from the gear or direction signal (Unknown when the car has none).
    #[serde(default)]
    pub direction: Direction,
}

/// Vehicle speed as reported by the vehicle (e.g. CAN), m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpeedSample {
    /// Timestamp, ns.
    pub t_ns: i64,
    /// Speed, m/s: a magnitude with `direction` Forward or Reverse, else signed or a magnitude.
    pub speed_mps: f64,
    /// Direction of travel from the gear or direction signal (Unknown when the car has none).
    #[serde(default)]
    pub direction: Direction,
}

/// GNSS fix type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GnssFix {
    /// No fix: the position is not usable (treated as an outage, counted as [`crate::Rejection::NoFix`]).
    #[default]
    None,
    /// 2-D fix.
    Fix2d,
    /// 3-D fix.
    Fix3d,
    /// Differential (SBAS/DGNSS).
    Dgnss,
    /// RTK float.
    RtkFloat,
    /// RTK fixed.
    RtkFixed,
}

/// GNSS position (WGS-84 geodetic, radians and ellipsoidal height) with optional NED velocity and quality.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnssSample {
    /// Timestamp (time of validity), ns.
    pub t_ns: i64,
    /// Geodetic latitude, rad.
    pub lat_rad: f64,
    /// Longitude, rad.
    pub lon_rad: f64,
    /// Ellipsoidal height, m.
    pub alt_m: f64,
    /// Velocity in NED, m/s, when the receiver reports it (Doppler). When absent, estimators that need a
    /// velocity derive it from consecutive positions.
    pub vel_ned_mps: Option<[f64; 3]>,
    /// Fix type.
    pub fix: GnssFix,
    /// Number of satellites used, if known.
    pub num_sats: Option<u8>,
    /// Horizontal dilution of precision, if known.
    pub hdop: Option<f64>,
    /// Horizontal position accuracy (1 sigma), m, if known.
    pub h_acc_m: Option<f64>,
    /// Speed accuracy (1 sigma), m/s, if known.
    pub speed_acc_mps: Option<f64>,
}

impl GnssSample {
    /// A 3-D fix with position only (convenience for tests and simulators).
    pub fn position(t_ns: i64, lat_rad: f64, lon_rad: f64, alt_m: f64) -> Self {
        Self {
            t_ns,
            lat_rad,
            lon_rad,
            alt_m,
            vel_ned_mps: None,
            fix: GnssFix::Fix3d,
            num_sats: None,
            hdop: None,
            h_acc_m: None,
            speed_acc_mps: None,
        }
    }
}

/// Magnetometer in the vehicle FRD frame, tesla.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagSample {
    /// Timestamp, ns.
    pub t_ns: i64,
    /// Magnetic flux density in FRD, T.
    pub mag_frd_t: [f64; 3],
}

/// Vehicle yaw rate (e.g. from the ESP on CAN), already mapped to FRD z (positive = turning right).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YawRateSample {
    /// Timestamp, ns.
    pub t_ns: i64,
    /// Yaw rate about FRD z, rad/s.
    pub yaw_rate_radps: f64,
}

/// One input to an estimator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Sample {
    /// IMU.
    Imu(ImuSample),
    /// Wheel speeds.
    WheelSpeed(WheelSpeedSample),
    /// Vehicle speed.
    VehicleSpeed(VehicleSpeedSample),
    /// GNSS.
    Gnss(GnssSample),
    /// Magnetometer.
    Mag(MagSample),
    /// Vehicle yaw rate.
    YawRate(YawRateSample),
}

/// Which stream a sample belongs to (timestamps are checked per stream).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stream {
    /// IMU.
    Imu = 0,
    /// Wheel speeds.
    WheelSpeed = 1,
    /// Vehicle speed.
    VehicleSpeed = 2,
    /// GNSS.
    Gnss = 3,
    /// Magnetometer.
    Mag = 4,
    /// Yaw rate.
    YawRate = 5,
}

impl Stream {
    /// Number of streams: the length of every array indexed by a stream (`stream as usize`).
    pub const COUNT: usize = 6;
    /// Every stream, in index order (`Stream::ALL[k] as usize == k`).
    pub const ALL: [Stream; Stream::COUNT] =
        [Stream::Imu, Stream::WheelSpeed, Stream::VehicleSpeed, Stream::Gnss, Stream::Mag, Stream::YawRate];
    /// Every stream's name, in index order: its input's key in navd's `[inputs]` table, the word logs,
    /// summaries and tests use (`Stream::NAMES[s as usize] == s.name()`).
    pub const NAMES: [&'static str; Stream::COUNT] = ["imu", "wheels", "vehicle_speed", "gnss", "mag", "yaw_rate"];

    /// The stream's name ([`Stream::NAMES`]).
    pub const fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

impl core::fmt::Display for Stream {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl Sample {
    /// The sample's timestamp, ns.
    pub fn t_ns(&self) -> i64 {
        match self {
            Sample::Imu(s) => s.t_ns,
            Sample::WheelSpeed(s) => s.t_ns,
            Sample::VehicleSpeed(s) => s.t_ns,
            Sample::Gnss(s) => s.t_ns,
            Sample::Mag(s) => s.t_ns,
            Sample::YawRate(s) => s.t_ns,
        }
    }

    /// The sample's stream.
    pub fn stream(&self) -> Stream {
        match self {
            Sample::Imu(_) => Stream::Imu,
            Sample::WheelSpeed(_) => Stream::WheelSpeed,
            Sample::VehicleSpeed(_) => Stream::VehicleSpeed,
            Sample::Gnss(_) => Stream::Gnss,
            Sample::Mag(_) => Stream::Mag,
            Sample::YawRate(_) => Stream::YawRate,
        }
    }

    /// True when every numeric field (including present optional ones) is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Sample::Imu(s) => all_finite(&s.accel_frd_mps2) && all_finite(&s.gyro_frd_radps),
            Sample::WheelSpeed(s) => all_finite(&s.wheels_mps),
            Sample::VehicleSpeed(s) => s.speed_mps.is_finite(),
            Sample::Gnss(s) => {
                all_finite(&[s.lat_rad, s.lon_rad, s.alt_m])
                    && s.vel_ned_mps.is_none_or(|v| all_finite(&v))
                    && s.hdop.is_none_or(f64::is_finite)
                    && s.h_acc_m.is_none_or(f64::is_finite)
                    && s.speed_acc_mps.is_none_or(f64::is_finite)
            }
            Sample::Mag(s) => all_finite(&s.mag_frd_t),
            Sample::YawRate(s) => s.yaw_rate_radps.is_finite(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stream_all_is_in_index_order() {
        for (k, s) in Stream::ALL.iter().enumerate() {
            assert_eq!(*s as usize, k);
        }
    }
}
