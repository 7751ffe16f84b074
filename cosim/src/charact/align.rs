//! Static alignment: roll and pitch from a still accelerometer (thesis Section 4, Tables 4.1-4.4,
//! Figs. 4.1-4.2), optionally pre-filtered per axis by a Chebyshev type II low-pass or the wavelet
//! denoiser, then the quaternion KF of [`ecu::attitude`] in its "modified" still mode
//! (`Phi = I`, process noise reduced by `still_q_factor`). Yaw is not observable from gravity and is
//! held at zero.
//!
//! The reported sigma is the standard deviation of the roll/pitch estimates after `settle_s`
//! (the thesis's Table 4.4 statistic: how much the estimate fluctuates while the IMU is still),
//! next to the standard deviation of the raw per-sample accelerometer angles.

use ecu::attitude::{AttitudeKf, AttitudeKfConfig, MotionMode, quat_from_euler, roll_pitch_from_accel};
use ecu::denoise::{Chebyshev2, Chebyshev2Config, WaveletConfig, WaveletDenoiser};
use nalgebra::Vector3;

use crate::charact::CharactError;

/// Pre-filter applied to each accelerometer axis before the KF.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum PreFilter {
    /// No pre-filtering.
    None,
    /// Chebyshev type II low-pass (primed with the first sample).
    Chebyshev2 {
        /// Design.
        design: Chebyshev2Config,
    },
    /// Wavelet denoiser.
    Wavelet {
        /// Configuration.
        config: WaveletConfig,
    },
}

/// Alignment result (angles in degrees).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AlignResult {
    /// Final roll estimate, deg.
    pub roll_deg: f64,
    /// Final pitch estimate, deg.
    pub pitch_deg: f64,
    /// Mean roll estimate after settling, deg.
    pub roll_mean_deg: f64,
    /// Mean pitch estimate after settling, deg.
    pub pitch_mean_deg: f64,
    /// Std of the roll estimate after settling, deg.
    pub roll_sigma_deg: f64,
    /// Std of the pitch estimate after settling, deg.
    pub pitch_sigma_deg: f64,
    /// Std of the raw per-sample accelerometer roll, deg.
    pub raw_roll_sigma_deg: f64,
    /// Std of the raw per-sample accelerometer pitch, deg.
    pub raw_pitch_sigma_deg: f64,
    /// Samples used after settling.
    pub n_settled: usize,
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt())
}

enum Pre {
    None,
    Cheby(Box<[Chebyshev2; 3]>),
    Wave(Box<[WaveletDenoiser; 3]>),
}

/// Runs the still-mode KF over uniformly sampled specific force (sensor axes as FRD, m/s^2).
pub fn static_alignment(
    accel_frd_mps2: &[Vector3<f64>],
    sample_rate_hz: f64,
    prefilter: &PreFilter,
    kf_config: &AttitudeKfConfig,
    settle_s: f64,
) -> Result<AlignResult, CharactError> {
    let settle = (settle_s * sample_rate_hz).ceil() as usize;
    if accel_frd_mps2.len() < settle + 2 {
        return Err(CharactError::Invalid(format!(
            "align: {} samples, need more than the {settle} settling samples",
            accel_frd_mps2.len()
        )));
    }
    let mut pre = match prefilter {
        PreFilter::None => Pre::None,
        PreFilter::Chebyshev2 { design } => {
            let f = Chebyshev2::new(*design).map_err(|e| CharactError::Invalid(format!("align: {e}")))?;
            Pre::Cheby(Box::new([f.clone(), f.clone(), f]))
        }
        PreFilter::Wavelet { config } => {
            let f = WaveletDenoiser::new(*config).map_err(|e| CharactError::Invalid(format!("align: {e}")))?;
            Pre::Wave(Box::new([f.clone(), f.clone(), f]))
        }
    };
    if let Pre::Cheby(fs) = &mut pre {
        for (i, f) in fs.iter_mut().enumerate() {
            f.prime(accel_frd_mps2[0][i]);
        }
    }
    let (r0, p0) = roll_pitch_from_accel(&accel_frd_mps2[0]);
    let mut kf = AttitudeKf::new(*kf_config, quat_from_euler(r0, p0, 0.0));
    kf.set_mode_override(Some(MotionMode::Still));
    let dt_ns = ecu::time::period_ns(sample_rate_hz);
    let (mut rolls, mut pitches, mut raw_r, mut raw_p) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (k, f) in accel_frd_mps2.iter().enumerate() {
        let ff = match &mut pre {
            Pre::None => *f,
            Pre::Cheby(fs) => Vector3::new(fs[0].process(f.x), fs[1].process(f.y), fs[2].process(f.z)),
            Pre::Wave(ws) => Vector3::new(ws[0].process(f.x), ws[1].process(f.y), ws[2].process(f.z)),
        };
        kf.propagate(k as i64 * dt_ns, &Vector3::zeros());
        kf.update_accel(&ff, Some(0.0));
        if k >= settle {
            let (r, p, _) = kf.euler_rad();
            rolls.push(r.to_degrees());
            pitches.push(p.to_degrees());
            let (rr, pr) = roll_pitch_from_accel(f);
            raw_r.push(rr.to_degrees());
            raw_p.push(pr.to_degrees());
        }
    }
    let (rm, rs) = mean_std(&rolls);
    let (pm, ps) = mean_std(&pitches);
    let (_, rrs) = mean_std(&raw_r);
    let (_, rps) = mean_std(&raw_p);
    let (r, p, _) = kf.euler_rad();
    Ok(AlignResult {
        roll_deg: r.to_degrees(),
        pitch_deg: p.to_degrees(),
        roll_mean_deg: rm,
        pitch_mean_deg: pm,
        roll_sigma_deg: rs,
        pitch_sigma_deg: ps,
        raw_roll_sigma_deg: rrs,
        raw_pitch_sigma_deg: rps,
        n_settled: rolls.len(),
    })
}
