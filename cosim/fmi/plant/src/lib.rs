//! The vehicle plant FMU: a kinematic bicycle model (`model`), its variable table (`vars`), the
//! modelDescription.xml writer (`xml`), the FMI 2.0 co-simulation C API (`ffi`, the only unsafe code) and
//! the `.fmu` packer (`package`). Build the archive with
//! `cargo run -p fmi-plant --bin build-fmu -- --out DIR`.

pub mod ffi;
pub mod model;
pub mod package;
pub mod vars;
pub mod xml;
