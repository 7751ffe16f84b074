//! `fmi-simulate`, the generic run mode, against FMPy: on the project's plant FMU through FMI 2.0 and
//! FMI 3.0, with variables of every type (Real, Integer, Boolean, String in both; Float32, Int8..UInt64
//! through FMI 3.0) (no third-party FMU could be obtained on this machine: the Modelica Reference-FMUs are not on
//! PyPI, FMPy ships none, and the PythonFMU examples of the `crane-fmu` wheel fail to instantiate in FMPy
//! itself). Against the committed FMPy golden (tests/golden/plant_fmpy.csv, `simulate_fmu` with the
//! same times and start values) and, when `fmpy` is installed, against a live `fmpy simulate` run with
//! other parameter settings (else SKIPPED, said loudly).
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use std::path::Path;
use std::process::Command;

/// A CSV as text cells: (header, rows). Cells are split at commas outside double quotes; a quoted cell
/// keeps its quotes (FMPy quotes its header names, which are unquoted here).
type Csv = (Vec<String>, Vec<Vec<String>>);

fn split_cells(line: &str) -> Vec<String> {
    let (mut cells, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => {
                quoted = !quoted;
                cur.push(c);
            }
            ',' if !quoted => cells.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    cells.push(cur);
    cells
}

fn read_csv(text: &str) -> Csv {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = split_cells(lines.next().unwrap()).iter().map(|h| h.trim().trim_matches('"').to_string()).collect();
    (header, lines.map(split_cells).collect())
}

/// A cell as a number: True/False (FMPy's Boolean) = 1/0; None for a String cell.
fn num(cell: &str) -> Option<f64> {
    match cell.trim() {
        "True" => Some(1.0),
        "False" => Some(0.0),
        c => c.parse().ok(),
    }
}

/// Worst relative difference over the columns both share, rows matched by time (`b` every `stride` rows
/// of `a`); panics on a time mismatch, and unless the cells are equal text where `b`'s cell is not a
/// decimal fraction (integers, Booleans). Returns (worst, values compared).
fn compare(a: &Csv, b: &Csv, stride: usize) -> (f64, usize) {
    let (mut worst, mut n) = (0.0f64, 0);
    assert_eq!(a.1.len(), (b.1.len() - 1) * stride + 1, "row counts");
    for (i, rb) in b.1.iter().enumerate() {
        let ra = &a.1[i * stride];
        assert!((num(&ra[0]).unwrap() - num(&rb[0]).unwrap()).abs() < 1e-9, "time {} vs {}", ra[0], rb[0]);
        for (j, name) in b.0.iter().enumerate().skip(1) {
            let Some(k) = a.0.iter().position(|x| x == name) else { continue };
            let (x, y) = (num(&ra[k]).unwrap(), num(&rb[j]).unwrap());
            if !rb[j].contains(['.', 'e']) {
                assert_eq!(ra[k], rb[j], "{name} at row {i}: the same integer or Boolean text");
            }
            worst = worst.max((x - y).abs() / y.abs().max(1.0));
            n += 1;
        }
    }
    (worst, n)
}

/// A column of `c` by name.
fn column<'a>(c: &'a Csv, name: &str) -> Vec<&'a str> {
    let k = c.0.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {:?}", c.0));
    c.1.iter().map(|r| r[k].as_str()).collect()
}

