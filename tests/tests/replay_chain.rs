//! The whole chain end to end: simulator -> recorded drive on disk (candump log encoded with the sensor DBC)
//! -> `cosim replay` through navd's in-memory bus (navd's input mapping, pipeline, estimator, output
//! encoder) -> output frames received and decoded with navecu_output.dbc, equal to the core's offline
//! replay of the same log (`e2e_tests::core_offline_replay`: the `ecu` estimator fed directly) in count
//! and bit for bit; and the same on the real RAV4 drive with the car's own CAN frames (needs ../shared).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::drive::recorded::{self, RecordOptions, VehicleBus, VehicleFrames};
use cosim::drive::{dbc_ref, import_comma};
use cosim::replay::output::OutputDecoder;
use cosim::replay::{ReplayOptions, prepare, run_virtual};
use cosim::sim::{Profile, SimConfig, simulate};
use e2e_tests::{core_offline_replay, shared_or_skip};

fn tmp(tag: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("e2e-replay-{tag}-{}", std::process::id()))
}

/// Replays the recorded drive in `dir` through navd's bus and checks it against the core's replay.
fn check(dir: &std::path::Path, estimator: &str, epochs: usize) {
    let rec = recorded::open_recorded(dir).unwrap();
    let opts = ReplayOptions { estimator: estimator.into(), ..ReplayOptions::default() };
    let got = run_virtual(&prepare(&rec, &opts).unwrap()).unwrap();
    let want = core_offline_replay(&rec, estimator, 10.0);
    let dec = OutputDecoder::new().unwrap();
    let (a, b) = (dec.decode(&got.outputs), dec.decode(&want));
    assert_eq!(a.len(), epochs, "output epochs");
    assert_eq!(a.len(), b.len(), "same count");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.t_ns, y.t_ns);
        assert!(x.crc_ok && y.crc_ok);
        let bits = |r: &cosim::replay::output::OutputRow| r.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(x), bits(y), "epoch at {} s differs", x.t_ns as f64 * 1e-9);
    }
    assert_eq!(got.outputs, want, "and the frames themselves");
    // The estimate is live, not a constant: the decoded speed moves.
    let k = dec.columns().iter().position(|c| c == "NAV_VELOCITY.SPEED").unwrap();
    let max_speed = a.iter().map(|r| r.values[k]).fold(0.0, f64::max);
    assert!(max_speed > 5.0, "{max_speed}");
}

#[test]
fn simulated_drive_through_navd_bus_equals_the_core_offline_replay() {
    let d = simulate(&Profile::thesis(), &SimConfig::default(), 4);
    let dir = tmp("sim");
    let dbc = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../dbc/data/navecu_sensors.dbc");
    recorded::write_recorded(&d, &dir, &dbc).unwrap();
    let toml = std::fs::read_to_string(dir.join("drive.toml")).unwrap();
    assert!(toml.contains("dbc = \"project:navecu_sensors.dbc\""), "portable DBC reference: {toml}");
    for est in ["ekf", "ukf", "lkf"] {
        check(&dir, est, 1981);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn rav4_drive_with_its_can_frames_through_navd_bus_equals_the_core_offline_replay() {
    let Some(src) = shared_or_skip("drives/comma2k19-rav4-seg40") else { return };
    let d = import_comma::import(&src).unwrap();
    let vs = import_comma::vehicle_source(&src).unwrap();
    let dir = tmp("rav4");
    let o = RecordOptions { dbc: dbc_ref::SENSOR_REF.into(), vehicle: Some(VehicleFrames { bus: VehicleBus::toyota_rav4(), frames: vs.frames }), gps_time_offset_s: vs.gps_time_offset_s, gnss_gps_time_s: Some(vs.gnss_gps_time_s) };
    recorded::write_recorded_with(&d, &dir, &o).unwrap();
    check(&dir, "ekf", 600);
    std::fs::remove_dir_all(&dir).ok();
}
