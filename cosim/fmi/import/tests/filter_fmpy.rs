//! The filter FMU simulated by FMPy (golden CSVs from scripts/make_filter_goldens.sh: `fmpy` stepping
//! navecu_filter.fmu on the input CSV that `filter-inputs` writes for a drive) gives the same estimates
//! as the core's own replay of the same drive (`filter_stream` -> `ecu::build(kind)` -> `process`),
//! within 1e-9. FMPy is not needed here: the test reads the committed goldens.
//!
//! Each golden row holds `n_samples`, the number of samples the FMU had been handed; the replay feeds
//! exactly that many samples of the stream before comparing, so the comparison does not depend on how
//! FMPy placed its communication points (it is checked separately that every sample older than the row
//! by more than one communication step had been delivered).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use ecu::{Estimate, EstimatorConfig, EstimatorKind, Mode};
use fmi_import::filter_io::{Table, filter_stream, load_drive, read_table, t_s};
use std::path::Path;

fn golden(name: &str) -> Table {
    read_table(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(name)).unwrap()
}

/// The value an output column must have for estimate `e` (written out here from the `Estimate` fields,
/// independently of the FMU's own output code).
fn expected(e: &Estimate, rejected: u64, n: usize, col: &str) -> f64 {
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    let v3 = |o: Option<[f64; 3]>, i: usize, none: f64| o.map_or(none, |a| a[i]);
    let axis = |c: char| match c {
        'n' | 'x' => 0,
        'e' | 'y' => 1,
        _ => 2,
    };
    match col {
        "est_t_s" => ecu::time::ns_to_s(e.t_ns),
        "mode" => match e.mode {
            Mode::Aligning => 0.0,
            Mode::GnssAided => 1.0,
            Mode::DeadReckoning { .. } => 2.0,
            Mode::Degraded => 3.0,
        },
        "dr_since_s" => match e.mode {
            Mode::DeadReckoning { since_ns } => ecu::time::ns_to_s(since_ns),
            _ => -1.0,
        },
        "pos_valid" => b(e.pos_ned_m.is_some()),
        "lla_valid" => b(e.lat_lon_alt.is_some()),
        "pos_n_m" | "pos_e_m" | "pos_d_m" => v3(e.pos_ned_m, axis(col.as_bytes()[4] as char), 0.0),
        "ref_lat_rad" => e.ref_geodetic.map_or(0.0, |g| g.lat_rad),
        "ref_lon_rad" => e.ref_geodetic.map_or(0.0, |g| g.lon_rad),
        "ref_alt_m" => e.ref_geodetic.map_or(0.0, |g| g.alt_m),
        "lat_rad" => e.lat_lon_alt.map_or(0.0, |g| g.lat_rad),
        "lon_rad" => e.lat_lon_alt.map_or(0.0, |g| g.lon_rad),
        "alt_m" => e.lat_lon_alt.map_or(0.0, |g| g.alt_m),
        "vel_n_mps" | "vel_e_mps" | "vel_d_mps" => e.vel_ned_mps[axis(col.as_bytes()[4] as char)],
        "speed_mps" => e.speed_mps,
        "heading_rad" => e.heading_rad,
        "distance_m" => e.distance_m,
        "accel_bias_x_frd_mps2" | "accel_bias_y_frd_mps2" | "accel_bias_z_frd_mps2" => {
            e.accel_bias_frd_mps2[axis(col.as_bytes()[11] as char)]
        }
        "gyro_bias_x_frd_radps" | "gyro_bias_y_frd_radps" | "gyro_bias_z_frd_radps" => {
            e.gyro_bias_frd_radps[axis(col.as_bytes()[10] as char)]
        }
        "accel_scale_valid" => b(e.accel_scale_x.is_some()),
        "accel_scale_x" => e.accel_scale_x.unwrap_or(0.0),
        "std_speed_mps" => e.std.speed_mps,
        "std_distance_m" => e.std.distance_m,
        "std_vel_n_mps" | "std_vel_e_mps" | "std_vel_d_mps" => v3(e.std.vel_ned_mps, axis(col.as_bytes()[8] as char), -1.0),
        "std_heading_rad" => e.std.heading_rad.unwrap_or(-1.0),
        "std_pos_n_m" | "std_pos_e_m" | "std_pos_d_m" => v3(e.std.pos_ned_m, axis(col.as_bytes()[8] as char), -1.0),
        "n_samples" => n as f64,
        "n_rejected" => rejected as f64,
        other => panic!("golden column {other} has no expected value"),
    }
}

