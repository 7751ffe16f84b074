//! The generic run mode (`fmi-simulate`): any FMI 2.0 or FMI 3.0 co-simulation FMU from a start to a
//! stop time on a fixed communication step, with parameter settings by name, to a CSV of its outputs
//! at every communication point, as `fmpy simulate` does for co-simulation FMUs (our `step_s` is FMPy's
//! `--output-interval`, its communication step for co-simulation).
//!
//! Defaults, from modelDescription.xml's `<DefaultExperiment>`: start time `startTime` (else 0 s), stop
//! time `stopTime` (else start + 1 s), step `stepSize` (else (stop - start) / 500). Communication points
//! `start + k * step` for `k = 0..n`, `n = ceil((stop - start) / step)`, the last point clamped to `stop`
//! (no accumulated rounding). Settings `NAME=VALUE` are applied after instantiation and before
//! initialisation: Real/Float64 and Float32 a number, Integer, Int8..UInt64 and Enumeration an integer
//! within the type's range, Boolean `true`/`false`/`1`/`0`, String the text as it is.
//!
//! Recorded: every variable with causality `output` (or the names asked for) of every scalar type but
//! Binary and Clock, in FMPy's column order: grouped by type (FMI 2.0: Real, Integer and Enumeration,
//! Boolean; FMI 3.0: Float32, Float64, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64 and
//! Enumeration, UInt64, Boolean), modelDescription order inside a group, and the String variables last
//! (FMPy 0.3.32 does not record String variables at all). CSV cells ([`csv_text`]): numbers as the
//! shortest decimal that reads back to the same value (Float32 at single precision), Boolean `True` /
//! `False` as `fmpy simulate` writes them (NumPy's bool), a String in double quotes with `"` doubled
//! (RFC 4180).

use crate::error::{FmiError, Result};
use crate::fmu::{Fmu, Value};
use crate::model_description::BaseType;

/// What to simulate; `None` = the FMU's default experiment (module doc).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimulateOptions {
    pub start_s: Option<f64>,
    pub stop_s: Option<f64>,
    pub step_s: Option<f64>,
    /// `(name, value text)` settings.
    pub set: Vec<(String, String)>,
    /// Output variables (default: every output of a recordable type).
    pub outputs: Option<Vec<String>>,
}

/// The recorded values: `rows[k][j]` is variable `names[j]` at `t_s[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimTable {
    pub names: Vec<String>,
    pub t_s: Vec<f64>,
    pub rows: Vec<Vec<Value>>,
}

/// The resolved times of a run (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Times {
    pub start_s: f64,
    pub stop_s: f64,
    pub step_s: f64,
}

fn bad(fmu: &Fmu, reason: String) -> FmiError {
    FmiError::Config { path: fmu.path.clone(), reason }
}

/// The times of the run: the options, else the default experiment, else the module doc's defaults.
pub fn times(fmu: &Fmu, o: &SimulateOptions) -> Result<Times> {
    let d = fmu.md.default_experiment;
    let start_s = o.start_s.or(d.start_s).unwrap_or(0.0);
    let stop_s = o.stop_s.or(d.stop_s).unwrap_or(start_s + 1.0);
    let step_s = o.step_s.or(d.step_s).unwrap_or((stop_s - start_s) / 500.0);
    if !(start_s.is_finite() && stop_s > start_s && step_s > 0.0 && step_s.is_finite()) {
        return Err(bad(fmu, format!("times: start {start_s} s, stop {stop_s} s, step {step_s} s (need stop > start, step > 0)")));
    }
    Ok(Times { start_s, stop_s, step_s })
}

/// FMPy's column group of a base type (module doc); None = not recordable (Binary, Clock).
fn group(base: BaseType, fmi3: bool) -> Option<usize> {
    use BaseType as B;
    let order: &[&[B]] = if fmi3 {
        &[
            &[B::Float32],
            &[B::Real],
            &[B::Int8],
            &[B::UInt8],
            &[B::Int16],
            &[B::UInt16],
            &[B::Integer],
            &[B::UInt32],
            &[B::Int64, B::Enumeration],
            &[B::UInt64],
            &[B::Boolean],
            &[B::String],
        ]
    } else {
        &[&[B::Real], &[B::Integer, B::Enumeration], &[B::Boolean], &[B::String]]
    };
    order.iter().position(|g| g.contains(&base))
}

