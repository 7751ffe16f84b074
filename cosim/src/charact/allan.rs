//! Overlapping Allan deviation (IEEE Std 647/952; NIST SP 1065 eq. 11), streaming.
//!
//! Rate samples `y[k]` (e.g. m/s^2 or rad/s) at interval `tau0_s` are integrated to "phase"
//! `x[i] = tau0 * sum_{k<i} (y[k] - y[0])` (x[0] = 0; subtracting a constant does not change the
//! Allan variance and keeps the integral small, so rounding stays harmless; the sum is compensated,
//! Neumaier). For each averaging factor m (tau = m tau0)
//! `avar(tau) = sum_{i=0}^{n-1} (x[i+2m] - 2x[i+m] + x[i])^2 / (2 n tau^2)`, `n = N + 1 - 2m`,
//! which is exactly `allantools.oadev(y, rate, data_type="freq", taus=...)`.
//!
//! Memory: the only history kept is a ring of the last `2 m_max + 1` phase values, shared by all
//! taus; each sample costs one update per tau (octave taus: ~22 for an hour at 1 kHz). With the
//! allantools "octave" taus up to the largest m with n >= 2 (m_max <= N/2) the ring is at most N+1
//! values (one hour at 1 kHz: m_max = 2^20, ring 2^21+1 f64 = 16.8 MB per axis); cap `m_max` to cap
//! memory. Nothing else grows with the recording length.
//!
//! Confidence: the simple IEEE 952 / El-Sheimy approximation of the relative standard error of the
//! Allan deviation, `1/sqrt(2 (N/m - 1))` (N rate samples, N/m clusters). It ignores the noise type
//! (Greenhall's EDF would be tighter for white noise at overlapping estimates and wider for
//! random walk at long taus); `n` is reported too so callers can do better, and
//! [`crate::charact::allan_ci`] gives noise-type EDF and chi-square intervals (allantools
//! `edf_simple` + `confidence_interval`), which `navcal identify` prints using the fitted model.

use crate::charact::CharactError;

/// Neumaier compensated sum.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct KahanSum {
    sum: f64,
    comp: f64,
}

impl KahanSum {
    pub(crate) fn add(&mut self, v: f64) {
        let t = self.sum + v;
        if self.sum.abs() >= v.abs() {
            self.comp += (self.sum - t) + v;
        } else {
            self.comp += (v - t) + self.sum;
        }
        self.sum = t;
    }
    pub(crate) fn value(&self) -> f64 {
        self.sum + self.comp
    }
}

/// One point of the Allan deviation curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AllanPoint {
    /// Averaging factor m (tau = m tau0).
    pub m: u64,
    /// Averaging time in s.
    pub tau_s: f64,
    /// Overlapping Allan deviation in the input's unit.
    pub adev: f64,
    /// Number of second differences summed (allantools `ns`).
    pub n: u64,
    /// Relative 1-sigma error of `adev`, `1/sqrt(2 (N/m - 1))`.
    pub rel_err: f64,
}

impl AllanPoint {
    /// Allan variance.
    pub fn avar(&self) -> f64 {
        self.adev * self.adev
    }
}

/// Streaming overlapping Allan deviation at a fixed set of averaging factors.
#[derive(Debug, Clone)]
pub struct OverlappingAllan {
    tau0_s: f64,
    ms: Vec<u64>,
    sums: Vec<KahanSum>,
    counts: Vec<u64>,
    ring: Vec<f64>,
    y_ref: Option<f64>,
    phase: KahanSum,
    n_phase: u64,
    head: usize,
}

/// allantools "octave" averaging factors for `n_samples` rate samples: m = 1, 2, 4, ... with at
/// least 2 second differences (`N + 1 - 2m >= 2`).
pub fn octave_ms(n_samples: u64) -> Vec<u64> {
    let mut ms = Vec::new();
    let mut m = 1u64;
    while n_samples + 1 >= 2 * m + 2 {
        ms.push(m);
        m *= 2;
    }
    ms
}

