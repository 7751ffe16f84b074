//! Learned calibration: what a filter has estimated about its sensors that stays true across a power cycle
//! (the biases drift slowly, the odometer scale and the mounting do not change between drives), so a
//! service can persist it and give it back to the filter at the next start instead of learning it again.
//!
//! Frames and signs (as in `fusion::state`): biases in the IMU frame, IEEE 952 sense (measured = true +
//! bias); odometer scale error `k` with `wheel = (1 + k) v_forward`; mounting residual pitch and yaw of the
//! vehicle frame relative to the IMU frame (`C_bv = R_z(yaw) R_y(pitch)`); the offset of the vehicle's own
//! (CAN) yaw-rate sensor, measured = true + offset.

use serde::{Deserialize, Serialize};

/// A filter's learned calibration.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Accelerometer bias, IMU frame, m/s^2.
    pub accel_bias_mps2: [f64; 3],
    /// Gyro bias, IMU frame, rad/s.
    pub gyro_bias_radps: [f64; 3],
    /// Odometer scale-factor error k (wheel = (1 + k) true), dimensionless.
    pub odometer_scale_error: f64,
    /// Mounting residual pitch, rad.
    pub mount_pitch_rad: f64,
    /// Mounting residual yaw, rad.
    pub mount_yaw_rad: f64,
    /// Offset of the vehicle's yaw-rate sensor, rad/s.
    pub yaw_rate_offset_radps: f64,
}

/// Bounds a calibration must be within to be believed (a value outside is a damaged file or a diverged
/// filter, not a sensor): |accel bias| <= 2 m/s^2 (0.2 g), |gyro bias| <= 0.1 rad/s (5.7 deg/s),
/// |k| <= 0.2, |mounting| <= 0.35 rad (20 deg), |yaw-rate offset| <= 0.1 rad/s; everything finite.
impl Calibration {
    /// Whether every value is finite and within the bounds above.
    pub fn is_plausible(&self) -> bool {
        let within = |v: f64, b: f64| v.is_finite() && v.abs() <= b;
        self.accel_bias_mps2.iter().all(|v| within(*v, 2.0))
            && self.gyro_bias_radps.iter().all(|v| within(*v, 0.1))
            && within(self.odometer_scale_error, 0.2)
            && within(self.mount_pitch_rad, 0.35)
            && within(self.mount_yaw_rad, 0.35)
            && within(self.yaw_rate_offset_radps, 0.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds() {
        let mut c = Calibration { accel_bias_mps2: [0.1, -0.2, 0.05], gyro_bias_radps: [1e-3; 3], odometer_scale_error: 0.01, ..Default::default() };
        assert!(c.is_plausible());
        c.gyro_bias_radps[2] = f64::NAN;
        assert!(!c.is_plausible());
        c.gyro_bias_radps[2] = 0.0;
        c.mount_yaw_rad = 0.5;
        assert!(!c.is_plausible());
    }
}
