//! Replay throughput of the benchmark path (time-ordered vehicle-frame stream -> estimator -> estimate at
//! every truth epoch) on the simulated 10-minute default drive, one core, no outage. The real-time factor
//! is drive duration / time per replay; the `dr-hold` replay in the same run (the core's hold-last-velocity
//! baseline, the cheapest estimator) is the baseline, about the cost of the replay loop itself.
//! Run: `cargo bench -p cosim --bench replay`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use cosim::bench::{estimators, input_stream, replay};
use cosim::sim::{Profile, SimConfig, simulate};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench_replay(c: &mut Criterion) {
    let d = simulate(&Profile::default_drive(), &SimConfig::default(), 1);
    let stream = input_stream(&d);
    let truth_t: Vec<i64> = d.truth.iter().map(|t| t.t_ns).collect();
    let dur_s = d.truth_duration_s();
    let mut g = c.benchmark_group("replay_default_drive_600s");
    g.sample_size(10);
    for name in ["dr-hold", "odo-gyro-dr", "ekf", "aekf", "ukf"] {
        let f = estimators::by_names(name).unwrap().remove(0);
        g.bench_function(name, |b| {
            b.iter(|| black_box(replay(f.as_ref(), &d.meta, &stream, &truth_t, None, None)))
        });
        let t = std::time::Instant::now();
        let n = 3;
        for _ in 0..n {
            black_box(replay(f.as_ref(), &d.meta, &stream, &truth_t, None, None).expect("the replay runs"));
        }
        let per = t.elapsed().as_secs_f64() / f64::from(n);
        eprintln!("{name}: {:.0} x real time ({} samples, {:.1} ms per {dur_s:.0} s replay)", dur_s / per, stream.len(), per * 1e3);
    }
    g.finish();
}

criterion_group!(benches, bench_replay);
criterion_main!(benches);
