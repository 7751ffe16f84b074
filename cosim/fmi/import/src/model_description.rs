//! A minimal reader of FMI 2.0 and FMI 3.0 `modelDescription.xml`: fmiVersion, guid (FMI 3.0:
//! instantiationToken), the co-simulation modelIdentifier and the variables (name, value reference,
//! causality, base type; FMI 2.0 `<ScalarVariable><Real/>`, FMI 3.0 `<Float64 .../>`). Attribute values
//! are unescaped for the five XML entities; comments and processing instructions are skipped.

/// Base type of a scalar variable (FMI 3.0: Float64 = Real, Int32 = Integer; Float32 and Int8..UInt64
/// exist in FMI 3.0 only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
    Float32,
    Int8,
    UInt8,
    Int16,
    UInt16,
    UInt32,
    Int64,
    UInt64,
    /// An FMI 3.0 type this importer does not read (Binary, Clock).
    Other,
}

/// FMI 3.0 variable element names and their base type.
const FMI3_TYPES: [(&str, BaseType); 15] = [
    ("Float64", BaseType::Real),
    ("Int32", BaseType::Integer),
    ("Boolean", BaseType::Boolean),
    ("String", BaseType::String),
    ("Enumeration", BaseType::Enumeration),
    ("Float32", BaseType::Float32),
    ("Int8", BaseType::Int8),
    ("UInt8", BaseType::UInt8),
    ("Int16", BaseType::Int16),
    ("UInt16", BaseType::UInt16),
    ("UInt32", BaseType::UInt32),
    ("Int64", BaseType::Int64),
    ("UInt64", BaseType::UInt64),
    ("Binary", BaseType::Other),
    ("Clock", BaseType::Other),
];

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub vr: u32,
    pub causality: String,
    pub base: BaseType,
}

/// `<DefaultExperiment>`: the times (s) the FMU's author suggests (each optional).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_s: Option<f64>,
    pub stop_s: Option<f64>,
    pub step_s: Option<f64>,
}

/// The parts of modelDescription.xml the importer needs.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub guid: String,
    pub cs_model_identifier: Option<String>,
    pub variables: Vec<ScalarVariable>,
    pub default_experiment: DefaultExperiment,
}

fn default_experiment(t: &[(&str, &str)]) -> DefaultExperiment {
    let Some((_, tag)) = t.iter().find(|(n, _)| *n == "DefaultExperiment") else { return DefaultExperiment::default() };
    let num = |a: &str| attr(tag, a).and_then(|v| v.trim().parse::<f64>().ok());
    DefaultExperiment { start_s: num("startTime"), stop_s: num("stopTime"), step_s: num("stepSize") }
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&apos;", "'").replace("&amp;", "&")
}

/// Attributes of the start tag beginning at `tag` (text after '<' up to the matching '>').
fn attr(tag: &str, name: &str) -> Option<String> {
    let mut rest = tag;
    while let Some(i) = rest.find(name) {
        let before_ok = i == 0 || rest[..i].ends_with(|c: char| c.is_whitespace());
        let after = rest[i + name.len()..].trim_start();
        if before_ok && let Some(a) = after.strip_prefix('=') {
            let a = a.trim_start();
            let q = a.chars().next()?;
            if q == '"' || q == '\'' {
                let end = a[1..].find(q)?;
                return Some(unescape(&a[1..1 + end]));
            }
        }
        rest = &rest[i + name.len()..];
    }
    None
}

/// Start tags in document order: (element name, the tag text).
fn tags(xml: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        if let Some(r) = rest.strip_prefix("!--") {
            rest = r.find("-->").map_or("", |j| &r[j + 3..]);
            continue;
        }
        let Some(end) = rest.find('>') else { break };
        let tag = &rest[..end];
        rest = &rest[end + 1..];
        if tag.starts_with('?') || tag.starts_with('/') || tag.starts_with('!') {
            continue;
        }
        let name_end = tag.find(|c: char| c.is_whitespace() || c == '/').unwrap_or(tag.len());
        out.push((&tag[..name_end], tag));
    }
    out
}

