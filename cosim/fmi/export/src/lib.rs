//! The FMU export layer shared by the project's FMUs (`fmi-plant`, `fmi-filter`).
//!
//! - [`vars`]: the variable table type. Each FMU has ONE `const` table; it drives both the C API (which
//!   checks causality and variability of every get/set against it) and `modelDescription.xml`.
//! - [`xml`]: `modelDescription.xml` for FMI 2.0 and FMI 3.0 co-simulation, written from the table.
//! - [`slave`]: the safe trait an FMU model implements ([`Slave`]): values by value reference, initialise,
//!   do a step. No raw pointers.
//! - [`instance`], [`fmi2`], [`fmi3`]: the C API (the only `unsafe` code). Every exported function runs
//!   inside `catch_unwind`; a panic becomes `fmi2Error` / `fmi3Error` with the panic message logged.
//!   An FMU crate exports the symbols with `fmi_export::export_fmi2!(Model);` and/or `export_fmi3!`.
//! - [`package`]: the `.fmu` zip.

pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod package;
pub mod slave;
pub mod vars;
pub mod xml;

pub use slave::{Slave, StepError};
pub use vars::{Causality, Kind, ModelInfo, Value, Var, Variability};
