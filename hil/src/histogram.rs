//! Latency statistics and a log-spaced histogram, sans-IO: integer nanosecond samples in, figures out.
//!
//! Quantiles use the nearest-rank definition: the `q` quantile of `n` samples is the smallest sample `x`
//! with at least `ceil(q n)` samples `<= x` (so p100 is the maximum and every quantile is a measured
//! value, never an interpolation). The histogram has `bins_per_decade` logarithmically spaced bins per
//! factor of ten (latencies span decades: a few microseconds natively, milliseconds in an emulated guest);
//! the first bin starts at 0, bin `i` holds `edges[i] <= x < edges[i + 1]`.

use serde::Serialize;

/// Summary of a set of latencies, nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Samples.
    pub count: usize,
    /// Smallest.
    pub min_ns: i64,
    /// Median.
    pub p50_ns: i64,
    /// 90th percentile.
    pub p90_ns: i64,
    /// 99th percentile.
    pub p99_ns: i64,
    /// Largest.
    pub max_ns: i64,
    /// Mean.
    pub mean_ns: f64,
}

/// The nearest-rank `q` quantile (0 < q <= 1) of `sorted` (ascending); `None` when empty.
pub fn quantile(sorted: &[i64], q: f64) -> Option<i64> {
    if sorted.is_empty() {
        return None;
    }
    let n = sorted.len();
    let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
    sorted.get(rank - 1).copied()
}

impl Stats {
    /// The statistics of `samples` (any order); `None` when empty.
    pub fn of(samples: &[i64]) -> Option<Self> {
        let mut s = samples.to_vec();
        s.sort_unstable();
        let q = |p| quantile(&s, p);
        Some(Self {
            count: s.len(),
            min_ns: *s.first()?,
            p50_ns: q(0.50)?,
            p90_ns: q(0.90)?,
            p99_ns: q(0.99)?,
            max_ns: *s.last()?,
            mean_ns: s.iter().map(|&x| x as f64).sum::<f64>() / s.len() as f64,
        })
    }
}

/// A histogram of latencies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Histogram {
    /// Bin edges, ns, ascending; `edges.len() == counts.len() + 1`.
    pub edges_ns: Vec<i64>,
    /// Samples per bin.
    pub counts: Vec<u64>,
}

impl Histogram {
    /// Log-spaced bins covering every sample: edges `0, 10^(k/b), 10^((k+1)/b), ...` (rounded to whole
    /// nanoseconds, duplicates dropped) from the decade below the smallest positive sample up to the first
    /// edge above the largest. Negative samples (clock trouble) fall in the first bin.
    pub fn log(samples: &[i64], bins_per_decade: u32) -> Self {
        let b = f64::from(bins_per_decade.max(1));
        let max = samples.iter().copied().max().unwrap_or(0).max(1);
        let min_pos = samples.iter().copied().filter(|&x| x > 0).min().unwrap_or(1);
        let k0 = (min_pos as f64).log10().floor() * b;
        let mut edges = vec![0i64];
        let mut k = k0;
        loop {
            let e = 10f64.powf(k / b).round() as i64;
            if e > *edges.last().unwrap_or(&0) {
                edges.push(e);
            }
            if e > max {
                break;
            }
            k += 1.0;
        }
        let mut counts = vec![0u64; edges.len() - 1];
        for &x in samples {
            // The last edge is > max, so every sample has a bin.
            let i = edges.partition_point(|&e| e <= x).saturating_sub(1).min(counts.len() - 1);
            counts[i] += 1;
        }
        Self { edges_ns: edges, counts }
    }

    /// A text rendering: one line per non-empty bin with a bar scaled to `width` characters.
    pub fn to_text(&self, width: usize) -> String {
        let peak = self.counts.iter().copied().max().unwrap_or(0).max(1);
        let mut s = String::new();
        for (i, &c) in self.counts.iter().enumerate() {
            if c == 0 {
                continue;
            }
            let bar = "#".repeat(((c as f64 / peak as f64) * width as f64).ceil() as usize);
            s.push_str(&format!(
                "{:>10.1} .. {:>10.1} us {:>7} {bar}\n",
                self.edges_ns[i] as f64 / 1e3,
                self.edges_ns[i + 1] as f64 / 1e3,
                c
            ));
        }
        s
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn quantiles_of_one_to_hundred() {
        let v: Vec<i64> = (1..=100).rev().collect();
        let s = Stats::of(&v).unwrap();
        assert_eq!((s.min_ns, s.p50_ns, s.p90_ns, s.p99_ns, s.max_ns), (1, 50, 90, 99, 100));
        assert!((s.mean_ns - 50.5).abs() < 1e-12);
        assert_eq!(Stats::of(&[]), None);
        assert_eq!(quantile(&[7], 0.99), Some(7));
    }

    #[test]
    fn log_bins_of_microsecond_samples() {
        let h = Histogram::log(&[1_500, 2_000, 2_500, 9_999, 10_000, 250_000], 10);
        assert_eq!(h.edges_ns[0], 0);
        assert_eq!(h.edges_ns[1], 1_000);
        assert!(*h.edges_ns.last().unwrap() > 250_000);
        assert_eq!(h.counts.iter().sum::<u64>(), 6);
        // 10 000 is an edge: it starts its bin.
        let i = h.edges_ns.iter().position(|&e| e == 10_000).unwrap();
        assert_eq!(h.counts[i], 1);
        assert!(h.to_text(20).contains("10.0 .."));
    }

    proptest! {
        /// Nearest rank against its definition: the smallest sample with at least ceil(q n) samples <= it.
        #[test]
        fn quantile_is_the_nearest_rank(v in prop::collection::vec(-1000i64..1_000_000, 1..200), q in 0.001f64..1.0) {
            let mut s = v.clone();
            s.sort_unstable();
            let need = (q * v.len() as f64).ceil() as usize;
            let naive = v.iter().copied().filter(|&x| v.iter().filter(|&&y| y <= x).count() >= need).min().unwrap();
            prop_assert_eq!(quantile(&s, q), Some(naive));
        }

        /// Every sample is counted once, in the bin whose edges hold it (negative ones in the first).
        #[test]
        fn histogram_holds_every_sample(v in prop::collection::vec(-10i64..100_000_000, 1..300), b in 1u32..20) {
            let h = Histogram::log(&v, b);
            prop_assert_eq!(h.edges_ns.len(), h.counts.len() + 1);
            prop_assert!(h.edges_ns.windows(2).all(|w| w[0] < w[1]));
            prop_assert_eq!(h.counts.iter().sum::<u64>(), v.len() as u64);
            for (i, &c) in h.counts.iter().enumerate() {
                let inside = v.iter().filter(|&&x| (x >= h.edges_ns[i] || i == 0) && x < h.edges_ns[i + 1]).count() as u64;
                prop_assert_eq!(c, inside);
            }
        }
    }
}
