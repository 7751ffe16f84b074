//! modelDescription.xml of the filter FMU, from the table in `vars.rs`.

use crate::vars::{INFO, VARS};

/// FMI 2.0 text.
pub fn model_description() -> String {
    fmi_export::xml::fmi2(&INFO, VARS)
}

/// FMI 3.0 text.
pub fn model_description_fmi3() -> String {
    fmi_export::xml::fmi3(&INFO, VARS)
}
