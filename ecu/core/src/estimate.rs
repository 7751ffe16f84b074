//! What an estimator reports.

use serde::{Deserialize, Serialize};

use crate::geodesy::Geodetic;

/// Operating mode of an estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case", tag = "mode")]
pub enum Mode {
    /// No usable input yet, or heading not initialised.
    #[default]
    Aligning,
    /// GNSS updates arrive.
    GnssAided,
    /// No GNSS update since `since_ns` (dead reckoning on the IMU model).
    DeadReckoning {
        /// Time of the last GNSS update, ns.
        since_ns: i64,
    },
    /// A numerical repair or a time gap happened recently; the estimate is usable but suspect.
    Degraded,
}

impl Mode {
    /// Every mode, in the order of the output frames' mode code.
    pub const NAMES: [&'static str; 4] = ["aligning", "GNSS-aided", "dead reckoning", "degraded"];

    /// Index into [`Mode::NAMES`] (0 aligning, 1 GNSS-aided, 2 dead reckoning, 3 degraded).
    pub const fn index(&self) -> usize {
        match self {
            Mode::Aligning => 0,
            Mode::GnssAided => 1,
            Mode::DeadReckoning { .. } => 2,
            Mode::Degraded => 3,
        }
    }

    /// The mode in words, for people.
    pub const fn name(&self) -> &'static str {
        Self::NAMES[self.index()]
    }
}

/// One-sigma standard deviations of the reported quantities (from the estimator's own covariance).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct EstimateStd {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Distance travelled, m.
    pub distance_m: f64,
    /// Velocity NED, m/s (None when the estimator has no 2-D/3-D velocity covariance).
    pub vel_ned_mps: Option<[f64; 3]>,
    /// Heading, rad (None when heading is not a state).
    pub heading_rad: Option<f64>,
    /// Horizontal position NED, m (None when position is not a state).
    pub pos_ned_m: Option<[f64; 3]>,
}

/// The output of an estimator at its current time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Estimate {
    /// Time of validity, ns (the last accepted sample).
    pub t_ns: i64,
    /// Mode.
    pub mode: Mode,
    /// Position in the local NED frame at [`Estimate::ref_geodetic`], m.
    pub pos_ned_m: Option<[f64; 3]>,
    /// The NED reference point on WGS-84: the first GNSS fix unless configured.
    pub ref_geodetic: Option<Geodetic>,
    /// Position on WGS-84 (latitude, longitude, ellipsoidal height).
    pub lat_lon_alt: Option<Geodetic>,
    /// Velocity in NED, m/s.
    pub vel_ned_mps: [f64; 3],
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Heading, rad, clockwise from true north, in [0, 2 pi).
    pub heading_rad: f64,
    /// Distance travelled since start, m.
    pub distance_m: f64,
    /// Accelerometer bias in FRD, m/s^2 (model: measured = true + bias). Unestimated axes are 0.
    pub accel_bias_frd_mps2: [f64; 3],
    /// Gyro bias in FRD, rad/s (measured = true + bias). Unestimated axes are 0.
    pub gyro_bias_frd_radps: [f64; 3],
    /// Forward accelerometer scale factor error (measured = (1 + k) true + bias), when estimated.
    pub accel_scale_x: Option<f64>,
    /// Standard deviations.
    pub std: EstimateStd,
    /// Acceleration of the vehicle in its own frame (FRD), m/s^2: gravity removed, accelerometer bias
    /// corrected, low-passed over ~0.1 s. x > 0 speeding up (< 0 braking), y > 0 pointing right (the
    /// centripetal acceleration of a right turn), z > 0 down. None when the estimator has no 3-D attitude
    /// to remove gravity with (the planar filters) or is not aligned yet.
    pub accel_frd_mps2: Option<[f64; 3]>,
    /// Roll and pitch of the vehicle frame against the local level (FRD Euler angles), rad: roll > 0
    /// right side down, pitch > 0 nose up. None without a 3-D attitude.
    pub roll_pitch_rad: Option<[f64; 2]>,
    /// The estimator's still detector (IMU quiet and wheels still), None when it has none.
    pub still: Option<bool>,
}

/// Wrap an angle to [0, 2 pi).
pub fn wrap_2pi(a: f64) -> f64 {
    let t = core::f64::consts::TAU;
    let w = a.rem_euclid(t);
    if w >= t { 0.0 } else { w }
}

/// Wrap an angle to [-pi, pi).
pub fn wrap_pi(a: f64) -> f64 {
    let p = core::f64::consts::PI;
    (a + p).rem_euclid(2.0 * p) - p
}
