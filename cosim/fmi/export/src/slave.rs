//! The safe interface an FMU model implements; the C API in [`crate::fmi2`] / [`crate::fmi3`] wraps it.

use crate::vars::{ModelInfo, Value, Var};

/// Why a step did not complete.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StepError {
    /// The step was not done; the FMU stays usable (fmi2Discard / fmi3Discard).
    Discard(String),
    /// The FMU is unusable from now on (fmi2Error / fmi3Error).
    Error(String),
}

/// A co-simulation model. The C layer has already checked that a value reference exists in
/// [`Slave::VARS`] with the right base type and a causality that allows the call (parameters only before
/// the end of initialisation, inputs at any time, outputs never set).
pub trait Slave: Sized {
    const INFO: ModelInfo;
    const VARS: &'static [Var];
    /// A model with every parameter and input at its table start value.
    fn new() -> Self;
    fn get_real(&self, vr: u32) -> Option<f64>;
    /// Returns false when `vr` cannot be set (should not happen after the table check).
    fn set_real(&mut self, vr: u32, v: f64) -> bool;
    fn get_integer(&self, vr: u32) -> Option<i32>;
    fn set_integer(&mut self, vr: u32, v: i32) -> bool;
    /// A Boolean, String or FMI 3.0-only variable (Float32, Int8..UInt64) by value reference; the
    /// default serves none. A value outside the variable's own type is an error in the C layer.
    fn get_value(&self, _vr: u32) -> Option<Value<'_>> {
        None
    }
    /// Sets such a variable; false when `vr` cannot be set. The default sets none.
    fn set_value(&mut self, _vr: u32, _v: Value<'_>) -> bool {
        false
    }
    /// End of initialisation at `start_s`: validate the parameters and build the model. Err = message.
    fn initialize(&mut self, start_s: f64) -> Result<(), String>;
    /// One communication step from `t_s` (the current communication point, already checked to be the
    /// FMU's time) by `h_s > 0`. Must not allocate on success.
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), StepError>;
}
