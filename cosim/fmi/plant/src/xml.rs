//! `modelDescription.xml` (FMI 2.0 and 3.0 co-simulation) written from the variable table in `vars.rs`.

use crate::vars::{INFO, VARS};

/// The FMI 2.0 modelDescription.xml text.
pub fn model_description() -> String {
    fmi_export::xml::fmi2(&INFO, VARS)
}

/// The FMI 3.0 modelDescription.xml text.
pub fn model_description_fmi3() -> String {
    fmi_export::xml::fmi3(&INFO, VARS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vars::{Causality, GUID};

    #[test]
    fn every_variable_is_described_once() {
        let x = model_description();
        for v in VARS {
            assert_eq!(x.matches(&format!("name=\"{}\"", v.name)).count(), 1, "{}", v.name);
        }
        assert!(x.contains(GUID));
        let n_out = VARS.iter().filter(|v| v.causality == Causality::Output).count();
        assert_eq!(x.matches("<Unknown index=").count(), 2 * n_out);
        let x3 = model_description_fmi3();
        assert!(x3.contains("fmiVersion=\"3.0\"") && x3.contains(GUID));
        assert_eq!(x3.matches("<Output valueReference=").count(), n_out);
    }
}
