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

/// Base type: Real (FMI 2.0) = Float64 (FMI 3.0); Integer (FMI 2.0) = Int32 (FMI 3.0); Boolean and
/// String exist in both; the others are FMI 3.0 only (left out of the FMI 2.0 modelDescription.xml and
/// not served by the fmi2 functions, see [`Kind::fmi3_only`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
    Float32,
    Int8,
    UInt8,
    Int16,
    UInt16,
    UInt32,
    Int64,
    UInt64,
}

impl Kind {
    /// A type FMI 2.0 does not have.
    pub const fn fmi3_only(self) -> bool {
        !matches!(self, Kind::Real | Kind::Integer | Kind::Boolean | Kind::String)
    }
    /// Floating point (the only kinds that may be continuous and carry a unit).
    pub const fn is_float(self) -> bool {
        matches!(self, Kind::Real | Kind::Float32)
    }
    /// The FMI 3.0 element name (FMI 2.0: Real, Integer, Boolean, String).
    pub const fn fmi3_name(self) -> &'static str {
        match self {
            Kind::Real => "Float64",
            Kind::Integer => "Int32",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
            Kind::Float32 => "Float32",
            Kind::Int8 => "Int8",
            Kind::UInt8 => "UInt8",
            Kind::Int16 => "Int16",
            Kind::UInt16 => "UInt16",
            Kind::UInt32 => "UInt32",
            Kind::Int64 => "Int64",
            Kind::UInt64 => "UInt64",
        }
    }
}

/// One value of a non-Real, non-Integer variable, as the model hands it over or receives it
/// ([`crate::Slave::get_value`]). Integer widths other than Int32 travel as `Int` (signed) or `UInt`
/// (unsigned); the C layer checks the range of the variable's own type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    Float32(f32),
    Int(i64),
    UInt(u64),
    Bool(bool),
    Text(&'a str),
}

/// One scalar variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Var {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    /// Start value (parameters and inputs; an integer start is stored as f64, exact below 2^53; a
    /// Boolean as 0 or 1; a String's start is `text_start`, and `start` is then `Some(0.0)`).
    pub start: Option<f64>,
    /// Start value of a String parameter or input.
    pub text_start: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
}

impl Var {
    /// A fixed parameter with a start value.
    pub const fn param(name: &'static str, vr: u32, kind: Kind, start: f64, unit: &'static str, d: &'static str) -> Self {
        Var { name, vr, kind, causality: Causality::Parameter, variability: Variability::Fixed, start: Some(start), text_start: "", unit, description: d }
    }
    /// A discrete input with a start value.
    pub const fn input(name: &'static str, vr: u32, kind: Kind, start: f64, unit: &'static str, d: &'static str) -> Self {
        Var { name, vr, kind, causality: Causality::Input, variability: Variability::Discrete, start: Some(start), text_start: "", unit, description: d }
    }
    /// A fixed String parameter with a start text.
    pub const fn param_text(name: &'static str, vr: u32, start: &'static str, d: &'static str) -> Self {
        let mut v = Self::param(name, vr, Kind::String, 0.0, "", d);
        v.text_start = start;
        v
    }
    /// An output.
    pub const fn output(name: &'static str, vr: u32, kind: Kind, variability: Variability, unit: &'static str, d: &'static str) -> Self {
        Var { name, vr, kind, causality: Causality::Output, variability, start: None, text_start: "", unit, description: d }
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
        if a.variability == Variability::Continuous && !a.kind.is_float() {
            return Err(format!("{}: only floating-point variables can be continuous", a.name));
        }
        if (a.causality == Causality::Parameter) != (a.variability == Variability::Fixed) {
            return Err(format!("{}: parameters, and only they, are fixed", a.name));
        }
    }
    Ok(())
}
