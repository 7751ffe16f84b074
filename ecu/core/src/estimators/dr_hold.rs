//! "dr-hold": the GNSS-only benchmark baseline. Position and velocity are the last GNSS fix's; during an
//! outage the last velocity is held and the position extrapolated with it. No IMU is used (IMU samples only
//! advance the clock). Its speed uncertainty grows as `sigma_v^2 + (sigma_a dt)^2`, with `sigma_a` an assumed
//! typical unknown acceleration (config), so its NEES is honest for a vehicle within that acceleration.

use super::common::{GnssFrontEnd, mode_for};
use super::CommonConfig;
use crate::error::{Result, ensure};
use crate::estimate::{Estimate, EstimateStd, wrap_2pi};
use crate::estimator::{Estimator, InputGuard, Rejection, RejectionCounts};
use crate::sample::Sample;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Configuration (`[dr_hold]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrHoldConfig {
    /// GNSS velocity 1-sigma, m/s.
    pub gnss_vel_std_mps: f64,
    /// GNSS position 1-sigma, m.
    pub gnss_pos_std_m: f64,
    /// Assumed 1-sigma of the unknown acceleration during a hold, m/s^2.
    pub accel_std_mps2: f64,
}

impl Default for DrHoldConfig {
    fn default() -> Self {
        Self { gnss_vel_std_mps: 0.2, gnss_pos_std_m: 2.0, accel_std_mps2: 1.0 }
    }
}

impl DrHoldConfig {
    /// Validate.
    pub fn validate(&self) -> Result<()> {
        ensure(self.gnss_vel_std_mps > 0.0 && self.gnss_pos_std_m > 0.0 && self.accel_std_mps2 > 0.0, "dr_hold.*", "must be > 0")
    }
}

/// GNSS-only hold-last-velocity estimator.
#[derive(Debug, Clone)]
pub struct DrHold {
    cfg: DrHoldConfig,
    common: CommonConfig,
    guard: InputGuard,
    gnss: GnssFrontEnd,
    fix: Option<(i64, Vector3<f64>, Vector3<f64>)>, // t, pos, vel
    distance_at_fix: f64,
    now_ns: i64,
}

impl DrHold {
    /// New.
    pub fn new(cfg: DrHoldConfig, common: CommonConfig) -> Self {
        Self { cfg, common, guard: InputGuard::new(common.max_imu_gap_s), gnss: GnssFrontEnd::default(), fix: None, distance_at_fix: 0.0, now_ns: 0 }
    }
    fn held(&self) -> f64 {
        self.fix.map_or(0.0, |(t, _, _)| crate::time::ns_to_s(self.now_ns - t).max(0.0))
    }
}

impl Estimator for DrHold {
    fn name(&self) -> &'static str {
        "dr-hold"
    }
    fn process(&mut self, s: &Sample) -> std::result::Result<(), Rejection> {
        match self.guard.admit(s) {
            Ok(_) => {}
            Err(Rejection::TimeGap) => {
                self.now_ns = s.t_ns();
                return Err(Rejection::TimeGap);
            }
            Err(e) => return Err(e),
        }
        self.now_ns = self.now_ns.max(s.t_ns());
        if let Sample::Gnss(g) = s {
            let Some(obs) = self.gnss.observe(g) else {
                return Err(self.guard.reject(Rejection::NoFix));
            };
            if let Some((t, p, v)) = self.fix {
                let dt = crate::time::ns_to_s(obs.t_ns - t);
                // distance: along the held velocity across an outage, along the chord otherwise
                let d = if dt > self.common.gnss_outage_s { v.xy().norm() * dt } else { (obs.pos_ned_m - p).xy().norm() };
                self.distance_at_fix += d;
            }
            let v = if obs.has_vel { obs.vel_ned_mps } else { Vector3::zeros() };
            self.fix = Some((obs.t_ns, obs.pos_ned_m, v));
        }
        Ok(())
    }
    fn estimate(&self) -> Estimate {
        let dt = self.held();
        let (pos, vel) = self.fix.map_or((None, Vector3::zeros()), |(_, p, v)| (Some(p + v * dt), v));
        let sp = vel.xy().norm();
        let sv = (self.cfg.gnss_vel_std_mps.powi(2) + (self.cfg.accel_std_mps2 * dt).powi(2)).sqrt();
        let sp_pos = (self.cfg.gnss_pos_std_m.powi(2) + (self.cfg.gnss_vel_std_mps * dt).powi(2) + (0.5 * self.cfg.accel_std_mps2 * dt * dt).powi(2)).sqrt();
        let ned = self.gnss.ned();
        let lla = match (ned, pos) {
            (Some(n), Some(p)) => Some(n.ned_to_geodetic(&p)),
            _ => None,
        };
        Estimate {
            t_ns: self.now_ns,
            mode: mode_for(self.fix.is_some(), self.fix.map(|f| f.0), self.now_ns, self.common.gnss_outage_s, false),
            pos_ned_m: pos.map(|p| [p.x, p.y, p.z]),
            ref_geodetic: ned.map(|n| n.origin),
            lat_lon_alt: lla,
            vel_ned_mps: [vel.x, vel.y, vel.z],
            speed_mps: sp,
            heading_rad: wrap_2pi(vel.y.atan2(vel.x)),
            distance_m: self.distance_at_fix + sp * dt,
            accel_bias_frd_mps2: [0.0; 3],
            gyro_bias_frd_radps: [0.0; 3],
            accel_scale_x: None,
            std: EstimateStd {
                speed_mps: sv,
                distance_m: self.cfg.gnss_pos_std_m + sv * dt,
                vel_ned_mps: Some([sv, sv, sv]),
                heading_rad: if sp > 0.5 { Some(sv / sp) } else { None },
                pos_ned_m: Some([sp_pos, sp_pos, sp_pos]),
            },
            // no 3-D attitude to take gravity out with, no still detector: no vehicle-frame acceleration
            ..Estimate::default()
        }
    }
    fn rejections(&self) -> &RejectionCounts {
        &self.guard.counts
    }
}
