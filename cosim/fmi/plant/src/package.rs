//! The `.fmu` packer (shared with the filter FMU, in `fmi_export::package`).

pub use fmi_export::package::{PLATFORM_FMI2, PLATFORM_FMI3, PackError, pack_fmu, sibling_cdylib, write_fmus};
