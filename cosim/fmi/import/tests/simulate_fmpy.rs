//! `fmi-simulate`, the generic run mode, against FMPy: on the project's plant FMU through FMI 2.0 and
//! FMI 3.0 (no third-party FMU could be obtained on this machine: the Modelica Reference-FMUs are not on
//! PyPI, FMPy ships none, and the PythonFMU examples of the `crane-fmu` wheel fail to instantiate in FMPy
//! itself). Against the committed FMPy golden (tests/golden/plant_fmpy.csv, `simulate_fmu` with the
//! same times and start values) and, when `fmpy` is installed, against a live `fmpy simulate` run with
//! other parameter settings (else SKIPPED, said loudly).
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use std::path::Path;
use std::process::Command;

/// (header, rows) of a CSV of numbers (FMPy quotes its header names).
fn read_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines.next().unwrap().split(',').map(|h| h.trim().trim_matches('"').to_string()).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect()).collect();
    (header, rows)
}

/// Worst relative difference over the columns both share, rows matched by time (`b` every `stride` rows
/// of `a`); panics on a time mismatch. Returns (worst, values compared).
fn compare(a: &(Vec<String>, Vec<Vec<f64>>), b: &(Vec<String>, Vec<Vec<f64>>), stride: usize) -> (f64, usize) {
    let (mut worst, mut n) = (0.0f64, 0);
    assert_eq!(a.1.len(), (b.1.len() - 1) * stride + 1, "row counts");
    for (i, rb) in b.1.iter().enumerate() {
        let ra = &a.1[i * stride];
        assert!((ra[0] - rb[0]).abs() < 1e-9, "time {} vs {}", ra[0], rb[0]);
        for (j, name) in b.0.iter().enumerate().skip(1) {
            let Some(k) = a.0.iter().position(|x| x == name) else { continue };
            worst = worst.max((ra[k] - rb[j]).abs() / rb[j].abs().max(1.0));
            n += 1;
        }
    }
    (worst, n)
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
fn simulate_equals_a_live_fmpy_run_with_other_settings() {
    if Command::new("fmpy").arg("--version").output().is_err() {
        eprintln!("SKIPPED: `fmpy` is not installed (pip install fmpy==0.3.32); the live FMPy comparison did not run");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for fmu in [common::build_plant_fmu(dir.path()), common::build_plant_fmu3(dir.path())] {
        let ref_csv = dir.path().join("fmpy.csv");
        let st = Command::new("fmpy")
            .args(["simulate", fmu.to_str().unwrap(), "--start-time", "0", "--stop-time", "30", "--output-interval", "0.05"])
            .args(["--start-values", "profile", "1", "wheelbase_m", "3.1", "--output-file", ref_csv.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(st.status.success(), "fmpy simulate failed: {}", String::from_utf8_lossy(&st.stderr));
        let fmpy = read_csv(&std::fs::read_to_string(&ref_csv).unwrap());
        let args = ["--stop-time", "30", "--step-size", "0.05", "--set", "profile=1", "--set", "wheelbase_m=3.1", "-o", "-"];
        let ours = read_csv(&simulate(&fmu, &args));
        assert_eq!(ours.0[1..], fmpy.0[1..], "the same output variables, in the same order");
        let (worst, n) = compare(&ours, &fmpy, 1);
        eprintln!("{}: {n} values against live `fmpy simulate`, worst relative difference {worst:e}", fmu.display());
        assert!(n >= 601 * 20 && worst <= 1e-12, "worst {worst}");
        // a circle at 10 m/s with delta = 0.1 rad and L = 3.1 m: yaw rate v tan(delta) / L
        let r = ours.0.iter().position(|h| h == "yaw_rate_radps").unwrap();
        let want = 10.0 * 0.1f64.tan() / 3.1;
        assert!((ours.1.last().unwrap()[r] - want).abs() < 1e-6 * want, "yaw rate {}", ours.1.last().unwrap()[r]);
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
    // the default output file, with the default experiment of the modelDescription
    let out = run(&[fmu.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.path().join("navecu_plant_out.csv").is_file());
    let help = String::from_utf8(run(&["--help"]).stdout).unwrap();
    for w in ["--start-time", "--stop-time", "--step-size", "--set <NAME=VALUE>", "--output-variables", "--output-file", "`-` = stdout", "(s)", "DefaultExperiment"] {
        assert!(help.contains(w), "--help lacks `{w}`:\n{help}");
    }
}