impl OverlappingAllan {
    /// Accumulator for the given averaging factors (sorted, deduplicated, zeros dropped).
    pub fn new(sample_rate_hz: f64, mut ms: Vec<u64>) -> Result<Self, CharactError> {
        if !(sample_rate_hz > 0.0 && sample_rate_hz.is_finite()) {
            return Err(CharactError::Invalid(format!("allan: sample rate {sample_rate_hz} Hz must be > 0")));
        }
        ms.retain(|&m| m > 0);
        ms.sort_unstable();
        ms.dedup();
        let Some(&m_max) = ms.last() else {
            return Err(CharactError::Invalid("allan: no averaging factor".into()));
        };
        let len = usize::try_from(2 * m_max + 1)
            .map_err(|_| CharactError::Invalid(format!("allan: m_max {m_max} too large")))?;
        Ok(Self {
            tau0_s: 1.0 / sample_rate_hz,
            sums: vec![KahanSum::default(); ms.len()],
            counts: vec![0; ms.len()],
            ms,
            ring: vec![0.0; len],
            y_ref: None,
            phase: KahanSum::default(),
            n_phase: 0,
            head: 0,
        })
    }

    /// Octave taus up to `m_max` (memory cap: ring of `2 m_max + 1` f64).
    pub fn octave(sample_rate_hz: f64, m_max: u64) -> Result<Self, CharactError> {
        let mut ms = Vec::new();
        let mut m = 1u64;
        while m <= m_max {
            ms.push(m);
            m *= 2;
        }
        Self::new(sample_rate_hz, ms)
    }

    fn push_phase(&mut self, x: f64) {
        let len = self.ring.len();
        let head = self.head;
        self.ring[head] = x;
        let i = self.n_phase;
        let back = |k: usize| if head >= k { head - k } else { head + len - k };
        for (j, &m) in self.ms.iter().enumerate() {
            if i < 2 * m {
                break;
            }
            // m <= m_max, so 2m < len: both indices are inside the ring
            let m = m as usize;
            let v = x - 2.0 * self.ring[back(m)] + self.ring[back(2 * m)];
            self.sums[j].add(v * v);
            self.counts[j] += 1;
        }
        self.head = if head + 1 == len { 0 } else { head + 1 };
        self.n_phase += 1;
    }

    /// Adds one rate sample.
    pub fn push(&mut self, y: f64) {
        let y_ref = match self.y_ref {
            Some(r) => r,
            None => {
                self.y_ref = Some(y);
                self.push_phase(0.0);
                y
            }
        };
        self.phase.add((y - y_ref) * self.tau0_s);
        self.push_phase(self.phase.value());
    }

    /// Number of rate samples so far.
    pub fn n_samples(&self) -> u64 {
        self.n_phase.saturating_sub(1)
    }

    /// Bytes held by the history ring (the only state that grows with m_max).
    pub fn ring_bytes(&self) -> usize {
        self.ring.len() * std::mem::size_of::<f64>()
    }

    /// The curve so far: taus with at least 2 second differences (as allantools keeps).
    pub fn result(&self) -> Vec<AllanPoint> {
        let n_samples = self.n_samples() as f64;
        self.ms
            .iter()
            .zip(self.sums.iter().zip(&self.counts))
            .filter(|(_, (_, c))| **c >= 2)
            .map(|(&m, (s, &c))| {
                let tau_s = m as f64 * self.tau0_s;
                let adev = (s.value() / (2.0 * c as f64)).sqrt() / tau_s;
                let clusters = n_samples / m as f64;
                let rel_err = if clusters > 1.0 { 1.0 / (2.0 * (clusters - 1.0)).sqrt() } else { f64::INFINITY };
                AllanPoint { m, tau_s, adev, n: c, rel_err }
            })
            .collect()
    }
}

/// Offline convenience: overlapping ADEV of a whole series at the allantools "octave" taus.
pub fn oadev_octave(y: &[f64], sample_rate_hz: f64) -> Result<Vec<AllanPoint>, CharactError> {
    let ms = octave_ms(y.len() as u64);
    if ms.is_empty() {
        return Err(CharactError::Invalid(format!("allan: {} samples are too few", y.len())));
    }
    let mut acc = OverlappingAllan::new(sample_rate_hz, ms)?;
    for &v in y {
        acc.push(v);
    }
    Ok(acc.result())
}
