#![allow(clippy::unwrap_used, clippy::expect_used)]
//! The Allan plot writes a PNG and an SVG with the curve and the fitted lines.

use cosim::charact::allan::oadev_octave;
use cosim::charact::identify::{IdentifyConfig, identify};
use cosim::charact::plot::{AllanCurve, plot_allan};
use cosim::charact::synth::{SynthNoise, generate};

#[test]
fn writes_png_and_svg() {
    let y = generate(&SynthNoise { white_n: 1e-3, bias_instability_b: 3e-4, random_walk_k: 2e-5, ..Default::default() }, 1 << 17, 100.0, 1);
    let pts = oadev_octave(&y, 100.0).unwrap();
    let fit = identify(&pts, &IdentifyConfig::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("charact_plot_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("allan");
    plot_allan(&prefix, "synthetic", "m/s^2", &[AllanCurve { label: "accel x".into(), points: pts, fit: Some(fit) }]).unwrap();
    let png = std::fs::read(prefix.with_extension("png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(prefix.with_extension("svg")).unwrap();
    // the curve, its model and at least one term line
    assert!(svg.contains("<svg") && svg.matches("<polyline").count() >= 3, "svg lacks the fitted lines");
    std::fs::remove_dir_all(&dir).ok();
}
