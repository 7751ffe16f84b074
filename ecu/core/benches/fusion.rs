//! Criterion benchmarks of the fusion filter: one full IMU-rate step (strapdown + 22-state covariance
//! propagation + the scheduled NHC update) for the EKF and the UKF variant, and the replay of a whole drive as a
//! real-time factor (drive duration / replay time), with the thesis EKF replayed on the same stream in
//! the same run as the baseline. The synthetic drive always runs; the real drives run when
//! `FUSION_DRIVES=/tmp/fusion-rtk,/tmp/fusion-comma` points at drives imported by `cosim import`.
//!
//! Run: `CARGO_TARGET_DIR=... cargo bench -p ecu --bench fusion`
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/fusion_drive/mod.rs"]
mod fusion_drive;
#[path = "../tests/fusion_synth/mod.rs"]
mod fusion_synth;

use criterion::{Criterion, criterion_group, criterion_main};
use ecu::fusion::{FilterVariant, FusionConfig, FusionEkf};
use ecu::{Estimator, EstimatorConfig, EstimatorKind, ImuSample, Sample, build};
use std::hint::black_box;
use std::time::Instant;

fn ukf_config() -> EstimatorConfig {
    let mut c = EstimatorConfig::default();
    c.fusion.variant = FilterVariant::Ukf;
    c
}

fn warmed(cfg: FusionConfig) -> (FusionEkf, i64) {
    let (samples, _) = fusion_synth::generate(&fusion_synth::SynthOptions::default());
    let mut f = FusionEkf::new(cfg, EstimatorConfig::default().common);
    let mut t = 0;
    for s in samples.iter().take_while(|s| s.t_ns() < 100_000_000_000) {
        let _ = f.process(s);
        t = s.t_ns();
    }
    (f, t)
}

fn replay(est: &mut dyn Estimator, samples: &[Sample]) {
    for s in samples {
        let _ = est.process(black_box(s));
    }
}

fn rtf(name: &str, samples: &[Sample]) {
    let dur = (samples.last().unwrap().t_ns() - samples[0].t_ns()) as f64 * 1e-9;
    let time = |kind: EstimatorKind, cfg: &EstimatorConfig, runs: usize| {
        let mut best = f64::INFINITY;
        for _ in 0..runs {
            let mut e = build(kind, cfg).unwrap();
            let t0 = Instant::now();
            replay(e.as_mut(), samples);
            best = best.min(t0.elapsed().as_secs_f64());
        }
        best
    };
    let tf = time(EstimatorKind::FusionEkf, &EstimatorConfig::default(), 5);
    let tu = time(EstimatorKind::FusionEkf, &ukf_config(), 2);
    let te = time(EstimatorKind::Ekf, &EstimatorConfig::default(), 5);
    println!(
        "{name}: {dur:.0} s, {} samples: fusion-ekf replay {:.1} ms = real-time factor {:.0}x; fusion-ukf {:.1} ms = {:.0}x; thesis ekf {:.1} ms = {:.0}x; fusion-ekf / ekf time ratio {:.1}, fusion-ukf / fusion-ekf {:.1}",
        samples.len(),
        tf * 1e3,
        dur / tf,
        tu * 1e3,
        dur / tu,
        te * 1e3,
        dur / te,
        tf / te,
        tu / tf
    );
}

fn bench(c: &mut Criterion) {
    for (name, cfg) in [("fusion_imu_step", FusionConfig::default()), ("fusion_ukf_imu_step", ukf_config().fusion)] {
        let (f0, t_last) = warmed(cfg);
        c.bench_function(name, |b| {
            let mut f = f0.clone();
            let mut t = t_last;
            b.iter(|| {
                t += 10_000_000;
                let s = Sample::Imu(ImuSample { t_ns: t, accel_frd_mps2: [0.1, 0.02, -9.8], gyro_frd_radps: [0.0, 0.0, 0.01] });
                f.process(black_box(&s)).unwrap();
            });
        });
    }
    let (samples, _) = fusion_synth::generate(&fusion_synth::SynthOptions::default());
    c.bench_function("fusion_replay_synthetic_170s", |b| {
        b.iter(|| {
            let mut f = FusionEkf::new(FusionConfig::default(), EstimatorConfig::default().common);
            replay(&mut f, &samples);
            black_box(f.estimate())
        });
    });
    rtf("synthetic", &samples);
    if let Ok(list) = std::env::var("FUSION_DRIVES") {
        for dir in list.split(',').filter(|s| !s.is_empty()) {
            let d = fusion_drive::load(std::path::Path::new(dir));
            rtf(&d.name, &d.stream);
        }
    } else {
        println!("SKIPPED: real-drive replays (set FUSION_DRIVES to drives imported by `cosim import`)");
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
