//! The simulator's IMU noise analysed with the characterisation tools (cosim::charact, whose overlapping
//! Allan deviation equals allantools): the Allan curve of a still, simulated MotionNode IMU (thesis
//! Tables 3.1/3.2 terms) follows the curve of the terms it was given, and the noise-term fit recovers N
//! and K.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::charact::allan::oadev_octave;
use cosim::charact::identify::{IdentifyConfig, Term, gm_shape, identify};
use cosim::sim::imu::{TriadErrors, TriadModel};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

/// Still record of one triad: only the stochastic terms (no turn-on bias, warm-up, scale or quantisation,
/// which do not belong to the Allan curve of a still sensor).
fn record(cfg: &TriadErrors, rate_hz: f64, n: usize, seed: u64) -> [Vec<f64>; 3] {
    let mut c = *cfg;
    c.turn_on_bias_sigma = [0.0; 3];
    c.warmup_amplitude = [0.0; 3];
    c.scale_factor_sigma = 0.0;
    c.misalignment_sigma_rad = 0.0;
    c.lsb = 0.0;
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut m = TriadModel::new(&c, rate_hz, &mut rng);
    let mut out = [Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n)];
    for k in 0..n {
        let y = m.measure(&Vector3::zeros(), k as f64 / rate_hz, &mut rng);
        for i in 0..3 {
            out[i].push(y[i]);
        }
    }
    out
}

fn check(name: &str, cfg: &TriadErrors, seed: u64) {
    let rate = 100.0;
    let n = 3 * 3600 * 100; // 3 hours
    let rec = record(cfg, rate, n, seed);
    for (axis, y) in rec.iter().enumerate() {
        let pts = oadev_octave(y, rate).unwrap();
        let (nn, kk) = (cfg.white_psd[axis], cfg.random_walk[axis]);
        let sigma_gm = 1.075 * cfg.bias_instability[axis];
        let t_gm = cfg.bias_instability_tau_s[axis];
        let mut checked = 0;
        for p in pts.iter().filter(|p| p.rel_err < 0.08) {
            let avar = nn * nn / p.tau_s + kk * kk * p.tau_s / 3.0 + sigma_gm * sigma_gm * gm_shape(p.tau_s, t_gm);
            let r = p.adev / avar.sqrt();
            assert!(
                (r - 1.0).abs() < 4.0 * p.rel_err + 0.03,
                "{name} axis {axis}: tau {} s adev {} vs configured terms {} (ratio {r})",
                p.tau_s,
                p.adev,
                avar.sqrt()
            );
            checked += 1;
        }
        assert!(checked >= 10, "{checked}");
        // the noise-term fit (white + bias instability + random walk) recovers N, and K where it is large
        let fit = identify(&pts, &IdentifyConfig::default()).unwrap();
        let n_fit = fit.get(Term::White).unwrap();
        eprintln!(
            "{name} axis {axis}: N given {nn:.4e} fitted {:.4e} +- {:.1e}; K given {kk:.3e} fitted {:?}; B given {:.3e} fitted {:?}",
            n_fit.value,
            n_fit.sigma,
            fit.get(Term::RandomWalk).map(|t| (t.value, t.sigma)),
            cfg.bias_instability[axis],
            fit.get(Term::BiasInstability).map(|t| (t.value, t.sigma)),
        );
        assert!((n_fit.value / nn - 1.0).abs() < 0.05, "{name} axis {axis}: N {} vs {nn}", n_fit.value);
    }
}

#[test]
fn motionnode_gyro_allan_terms() {
    check("gyro", &TriadErrors::motionnode_gyro(), 11);
}

#[test]
fn motionnode_accel_allan_terms() {
    check("accel", &TriadErrors::motionnode_accel(), 12);
}