/// Parses the text; Err(reason) on a missing required element or attribute.
pub fn parse(xml: &str) -> Result<ModelDescription, String> {
    let t = tags(xml);
    let root = t.iter().find(|(n, _)| *n == "fmiModelDescription").ok_or("no <fmiModelDescription> element")?;
    let fmi_version = attr(root.1, "fmiVersion").ok_or("fmiModelDescription has no fmiVersion")?;
    let cs_model_identifier = t.iter().find(|(n, _)| *n == "CoSimulation").and_then(|(_, tag)| attr(tag, "modelIdentifier"));
    if fmi_version.starts_with("3.") {
        let guid = attr(root.1, "instantiationToken").ok_or("fmiModelDescription has no instantiationToken")?;
        let variables = fmi3_variables(&t)?;
        return Ok(ModelDescription { fmi_version, guid, cs_model_identifier, variables, default_experiment: default_experiment(&t) });
    }
    let guid = attr(root.1, "guid").ok_or("fmiModelDescription has no guid")?;
    let mut variables = Vec::new();
    for (k, (n, tag)) in t.iter().enumerate() {
        if *n != "ScalarVariable" {
            continue;
        }
        let name = attr(tag, "name").ok_or("a ScalarVariable has no name")?;
        let vr = attr(tag, "valueReference")
            .and_then(|v| v.parse::<u32>().ok())
            .ok_or_else(|| format!("ScalarVariable `{name}` has no valid valueReference"))?;
        let causality = attr(tag, "causality").unwrap_or_else(|| "local".into());
        let base = match t.get(k + 1).map(|(n, _)| *n) {
            Some("Real") => BaseType::Real,
            Some("Integer") => BaseType::Integer,
            Some("Boolean") => BaseType::Boolean,
            Some("String") => BaseType::String,
            Some("Enumeration") => BaseType::Enumeration,
            _ => return Err(format!("ScalarVariable `{name}` has no type element")),
        };
        variables.push(ScalarVariable { name, vr, causality, base });
    }
    Ok(ModelDescription { fmi_version, guid, cs_model_identifier, variables, default_experiment: default_experiment(&t) })
}

/// FMI 3.0: every variable is one element named after its type, inside `<ModelVariables>`.
fn fmi3_variables(t: &[(&str, &str)]) -> Result<Vec<ScalarVariable>, String> {
    let mut out = Vec::new();
    let mut inside = false;
    for (n, tag) in t {
        match *n {
            "ModelVariables" => inside = true,
            "ModelStructure" => inside = false,
            _ if inside => {
                let Some((_, base)) = FMI3_TYPES.iter().find(|(name, _)| name == n) else { continue };
                let name = attr(tag, "name").ok_or("a variable has no name")?;
                let vr = attr(tag, "valueReference")
                    .and_then(|v| v.parse::<u32>().ok())
                    .ok_or_else(|| format!("variable `{name}` has no valid valueReference"))?;
                let causality = attr(tag, "causality").unwrap_or_else(|| "local".into());
                out.push(ScalarVariable { name, vr, causality, base: *base });
            }
            _ => {}
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn parses_variables_and_skips_comments() {
        let x = r#"<?xml version="1.0"?><!-- <ScalarVariable name="no"> -->
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
<CoSimulation modelIdentifier="id"/>
<ModelVariables>
 <ScalarVariable name="a&amp;b" valueReference="3" causality="output"><Real/></ScalarVariable>
 <ScalarVariable name="k" valueReference="0" causality="parameter"><Integer start="1"/></ScalarVariable>
</ModelVariables></fmiModelDescription>"#;
        let m = parse(x).unwrap();
        assert_eq!(m.guid, "{g}");
        assert_eq!(m.cs_model_identifier.as_deref(), Some("id"));
        assert_eq!(m.variables.len(), 2);
        assert_eq!(m.variables[0].name, "a&b");
        assert_eq!(m.variables[0].vr, 3);
        assert_eq!(m.variables[1].base, BaseType::Integer);
        assert_eq!(m.default_experiment, DefaultExperiment::default());
        assert!(parse("<foo/>").is_err());
    }

    #[test]
    fn parses_fmi3_variables() {
        let x = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{t}">
<CoSimulation modelIdentifier="id"/><DefaultExperiment startTime="0" stopTime="3.5" stepSize="1e-3"/><ModelVariables>
 <Float64 name="time" valueReference="9" causality="independent"/>
 <Float64 name="y" valueReference="3" causality="output"/>
 <Int32 name="k" valueReference="4" causality="parameter" start="1"/>
</ModelVariables><ModelStructure><Output valueReference="3"/></ModelStructure></fmiModelDescription>"#;
        let m = parse(x).unwrap();
        assert_eq!((m.fmi_version.as_str(), m.guid.as_str()), ("3.0", "{t}"));
        assert_eq!(m.variables.len(), 3);
        assert_eq!((m.variables[1].name.as_str(), m.variables[1].vr, m.variables[1].base), ("y", 3, BaseType::Real));
        assert_eq!(m.variables[2].base, BaseType::Integer);
        let d = m.default_experiment;
        assert_eq!((d.start_s, d.stop_s, d.step_s), (Some(0.0), Some(3.5), Some(1e-3)));
    }
}
