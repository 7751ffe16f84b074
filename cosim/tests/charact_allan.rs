#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Overlapping Allan deviation against allantools oadev (golden file from
//! cosim/scripts/charact_make_golden_allan.py), at every tau, within 1e-9 relative.

use cosim::charact::allan::{OverlappingAllan, oadev_octave, octave_ms};

#[derive(serde::Deserialize)]
struct Case {
    sample_rate_hz: f64,
    y: Vec<f64>,
    taus_s: Vec<f64>,
    adev: Vec<f64>,
    n: Vec<u64>,
}

#[derive(serde::Deserialize)]
struct Golden {
    cases: Vec<Case>,
}

#[test]
fn oadev_matches_allantools() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/charact_allan.json");
    let golden: Golden = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(golden.cases.len(), 3);
    for c in &golden.cases {
        let pts = oadev_octave(&c.y, c.sample_rate_hz).unwrap();
        assert_eq!(pts.len(), c.adev.len(), "number of taus");
        for (p, ((tau, adev), n)) in pts.iter().zip(c.taus_s.iter().zip(&c.adev).zip(&c.n)) {
            assert!((p.tau_s - tau).abs() <= 1e-12 * tau, "tau {} vs {}", p.tau_s, tau);
            assert_eq!(p.n, *n);
            let rel = (p.adev - adev).abs() / adev;
            assert!(rel < 1e-9, "tau {tau}: {} vs {adev} (rel {rel:e})", p.adev);
        }
    }
}

#[test]
fn capped_streaming_equals_full_on_common_taus() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/charact_allan.json");
    let golden: Golden = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let c = &golden.cases[0];
    let full = oadev_octave(&c.y, c.sample_rate_hz).unwrap();
    let mut capped = OverlappingAllan::octave(c.sample_rate_hz, 64).unwrap();
    for &v in &c.y {
        capped.push(v);
    }
    assert_eq!(capped.ring_bytes(), 129 * 8);
    let part = capped.result();
    assert_eq!(part.len(), 7);
    for (a, b) in part.iter().zip(&full) {
        assert_eq!(a.m, b.m);
        assert!((a.adev - b.adev).abs() <= 1e-12 * b.adev);
    }
    // the simple confidence: 1/sqrt(2(N/m - 1))
    let p = &part[3];
    let expect = 1.0 / (2.0 * (c.y.len() as f64 / p.m as f64 - 1.0)).sqrt();
    assert!((p.rel_err - expect).abs() < 1e-15);
    assert_eq!(octave_ms(4), vec![1]);
    assert!(oadev_octave(&[1.0], 10.0).is_err());
}

#[derive(serde::Deserialize)]
struct EdfRow {
    n_phase: f64,
    m: f64,
    alpha: i32,
    edf: f64,
    lo: f64,
    hi: f64,
}

#[derive(serde::Deserialize)]
struct EdfGolden {
    ci: f64,
    rows: Vec<EdfRow>,
}

#[test]
fn edf_and_chi2_interval_match_allantools() {
    use cosim::charact::allan_ci::{PowerLaw, confidence_interval, edf_simple};
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/charact_edf.json");
    let golden: EdfGolden = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert!(golden.rows.len() > 50);
    for r in &golden.rows {
        let noise = match r.alpha {
            2 => PowerLaw::WhitePm,
            1 => PowerLaw::FlickerPm,
            0 => PowerLaw::WhiteFm,
            -1 => PowerLaw::FlickerFm,
            _ => PowerLaw::RandomWalkFm,
        };
        let edf = edf_simple(r.n_phase, r.m, noise);
        assert!((edf - r.edf).abs() <= 1e-9 * r.edf, "edf N {} m {} alpha {}: {edf} vs {}", r.n_phase, r.m, r.alpha, r.edf);
        let (lo, hi) = confidence_interval(1.0, r.edf, golden.ci);
        assert!((lo - r.lo).abs() <= 1e-9 * r.lo, "lo edf {}: {lo} vs {}", r.edf, r.lo);
        assert!((hi - r.hi).abs() <= 1e-9 * r.hi, "hi edf {}: {hi} vs {}", r.edf, r.hi);
    }
}
