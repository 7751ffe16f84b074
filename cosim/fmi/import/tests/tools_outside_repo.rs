//! The FMI tools as a new user runs them: from a folder outside the repository (no relative path to the
//! repo's DBC or config may be needed), with `--help` that lists every option's choices and defaults;
//! and the filter FMU's accuracy in the loop, which must equal the in-process core's on the same drive.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use std::path::Path;
use std::process::{Command, Output};

fn run(bin: &str, cwd: &Path, args: &[&str]) -> Output {
    let out = Command::new(bin).current_dir(cwd).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{bin} {args:?} failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn help(bin: &str) -> String {
    let tmp = tempfile::tempdir().unwrap();
    String::from_utf8(run(bin, tmp.path(), &["--help"]).stdout).unwrap()
}

#[test]
fn help_lists_every_option_with_its_choices_and_defaults() {
    let cosim = help(env!("CARGO_BIN_EXE_fmi-cosim"));
    for w in ["--fmu", "--config", "--dbc", "--estimator", "--filter", "--filter-estimator", "--md", "--plant-csv"] {
        assert!(cosim.contains(w), "fmi-cosim --help lacks {w}:\n{cosim}");
    }
    for w in ["odo-gyro-dr", "fusion-ekf", "fusion-ukf/vehicle", "pf", "built-in", "plant_200s.toml", "step_s", "(s)"] {
        assert!(cosim.contains(w), "fmi-cosim --help lacks `{w}`:\n{cosim}");
    }
    let bench = help(env!("CARGO_BIN_EXE_fmi-bench"));
    for w in ["--plant", "--filter", "--config", "--runs", "--estimators", "[default: 15]", "[default: fusion-ekf,ekf]", "dr-hold", "built-in"] {
        assert!(bench.contains(w), "fmi-bench --help lacks `{w}`:\n{bench}");
    }
    assert!(!bench.contains(env!("CARGO_MANIFEST_DIR")), "fmi-bench --help names a path of the build machine:\n{bench}");
    let inputs = help(env!("CARGO_BIN_EXE_filter-inputs"));
    for w in ["--drive", "--out", "sim:default:SEED", "comma:DIR", "`-` = stdout", "[default: sim:default:1]"] {
        assert!(inputs.contains(w), "filter-inputs --help lacks `{w}`:\n{inputs}");
    }
}

#[test]
fn fmi_cosim_and_fmi_bench_run_outside_the_repo_with_the_built_in_dbc_and_config() {
    let fmus = tempfile::tempdir().unwrap();
    let plant = common::build_plant_fmu(fmus.path());
    let filter = common::build_filter_fmu(fmus.path());
    let cwd = tempfile::tempdir().unwrap();
    let (plant, filter) = (plant.to_str().unwrap(), filter.to_str().unwrap());
    let out = run(
        env!("CARGO_BIN_EXE_fmi-cosim"),
        cwd.path(),
        &["--fmu", plant, "--estimator", "fusion-ekf", "--filter", filter, "--md", "t.md"],
    );
    let table = String::from_utf8(out.stdout).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("built-in navecu_sensors.dbc"), "{stderr}");
    // the rows of the 30 s windows: same numbers (3 significant digits) for the core and the filter FMU
    let row = |name: &str| {
        let head = format!("| {name} | 30 |");
        table.lines().find_map(|l| l.strip_prefix(&head)).map(str::to_string)
    };
    let core = row("fusion-ekf").unwrap_or_else(|| panic!("no fusion-ekf row:\n{table}"));
    let fmu = row("fusion-ekf (filter FMU)").unwrap_or_else(|| panic!("no filter FMU row:\n{table}"));
    assert_eq!(core, fmu, "{table}");
    assert_eq!(std::fs::read_to_string(cwd.path().join("t.md")).unwrap().trim(), table.trim());
    let out = run(
        env!("CARGO_BIN_EXE_fmi-bench"),
        cwd.path(),
        &["--plant", plant, "--filter", filter, "--runs", "1", "--estimators", "ekf", "--md", "acc.md"],
    );
    let bench = String::from_utf8(out.stdout).unwrap();
    assert!(bench.contains("| plant FMU + filter FMU ekf | 20001 |"), "{bench}");
    // the accuracy table of fmi-cosim: the same header, and the filter FMU's rows equal the core's
    let header = table.lines().find(|l| l.starts_with("| estimator |")).unwrap_or_else(|| panic!("no header:
{table}"));
    assert!(bench.lines().any(|l| l == header), "fmi-bench lacks fmi-cosim's table header:
{bench}");
    let acc = std::fs::read_to_string(cwd.path().join("acc.md")).unwrap();
    assert!(bench.contains(acc.trim()), "--md writes the printed table");
    let brow = |name: &str, w: &str| {
        let head = format!("| {name} | {w} |");
        acc.lines().find_map(|l| l.strip_prefix(&head)).map(str::to_string).unwrap_or_else(|| panic!("no {name} {w} s row:
{acc}"))
    };
    for w in ["30", "60"] {
        assert_eq!(brow("ekf", w), brow("ekf (filter FMU)", w), "{acc}");
    }
}

#[test]
fn filter_inputs_writes_to_stdout_outside_the_repo() {
    let cwd = tempfile::tempdir().unwrap();
    let out = run(env!("CARGO_BIN_EXE_filter-inputs"), cwd.path(), &["--drive", "sim:default:1", "--out", "-"]);
    let csv = String::from_utf8(out.stdout).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("time,imu_t_s,"), "{header}");
    assert!(csv.lines().count() > 60_000, "{} rows", csv.lines().count());
    assert!(String::from_utf8_lossy(&out.stderr).contains("samples over"));
}

/// Every number of two JSON values equal within `rel` (relative), all else equal.
fn assert_close(a: &serde_json::Value, b: &serde_json::Value, rel: f64, at: &str) {
    use serde_json::Value::{Array, Number, Object};
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= rel * x.abs().max(y.abs()).max(1e-9), "{at}: {x} vs {y}");
        }
        (Object(x), Object(y)) => {
            assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>(), "{at}");
            for (k, v) in x {
                assert_close(v, &y[k], rel, &format!("{at}.{k}"));
            }
        }
        (Array(x), Array(y)) => x.iter().zip(y).for_each(|(x, y)| assert_close(x, y, rel, at)),
        _ => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn filter_fmu_outage_metrics_in_the_loop_equal_the_in_process_core() {
    let dir = tempfile::tempdir().unwrap();
    let plant = fmi_import::Fmu::load(&common::build_plant_fmu(dir.path())).unwrap();
    let filter = fmi_import::Fmu::load(&common::build_filter_fmu(dir.path())).unwrap();
    let cfg = common::config();
    let table = fmi_import::master::run_plant(&plant, &cfg).unwrap();
    let drive = fmi_import::master::noisy_drive(&table, &cfg);
    let rec = tempfile::tempdir().unwrap();
    let drive = fmi_import::master::through_project_dbc(&drive, rec.path()).unwrap();
    for kind in [ecu::EstimatorKind::FusionEkf, ecu::EstimatorKind::Ekf] {
        let core = fmi_import::master::benchmark(&drive, kind.as_str()).unwrap().remove(0);
        let fmu = fmi_import::accuracy::filter_fmu_report(&filter, kind, &drive).unwrap();
        assert_eq!(fmu.estimator, format!("{kind} (filter FMU)"));
        assert!(!fmu.outages.is_empty() && fmu.no_outage.pos_rmse_m.is_some(), "{fmu:?}");
        let (mut c, f) = (serde_json::to_value(&core).unwrap(), serde_json::to_value(&fmu).unwrap());
        c["estimator"] = f["estimator"].clone();
        eprintln!("{kind}: core {c}\n{kind}: fmu  {f}");
        assert_close(&c, &f, 1e-9, kind.as_str());
    }
}
