#![allow(clippy::unwrap_used, clippy::expect_used)]
//! End-to-end: the navcal binary on a synthetic CSV writes a TOML block the filter config parses,
//! and the plot files.

use std::process::Command;

use cosim::charact::noise_toml::NoiseDoc;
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
    let doc: NoiseDoc = toml::from_str(&std::fs::read_to_string(&toml_path).unwrap()).unwrap();
    let ax = doc.imu_noise.accel_x.unwrap();
    let n = ax.velocity_random_walk_mps2_per_rthz.unwrap();
    let ns = ax.velocity_random_walk_mps2_per_rthz_1sigma.unwrap();
    assert!((n - 1e-3).abs() < 3.0 * ns, "N {n} +- {ns}");
    let ay = doc.imu_noise.accel_y.unwrap();
    assert!((ay.velocity_random_walk_mps2_per_rthz.unwrap() - 2e-3).abs() < 3.0 * ay.velocity_random_walk_mps2_per_rthz_1sigma.unwrap());
    assert!(dir.join("allan.png").exists() && dir.join("allan.svg").exists());
    std::fs::remove_dir_all(&dir).ok();
}
