//! Accuracy of the window of the core's rtk regression snapshot (`ecu/core/tests/fusion_golden_rtk.rs`),
//! by the benchmark's own metrics (docs/contracts/outage-benchmark.md): the fusion filter with the
//! per-vehicle configuration (`fusion-ekf/vehicle`, docs/fusion/configs/rtklibexplorer-drive0708.toml) on
//! the first 160 s of rtklibexplorer drive0708 (imported from ../shared in memory by `cosim import`'s
//! importer, drive check applied), GNSS withheld during the benchmark's first 30 s window (first GNSS epoch
//! + 120 s to + 150 s). Bounds (the benchmark's 30 s windows on this drive have median 0.98 and max 2.72
//! km/h vector velocity RMSE, docs/fusion/benchmark.md): vector velocity RMSE under 3 km/h, end error under
//! 10 % of the distance driven in the window, heading RMSE under 2 deg. Without ../shared: SKIPPED loudly.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench::{self, Outage, estimators::FusionVehicleFactory, metrics};
use cosim::check;
use cosim::drive::import_rtk;

/// The snapshot's span: GPS seconds of the week of the drive's first epoch + 160 s.
const UNTIL_NS: i64 = 243_418_500_000_000;

#[test]
fn rtk_snapshot_window_is_within_bounds() {
    let Some(imu) = shared_data::path("the rtk snapshot window test's drive", "drives/rtklibexplorer-drive0708/imu_1934_gpst.csv") else {
        return;
    };
    let mut d = import_rtk::import(imu.parent().unwrap()).unwrap();
    d.imu.retain(|s| s.t_ns <= UNTIL_NS);
    d.gnss.retain(|s| s.t_ns <= UNTIL_NS);
    d.truth.retain(|s| s.t_ns <= UNTIL_NS);
    let r = check::check_and_fix(&mut d, None);
    assert!(r.passes(false), "the cut drive fails the drive check: {}", r.summary());
    d.sort_by_time();
    let stream = bench::input_stream(&d);
    let first_gnss = stream.iter().find_map(|s| if let bench::Sample::Gnss(g) = s { Some(g.t_ns) } else { None }).unwrap();
    let s = 1_000_000_000;
    let o = Outage { length_s: 30, start_ns: first_gnss + 120 * s, end_ns: first_gnss + 150 * s };
    let f = FusionVehicleFactory { name: "fusion-ekf/vehicle", variant: ecu::fusion::FilterVariant::Ekf };
    let (cfg, from) = f.config(&d.meta.name).unwrap();
    assert!(from.is_some(), "the per-vehicle file of {} is read", d.meta.name);
    assert_eq!(cfg.fusion.gnss.lever_arm_m, [0.0, 0.0, -0.65]);
    let truth_t: Vec<i64> = d.truth.iter().map(|t| t.t_ns).collect();
    let track = bench::replay(&f, &d.meta, &stream, &truth_t, Some(&o), None).unwrap();
    let m = metrics::window_metrics(&metrics::TruthCtx::new(&d.truth), &track, &o);
    let (v, e, h) = (m.vel_rmse_vector_kmh.unwrap(), m.end_error_pct.unwrap(), m.heading_rmse_deg.unwrap());
    eprintln!(
        "rtk window +120-150 s: speed RMSE {:.2} km/h, vector {v:.2} km/h, end {:.2} m ({e:.2} % of {:.0} m), heading RMSE {h:.2} deg",
        m.vel_rmse_speed_kmh.unwrap(),
        m.end_error_m.unwrap(),
        m.distance_true_m
    );
    assert!(v < 3.0, "vector velocity RMSE {v} km/h");
    assert!(e < 10.0, "end error {e} %");
    assert!(h < 2.0, "heading RMSE {h} deg");
}
