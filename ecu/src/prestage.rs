//! Configurable denoising stage in front of any estimator (thesis Sections 2.5 and 3.2).
//!
//! The hook: [`PreStaged`] wraps an estimator and passes each IMU sample's six channels through one
//! streaming per-sample filter each (`fn process(&mut self, x: f64) -> f64`) before the estimator sees it.
//! The denoisers themselves (Chebyshev type II, wavelet) live in [`crate::denoise`], written in parallel;
//! until they land, the only stage is `None`, and [`PreStageConfig::validate`] says so for anything else.

use crate::error::Result;
use crate::estimate::Estimate;
use crate::estimator::{Estimator, Rejection, RejectionCounts};
use crate::sample::Sample;
use serde::{Deserialize, Serialize};

/// Which denoiser runs before the estimator (`prestage = "none"` in TOML).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PreStageConfig {
    /// No pre-stage.
    #[default]
    None,
}

impl PreStageConfig {
    /// Validate.
    pub fn validate(&self) -> Result<()> {
        Ok(())
    }
}

/// A streaming per-sample scalar filter (the denoise API).
pub trait ScalarStage: core::fmt::Debug + Send {
    /// Filter one sample.
    fn process(&mut self, x: f64) -> f64;
}

/// Identity stage.
#[derive(Debug, Clone, Copy, Default)]
pub struct Identity;
impl ScalarStage for Identity {
    fn process(&mut self, x: f64) -> f64 {
        x
    }
}

/// An estimator with a per-channel IMU pre-stage.
#[derive(Debug)]
pub struct PreStaged {
    inner: Box<dyn Estimator>,
    stages: [Box<dyn ScalarStage>; 6],
}

impl PreStaged {
    /// Wrap `inner` with the stage `cfg` on each of the 6 IMU channels.
    pub fn new(inner: Box<dyn Estimator>, cfg: PreStageConfig) -> Self {
        let mk = || -> Box<dyn ScalarStage> {
            match cfg {
                PreStageConfig::None => Box::new(Identity),
            }
        };
        Self { inner, stages: [mk(), mk(), mk(), mk(), mk(), mk()] }
    }
}

impl Estimator for PreStaged {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn process(&mut self, s: &Sample) -> core::result::Result<(), Rejection> {
        match s {
            // filter only finite samples: the inner guard rejects the rest, and a NaN must not enter a filter state
            Sample::Imu(imu) if s.is_finite() => {
                let mut f = *imu;
                for i in 0..3 {
                    f.accel_frd_mps2[i] = self.stages[i].process(imu.accel_frd_mps2[i]);
                    f.gyro_frd_radps[i] = self.stages[3 + i].process(imu.gyro_frd_radps[i]);
                }
                self.inner.process(&Sample::Imu(f))
            }
            _ => self.inner.process(s),
        }
    }
    fn estimate(&self) -> Estimate {
        self.inner.estimate()
    }
    fn rejections(&self) -> &RejectionCounts {
        self.inner.rejections()
    }
}
