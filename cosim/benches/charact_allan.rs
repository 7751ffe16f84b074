//! Bench binary: overlapping Allan deviation of one hour of 1 kHz data (3.6 M samples) per axis,
//! streaming accumulator vs an in-memory baseline (whole series + phase array, as allantools does),
//! with peak memory (VmHWM from /proc/self/status). Run:
//! `cargo bench -p cosim --bench charact_allan`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use cosim::charact::allan::{OverlappingAllan, octave_ms};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

const N: usize = 3_600_000;
const FS: f64 = 1000.0;

fn vm_kib(key: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with(key)).and_then(|l| l.split_whitespace().nth(1)?.parse().ok()))
        .unwrap_or(0)
}

fn sample(rng: &mut rand_chacha::ChaCha8Rng, rw: &mut f64) -> f64 {
    let a: f64 = StandardNormal.sample(rng);
    let b: f64 = StandardNormal.sample(rng);
    *rw += 1e-5 * b * (1.0 / FS).sqrt();
    0.01 + 1e-3 * FS.sqrt() * a + *rw
}

fn baseline(y: &[f64]) -> Vec<f64> {
    // allantools-style: mean-removed cumulative sum held in memory, then every tau over the array
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let mut phase = Vec::with_capacity(y.len() + 1);
    phase.push(0.0);
    let mut acc = 0.0;
    for v in y {
        acc += (v - mean) / FS;
        phase.push(acc);
    }
    octave_ms(y.len() as u64)
        .iter()
        .map(|&m| {
            let m = m as usize;
            let n = phase.len() - 2 * m;
            let s: f64 = (0..n).map(|i| (phase[i + 2 * m] - 2.0 * phase[i + m] + phase[i]).powi(2)).sum();
            (s / (2.0 * n as f64)).sqrt() / (m as f64 / FS)
        })
        .collect()
}

fn main() {
    let hwm0 = vm_kib("VmHWM:");
    println!("one hour at 1 kHz: {N} samples per axis, octave taus ({} of them)", octave_ms(N as u64).len());
    println!("VmHWM at start: {hwm0} KiB");
    let mut stream_total = 0.0;
    let mut stream_results = Vec::new();
    for axis in 0..3u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(axis);
        let mut rw = 0.0;
        let t = Instant::now();
        let mut acc = OverlappingAllan::new(FS, octave_ms(N as u64)).unwrap();
        for _ in 0..N {
            acc.push(sample(&mut rng, &mut rw));
        }
        let res = acc.result();
        let dt = t.elapsed().as_secs_f64();
        stream_total += dt;
        println!(
            "streaming axis {axis}: {:.3} s (incl. generating the samples), ring {:.1} MB, {} taus",
            dt,
            acc.ring_bytes() as f64 / 1e6,
            res.len()
        );
        stream_results.push(res);
        drop(acc);
        println!("  VmHWM {} KiB, VmRSS {} KiB", vm_kib("VmHWM:"), vm_kib("VmRSS:"));
    }
    let hwm_stream = vm_kib("VmHWM:");
    println!("VmHWM after streaming 3 axes: {hwm_stream} KiB (+{} KiB)", hwm_stream.saturating_sub(hwm0));
    // generation cost alone, to separate it out
    let t = Instant::now();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut rw = 0.0;
    let mut sink = 0.0;
    for _ in 0..N {
        sink += sample(&mut rng, &mut rw);
    }
    let gen_s = t.elapsed().as_secs_f64();
    println!("generation alone: {gen_s:.3} s per axis (sink {sink:.1})");
    let mut base_total = 0.0;
    for axis in 0..3u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(axis);
        let mut rw = 0.0;
        let y: Vec<f64> = (0..N).map(|_| sample(&mut rng, &mut rw)).collect();
        let t = Instant::now();
        let res = baseline(&y);
        let dt = t.elapsed().as_secs_f64() + gen_s;
        base_total += dt;
        let worst = res
            .iter()
            .zip(&stream_results[axis as usize])
            .map(|(b, s)| ((b - s.adev) / b).abs())
            .fold(0.0f64, f64::max);
        println!("in-memory baseline axis {axis}: {dt:.3} s (incl. generation), max rel diff vs streaming {worst:.1e}");
    }
    let hwm_base = vm_kib("VmHWM:");
    println!("VmHWM after baseline: {hwm_base} KiB");
    println!(
        "total 3 axes: streaming {stream_total:.2} s, baseline {base_total:.2} s, ratio streaming/baseline {:.2}; \
         streaming Allan alone (minus generation) {:.2} s per axis",
        stream_total / base_total,
        stream_total / 3.0 - gen_s
    );
}
