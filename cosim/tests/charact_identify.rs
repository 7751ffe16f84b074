#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Noise identification on seeded synthetic signals with known IEEE 952 terms: every term is
//! recovered within 3 of its stated 1-sigma uncertainties, and the stated uncertainty is informative.

use cosim::charact::allan::oadev_octave;
use cosim::charact::identify::{IdentifyConfig, Term, TermSet, identify};
use cosim::charact::synth::{SynthNoise, generate};

fn check(name: &str, fit: &cosim::charact::identify::NoiseFit, term: Term, truth: f64, max_rel_sigma: f64) {
    let est = fit.get(term).unwrap_or_else(|| panic!("{name}: {term:?} not found in {fit:?}"));
    eprintln!(
        "{name}: {term:?} truth {truth:.4e} est {:.4e} +- {:.2e} ({:+.1} sigma)",
        est.value,
        est.sigma,
        (est.value - truth) / est.sigma
    );
    assert!((est.value - truth).abs() <= 3.0 * est.sigma, "{name}: {term:?} off by more than 3 sigma");
    assert!(est.sigma <= max_rel_sigma * truth, "{name}: {term:?} sigma {} not informative", est.sigma);
}

#[test]
fn recovers_white_flicker_random_walk() {
    let truth = SynthNoise { bias: 0.2, white_n: 1e-3, bias_instability_b: 3e-4, random_walk_k: 2e-5, ..Default::default() };
    for seed in [1u64, 2] {
        let y = generate(&truth, 1 << 19, 100.0, seed);
        let pts = oadev_octave(&y, 100.0).unwrap();
        let fit = identify(&pts, &IdentifyConfig::default()).unwrap();
        let name = format!("NBK seed {seed}");
        check(&name, &fit, Term::White, truth.white_n, 0.05);
        check(&name, &fit, Term::BiasInstability, truth.bias_instability_b, 0.25);
        check(&name, &fit, Term::RandomWalk, truth.random_walk_k, 0.5);
    }
}

#[test]
fn recovers_white_and_gauss_markov() {
    let truth = SynthNoise { white_n: 1e-3, gm_sigma: 2e-3, gm_tau_s: 5.0, ..Default::default() };
    let cfg = IdentifyConfig {
        terms: TermSet { quantization: false, white: true, bias_instability: false, random_walk: false, gauss_markov: true },
        ..Default::default()
    };
    for seed in [3u64, 4] {
        let y = generate(&truth, 1 << 18, 100.0, seed);
        let pts = oadev_octave(&y, 100.0).unwrap();
        let fit = identify(&pts, &cfg).unwrap();
        let name = format!("N+GM seed {seed}");
        check(&name, &fit, Term::White, truth.white_n, 0.1);
        check(&name, &fit, Term::GaussMarkovSigma, truth.gm_sigma, 0.3);
        check(&name, &fit, Term::GaussMarkovTau, truth.gm_tau_s, 0.5);
    }
}

#[test]
fn recovers_quantization_and_white() {
    let truth = SynthNoise { white_n: 1e-4, quantization_q: 1e-4, ..Default::default() };
    let cfg = IdentifyConfig {
        terms: TermSet { quantization: true, white: true, bias_instability: false, random_walk: false, gauss_markov: false },
        min_m: 1,
        ..Default::default()
    };
    let y = generate(&truth, 1 << 17, 100.0, 9);
    let pts = oadev_octave(&y, 100.0).unwrap();
    let fit = identify(&pts, &cfg).unwrap();
    check("Q+N", &fit, Term::Quantization, truth.quantization_q, 0.1);
    check("Q+N", &fit, Term::White, truth.white_n, 0.1);
}

#[test]
fn toml_block_roundtrips_and_rejects_unknown_keys() {
    use cosim::charact::noise_toml::{AccelAxisNoise, ImuNoise, NoiseDoc};
    let truth = SynthNoise { white_n: 1e-3, bias_instability_b: 3e-4, random_walk_k: 2e-5, ..Default::default() };
    let y = generate(&truth, 1 << 16, 100.0, 1);
    let fit = identify(&oadev_octave(&y, 100.0).unwrap(), &IdentifyConfig::default()).unwrap();
    let doc = NoiseDoc { imu_noise: ImuNoise { accel_x: Some(AccelAxisNoise::from_fit(&fit)), ..Default::default() } };
    let text = toml::to_string(&doc).unwrap();
    assert!(text.contains("[imu_noise.accel_x]"), "{text}");
    assert!(text.contains("velocity_random_walk_mps2_per_rthz = "), "{text}");
    let back: NoiseDoc = toml::from_str(&text).unwrap();
    assert_eq!(back, doc);
    let bad = "[imu_noise.accel_x]\nvelocity_random_walk = 1.0\n";
    assert!(toml::from_str::<NoiseDoc>(bad).is_err());
}
