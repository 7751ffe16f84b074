//! The variable table type shared by the project's FMUs.
//!
//! Value references are unique across ALL variables of an FMU (FMI 3.0 requires it; FMI 2.0 only per
//! base type), so one table serves both standards unchanged.

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set before initialisation (FMI `parameter`).
    Parameter,
    /// Set by the importer at any communication point (FMI `input`).
    Input,
    /// Computed by the FMU (FMI `output`).
    Output,
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Constant after initialisation (parameters).
    Fixed,
    /// Changes only at communication points / events (piecewise constant): sampled sensor inputs, and
    /// filter outputs that change only when a step processes a sample. FMPy does not interpolate these.
    Discrete,
    /// Continuous-time (plant outputs).
    Continuous,
}

/// Base type: Real (FMI 2.0) = Float64 (FMI 3.0); Integer (FMI 2.0) = Int32 (FMI 3.0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
}

/// One scalar variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Var {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    /// Start value (parameters and inputs; an Integer start is stored as f64, exact below 2^53).
    pub start: Option<f64>,
    pub unit: &'static str,
    pub description: &'static str,
}

impl Var {
    /// A fixed parameter with a start value.
    pub const fn param(name: &'static str, vr: u32, kind: Kind, start: f64, unit: &'static str, d: &'static str) -> Self {
        Var { name, vr, kind, causality: Causality::Parameter, variability: Variability::Fixed, start: Some(start), unit, description: d }
    }
    /// A discrete input with a start value.
    pub const fn input(name: &'static str, vr: u32, kind: Kind, start: f64, unit: &'static str, d: &'static str) -> Self {
        Var { name, vr, kind, causality: Causality::Input, variability: Variability::Discrete, start: Some(start), unit, description: d }
    }
    /// An output.
    pub const fn output(name: &'static str, vr: u32, kind: Kind, variability: Variability, unit: &'static str, d: &'static str) -> Self {
        Var { name, vr, kind, causality: Causality::Output, variability, start: None, unit, description: d }
    }
}

/// What modelDescription.xml says about the FMU besides its variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Name of the shared library in `binaries/<platform>/` (without `.so`).
    pub model_identifier: &'static str,
    /// FMI 2.0 `guid` = FMI 3.0 `instantiationToken`; checked at instantiation.
    pub guid: &'static str,
    pub description: &'static str,
    pub generation_tool: &'static str,
    /// DefaultExperiment.
    pub stop_time_s: f64,
    pub step_size_s: f64,
}

/// The variable of `kind` with value reference `vr`: O(1) when the table is indexed by value reference
/// (`table[vr].vr == vr`), else a linear search.
pub fn find(table: &'static [Var], vr: u32) -> Option<&'static Var> {
    match table.get(vr as usize) {
        Some(v) if v.vr == vr => Some(v),
        _ => table.iter().find(|v| v.vr == vr),
    }
}

/// Table checks every FMU runs in a test: unique names, unique value references, parameters and inputs
/// have start values, outputs have none. Returns the first problem.
pub fn check_table(table: &[Var]) -> Result<(), String> {
    for (i, a) in table.iter().enumerate() {
        for b in &table[i + 1..] {
            if a.name == b.name {
                return Err(format!("duplicate name {}", a.name));
            }
            if a.vr == b.vr {
                return Err(format!("value reference {} used by {} and {}", a.vr, a.name, b.name));
            }
        }
        let needs_start = a.causality != Causality::Output;
        if needs_start != a.start.is_some() {
            return Err(format!("{}: start value {}", a.name, if needs_start { "missing" } else { "not allowed" }));
        }
        if (a.causality == Causality::Parameter) != (a.variability == Variability::Fixed) {
            return Err(format!("{}: parameters, and only they, are fixed", a.name));
        }
    }
    Ok(())
}