fn simulate(fmu: &Path, args: &[&str]) -> String {
    let cwd = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fmi-simulate")).current_dir(cwd.path()).arg(fmu).args(args).output().unwrap();
    assert!(out.status.success(), "fmi-simulate failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn simulate_equals_the_fmpy_golden_through_fmi2_and_fmi3() {
    let golden = read_csv(&std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/plant_fmpy.csv")).unwrap());
    let dir = tempfile::tempdir().unwrap();
    for fmu in [common::build_plant_fmu(dir.path()), common::build_plant_fmu3(dir.path())] {
        let args = ["--start-time", "0", "--stop-time", "200", "--step-size", "0.01", "--set", "profile=0", "--set", "wheelbase_m=2.7", "-o", "-"];
        let ours = read_csv(&simulate(&fmu, &args));
        assert_eq!(ours.1.len(), 20_001);
        let (worst, n) = compare(&ours, &golden, 10);
        eprintln!("{}: {n} values against the FMPy golden, worst relative difference {worst:e}", fmu.display());
        assert!(n > 2000 * 20 && worst <= 1e-12, "worst {worst}");
    }
}

#[test]
fn simulate_equals_a_live_fmpy_run_with_other_settings_of_every_type() {
    if Command::new("fmpy").arg("--version").output().is_err() {
        eprintln!("SKIPPED: `fmpy` is not installed (pip install fmpy==0.3.32); the live FMPy comparison did not run");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (fmu, fmi3) in [(common::build_plant_fmu(dir.path()), false), (common::build_plant_fmu3(dir.path()), true)] {
        // a String, a Boolean (FMPy takes true/false, ours also 1/0), a Real and, FMI 3.0 only, a Float32
        let mut fmpy_sets = vec!["profile_name", "circle", "mirror_steer", "true", "wheelbase_m", "3.1"];
        let mut ours_sets = vec!["--set", "profile_name=circle", "--set", "mirror_steer=1", "--set", "wheelbase_m=3.1"];
        if fmi3 {
            fmpy_sets.extend(["speed_scale", "1.5"]);
            ours_sets.extend(["--set", "speed_scale=1.5"]);
        }
        let ref_csv = dir.path().join("fmpy.csv");
        let st = Command::new("fmpy")
            .args(["simulate", fmu.to_str().unwrap(), "--start-time", "0", "--stop-time", "30", "--output-interval", "0.05"])
            .arg("--start-values")
            .args(&fmpy_sets)
            .args(["--output-file", ref_csv.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(st.status.success(), "fmpy simulate failed: {}", String::from_utf8_lossy(&st.stderr));
        let fmpy = read_csv(&std::fs::read_to_string(&ref_csv).unwrap());
        let mut args = vec!["--stop-time", "30", "--step-size", "0.05", "-o", "-"];
        args.extend(&ours_sets);
        let ours = read_csv(&simulate(&fmu, &args));
        // FMPy's columns in FMPy's order; ours adds the String output last (FMPy 0.3.32 records no String)
        assert_eq!(ours.0[1..ours.0.len() - 1], fmpy.0[1..], "the same output variables, in the same order");
        assert_eq!(ours.0.last().map(String::as_str), Some("active_profile"));
        assert!(column(&ours, "active_profile").iter().all(|c| *c == "\"circle\""));
        let (worst, n) = compare(&ours, &fmpy, 1);
        eprintln!("{}: {n} values against live `fmpy simulate`, worst relative difference {worst:e}", fmu.display());
        assert!(n >= 601 * 21 && worst <= 1e-12, "worst {worst}");
        // the Boolean output changes: at rest until the circle's ramp starts at 5 s, then moving
        let still = column(&fmpy, "standstill");
        assert_eq!((still[0], still[still.len() - 1]), ("True", "False"));
        // a circle at 10 m/s (x 1.5 through FMI 3.0) with delta = -0.1 rad (mirrored), L = 3.1 m:
        // yaw rate v tan(delta) / L, turning left
        let v = if fmi3 { 15.0 } else { 10.0 };
        let r = num(column(&ours, "yaw_rate_radps").last().unwrap()).unwrap();
        let want = v * (-0.1f64).tan() / 3.1;
        assert!((r - want).abs() < 1e-6 * want.abs(), "yaw rate {r}, want {want}");
        if fmi3 {
            assert_eq!(column(&ours, "turn_direction").last(), Some(&"-1"));
            assert_eq!(column(&ours, "speed_display_kph").last(), Some(&"54"));
            let cdeg = num(column(&ours, "yaw_rate_cdegps").last().unwrap()).unwrap();
            assert!((cdeg - (want.to_degrees() * 100.0).round()).abs() < 0.5, "yaw rate {cdeg} cdeg/s");
            assert_eq!(column(&ours, "time_ns").last(), Some(&"30000000000"));
            assert_eq!(column(&ours, "steps_done").last(), Some(&"600"));
        }
    }
}

#[test]
fn simulate_names_a_bad_setting_and_lists_its_options() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = common::build_plant_fmu(dir.path());
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_fmi-simulate")).current_dir(dir.path()).args(args).output().unwrap();
    let out = run(&[fmu.to_str().unwrap(), "--set", "no_such_var=1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no variable named `no_such_var`"));
    let out = run(&[fmu.to_str().unwrap(), "--set", "profile=1.5"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not an integer"), "{}", String::from_utf8_lossy(&out.stderr));
    let out = run(&[fmu.to_str().unwrap(), "--set", "mirror_steer=yes"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("`yes` is not a Boolean (true, false, 1 or 0)"), "{}", String::from_utf8_lossy(&out.stderr));
    // an unknown profile name is the FMU's initialisation error, with its message
    let out = run(&[fmu.to_str().unwrap(), "--set", "profile_name=oval"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code() == Some(1) && err.contains("profile_name = \"oval\" unknown (one of urban200, circle)"), "{err}");
    // FMI 3.0 only types: a UInt16 output records, a Float32 out of range is refused before the FMU
    let fmu3 = common::build_plant_fmu3(dir.path());
    let out = run(&[fmu3.to_str().unwrap(), "--stop-time", "1", "--output-variables", "heading_cdeg,standstill,speed_kph", "-o", "-"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().next(), Some("time,speed_kph,heading_cdeg,standstill"), "FMPy's type order: Float32, UInt16, Boolean");
    assert_eq!(text.lines().nth(1), Some("0.0,0.0,0,True"));
    let out = run(&[fmu3.to_str().unwrap(), "--set", "speed_scale=1e40"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a number within single precision"));
    // the default output file, with the default experiment of the modelDescription
    let out = run(&[fmu.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.path().join("navecu_plant_out.csv").is_file());
    let help = String::from_utf8(run(&["--help"]).stdout).unwrap();
    for w in ["--start-time", "--stop-time", "--step-size", "--set <NAME=VALUE>", "--output-variables", "--output-file", "`-` = stdout", "(s)", "DefaultExperiment"] {
        assert!(help.contains(w), "--help lacks `{w}`:\n{help}");
    }
}
