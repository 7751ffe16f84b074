//! `modelDescription.xml` for FMI 2.0 and FMI 3.0 co-simulation, written from the variable table (the
//! same `const` table the C layer checks every get/set against).

use crate::vars::{Causality, Kind, ModelInfo, Var, Variability};
use std::fmt::Write;

/// Value reference of the FMI 3.0 independent variable `time` (served by the C layer).
pub const TIME_VR: u32 = 999_999;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn causality(v: &Var) -> &'static str {
    match v.causality {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability(v: &Var) -> &'static str {
    match v.variability {
        Variability::Fixed => "fixed",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// `initial` attribute: exact for parameters, calculated for outputs, none for inputs (FMI 2.0 forbids it).
fn initial(v: &Var) -> &'static str {
    match v.causality {
        Causality::Parameter => " initial=\"exact\"",
        Causality::Input => "",
        Causality::Output => " initial=\"calculated\"",
    }
}

fn start(v: &Var) -> String {
    match (v.kind, v.start) {
        (Kind::Real, Some(s)) => format!(" start=\"{s:?}\""),
        (Kind::Integer, Some(s)) => format!(" start=\"{}\"", s as i64),
        (_, None) => String::new(),
    }
}

fn unit(v: &Var) -> String {
    if v.unit.is_empty() || v.kind == Kind::Integer { String::new() } else { format!(" unit=\"{}\"", esc(v.unit)) }
}

fn units(vars: &[Var]) -> String {
    let mut u: Vec<&str> = vars.iter().filter(|v| v.kind == Kind::Real && !v.unit.is_empty()).map(|v| v.unit).collect();
    u.sort_unstable();
    u.dedup();
    let mut s = String::from("  <UnitDefinitions>\n");
    for x in u {
        let _ = writeln!(s, "    <Unit name=\"{}\"/>", esc(x));
    }
    s.push_str("  </UnitDefinitions>\n");
    s
}

fn header(info: &ModelInfo, version: &str, token_attr: &str) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"{version}\" modelName=\"{}\" {token_attr}=\"{}\" description=\"{}\" generationTool=\"{}\" variableNamingConvention=\"flat\"{}>",
        esc(info.model_name),
        esc(info.guid),
        esc(info.description),
        esc(info.generation_tool),
        if version == "2.0" { " numberOfEventIndicators=\"0\"" } else { "" }
    );
    s
}

fn default_experiment(info: &ModelInfo) -> String {
    format!("  <DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\" stepSize=\"{:?}\"/>\n", info.stop_time_s, info.step_size_s)
}

/// FMI 2.0 co-simulation modelDescription.xml.
pub fn fmi2(info: &ModelInfo, vars: &[Var]) -> String {
    let mut s = header(info, "2.0", "guid");
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" canNotUseMemoryManagementFunctions=\"true\"/>",
        esc(info.model_identifier)
    );
    s.push_str(&units(vars));
    s.push_str(&default_experiment(info));
    s.push_str("  <ModelVariables>\n");
    for v in vars {
        let _ = write!(
            s,
            "    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"{} description=\"{}\">\n      ",
            esc(v.name),
            v.vr,
            causality(v),
            variability(v),
            initial(v),
            esc(v.description)
        );
        let tag = if v.kind == Kind::Real { "Real" } else { "Integer" };
        let _ = write!(s, "<{tag}{}{}/>\n    </ScalarVariable>\n", start(v), unit(v));
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    // 1-based indices into ModelVariables
    let outputs: Vec<usize> =
        vars.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i + 1).collect();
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

/// FMI 3.0 co-simulation modelDescription.xml (Real = Float64, Integer = Int32, plus the independent
/// variable `time` at [`TIME_VR`]).
pub fn fmi3(info: &ModelInfo, vars: &[Var]) -> String {
    let mut s = header(info, "3.0", "instantiationToken");
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" hasEventMode=\"false\" providesIntermediateUpdate=\"false\"/>",
        esc(info.model_identifier)
    );
    s.push_str(&units(vars));
    s.push_str(&default_experiment(info));
    s.push_str("  <ModelVariables>\n");
    let _ = writeln!(
        s,
        "    <Float64 name=\"time\" valueReference=\"{TIME_VR}\" causality=\"independent\" variability=\"continuous\" description=\"Simulation time\"/>"
    );
    for v in vars {
        let tag = if v.kind == Kind::Real { "Float64" } else { "Int32" };
        let _ = writeln!(
            s,
            "    <{tag} name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"{}{}{} description=\"{}\"/>",
            esc(v.name),
            v.vr,
            causality(v),
            variability(v),
            initial(v),
            start(v),
            unit(v),
            esc(v.description)
        );
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(s, "    <Output valueReference=\"{}\"/>", v.vr);
    }
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(s, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
    }
    s.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const INFO: ModelInfo = ModelInfo {
        model_name: "m",
        model_identifier: "m",
        guid: "{g}",
        description: "a & b",
        generation_tool: "t",
        stop_time_s: 1.0,
        step_size_s: 0.1,
    };
    const VARS: &[Var] = &[
        Var::param("k", 0, Kind::Integer, 3.0, "", "K"),
        Var::input("u_m", 1, Kind::Real, -1.0, "m", "U <in>"),
        Var::output("y", 2, Kind::Real, Variability::Discrete, "m", "Y"),
    ];

    #[test]
    fn both_versions_describe_every_variable_once() {
        for x in [fmi2(&INFO, VARS), fmi3(&INFO, VARS)] {
            for v in VARS {
                assert_eq!(x.matches(&format!("name=\"{}\"", v.name)).count(), 1, "{}", v.name);
            }
            assert!(x.contains("a &amp; b") && x.contains("U &lt;in&gt;"));
            assert!(x.contains("start=\"-1.0\"") && x.contains("start=\"3\""));
        }
        let x2 = fmi2(&INFO, VARS);
        assert!(x2.contains("guid=\"{g}\"") && x2.contains("<Unknown index=\"3\"/>"));
        assert!(x2.contains("causality=\"input\" variability=\"discrete\" description"));
        let x3 = fmi3(&INFO, VARS);
        assert!(x3.contains("instantiationToken=\"{g}\"") && x3.contains("<Output valueReference=\"2\"/>"));
        assert!(x3.contains("<Int32 name=\"k\"") && x3.contains("causality=\"independent\""));
        assert_eq!(crate::vars::check_table(VARS), Ok(()));
    }
}
