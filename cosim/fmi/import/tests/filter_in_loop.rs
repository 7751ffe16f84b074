//! The filter FMU in the co-simulation loop with the plant FMU (inputs set at every communication point,
//! doStep, outputs read) gives exactly the estimates of the core estimator called in-process on the same
//! samples, for the fusion EKF and the thesis EKF, over the 200 s plant scenario.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use ecu::EstimatorKind;
use fmi_import::Fmu;
use fmi_import::cosim_loop::{FilterSide, run_loop};

#[test]
fn filter_fmu_in_the_loop_equals_the_in_process_core() {
    let dir = tempfile::tempdir().unwrap();
    let plant = Fmu::load(&common::build_plant_fmu(dir.path())).unwrap();
    let filter = Fmu::load(&common::build_filter_fmu(dir.path())).unwrap();
    let cfg = common::config();
    for (idx, kind) in [(8, EstimatorKind::FusionEkf), (3, EstimatorKind::Ekf)] {
        assert_eq!(EstimatorKind::ALL[idx as usize], kind);
        let a = run_loop(&plant, FilterSide::Fmu(&filter, idx), &cfg).unwrap();
        let b = run_loop(&plant, FilterSide::Core(kind), &cfg).unwrap();
        assert_eq!(a.steps, 20_001);
        assert_eq!(a.trace.len(), 201);
        // samples: 20,001 IMU + 201 GNSS + 10,001 wheels
        assert_eq!(a.trace.last().unwrap()[4], 30_203.0, "{kind}");
        assert!(a.trace.last().unwrap()[0] >= 0.0);
        assert_eq!(a, b, "{kind}: filter FMU and in-process core differ");
        let moving = a.trace.iter().filter(|r| r[0] > 1.0).count();
        eprintln!("{kind}: {} trace points equal, {moving} while moving", a.trace.len());
        assert!(moving > 100, "{kind}: the estimate never moved");
    }
}
