//! The learned calibration survives a restart: a run of the fusion filter persists its biases, odometer
//! scale and mounting and its learned aiding terms (format version 5: with the squat gain); at the next start the filter's initial calibration is exactly the
//! persisted one. A corrupt file is reported, moved aside, and the filter starts from its defaults. Once in
//! process (library) and once through the `navd run` binary with SIGTERM between runs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::UdpSocket;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::{demo_frames, fusion_config, here, send_paced, tmp_dir};
use dbc::Frame;
use ecu::calibration::{Calibration, LearnedAiding, LearnedGnssLatency, LearnedImuNoise};
use navd::config::Config;
use navd::persist::{self, PersistedState, Restored};
use navd::pipeline::Pipeline;

#[test]
fn run_persist_restart_restores_the_calibration_and_a_corrupt_file_gives_defaults() {
    let cfg = fusion_config();
    let dir = tmp_dir("cal");
    let path = dir.join("state.json");
    // Run 1: the whole demo drive; the last epoch's calibration is what the service saves.
    let mut run1 = Pipeline::new(&cfg, 10.0).unwrap();
    let mut last = None;
    for (t, f) in demo_frames() {
        run1.on_frame(0, t, &f, &mut |e| last = Some(*e));
    }
    let e = last.unwrap();
    let learned = e.calibration.expect("the fusion filter learns a calibration");
    assert!(learned.is_plausible());
    let state = PersistedState { version: persist::VERSION, total_distance_m: e.total_distance_m, calibration: Some(learned), saved_at_ns: e.t_ns };
    persist::save(&path, &state).unwrap();
    // Run 2: the filter starts from exactly that calibration and the distance base.
    let mut run2 = Pipeline::new(&cfg, 10.0).unwrap();
    let fresh = run2.estimator().calibration().unwrap();
    match persist::restore(&path, &mut run2) {
        Restored::State { state: s, calibration_taken } => {
            assert_eq!(s, state);
            assert!(calibration_taken);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(run2.estimator().calibration(), Some(learned));
    assert_eq!(run2.total_distance_base_m, e.total_distance_m);
    // A calibration with every term away from the defaults round-trips too (the drive may leave some at 0).
    let crafted = Calibration {
        accel_bias_mps2: [0.031, -0.047, 0.12],
        gyro_bias_radps: [2.1e-3, -1.3e-3, 7.0e-4],
        odometer_scale_error: 0.0185,
        mount_pitch_rad: 0.012,
        mount_yaw_rad: -0.027,
        yaw_rate_offset_radps: 1.5e-3,
        sigma: None,
        aiding: Some(LearnedAiding {
            imu_noise: Some(LearnedImuNoise { gyro_arw_radps_per_sqrt_hz: [1.1e-3, 9e-4, 6e-4], accel_vrw_mps2_per_sqrt_hz: [0.012, 0.011, 0.02], allan_differences: 37.0 }),
            gnss_pos_std_floor_m: 0.35,
            gnss_vel_std_floor_mps: 0.06,
            gnss_latency: Some(LearnedGnssLatency { latency_s: 0.12, latency_std_s: 0.008 }),
        }),
        squat: Some(ecu::calibration::LearnedSquat { rad_per_mps2: 4.1e-3, std_rad_per_mps2: 3.0e-4 }),
    };
    persist::save(&path, &PersistedState { calibration: Some(crafted), ..state }).unwrap();
    let mut run3 = Pipeline::new(&cfg, 10.0).unwrap();
    assert!(matches!(persist::restore(&path, &mut run3), Restored::State { calibration_taken: true, .. }));
    assert_eq!(run3.estimator().calibration(), Some(crafted));
    // A damaged file: reported, moved aside, defaults.
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[20] ^= 0x04;
    std::fs::write(&path, &bytes).unwrap();
    let mut run4 = Pipeline::new(&cfg, 10.0).unwrap();
    match persist::restore(&path, &mut run4) {
        Restored::Unusable { error, moved_to } => {
            assert!(error.to_string().contains("corrupt"), "{error}");
            assert_eq!(moved_to.as_deref(), Some(persist::aside_path(&path, 1).as_path()));
        }
        other => panic!("{other:?}"),
    }
    assert!(!path.exists() && persist::aside_path(&path, 1).exists());
    assert_eq!(run4.estimator().calibration(), Some(fresh), "defaults");
    assert_eq!(run4.total_distance_base_m, 0.0);
    // An estimator that learns no calibration restores the distance and says it did not take one.
    persist::save(&path, &state).unwrap();
    let mut lkf = Pipeline::new(&Config { estimator: ecu::EstimatorKind::Lkf, ..cfg.clone() }, 10.0).unwrap();
    assert!(matches!(persist::restore(&path, &mut lkf), Restored::State { calibration_taken: false, .. }));
    assert_eq!(lkf.total_distance_base_m, e.total_distance_m);
}

/// SOURCE and RELEARNS of every NAV_CALIB frame `pipe` sends over the demo drive, decoded with the output DBC.
fn nav_calib_over_demo(pipe: &mut Pipeline) -> Vec<(f64, f64)> {
    let db = dbc::load::load_file(here().join("../../dbc/data/navecu_output.dbc")).unwrap();
    let m = db.message_index("NAV_CALIB").unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let mut out = Vec::new();
    for (t, f) in demo_frames() {
        pipe.on_frame(0, t, &f, &mut |e| {
            for fr in e.all_frames().filter(|fr| fr.id == db.messages[m].id) {
                assert!(navd::output::check_crc(fr));
                assert_eq!(db.decode(fr, &mut buf).unwrap().unwrap(), m);
                let sig = |name: &str| buf.value(db.messages[m].signal_index(name).unwrap()).unwrap();
                out.push((sig("SOURCE"), sig("RELEARNS")));
            }
        });
    }
    out
}

/// NAV_CALIB says where the calibration comes from (docs/output-frames.md): with no state file a cold
/// start (SOURCE 1), with navd's state file holding this car's calibration restored (SOURCE 2, still
/// under the misfit tests: the 10 s demo drive is far too short to drop it), and SOURCE 0 for an
/// estimator that learns none; RELEARNS 0 in all three, one frame per second of the 10 s drive. (A
/// calibration that does not fit, dropped and re-learned: cosim/tests/calib_replay.rs, on a simulated
/// drive long enough for the misfit tests.)
#[test]
fn nav_calib_reports_cold_restored_and_none() {
    let cfg = fusion_config();
    let dir = tmp_dir("cal-frame");
    let path = dir.join("state.json");
    let mut cold = Pipeline::new(&cfg, 10.0).unwrap();
    assert!(matches!(persist::restore(&path, &mut cold), Restored::Fresh));
    let frames = nav_calib_over_demo(&mut cold);
    assert_eq!(frames, vec![(1.0, 0.0); 10], "cold start, 1 Hz over 10 s");
    let learned = cold.estimator().calibration().unwrap();
    persist::save(&path, &PersistedState { version: persist::VERSION, total_distance_m: 5.0, calibration: Some(learned), saved_at_ns: 0 }).unwrap();
    let mut warm = Pipeline::new(&cfg, 10.0).unwrap();
    assert!(matches!(persist::restore(&path, &mut warm), Restored::State { calibration_taken: true, .. }));
    assert_eq!(nav_calib_over_demo(&mut warm), vec![(2.0, 0.0); 10], "restored, not dropped");
    let mut lkf = Pipeline::new(&Config { estimator: ecu::EstimatorKind::Lkf, ..cfg.clone() }, 10.0).unwrap();
    assert!(matches!(persist::restore(&path, &mut lkf), Restored::State { calibration_taken: false, .. }));
    assert_eq!(nav_calib_over_demo(&mut lkf), vec![(0.0, 0.0); 10], "learns none");
}

/// Runs `navd run` on `config`, feeds it 4 s of the demo drive's moving part over cannelloni at 4x, stops it with
/// SIGTERM, and returns its stderr.
fn run_navd(config: &Path, rig: &UdpSocket, navd_port: u16, frames: &[(i64, Frame)]) -> String {
    let child = Command::new(env!("CARGO_BIN_EXE_navd"))
        .args(["run", "--config"])
        .arg(config)
        .env("RUST_LOG", "info")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // 4 s of log at 4x after 300 ms for navd to open its socket.
    let sent = send_paced(rig, navd_port, frames, 4, Instant::now(), Duration::from_millis(300), Duration::from_millis(1300));
    assert!(sent > 100);
    std::thread::sleep(Duration::from_millis(200));
    let term = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(term.success());
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "navd exited with {:?}", out.status);
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn navd_run_reports_a_corrupt_file_and_restores_its_own_saved_calibration() {
    let dir = tmp_dir("cal-bin");
    let state = dir.join("state.json");
    std::fs::write(&state, b"{\"version\": 2, \"total_distance_m\": 1e99}\nfnv1a64=0000000000000000\n").unwrap();
    let rig = UdpSocket::bind("127.0.0.1:0").unwrap();
    let navd_port = UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let demo = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
    let body = &demo[demo.find("[inputs.imu]").unwrap()..];
    let sensors = here().join("../../dbc/data/navecu_sensors.dbc");
    let cfg = format!(
        "estimator = \"fusion-ekf\"\n[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}]\n\
         transport = {{ kind = \"cannelloni\", bind = \"127.0.0.1:{navd_port}\", peer = \"{}\" }}\n\n\
         [persist]\npath = {state:?}\ninterval_s = 0.5\n\n{body}",
        rig.local_addr().unwrap()
    );
    let config = dir.join("navd.toml");
    std::fs::write(&config, cfg).unwrap();
    let frames: Vec<(i64, Frame)> = demo_frames().into_iter().skip_while(|(t, _)| *t < 1_700_000_002_900_000_000).collect();
    let log1 = run_navd(&config, &rig, navd_port, &frames);
    assert!(log1.contains("saved state unusable: starting from defaults"), "{log1}");
    assert!(persist::aside_path(&state, 1).exists(), "the bad file is kept aside");
    let saved = persist::load(&state).unwrap().expect("saved at shutdown");
    assert_eq!(saved.version, persist::VERSION);
    let cal = saved.calibration.expect("fusion-ekf persists its calibration");
    assert!(saved.total_distance_m > 0.0 && saved.total_distance_m < 1e6);
    // Restart: the saved calibration is restored into the filter (the log says so, with the values).
    let log2 = run_navd(&config, &rig, navd_port, &frames);
    assert!(log2.contains("state restored") && log2.contains("calibration_taken=true"), "{log2}");
    assert!(log2.contains(&format!("odometer_scale_error: {:?}", cal.odometer_scale_error)), "{log2}");
    let again = persist::load(&state).unwrap().unwrap();
    assert!(again.total_distance_m > saved.total_distance_m, "the lifetime distance grew across the restart");
}
