//! `modelDescription.xml` (FMI 2.0, co-simulation) written from the variable table in `vars.rs`.

use crate::vars::{Causality, GUID, Kind, MODEL_IDENTIFIER, MODEL_NAME, VARS, Var};
use std::fmt::Write;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn var_xml(v: &Var, out: &mut String) {
    let (caus, variab, initial) = match v.causality {
        Causality::Parameter => ("parameter", "fixed", "exact"),
        Causality::Output => ("output", "continuous", "calculated"),
    };
    let _ = write!(
        out,
        "    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{caus}\" variability=\"{variab}\" initial=\"{initial}\" description=\"{}\">\n      ",
        esc(v.name),
        v.vr,
        esc(v.description)
    );
    let start = match (v.kind, v.start) {
        (Kind::Real, Some(s)) => format!(" start=\"{s:?}\""),
        (Kind::Integer, Some(s)) => format!(" start=\"{}\"", s as i64),
        (_, None) => String::new(),
    };
    let unit = if v.unit.is_empty() || v.kind == Kind::Integer { String::new() } else { format!(" unit=\"{}\"", esc(v.unit)) };
    match v.kind {
        Kind::Real => {
            let _ = write!(out, "<Real{start}{unit}/>");
        }
        Kind::Integer => {
            let _ = write!(out, "<Integer{start}/>");
        }
    }
    out.push_str("\n    </ScalarVariable>\n");
}

/// The complete modelDescription.xml text.
pub fn model_description() -> String {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{MODEL_NAME}\" guid=\"{GUID}\" description=\"Kinematic bicycle vehicle plant with ideal IMU (FRD), wheel and GNSS outputs\" generationTool=\"navecu fmi-plant\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">"
    );
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\" canNotUseMemoryManagementFunctions=\"true\"/>"
    );
    let mut units: Vec<&str> = VARS.iter().filter(|v| v.kind == Kind::Real && !v.unit.is_empty()).map(|v| v.unit).collect();
    units.sort_unstable();
    units.dedup();
    s.push_str("  <UnitDefinitions>\n");
    for u in units {
        let _ = writeln!(s, "    <Unit name=\"{}\"/>", esc(u));
    }
    s.push_str("  </UnitDefinitions>\n");
    s.push_str("  <DefaultExperiment startTime=\"0.0\" stopTime=\"200.0\" stepSize=\"0.01\"/>\n");
    s.push_str("  <ModelVariables>\n");
    for v in VARS {
        var_xml(v, &mut s);
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let outputs: Vec<usize> =
        VARS.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i + 1).collect();
    for i in &outputs {
        let _ = writeln!(s, "      <Unknown index=\"{i}\"/>");
    }
    s.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in &outputs {
        let _ = writeln!(s, "      <Unknown index=\"{i}\"/>");
    }
    s.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variable_is_described_once() {
        let x = model_description();
        for v in VARS {
            assert_eq!(x.matches(&format!("name=\"{}\"", v.name)).count(), 1, "{}", v.name);
        }
        assert!(x.contains(GUID));
        let n_out = VARS.iter().filter(|v| v.causality == Causality::Output).count();
        assert_eq!(x.matches("<Unknown index=").count(), 2 * n_out);
    }
}
