//! The generic run mode (`fmi-simulate`): any FMI 2.0 or FMI 3.0 co-simulation FMU from a start to a
//! stop time on a fixed communication step, with parameter settings by name, to a CSV of its outputs
//! at every communication point, as `fmpy simulate` does for co-simulation FMUs (our `step_s` is FMPy's
//! `--output-interval`, its communication step for co-simulation).
//!
//! Defaults, from modelDescription.xml's `<DefaultExperiment>`: start time `startTime` (else 0 s), stop
//! time `stopTime` (else start + 1 s), step `stepSize` (else (stop - start) / 500). Communication points
//! `start + k * step` for `k = 0..n`, `n = ceil((stop - start) / step)`, the last point clamped to `stop`
//! (no accumulated rounding). Settings `NAME=VALUE` are applied after instantiation and before
//! initialisation (Real: a float, Integer and FMI 2.0 Enumeration: an integer); Boolean and String
//! variables are refused with a message (this importer does not call their setters). Outputs: every
//! variable with causality `output` of a Real or Integer type (in modelDescription order), or the names
//! asked for.

use crate::error::{FmiError, Result};
use crate::fmu::Fmu;
use crate::master::PlantTable;
use crate::model_description::BaseType;

/// What to simulate; `None` = the FMU's default experiment (module doc).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimulateOptions {
    pub start_s: Option<f64>,
    pub stop_s: Option<f64>,
    pub step_s: Option<f64>,
    /// `(name, value text)` settings.
    pub set: Vec<(String, String)>,
    /// Output variables (default: every Real or Integer output).
    pub outputs: Option<Vec<String>>,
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

/// The output variables: (name, value reference, Real or Integer).
fn outputs(fmu: &Fmu, o: &SimulateOptions) -> Result<Vec<(String, u32, BaseType)>> {
    let readable = |b: BaseType| b == BaseType::Real || b == BaseType::Integer;
    match &o.outputs {
        None => Ok(fmu
            .md
            .variables
            .iter()
            .filter(|v| v.causality == "output" && readable(v.base))
            .map(|v| (v.name.clone(), v.vr, v.base))
            .collect()),
        Some(names) => names
            .iter()
            .map(|n| {
                let v = fmu.variable(n)?;
                if !readable(v.base) {
                    return Err(bad(fmu, format!("output `{n}` is {:?}: only Real and Integer variables can be recorded", v.base)));
                }
                Ok((v.name.clone(), v.vr, v.base))
            })
            .collect(),
    }
}

/// Applies one `NAME=VALUE` setting.
fn apply(fmu: &Fmu, inst: &mut crate::fmu::Instance<'_>, name: &str, value: &str) -> Result<()> {
    let v = fmu.variable(name)?;
    let parse_err = |what: &str| bad(fmu, format!("--set {name}={value}: `{value}` is not {what}"));
    match v.base {
        BaseType::Real => inst.set_real(v.vr, value.trim().parse().map_err(|_| parse_err("a number"))?, name),
        BaseType::Integer => inst.set_integer(v.vr, value.trim().parse().map_err(|_| parse_err("an integer"))?, name),
        BaseType::Enumeration if !fmu.is_fmi3() => {
            inst.set_integer(v.vr, value.trim().parse().map_err(|_| parse_err("an integer (enumeration item)"))?, name)
        }
        other => Err(bad(fmu, format!("--set {name}: a {other:?} variable; this importer sets Real and Integer variables only"))),
    }
}

/// Runs the FMU (module doc) and returns the outputs at every communication point.
pub fn simulate(fmu: &Fmu, o: &SimulateOptions) -> Result<PlantTable> {
    let t = times(fmu, o)?;
    let outs = outputs(fmu, o)?;
    let names: Vec<String> = outs.iter().map(|(n, ..)| n.clone()).collect();
    let (reals, ints): (Vec<_>, Vec<_>) = (0..outs.len()).partition(|&i| outs[i].2 == BaseType::Real);
    let real_vrs: Vec<u32> = reals.iter().map(|&i| outs[i].1).collect();
    let int_vrs: Vec<u32> = ints.iter().map(|&i| outs[i].1).collect();
    let real_names: Vec<String> = reals.iter().map(|&i| names[i].clone()).collect();
    let int_names: Vec<String> = ints.iter().map(|&i| names[i].clone()).collect();
    let mut inst = fmu.instantiate("fmi_simulate")?;
    inst.setup(t.start_s, Some(t.stop_s))?;
    for (n, v) in &o.set {
        apply(fmu, &mut inst, n, v)?;
    }
    inst.enter_initialization()?;
    inst.exit_initialization()?;
    let n = ((t.stop_s - t.start_s) / t.step_s - 1e-9).ceil().max(1.0) as usize;
    let point = |k: usize| (t.start_s + k as f64 * t.step_s).min(t.stop_s);
    let (mut rbuf, mut ibuf) = (vec![0.0; real_vrs.len()], vec![0i32; int_vrs.len()]);
    let mut table = PlantTable { names, t_s: Vec::with_capacity(n + 1), rows: Vec::with_capacity(n + 1) };
    for k in 0..=n {
        if k > 0 {
            let h = point(k) - inst.t_s;
            inst.do_step(h)?;
            inst.t_s = point(k);
        }
        inst.get_real(&real_vrs, &mut rbuf, &real_names)?;
        inst.get_integers(&int_vrs, &mut ibuf, &int_names)?;
        let mut row = vec![0.0; outs.len()];
        reals.iter().zip(&rbuf).for_each(|(&i, x)| row[i] = *x);
        ints.iter().zip(&ibuf).for_each(|(&i, x)| row[i] = f64::from(*x));
        table.t_s.push(inst.t_s);
        table.rows.push(row);
    }
    inst.terminate()?;
    Ok(table)
}

/// Parses `NAME=VALUE`.
pub fn parse_setting(s: &str) -> std::result::Result<(String, String), String> {
    match s.split_once('=') {
        Some((n, v)) if !n.trim().is_empty() => Ok((n.trim().to_string(), v.trim().to_string())),
        _ => Err(format!("`{s}`: expected NAME=VALUE")),
    }
}
