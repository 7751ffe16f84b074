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

/// The `start` attribute (FMI 2.0 also for String; FMI 3.0 writes a String's start as a `<Start>`
/// element, see [`fmi3`]).
fn start(v: &Var) -> String {
    match (v.kind, v.start) {
        (Kind::Real, Some(s)) => format!(" start=\"{s:?}\""),
        (Kind::Float32, Some(s)) => format!(" start=\"{:?}\"", s as f32),
        (Kind::Boolean, Some(s)) => format!(" start=\"{}\"", s != 0.0),
        (Kind::String, Some(_)) => format!(" start=\"{}\"", esc(v.text_start)),
        (_, Some(s)) => format!(" start=\"{}\"", s as i64),
        (_, None) => String::new(),
    }
}

fn unit(v: &Var) -> String {
    if v.unit.is_empty() || !v.kind.is_float() { String::new() } else { format!(" unit=\"{}\"", esc(v.unit)) }
}

fn units(vars: &[Var]) -> String {
    let mut u: Vec<&str> = vars.iter().filter(|v| v.kind.is_float() && !v.unit.is_empty()).map(|v| v.unit).collect();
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

/// FMI 2.0 co-simulation modelDescription.xml (the FMI 3.0-only kinds are left out).
pub fn fmi2(info: &ModelInfo, vars: &[Var]) -> String {
    let vars: Vec<Var> = vars.iter().filter(|v| !v.kind.fmi3_only()).copied().collect();
    let vars = &vars[..];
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
        let tag = match v.kind {
            Kind::Real => "Real",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
            _ => "Integer",
        };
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

/// FMI 3.0 co-simulation modelDescription.xml (Real = Float64, Integer = Int32, the other kinds by their
/// FMI 3.0 names, a String start as a `<Start value>` child, plus the independent variable `time` at
/// [`TIME_VR`]).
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
        let tag = v.kind.fmi3_name();
        let text_start = v.kind == Kind::String && v.start.is_some();
        let _ = write!(
            s,
            "    <{tag} name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"{}{}{} description=\"{}\"",
            esc(v.name),
            v.vr,
            causality(v),
            variability(v),
            initial(v),
            if text_start { String::new() } else { start(v) },
            unit(v),
            esc(v.description)
        );
        if text_start {
            let _ = writeln!(s, ">\n      <Start value=\"{}\"/>\n    </{tag}>", esc(v.text_start));
        } else {
            s.push_str("/>\n");
        }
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
        Var::param_text("label", 3, "a \"b\"", "L"),
        Var::output("on", 4, Kind::Boolean, Variability::Discrete, "", "On"),
        Var::output("n", 5, Kind::UInt16, Variability::Discrete, "", "N"),
    ];

    #[test]
    fn both_versions_describe_every_variable_once() {
        for x in [fmi2(&INFO, VARS), fmi3(&INFO, VARS)] {
            for v in VARS.iter().filter(|v| !v.kind.fmi3_only()) {
                assert_eq!(x.matches(&format!("name=\"{}\"", v.name)).count(), 1, "{}", v.name);
            }
            assert!(x.contains("a &amp; b") && x.contains("U &lt;in&gt;"));
            assert!(x.contains("start=\"-1.0\"") && x.contains("start=\"3\""));
        }
        let x2 = fmi2(&INFO, VARS);
        assert!(x2.contains("guid=\"{g}\"") && x2.contains("<Unknown index=\"3\"/>"));
        assert!(x2.contains("causality=\"input\" variability=\"discrete\" description"));
        assert!(x2.contains("<String start=\"a &quot;b&quot;\"/>") && x2.contains("<Boolean/>"));
        assert!(!x2.contains("name=\"n\"") && x2.contains("<Unknown index=\"5\"/>") && !x2.contains("index=\"6\""));
        let x3 = fmi3(&INFO, VARS);
        assert!(x3.contains("instantiationToken=\"{g}\"") && x3.contains("<Output valueReference=\"2\"/>"));
        assert!(x3.contains("<Int32 name=\"k\"") && x3.contains("causality=\"independent\""));
        assert!(x3.contains("<Start value=\"a &quot;b&quot;\"/>\n    </String>") && x3.contains("<UInt16 name=\"n\""));
        assert_eq!(crate::vars::check_table(VARS), Ok(()));
    }
}