/// The output variables in FMPy's order: (name, value reference, base type).
fn outputs(fmu: &Fmu, o: &SimulateOptions) -> Result<Vec<(String, u32, BaseType)>> {
    let fmi3 = fmu.is_fmi3();
    if let Some(names) = &o.outputs {
        for n in names {
            let v = fmu.variable(n)?;
            if group(v.base, fmi3).is_none() {
                return Err(bad(fmu, format!("output `{n}` is {:?}: Binary and Clock variables cannot be recorded", v.base)));
            }
        }
    }
    let wanted = |name: &str, causality: &str| match &o.outputs {
        Some(names) => names.iter().any(|n| n == name),
        None => causality == "output",
    };
    let mut out: Vec<(usize, (String, u32, BaseType))> = fmu
        .md
        .variables
        .iter()
        .filter(|v| v.name != "time" && wanted(&v.name, &v.causality))
        .filter_map(|v| group(v.base, fmi3).map(|g| (g, (v.name.clone(), v.vr, v.base))))
        .collect();
    out.sort_by_key(|(g, _)| *g);
    Ok(out.into_iter().map(|(_, v)| v).collect())
}

/// The value of `--set NAME=VALUE` for a variable of type `base` (module doc).
pub fn parse_value(base: BaseType, text: &str) -> std::result::Result<Value, String> {
    let t = text.trim();
    let int = |lo: i64, hi: i64| match t.parse::<i64>() {
        Ok(x) if (lo..=hi).contains(&x) => Ok(Value::Int(x)),
        _ => Err(format!("`{t}` is not an integer in [{lo}, {hi}]")),
    };
    let uint = |hi: u64| match t.parse::<u64>() {
        Ok(x) if x <= hi => Ok(Value::UInt(x)),
        _ => Err(format!("`{t}` is not an integer in [0, {hi}]")),
    };
    match base {
        BaseType::Real => t.parse().map(Value::Real).map_err(|_| format!("`{t}` is not a number")),
        BaseType::Float32 => match t.parse::<f32>() {
            Ok(x) if x.is_finite() || t.parse::<f64>().is_ok_and(|d| !d.is_finite()) => Ok(Value::Float32(x)),
            _ => Err(format!("`{t}` is not a number within single precision")),
        },
        BaseType::Integer => int(i32::MIN.into(), i32::MAX.into()),
        BaseType::Int8 => int(i8::MIN.into(), i8::MAX.into()),
        BaseType::Int16 => int(i16::MIN.into(), i16::MAX.into()),
        BaseType::Int64 | BaseType::Enumeration => int(i64::MIN, i64::MAX),
        BaseType::UInt8 => uint(u8::MAX.into()),
        BaseType::UInt16 => uint(u16::MAX.into()),
        BaseType::UInt32 => uint(u32::MAX.into()),
        BaseType::UInt64 => uint(u64::MAX),
        BaseType::Boolean => match t.to_ascii_lowercase().as_str() {
            "true" | "1" => Ok(Value::Bool(true)),
            "false" | "0" => Ok(Value::Bool(false)),
            _ => Err(format!("`{t}` is not a Boolean (true, false, 1 or 0)")),
        },
        BaseType::String => Ok(Value::Text(text.to_string())),
        BaseType::Other => Err("a Binary or Clock variable cannot be set".into()),
    }
}

/// Applies one `NAME=VALUE` setting.
fn apply(fmu: &Fmu, inst: &mut crate::fmu::Instance<'_>, name: &str, value: &str) -> Result<()> {
    let v = fmu.variable(name)?;
    let base = if v.base == BaseType::Enumeration && !fmu.is_fmi3() { BaseType::Integer } else { v.base };
    let x = parse_value(base, value).map_err(|e| bad(fmu, format!("--set {name}={value}: {e} ({:?} variable)", v.base)))?;
    inst.set_value(base, v.vr, &x, name)
}

