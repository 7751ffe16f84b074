#![allow(clippy::unwrap_used, clippy::expect_used)]
//! End-to-end: the navcal binary on a synthetic CSV writes the `[filter.fusion.imu]` block that navd's
//! configuration accepts as it is (appended to a navd config, `Config::load` takes it and the filter gets
//! the fitted values), and the plot files.

use std::process::Command;

use cosim::charact::synth::{SynthNoise, generate};

#[test]
fn identify_writes_parsable_toml_and_plots() {
    let dir = std::env::temp_dir().join(format!("charact_navcal_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("still.csv");
    let fs = 100.0;
    let x = generate(&SynthNoise { white_n: 1e-3, bias_instability_b: 3e-4, random_walk_k: 2e-5, ..Default::default() }, 1 << 17, fs, 7);
    let y = generate(&SynthNoise { white_n: 2e-3, ..Default::default() }, 1 << 17, fs, 8);
    let mut text = String::from("t_s,ax,ay\n");
    for (k, (a, b)) in x.iter().zip(&y).enumerate() {
        text.push_str(&format!("{:.3},{a:.9e},{b:.9e}\n", k as f64 / fs));
    }
    std::fs::write(&csv, text).unwrap();
    let toml_path = dir.join("noise.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_navcal"))
        .args(["identify", "--input"])
        .arg(&csv)
        .args(["--columns", "ax,ay", "--time-column", "t_s", "--kind", "accel", "--plot"])
        .arg(dir.join("allan"))
        .arg("--toml")
        .arg(&toml_path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let block = std::fs::read_to_string(&toml_path).unwrap();
    // navd takes the file as it is, appended to its configuration
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/../ecu/navd/config/demo.toml");
    let mut navd_toml = std::fs::read_to_string(demo).unwrap().replace("../../../dbc/data/", concat!(env!("CARGO_MANIFEST_DIR"), "/../dbc/data/"));
    navd_toml.push('\n');
    navd_toml.push_str(&block);
    let navd_path = dir.join("navd.toml");
    std::fs::write(&navd_path, &navd_toml).unwrap();
    let cfg = navd::config::Config::load(&navd_path).unwrap_or_else(|e| panic!("navd rejects navcal's block: {e}\n{block}"));
    let vrw = cfg.filter.fusion.imu.accel_vrw_mps2_per_sqrt_hz;
    let rms = ((1e-3f64 * 1e-3 + 2e-3 * 2e-3) / 2.0).sqrt();
    assert!((vrw - rms).abs() < 0.1 * rms, "accel VRW {vrw} vs the RMS of the axes' N {rms}\n{block}");
    // stdout without --toml is valid TOML too (everything but the block is a comment)
    let out = Command::new(env!("CARGO_BIN_EXE_navcal"))
        .args(["identify", "--input"])
        .arg(&csv)
        .args(["--columns", "ax,ay", "--time-column", "t_s", "--kind", "gyro"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    let table: toml::Table = toml::from_str(&stdout).unwrap_or_else(|e| panic!("stdout is not TOML: {e}\n{stdout}"));
    assert!(table["filter"]["fusion"]["imu"].get("gyro_arw_radps_per_sqrt_hz").is_some(), "{stdout}");
    assert!(stdout.contains("gyro x (column ax)"), "{stdout}");
    // the accel run and a gyro run into one file: both kinds' keys, navd still takes it
    let out = Command::new(env!("CARGO_BIN_EXE_navcal"))
        .args(["identify", "--input"])
        .arg(&csv)
        .args(["--columns", "ax,ay", "--time-column", "t_s", "--kind", "gyro", "--toml"])
        .arg(&toml_path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let both: toml::Table = toml::from_str(&std::fs::read_to_string(&toml_path).unwrap()).unwrap();
    let imu = &both["filter"]["fusion"]["imu"];
    assert!(imu.get("accel_vrw_mps2_per_sqrt_hz").is_some() && imu.get("gyro_arw_radps_per_sqrt_hz").is_some(), "{both}");
    assert!(dir.join("allan.png").exists() && dir.join("allan.svg").exists());
    std::fs::remove_dir_all(&dir).ok();
}
