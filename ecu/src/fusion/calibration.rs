//! The fusion filter's learned calibration out and in ([`crate::calibration::Calibration`]): the nominal
//! biases, odometer scale error, mounting residuals and yaw-rate offset.
//!
//! Restoring sets the nominal values only; the error-state covariance stays the configured prior, so a
//! restored value is the starting guess the filter keeps refining (and corrects if it is wrong), not a
//! certainty. The mounting is restored only when the filter estimates it (`mounting.estimate`); otherwise
//! the configured mounting is authoritative.

use super::FusionEkf;
use crate::calibration::Calibration;
use nalgebra::Vector3;

impl FusionEkf {
    /// The learned calibration now.
    pub fn learned_calibration(&self) -> Calibration {
        let n = &self.nom;
        Calibration {
            accel_bias_mps2: n.accel_bias.into(),
            gyro_bias_radps: n.gyro_bias.into(),
            odometer_scale_error: n.odo_scale,
            mount_pitch_rad: n.mount_pitch_rad,
            mount_yaw_rad: n.mount_yaw_rad,
            yaw_rate_offset_radps: n.yaw_rate_offset_radps,
        }
    }

    /// Starts from `c` (before the first sample); `false` (and nothing changed) when it is implausible.
    pub fn restore_learned_calibration(&mut self, c: &Calibration) -> bool {
        if !c.is_plausible() {
            return false;
        }
        self.nom.accel_bias = Vector3::from(c.accel_bias_mps2);
        self.nom.gyro_bias = Vector3::from(c.gyro_bias_radps);
        self.nom.odo_scale = c.odometer_scale_error;
        self.nom.yaw_rate_offset_radps = c.yaw_rate_offset_radps;
        if self.cfg.mounting.estimate {
            self.nom.mount_pitch_rad = c.mount_pitch_rad;
            self.nom.mount_yaw_rad = c.mount_yaw_rad;
        }
        true
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::estimator::Estimator;
    use crate::estimators::CommonConfig;
    use crate::fusion::FusionConfig;

    #[test]
    fn restore_then_read_back_and_refuse_implausible() {
        let mut cfg = FusionConfig::default();
        cfg.mounting.estimate = true;
        let mut f = FusionEkf::new(cfg, CommonConfig::default());
        let c = Calibration {
            accel_bias_mps2: [0.05, -0.03, 0.12],
            gyro_bias_radps: [1e-3, -2e-3, 5e-4],
            odometer_scale_error: 0.021,
            mount_pitch_rad: 0.01,
            mount_yaw_rad: -0.02,
            yaw_rate_offset_radps: 3e-3,
        };
        assert!(f.restore_calibration(&c));
        assert_eq!(f.calibration(), Some(c));
        assert_eq!(f.estimate().gyro_bias_frd_radps, c.gyro_bias_radps);
        let bad = Calibration { odometer_scale_error: f64::INFINITY, ..c };
        assert!(!f.restore_calibration(&bad));
        assert_eq!(f.calibration(), Some(c), "a refused calibration changes nothing");
    }
}
