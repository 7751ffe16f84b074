//! The project's importer and FMPy (golden CSV from scripts/make_plant_reference.py) give the same plant
//! outputs for the same FMU and communication points, through FMI 2.0 and through FMI 3.0 (the same model
//! behind both C APIs; scripts/fmpy_check.sh also checks FMPy's FMI 3.0 run against its FMI 2.0 run).
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use fmi_import::master::run_plant;

#[test]
fn master_outputs_equal_fmpy() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = fmi_import::Fmu::load(&common::build_plant_fmu(dir.path())).unwrap();
    assert_eq!(fmu.binary_version(), "2.0");
    assert!(!fmu.is_fmi3());
    compare_with_golden(&fmu);
}

#[test]
fn fmi3_master_outputs_equal_fmpy_and_fmi2() {
    let dir = tempfile::tempdir().unwrap();
    let fmu3 = fmi_import::Fmu::load(&common::build_plant_fmu3(dir.path())).unwrap();
    assert_eq!(fmu3.binary_version(), "3.0");
    assert!(fmu3.is_fmi3() && fmu3.md.fmi_version == "3.0");
    compare_with_golden(&fmu3);
    let fmu2 = fmi_import::Fmu::load(&common::build_plant_fmu(dir.path())).unwrap();
    let cfg = common::config();
    let (a, b) = (run_plant(&fmu2, &cfg).unwrap(), run_plant(&fmu3, &cfg).unwrap());
    assert_eq!(a, b, "FMI 2.0 and FMI 3.0 runs of the same plant differ");
}

fn compare_with_golden(fmu: &fmi_import::Fmu) {
    let cfg = common::config();
    let table = run_plant(fmu, &cfg).unwrap();
    assert_eq!(table.t_s.len(), 20_001);
    let golden = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/plant_fmpy.csv")).unwrap();
    let mut lines = golden.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (mut worst, mut worst_name, mut compared) = (0.0f64, String::new(), 0usize);
    for (i, line) in lines.enumerate() {
        let vals: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let k = i * 10;
        assert!((vals[0] - table.t_s[k]).abs() < 1e-9, "time row {i}");
        for (name, v) in header.iter().zip(&vals).skip(1) {
            let Some(c) = table.col(name) else { continue };
            let ours = table.rows[k][c];
            let d = (ours - v).abs() / v.abs().max(1.0);
            if d > worst {
                worst = d;
                worst_name = format!("{name} at t = {}", vals[0]);
            }
            compared += 1;
        }
    }
    eprintln!("compared {compared} values with FMPy: worst relative difference {worst:e} ({worst_name})");
    assert!(compared > 2000 * 20);
    assert!(worst <= 1e-12, "worst {worst} at {worst_name}");
}