/// Runs the FMU (module doc) and returns the outputs at every communication point.
pub fn simulate(fmu: &Fmu, o: &SimulateOptions) -> Result<SimTable> {
    let t = times(fmu, o)?;
    let outs = outputs(fmu, o)?;
    let names: Vec<String> = outs.iter().map(|(n, ..)| n.clone()).collect();
    // consecutive runs of one base type: one get call each
    let mut runs: Vec<(BaseType, Vec<u32>, Vec<String>)> = Vec::new();
    for (n, vr, b) in &outs {
        match runs.last_mut() {
            Some((rb, vrs, ns)) if rb == b => {
                vrs.push(*vr);
                ns.push(n.clone());
            }
            _ => runs.push((*b, vec![*vr], vec![n.clone()])),
        }
    }
    let mut inst = fmu.instantiate("fmi_simulate")?;
    inst.setup(t.start_s, Some(t.stop_s))?;
    for (n, v) in &o.set {
        apply(fmu, &mut inst, n, v)?;
    }
    inst.enter_initialization()?;
    inst.exit_initialization()?;
    let n = ((t.stop_s - t.start_s) / t.step_s - 1e-9).ceil().max(1.0) as usize;
    let point = |k: usize| (t.start_s + k as f64 * t.step_s).min(t.stop_s);
    let mut table = SimTable { names, t_s: Vec::with_capacity(n + 1), rows: Vec::with_capacity(n + 1) };
    for k in 0..=n {
        if k > 0 {
            let h = point(k) - inst.t_s;
            inst.do_step(h)?;
            inst.t_s = point(k);
        }
        let mut row = Vec::with_capacity(outs.len());
        for (b, vrs, ns) in &runs {
            row.extend(inst.get_values(*b, vrs, ns)?);
        }
        table.t_s.push(inst.t_s);
        table.rows.push(row);
    }
    inst.terminate()?;
    Ok(table)
}

/// One CSV cell (module doc).
pub fn cell(v: &Value) -> String {
    match v {
        Value::Real(x) => format!("{x:?}"),
        Value::Float32(x) => format!("{x:?}"),
        Value::Int(i) => i.to_string(),
        Value::UInt(u) => u.to_string(),
        Value::Bool(b) => (if *b { "True" } else { "False" }).to_string(),
        Value::Text(t) => format!("\"{}\"", t.replace('"', "\"\"")),
    }
}

/// The table as CSV: a header `time,NAME,...`, one row per communication point (module doc).
pub fn csv_text(t: &SimTable) -> String {
    let mut s = String::from("time");
    for n in &t.names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (ts, r) in t.t_s.iter().zip(&t.rows) {
        s.push_str(&format!("{ts:?}"));
        for v in r {
            s.push(',');
            s.push_str(&cell(v));
        }
        s.push('\n');
    }
    s
}

/// Parses `NAME=VALUE`.
pub fn parse_setting(s: &str) -> std::result::Result<(String, String), String> {
    match s.split_once('=') {
        Some((n, v)) if !n.trim().is_empty() => Ok((n.trim().to_string(), v.trim().to_string())),
        _ => Err(format!("`{s}`: expected NAME=VALUE")),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn settings_parse_per_type_with_ranges() {
        assert_eq!(parse_value(BaseType::Boolean, "TRUE"), Ok(Value::Bool(true)));
        assert_eq!(parse_value(BaseType::Boolean, "0"), Ok(Value::Bool(false)));
        assert!(parse_value(BaseType::Boolean, "yes").unwrap_err().contains("not a Boolean"));
        assert_eq!(parse_value(BaseType::String, " a, b "), Ok(Value::Text(" a, b ".into())));
        assert_eq!(parse_value(BaseType::Int8, "-128"), Ok(Value::Int(-128)));
        assert!(parse_value(BaseType::Int8, "128").unwrap_err().contains("[-128, 127]"));
        assert!(parse_value(BaseType::UInt8, "-1").is_err());
        assert_eq!(parse_value(BaseType::UInt64, "18446744073709551615"), Ok(Value::UInt(u64::MAX)));
        assert_eq!(parse_value(BaseType::Float32, "1.1"), Ok(Value::Float32(1.1)));
        assert!(parse_value(BaseType::Float32, "1e39").is_err());
        assert!(parse_value(BaseType::Integer, "1.5").unwrap_err().contains("not an integer"));
    }

    #[test]
    fn cells_are_written_as_fmpy_and_rfc_4180_do() {
        assert_eq!(cell(&Value::Bool(true)), "True");
        assert_eq!(cell(&Value::Float32(0.1)), "0.1");
        assert_eq!(cell(&Value::Real(0.1f32 as f64)), "0.10000000149011612");
        assert_eq!(cell(&Value::Text("say \"hi\", twice".into())), "\"say \"\"hi\"\", twice\"");
        assert_eq!(cell(&Value::UInt(u64::MAX)), "18446744073709551615");
    }
}
