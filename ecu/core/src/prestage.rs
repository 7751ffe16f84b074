//! Configurable denoising stage in front of any estimator (thesis Sections 2.5 and 3.2).
//!
//! [`PreStaged`] wraps an estimator and passes the three accelerometer channels of each IMU sample through
//! one streaming per-sample denoiser each ([`crate::denoise`]: Chebyshev type II low-pass, causal wavelet,
//! or the Chebyshev II followed by the wavelet) before the estimator sees it. The gyro channels are passed
//! through unchanged (the thesis denoises the accelerometer, Section 3.2; a wavelet threshold in m/s^2 would
//! be meaningless on rad/s). The Chebyshev II is primed with the first sample (no start-up transient);
//! the wavelet pads its history with the first sample. Non-finite samples bypass the stage (the inner
//! estimator rejects them), so a NaN never enters a denoiser's state.

use crate::denoise::{Chebyshev2, Chebyshev2Config, WaveletConfig, WaveletDenoiser};
use crate::error::{Error, Result};
use crate::estimate::Estimate;
use crate::estimator::{Estimator, Rejection, RejectionCounts};
use crate::sample::Sample;
use serde::{Deserialize, Serialize};

/// Which denoiser runs before the estimator (TOML: `[prestage] kind = "chebyshev2"`, plus the fields of
/// its config; `kind = "none"` is the default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum PreStageConfig {
    /// No pre-stage.
    #[default]
    None,
    /// Chebyshev type II low-pass (Section 2.5).
    Chebyshev2(Chebyshev2Config),
    /// Causal wavelet denoiser (Section 3.2).
    Wavelet(WaveletConfig),
    /// Chebyshev II, then the wavelet.
    Chebyshev2Wavelet {
        /// The low-pass.
        chebyshev2: Chebyshev2Config,
        /// The wavelet stage.
        wavelet: WaveletConfig,
    },
}

fn bad(e: crate::denoise::DenoiseError) -> Error {
    Error::InvalidConfig { key: "prestage", message: e.to_string() }
}

impl PreStageConfig {
    /// Validate (by designing the filters).
    pub fn validate(&self) -> Result<()> {
        Stage::new(self).map(|_| ())
    }
}

#[derive(Debug, Clone)]
enum Stage {
    Identity,
    Cheby(Chebyshev2, bool),
    Wavelet(WaveletDenoiser),
    Both(Chebyshev2, bool, WaveletDenoiser),
}

impl Stage {
    fn new(cfg: &PreStageConfig) -> Result<Self> {
        Ok(match cfg {
            PreStageConfig::None => Stage::Identity,
            PreStageConfig::Chebyshev2(c) => Stage::Cheby(Chebyshev2::new(*c).map_err(bad)?, false),
            PreStageConfig::Wavelet(w) => Stage::Wavelet(WaveletDenoiser::new(*w).map_err(bad)?),
            PreStageConfig::Chebyshev2Wavelet { chebyshev2, wavelet } => {
                Stage::Both(Chebyshev2::new(*chebyshev2).map_err(bad)?, false, WaveletDenoiser::new(*wavelet).map_err(bad)?)
            }
        })
    }
    fn process(&mut self, x: f64) -> f64 {
        match self {
            Stage::Identity => x,
            Stage::Cheby(c, primed) => {
                if !*primed {
                    c.prime(x);
                    *primed = true;
                }
                c.process(x)
            }
            Stage::Wavelet(w) => w.process(x),
            Stage::Both(c, primed, w) => {
                if !*primed {
                    c.prime(x);
                    *primed = true;
                }
                w.process(c.process(x))
            }
        }
    }
}

/// An estimator with the accelerometer pre-stage.
#[derive(Debug, Clone)]
pub struct PreStaged {
    inner: Box<dyn Estimator>,
    stages: [Stage; 3],
}

impl PreStaged {
    /// Wrap `inner` with the stage `cfg` on each accelerometer channel.
    pub fn new(inner: Box<dyn Estimator>, cfg: &PreStageConfig) -> Result<Self> {
        let s = Stage::new(cfg)?;
        Ok(Self { inner, stages: [s.clone(), s.clone(), s] })
    }
}

impl Estimator for PreStaged {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn process(&mut self, s: &Sample) -> core::result::Result<(), Rejection> {
        match s {
            Sample::Imu(imu) if s.is_finite() => {
                let mut f = *imu;
                for i in 0..3 {
                    f.accel_frd_mps2[i] = self.stages[i].process(imu.accel_frd_mps2[i]);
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
    fn still_force_anomaly(&self) -> Option<crate::estimator::StillForceAnomaly> {
        self.inner.still_force_anomaly()
    }
    fn calibration(&self) -> Option<crate::calibration::Calibration> {
        self.inner.calibration()
    }
    fn calibration_status(&self) -> Option<crate::calibration::CalibrationStatus> {
        self.inner.calibration_status()
    }
    fn restore_calibration(&mut self, c: &crate::calibration::Calibration) -> bool {
        self.inner.restore_calibration(c)
    }
}
