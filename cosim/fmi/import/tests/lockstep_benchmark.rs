//! The plant FMU in lockstep with the ECU estimators over the 200 s scenario, through the sensor DBC,
//! and the outage benchmark table.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use fmi_import::master::{benchmark, noisy_drive, run_plant, through_dbc};

#[test]
fn plant_fmu_drives_the_ecu_and_the_benchmark_table_is_produced() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = fmi_import::Fmu::load(&common::build_plant_fmu(dir.path())).unwrap();
    let cfg = common::config();
    let table = run_plant(&fmu, &cfg).unwrap();
    let drive = noisy_drive(&table, &cfg);
    assert_eq!(drive.imu.len(), 20_001);
    assert!(drive.gnss.len() >= 999);
    let dbc = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../dbc/data/navecu_sensors.dbc");
    let rec = tempfile::tempdir().unwrap();
    let decoded = through_dbc(&drive, std::path::Path::new(dbc), rec.path()).unwrap();
    assert_eq!(decoded.imu.len(), drive.imu.len());
    assert_eq!(decoded.gnss.len(), drive.gnss.len());
    let reports = benchmark(&decoded, "ekf,dr-hold").unwrap();
    let md = cosim::bench::report::markdown(&reports);
    eprintln!("{md}");
    assert_eq!(reports.len(), 2);
    for r in &reports {
        assert!(!r.outages.is_empty(), "{}: no outage windows", r.estimator);
        let pos = r.no_outage.pos_rmse_m.unwrap();
        assert!(pos.is_finite() && pos < 20.0, "{}: no-outage position RMSE {pos}", r.estimator);
    }
    assert!(md.contains("ekf") && md.contains("dr-hold"));
}
