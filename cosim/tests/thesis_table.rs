//! `cosim thesis-table` on a reduced set (one seed, one window of each thesis table, every estimator):
//! structural facts only, no number copied from the output.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench::estimators;
use cosim::bench::thesis::{self, TableConfig, ThesisTable, WINDOWS};

const STILL: (u32, u32) = (20, 80); // Table 6.2: inside the first still period (0-82 s)
const DYNAMIC: (u32, u32) = (20, 120); // Table 6.3: still, then the 82-115 s high dynamics

fn run_reduced(names: &str) -> ThesisTable {
    let windows = WINDOWS.iter().copied().filter(|w| [STILL, DYNAMIC].contains(&(w.start_s, w.end_s))).collect();
    let cfg = TableConfig {
        first_seed: 1,
        seeds: 1,
        slow_seeds: 1,
        slow: estimators::SLOW.iter().map(|s| s.to_string()).collect(),
        windows,
        estimators: {
            let mut v = estimators::by_names(names).unwrap();
            if names == "all" {
                v.retain(|f| !thesis::NOT_IN_TABLE.contains(&f.name()));
                v.extend(thesis::variants().unwrap());
            }
            v
        },
    };
    thesis::run(&cfg).unwrap()
}

fn rmse(t: &ThesisTable, win: (u32, u32), est: &str) -> f64 {
    let row = t.rows.iter().find(|r| (r.window.start_s, r.window.end_s) == win).unwrap();
    row.cells.iter().find(|c| c.estimator == est).unwrap().rmse_kmh.median.unwrap()
}

#[test]
fn reduced_thesis_table_is_complete_and_meaningful() {
    let t = run_reduced("all");
    let mut all_names: Vec<String> =
        estimators::all().iter().map(|f| f.name().to_string()).filter(|n| !thesis::NOT_IN_TABLE.contains(&n.as_str())).collect();
    all_names.extend(thesis::variants().unwrap().iter().map(|f| f.name().to_string()));
    assert_eq!(t.rows.len(), 2);
    for r in &t.rows {
        let names: Vec<&str> = r.cells.iter().map(|c| c.estimator.as_str()).collect();
        assert_eq!(names, all_names.iter().map(String::as_str).collect::<Vec<_>>());
        for c in &r.cells {
            assert_eq!(c.seeds, vec![1]);
            let (rm, dv) = (c.rmse_kmh.median.unwrap(), c.dv_kmh.median.unwrap());
            assert!(rm.is_finite() && dv.is_finite() && rm >= 0.0, "{} {}: {rm} {dv}", c.estimator, r.window.label());
            // |(|a| - |b|)| <= |a - b| at every epoch, so the speed RMSE cannot exceed the max vector error
            assert!(rm <= dv + 1e-9, "{} {}: RMSE {rm} > max dV {dv}", c.estimator, r.window.label());
            eprintln!("{:>16} {:>9}: RMSE {rm:7.2} km/h, dV {dv:7.2} km/h", c.estimator, r.window.label());
        }
    }

    // Still window: the truth speed is zero throughout, so holding the last GNSS velocity errs only by that
    // fix's velocity noise (the simulator's GNSS velocity noise is centimetres per second).
    assert!(rmse(&t, STILL, "dr-hold") < 1.0);
    // Dynamic window: the car goes from standstill to about 60 km/h with GNSS withheld; holding the last
    // (zero) velocity misses all of it, while every estimator that integrates the accelerometer must
    // follow it, so each of them beats that dead reckoning.
    let hold = rmse(&t, DYNAMIC, "dr-hold");
    assert!(hold > 10.0, "dr-hold should miss the acceleration: {hold}");
    for est in ["lkf", "kgca", "ikf", "ekf", "aekf", "ukf", "pf", thesis::UKF_TR_ROT, thesis::FUSION_EKF_STILL, thesis::FUSION_UKF_STILL] {
        let r = rmse(&t, DYNAMIC, est);
        assert!(r < hold, "{est}: RMSE {r} km/h not below dr-hold's {hold} km/h in 20-120 s");
    }

    let md = thesis::markdown(&t);
    for r in &t.rows {
        let line = md.lines().find(|l| l.starts_with(&format!("| {} |", r.window.label())));
        assert!(line.is_some(), "no row for {} in\n{md}", r.window.label());
    }
    for n in &all_names {
        assert!(md.contains(&format!(" {n}")), "no column for {n}");
    }
    // the thesis's own figures appear (from the constant table, not from our output)
    assert!(md.contains(&format!("**{} / {}**", WINDOWS[4].ukf.rmse_kmh, WINDOWS[4].ukf.dv_kmh)));
}

#[test]
fn thesis_table_is_deterministic() {
    let a = run_reduced("lkf,ukf");
    let b = run_reduced("lkf,ukf");
    assert_eq!(a, b);
}
