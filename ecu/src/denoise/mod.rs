//! Denoising front ends (thesis Sections 2.5 and 3.2): a Chebyshev type II low-pass and a causal
//! wavelet (stationary Haar, "à trous") denoiser with soft thresholding.
//!
//! Both are sans-IO, stream one sample at a time through `process(x) -> y`, keep fixed-size state
//! (no heap, no allocation per sample) and are meant to sit in front of an estimator on one signal
//! channel (e.g. one accelerometer axis in m/s^2). The sample rate is a design input: feed them
//! uniformly sampled data at that rate.

mod chebyshev2;
mod wavelet;

pub use chebyshev2::{Biquad, Chebyshev2, Chebyshev2Config, MAX_CHEBY2_ORDER};
pub use wavelet::{MAX_WAVELET_LEVELS, WaveletConfig, WaveletDenoiser, WaveletThreshold};

/// A filter design or configuration that cannot be realised.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DenoiseError {
    /// A design parameter is out of range; `what` names it and gives the admissible range.
    #[error("denoise design: {what} (got {value})")]
    BadParameter {
        /// Which parameter and its admissible range.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
}
