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
fn filter_block_takes_the_fitted_white_noise_and_rejects_foreign_files() {
    use cosim::charact::filter_block::{SensorKind, filter_keys, previous_keys, render};
    let fit_of = |n: f64, seed: u64| {
        let y = generate(&SynthNoise { white_n: n, ..Default::default() }, 1 << 16, 100.0, seed);
        identify(&oadev_octave(&y, 100.0).unwrap(), &IdentifyConfig::default()).unwrap()
    };
    let fits = [fit_of(6e-4, 1), fit_of(8e-4, 2), fit_of(1e-4, 3)];
    let keys = filter_keys(SensorKind::Gyro, &fits);
    let get = |k: &str| keys.iter().find(|x| x.key == k).map(|x| x.value);
    let xy = get("gyro_arw_radps_per_sqrt_hz").unwrap();
    let rms = ((6e-4f64 * 6e-4 + 8e-4 * 8e-4) / 2.0).sqrt();
    assert!((xy - rms).abs() < 0.1 * rms, "x/y ARW {xy} vs {rms}");
    let z = get("gyro_arw_z_radps_per_sqrt_hz").unwrap();
    assert!((z - 1e-4).abs() < 0.1e-4, "z ARW {z}");
    // no Gauss-Markov term was fitted: no GM key (a bias instability is not a GM process)
    assert!(get("gyro_bias_gm_std_radps").is_none());
    let text = render(SensorKind::Gyro, &["test".into()], &keys, &Default::default());
    let back = toml::from_str::<ecu::FilterFile>(&text).unwrap().filter;
    assert!((back.fusion.imu.gyro_arw_radps_per_sqrt_hz - xy).abs() < 1e-4 * xy);
    // a later accel run keeps the gyro keys
    let prev = previous_keys(std::path::Path::new("noise.toml"), &text).unwrap();
    let acc = filter_keys(SensorKind::Accel, &[fit_of(1e-3, 4)]);
    let both = render(SensorKind::Accel, &[], &acc, &prev);
    let back = toml::from_str::<ecu::FilterFile>(&both).unwrap().filter;
    assert!((back.fusion.imu.gyro_arw_radps_per_sqrt_hz - xy).abs() < 1e-4 * xy);
    assert!((back.fusion.imu.accel_vrw_mps2_per_sqrt_hz - 1e-3).abs() < 1e-4);
    // a whole configuration is not overwritten
    let err = previous_keys(std::path::Path::new("navd.toml"), "[[bus]]\nname = \"a\"\n").unwrap_err();
    assert!(err.to_string().contains("holds more than a navcal"), "{err}");
}

#[test]
fn rtklibexplorer_still_terms() {
    let Some(path) = shared_data::path("rtklibexplorer_still_terms", "drives/rtklibexplorer-drive0708/imu_1934.csv") else {
        return;
    };
    let text = std::fs::read_to_string(&path).expect("imu_1934.csv of the rtklibexplorer drive");
    // first 15 s are still (engine running): columns ax, ay, az [g], gx, gy, gz [deg/s], tick [ms]
    let mut cols = vec![Vec::new(); 6];
    let mut t0 = None;
    for line in text.lines() {
        let v: Vec<f64> = line.split(',').filter_map(|s| s.trim().parse().ok()).collect();
        if v.len() != 7 {
            continue;
        }
        if v[6] * 1e-3 - *t0.get_or_insert(v[6] * 1e-3) >= 15.0 {
            break;
        }
        for i in 0..3 {
            cols[i].push(v[i] * 9.80665);
            cols[i + 3].push(v[i + 3].to_radians());
        }
    }
    // above the engine-vibration bump (tau >= 0.16 s), white noise only: 15 s cannot show more
    let cfg = IdentifyConfig {
        terms: TermSet { quantization: false, white: true, bias_instability: false, random_walk: false, gauss_markov: false },
        min_m: 16,
        ..Default::default()
    };
    let names = ["accel x", "accel y", "accel z", "gyro x", "gyro y", "gyro z"];
    let mut n_found = Vec::new();
    for (name, c) in names.iter().zip(&cols) {
        let fit = identify(&oadev_octave(c, 100.0).unwrap(), &cfg).unwrap();
        let n = fit.get(Term::White).unwrap();
        eprintln!("rtklibexplorer still 15 s, {name}: N = {:.3e} +- {:.1e} (SI per sqrt(Hz)), chi2 {:.1}/{} dof", n.value, n.sigma, fit.chi2, fit.dof);
        n_found.push(n);
    }
    // upstream figure for the gyro: 0.0038 deg/s/rtHz; z (least vibration) matches it
    let upstream = 0.0038f64.to_radians();
    let gz = n_found[5];
    eprintln!("gyro z N = {:.5} deg/s/rtHz vs upstream 0.0038", gz.value.to_degrees());
    assert!((gz.value - upstream).abs() < 3.0 * gz.sigma, "gyro z N {} vs upstream {upstream}", gz.value);
}