/// Compares one golden with the core's replay of `drive`; returns (values compared, worst difference).
fn compare(drive: &str, kind: EstimatorKind, golden_name: &str) -> (usize, f64) {
    let d = load_drive(drive).unwrap();
    let stream = filter_stream(&d);
    let g = golden(golden_name);
    let n_col = g.col("n_samples").unwrap();
    let mut est = ecu::build(kind, &EstimatorConfig::default()).unwrap();
    let (mut fed, mut compared, mut worst, mut worst_at) = (0usize, 0usize, 0.0f64, String::from("all equal"));
    for row in &g.rows {
        let t = row[0];
        let n = row[n_col] as usize;
        assert!(n >= fed && n <= stream.len(), "{golden_name}: n_samples {n} at t = {t} (fed {fed})");
        while fed < n {
            let _ = est.process(&stream[fed]);
            fed += 1;
        }
        // every sample older than one communication step (0.01 s) has been delivered, none from the future
        let due = stream.iter().take_while(|s| t_s(s.t_ns()) < t - 0.0101).count();
        assert!(n >= due, "{golden_name}: at t = {t} only {n} of {due} due samples delivered");
        assert!(n == 0 || t_s(stream[n - 1].t_ns()) <= t + 1e-9, "{golden_name}: sample from the future at t = {t}");
        let e = est.estimate();
        let rejected = est.rejections().total();
        for (c, name) in g.names.iter().enumerate().skip(1) {
            let want = expected(&e, rejected, fed, name);
            let got = row[c];
            // a NaN on either side counts as an infinite difference
            let diff = match (got - want).abs() / want.abs().max(1.0) {
                d if d.is_nan() => f64::INFINITY,
                d => d,
            };
            if diff > worst {
                worst = diff;
                worst_at = format!("{name} at t = {t}: FMPy {got:e}, core {want:e}");
            }
            compared += 1;
        }
    }
    assert_eq!(fed, stream.len(), "{golden_name}: the FMU was handed every sample of the drive");
    // not a vacuous comparison: the filter was aided and moving over most of the drive
    let (speed, mode) = (g.col("speed_mps").unwrap(), g.col("mode").unwrap());
    let moving = g.rows.iter().filter(|r| r[speed] > 1.0).count();
    let aided = g.rows.iter().filter(|r| r[mode] == 1.0).count();
    assert!(moving > g.rows.len() / 2 && aided > g.rows.len() / 2, "{golden_name}: moving {moving}, aided {aided}");
    eprintln!("{golden_name}: {} rows, {compared} values, {fed} samples; worst relative difference {worst:e} ({worst_at})", g.rows.len());
    assert!(worst <= 1e-9, "{golden_name}: worst {worst:e}: {worst_at}");
    (compared, worst)
}

#[test]
fn fmpy_filter_fmu_equals_core_replay_on_the_simulated_default_drive() {
    let (n, _) = compare("sim:default:1", EstimatorKind::FusionEkf, "filter_sim_fusion-ekf.csv");
    assert!(n > 10_000);
    let (n, _) = compare("sim:default:1", EstimatorKind::Ekf, "filter_sim_ekf.csv");
    assert!(n > 10_000);
}

#[test]
fn fmpy_filter_fmu_equals_core_replay_on_the_comma2k19_drive() {
    let Some(dir) = shared_data::path("fmpy_filter_fmu_equals_core_replay_on_the_comma2k19_drive", "drives/comma2k19-rav4-seg40") else {
        return;
    };
    let spec = format!("comma:{}", dir.display());
    let (n, _) = compare(&spec, EstimatorKind::FusionEkf, "filter_comma_fusion-ekf.csv");
    assert!(n > 4_000);
    let (n, _) = compare(&spec, EstimatorKind::Ekf, "filter_comma_ekf.csv");
    assert!(n > 4_000);
}
