//! The noise block the fusion filter reads, in continuous-time units (IEEE Std 952 names).
//!
//! ```toml
//! [imu_noise.accel_x]
//! velocity_random_walk_mps2_per_rthz = 7.0e-4   # N: white accel noise density, PSD = N^2
//! bias_instability_mps2 = 2.2e-4                # B (flicker floor)
//! accel_random_walk_mps3_per_rthz = 1.5e-5      # K: bias random walk, PSD of d(bias)/dt = K^2
//! gauss_markov_sigma_mps2 = 3.0e-4              # correlated bias: stationary std
//! gauss_markov_tau_s = 3.8                      # and its correlation time
//! ```
//! Gyro axes use `angle_random_walk_radps_per_rthz`, `bias_instability_radps`,
//! `rate_random_walk_radps2_per_rthz`, `gauss_markov_sigma_radps`, `gauss_markov_tau_s`,
//! `angle_quantization_rad`. Every key is optional (absent: term not identified); each has a
//! `_1sigma` companion with the fit's uncertainty. Axes are those of the recording's sensor frame.

use crate::charact::identify::{NoiseFit, Term};

/// One accelerometer axis (m/s^2 rate signal).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelAxisNoise {
    /// N, m/s^2/sqrt(Hz) (= m/s/sqrt(s)).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub velocity_random_walk_mps2_per_rthz: Option<f64>,
    /// 1-sigma of N.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub velocity_random_walk_mps2_per_rthz_1sigma: Option<f64>,
    /// B, m/s^2.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub bias_instability_mps2: Option<f64>,
    /// 1-sigma of B.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub bias_instability_mps2_1sigma: Option<f64>,
    /// K, m/s^3/sqrt(Hz).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub accel_random_walk_mps3_per_rthz: Option<f64>,
    /// 1-sigma of K.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub accel_random_walk_mps3_per_rthz_1sigma: Option<f64>,
    /// Gauss-Markov stationary std, m/s^2.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gauss_markov_sigma_mps2: Option<f64>,
    /// 1-sigma of the GM std.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gauss_markov_sigma_mps2_1sigma: Option<f64>,
    /// Gauss-Markov correlation time, s.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gauss_markov_tau_s: Option<f64>,
    /// 1-sigma of the correlation time.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gauss_markov_tau_s_1sigma: Option<f64>,
    /// Q, m/s.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub velocity_quantization_mps: Option<f64>,
    /// 1-sigma of Q.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub velocity_quantization_mps_1sigma: Option<f64>,
}

/// One gyro axis (rad/s rate signal).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroAxisNoise {
    /// N, rad/s/sqrt(Hz).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angle_random_walk_radps_per_rthz: Option<f64>,
    /// 1-sigma of N.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angle_random_walk_radps_per_rthz_1sigma: Option<f64>,
    /// B, rad/s.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub bias_instability_radps: Option<f64>,
    /// 1-sigma of B.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub bias_instability_radps_1sigma: Option<f64>,
    /// K, rad/s^2/sqrt(Hz).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub rate_random_walk_radps2_per_rthz: Option<f64>,
    /// 1-sigma of K.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub rate_random_walk_radps2_per_rthz_1sigma: Option<f64>,
    /// Gauss-Markov stationary std, rad/s.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gauss_markov_sigma_radps: Option<f64>,
    /// 1-sigma of the GM std.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gauss_markov_sigma_radps_1sigma: Option<f64>,
    /// Gauss-Markov correlation time, s.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gauss_markov_tau_s: Option<f64>,
    /// 1-sigma of the correlation time.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gauss_markov_tau_s_1sigma: Option<f64>,
    /// Q, rad.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angle_quantization_rad: Option<f64>,
    /// 1-sigma of Q.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angle_quantization_rad_1sigma: Option<f64>,
}

/// The `[imu_noise]` table: per axis, sensor frame.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuNoise {
    /// Accelerometer x.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub accel_x: Option<AccelAxisNoise>,
    /// Accelerometer y.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub accel_y: Option<AccelAxisNoise>,
    /// Accelerometer z.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub accel_z: Option<AccelAxisNoise>,
    /// Gyro x.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gyro_x: Option<GyroAxisNoise>,
    /// Gyro y.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gyro_y: Option<GyroAxisNoise>,
    /// Gyro z.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gyro_z: Option<GyroAxisNoise>,
}

/// The document wrapper: `[imu_noise]` at the top level.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseDoc {
    /// The noise block.
    pub imu_noise: ImuNoise,
}

fn pair(fit: &NoiseFit, t: Term) -> (Option<f64>, Option<f64>) {
    fit.get(t).map_or((None, None), |e| (Some(e.value), Some(e.sigma)))
}

impl AccelAxisNoise {
    /// From a fit of an accelerometer axis in m/s^2.
    pub fn from_fit(fit: &NoiseFit) -> Self {
        let (n, ns) = pair(fit, Term::White);
        let (b, bs) = pair(fit, Term::BiasInstability);
        let (k, ks) = pair(fit, Term::RandomWalk);
        let (g, gs) = pair(fit, Term::GaussMarkovSigma);
        let (t, ts) = pair(fit, Term::GaussMarkovTau);
        let (q, qs) = pair(fit, Term::Quantization);
        Self {
            velocity_random_walk_mps2_per_rthz: n,
            velocity_random_walk_mps2_per_rthz_1sigma: ns,
            bias_instability_mps2: b,
            bias_instability_mps2_1sigma: bs,
            accel_random_walk_mps3_per_rthz: k,
            accel_random_walk_mps3_per_rthz_1sigma: ks,
            gauss_markov_sigma_mps2: g,
            gauss_markov_sigma_mps2_1sigma: gs,
            gauss_markov_tau_s: t,
            gauss_markov_tau_s_1sigma: ts,
            velocity_quantization_mps: q,
            velocity_quantization_mps_1sigma: qs,
        }
    }
}

impl GyroAxisNoise {
    /// From a fit of a gyro axis in rad/s.
    pub fn from_fit(fit: &NoiseFit) -> Self {
        let (n, ns) = pair(fit, Term::White);
        let (b, bs) = pair(fit, Term::BiasInstability);
        let (k, ks) = pair(fit, Term::RandomWalk);
        let (g, gs) = pair(fit, Term::GaussMarkovSigma);
        let (t, ts) = pair(fit, Term::GaussMarkovTau);
        let (q, qs) = pair(fit, Term::Quantization);
        Self {
            angle_random_walk_radps_per_rthz: n,
            angle_random_walk_radps_per_rthz_1sigma: ns,
            bias_instability_radps: b,
            bias_instability_radps_1sigma: bs,
            rate_random_walk_radps2_per_rthz: k,
            rate_random_walk_radps2_per_rthz_1sigma: ks,
            gauss_markov_sigma_radps: g,
            gauss_markov_sigma_radps_1sigma: gs,
            gauss_markov_tau_s: t,
            gauss_markov_tau_s_1sigma: ts,
            angle_quantization_rad: q,
            angle_quantization_rad_1sigma: qs,
        }
    }
}
