//! Golden test: the fusion filter's trace on the synthetic drive (with a 30 s outage and a glitch),
//! rounded, must equal the committed snapshot `tests/fusion_golden/synthetic.txt` line for line, and two
//! replays must be bit-identical. Any change of behaviour shows up in review as a diff of the snapshot.
//! Regenerate (after an intended change): `FUSION_BLESS=1 cargo test -p ecu --test fusion_golden`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod fusion_synth;

use ecu::fusion::{FusionConfig, FusionEkf};
use ecu::{Estimate, Estimator, EstimatorConfig};
use fusion_synth::{SynthOptions, generate};

fn trace() -> (Vec<Estimate>, String) {
    let o = SynthOptions { outage_s: Some((60.0, 90.0)), glitch: Some((120.0, 128.0, 30.0)), ..SynthOptions::default() };
    let (samples, _) = generate(&o);
    let mut f = FusionEkf::new(FusionConfig::default(), EstimatorConfig::default().common);
    let mut out = Vec::new();
    let mut text = String::from("# t_s mode lat_deg lon_deg alt_m vn ve vd heading_deg distance_m std_pos_n std_vel_n std_heading_deg\n");
    let mut next = 0i64;
    for s in &samples {
        let _ = f.process(s);
        if s.t_ns() >= next {
            next += 1_000_000_000;
            let e = f.estimate();
            out.push(e);
            let [la, lo, h] = e.lat_lon_alt.unwrap_or([0.0; 3]);
            let sp = e.std.pos_ned_m.map_or(0.0, |p| p[0]);
            let sv = e.std.vel_ned_mps.map_or(0.0, |v| v[0]);
            let sh = e.std.heading_rad.unwrap_or(0.0).to_degrees();
            let mode = match e.mode {
                ecu::Mode::Aligning => "aligning".to_string(),
                ecu::Mode::GnssAided => "aided".to_string(),
                ecu::Mode::DeadReckoning { since_ns } => format!("dr-since-{:.0}", since_ns as f64 * 1e-9),
                ecu::Mode::Degraded => "degraded".to_string(),
            };
            text += &format!(
                "{:.2} {mode} {:.8} {:.8} {:.2} {:.3} {:.3} {:.3} {:.3} {:.2} {:.3} {:.4} {:.3}\n",
                e.t_ns as f64 * 1e-9,
                la.to_degrees(),
                lo.to_degrees(),
                h,
                e.vel_ned_mps[0],
                e.vel_ned_mps[1],
                e.vel_ned_mps[2],
                e.heading_rad.to_degrees(),
                e.distance_m,
                sp,
                sv,
                sh
            );
        }
    }
    (out, text)
}

#[test]
fn replay_is_bit_identical_and_matches_snapshot() {
    let (a, text) = trace();
    let (b, text2) = trace();
    assert_eq!(a, b, "two replays differ");
    assert_eq!(text, text2);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fusion_golden/synthetic.txt");
    if std::env::var("FUSION_BLESS").is_ok() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &text).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let want = std::fs::read_to_string(&path).expect("snapshot exists (FUSION_BLESS=1 to create it)");
    for (i, (g, w)) in text.lines().zip(want.lines()).enumerate() {
        assert_eq!(g, w, "snapshot line {} differs", i + 1);
    }
    assert_eq!(text.lines().count(), want.lines().count());
}
