//! Sensor characterisation (thesis Chapters 2.3, 3 and 4): overlapping Allan deviation, noise term
//! identification, frame statistics, six-position accelerometer calibration, static alignment and
//! magnetometer calibration. Sans-IO: slices and samples in, results out; the `navcal` binary does
//! the IO.

pub mod align;
pub mod allan;
pub mod allan_ci;
pub mod filter_block;
pub mod frames;
pub mod identify;
pub mod magcal;
pub mod plot;
pub mod sixpos;
pub mod synth;

/// Errors of the characterisation tools.
#[derive(Debug, thiserror::Error)]
pub enum CharactError {
    /// Input or configuration that the computation cannot use; the message says which and why.
    #[error("{0}")]
    Invalid(String),
}
