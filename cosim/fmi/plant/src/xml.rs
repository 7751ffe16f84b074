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
        let x3 = model_description_fmi3();
        for v in VARS {
            let want2 = usize::from(!v.kind.fmi3_only());
            assert_eq!(x.matches(&format!("name=\"{}\"", v.name)).count(), want2, "{}", v.name);
            assert_eq!(x3.matches(&format!("name=\"{}\"", v.name)).count(), 1, "{}", v.name);
        }
        assert!(x.contains(GUID));
        let outputs = || VARS.iter().filter(|v| v.causality == Causality::Output);
        assert_eq!(x.matches("<Unknown index=").count(), 2 * outputs().filter(|v| !v.kind.fmi3_only()).count());
        assert!(x3.contains("fmiVersion=\"3.0\"") && x3.contains(GUID));
        assert_eq!(x3.matches("<Output valueReference=").count(), outputs().count());
        assert!(x.contains("<Boolean start=\"false\"/>") && x.contains("<String start=\"\"/>"));
        assert!(x3.contains("<Float32 name=\"speed_scale\"") && x3.contains("<Start value=\"\"/>"));
    }
}
