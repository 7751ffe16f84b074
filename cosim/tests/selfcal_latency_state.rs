//! The GNSS latency as an error state of the fusion filter (`gnss.latency_state`, opt-in;
//! `ecu::fusion::latency`, "Latency state"): on the simulator with a receiver whose fixes (position and
//! velocity) are stamped `latency_s` after their time of validity (`cosim::sim::GnssConfig`), the two
//! latency states (position, velocity) converge to the simulated latency from the uniform 0..0.2 s prior,
//! with wheels and without (the state needs no wheel speeds: the IMU's velocity and acceleration against
//! the fixes carry the latency).
//!
//! Asserted, for 0, 0.16 s (comma's u-blox) and 0.35 s (outside the prior's range), on
//! `Profile::default_drive()` fed through the benchmark's input stream: each state ends within 3 of its
//! own 1-sigma plus 0.01 s of the truth and its 1-sigma at most 0.02 s; both are within 0.03 s of the
//! truth from 450 s at the latest (of the 590 s drive) and stay so. Printed: the convergence time and the
//! final 1-sigma.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench;
use cosim::sim::{Profile, SimConfig, simulate};
use ecu::Estimator;

/// "Converged": both states within this of the truth, s (1.2 m along track at 40 m/s).
const NEAR_S: f64 = 0.03;

struct Run {
    end: [(f64, f64); 2],
    /// From when on both states stay within [`NEAR_S`] of the truth, s of drive time.
    converged_s: Option<f64>,
}

fn run(latency_s: f64, wheels: bool, seed: u64) -> Run {
    let mut sc = SimConfig::default();
    sc.gnss.latency_s = latency_s;
    if !wheels {
        sc.wheels = None;
        sc.yaw_rate = None;
    }
    let d = simulate(&Profile::default_drive(), &sc, seed);
    let mut cfg = ecu::EstimatorConfig::default();
    cfg.fusion.gnss.latency_state = true;
    let mut f = ecu::fusion::FusionEkf::new(cfg.fusion, cfg.common);
    let stream = bench::input_stream(&d);
    let t0 = stream.first().map_or(0, |s| s.t_ns());
    let mut converged_s = None;
    for s in &stream {
        let _ = f.process(s);
        let Some(st) = f.latency_state() else { panic!("the latency is a state") };
        let near = st.iter().all(|(l, _)| (l - latency_s).abs() <= NEAR_S);
        match (near, converged_s) {
            (true, None) => converged_s = Some(ecu::time::ns_to_s(s.t_ns() - t0)),
            (false, Some(_)) => converged_s = None,
            _ => {}
        }
    }
    Run { end: f.latency_state().unwrap(), converged_s }
}

#[test]
fn gnss_latency_states_converge_to_the_simulated_truth() {
    for (truth, seed) in [(0.0, 1911), (0.16, 1912), (0.35, 1913)] {
        for wheels in [true, false] {
            let r = run(truth, wheels, seed);
            eprintln!(
                "truth {truth:.3} s, wheels {wheels}: position {:.4} +- {:.4} s, velocity {:.4} +- {:.4} s, within {NEAR_S} s from {}",
                r.end[0].0,
                r.end[0].1,
                r.end[1].0,
                r.end[1].1,
                r.converged_s.map_or("never".into(), |t| format!("{t:.0} s"))
            );
            for (l, s) in r.end {
                assert!((l - truth).abs() <= 3.0 * s + 0.01, "truth {truth}, wheels {wheels}: {l:.4} +- {s:.4}");
                assert!(s <= 0.02, "truth {truth}, wheels {wheels}: 1-sigma {s:.4}");
            }
            assert!(r.converged_s.is_some_and(|t| t <= 450.0), "truth {truth}, wheels {wheels}: from {:?} s", r.converged_s);
        }
    }
}

#[test]
fn a_configured_latency_is_no_state() {
    let mut cfg = ecu::EstimatorConfig::default();
    cfg.fusion.gnss.latency_state = true;
    cfg.fusion.gnss.latency_s = 0.1;
    let f = ecu::fusion::FusionEkf::new(cfg.fusion, cfg.common);
    assert!(f.latency_state().is_none());
    assert_eq!(f.gnss_latency_in_use_s(), 0.1);
}
