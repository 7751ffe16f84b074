//! Confidence intervals of the Allan deviation from equivalent degrees of freedom (EDF), as an
//! alternative to the simple `1/sqrt(2(N/m - 1))` of [`crate::charact::allan`].
//!
//! EDF: the simple noise-type formulas of NIST SP 1065 Table 5 (Howe, Allan and Barnes; Stein
//! 1985), identical to `allantools.edf_simple(N, m, alpha)` (N = number of phase points = rate
//! samples + 1, alpha the exponent of the frequency PSD: +2 white PM, +1 flicker PM, 0 white FM,
//! -1 flicker FM, -2 random walk FM). Not Greenhall's exact algorithm (allantools `edf_greenhall`).
//! The interval is NIST SP 1065 eq. (45): `avar * edf / chi2(p_hi, edf) .. avar * edf / chi2(p_lo, edf)`,
//! as `allantools.confidence_interval(dev, edf, ci)`. The chi-square quantile is computed here
//! (regularised incomplete gamma, Newton iteration), no table.

use crate::charact::identify::{NoiseFit, Term};

/// Power-law noise types by the exponent alpha of the frequency PSD `S_y(f) ~ f^alpha`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum PowerLaw {
    /// alpha = +2 (quantisation Q: slope -1 in ADEV).
    WhitePm,
    /// alpha = +1.
    FlickerPm,
    /// alpha = 0 (white noise N: slope -1/2).
    WhiteFm,
    /// alpha = -1 (bias instability B: slope 0).
    FlickerFm,
    /// alpha = -2 (random walk K: slope +1/2).
    RandomWalkFm,
}

impl PowerLaw {
    /// The exponent alpha.
    pub fn alpha(self) -> i32 {
        match self {
            Self::WhitePm => 2,
            Self::FlickerPm => 1,
            Self::WhiteFm => 0,
            Self::FlickerFm => -1,
            Self::RandomWalkFm => -2,
        }
    }
}

/// EDF of the overlapping Allan variance at averaging factor m for `n_phase` phase points.
pub fn edf_simple(n_phase: f64, m: f64, noise: PowerLaw) -> f64 {
    let n = n_phase;
    match noise {
        PowerLaw::WhitePm => (n + 1.0) * (n - 2.0 * m) / (2.0 * (n - m)),
        PowerLaw::WhiteFm => (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * (4.0 * m * m / (4.0 * m * m + 5.0)),
        PowerLaw::FlickerPm => {
            let a = (n - 1.0) / (2.0 * m);
            let b = (2.0 * m + 1.0) * (n - 1.0) / 4.0;
            (a.ln() * b.ln()).sqrt().exp()
        }
        PowerLaw::FlickerFm => {
            if m < 2.0 {
                2.0 * (n - 2.0) / (2.3 * n - 4.9)
            } else {
                5.0 * n * n / (4.0 * m * (n + 3.0 * m))
            }
        }
        PowerLaw::RandomWalkFm => (n - 2.0) / (m * (n - 3.0).powi(2)) * ((n - 1.0).powi(2) - 3.0 * m * (n - 1.0) + 4.0 * m * m),
    }
}

fn ln_gamma(x: f64) -> f64 {
    // Lanczos (g = 7, n = 9), |error| < 1e-15 for x > 0
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised lower incomplete gamma P(a, x).
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let lg = ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-17 {
                break;
            }
        }
        sum * (-x + a * x.ln() - lg).exp()
    } else {
        // continued fraction for Q (modified Lentz)
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-17 {
                break;
            }
        }
        1.0 - (-x + a * x.ln() - lg).exp() * h
    }
}

/// Quantile of the chi-square distribution with `k` (real, > 0) degrees of freedom.
pub fn chi2_ppf(p: f64, k: f64) -> f64 {
    let cdf = |x: f64| gamma_p(0.5 * k, 0.5 * x);
    // bracket then bisect + Newton polish
    let (mut lo, mut hi) = (0.0, k.max(1.0));
    while cdf(hi) < p {
        lo = hi;
        hi *= 2.0;
    }
    let mut x = 0.5 * (lo + hi);
    for _ in 0..200 {
        let f = cdf(x) - p;
        if f > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        // Newton step with the chi-square density, kept inside the bracket
        let ln_pdf = (0.5 * k - 1.0) * x.ln() - 0.5 * x - 0.5 * k * 2f64.ln() - ln_gamma(0.5 * k);
        let pdf = ln_pdf.exp();
        let mut next = if pdf > 0.0 { x - f / pdf } else { 0.5 * (lo + hi) };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 1e-15 * x.abs().max(1e-300) {
            x = next;
            break;
        }
        x = next;
    }
    x
}

/// Lower and upper deviation bounds for a deviation `dev` with `edf` degrees of freedom and the
/// two-sided probability `ci` (0.682689492137086 for 1 sigma), as allantools.confidence_interval.
pub fn confidence_interval(dev: f64, edf: f64, ci: f64) -> (f64, f64) {
    let ci_l = ci.abs().min((ci - 1.0).abs()) / 2.0;
    let ci_h = 1.0 - ci_l;
    let chi2_l = chi2_ppf(ci_l, edf);
    let chi2_h = chi2_ppf(ci_h, edf);
    let var = dev * dev;
    ((edf * var / chi2_h).sqrt(), (edf * var / chi2_l).sqrt())
}

/// The dominant power-law noise of a fitted model at tau (largest term contribution; a
/// Gauss-Markov term counts as random walk below its correlation time and white above).
pub fn dominant_noise(fit: &NoiseFit, tau_s: f64) -> PowerLaw {
    let mut best = (PowerLaw::WhiteFm, 0.0);
    for term in [Term::Quantization, Term::White, Term::BiasInstability, Term::RandomWalk, Term::GaussMarkovSigma] {
        if let Some(v) = fit.term_avar(term, tau_s) {
            let kind = match term {
                Term::Quantization => PowerLaw::WhitePm,
                Term::White => PowerLaw::WhiteFm,
                Term::BiasInstability => PowerLaw::FlickerFm,
                Term::RandomWalk => PowerLaw::RandomWalkFm,
                _ => match fit.get(Term::GaussMarkovTau) {
                    Some(t) if tau_s < t.value => PowerLaw::RandomWalkFm,
                    _ => PowerLaw::WhiteFm,
                },
            };
            if v > best.1 {
                best = (kind, v);
            }
        }
    }
    best.0
}
