//! Identification of the IEEE Std 952 noise terms from an Allan variance curve (thesis Section 3.3,
//! Tables 3.1-3.2) by a weighted least-squares fit in the variance domain of
//! `avar(tau) = 3 Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + q_gm f_gm(tau; T)`:
//! the lines of slope -1 (quantisation Q), -1/2 (white noise N: angle/velocity random walk),
//! 0 (bias instability B), +1/2 (rate/acceleration random walk K) in the log-log ADEV plot, and
//! the first-order Gauss-Markov shape
//! `f_gm(tau; T) = (2T/tau) [1 - (T/(2tau)) (3 - 4 e^{-tau/T} + e^{-2tau/T})]` with `q_gm = sigma^2`
//! (slope +1/2 for tau << T, -1/2 for tau >> T, peak near tau = 1.89 T).
//!
//! All coefficients enter linearly except T, which is found by a grid search (profile chi^2); a
//! Gauss-Markov term below two standard errors, or with T outside the fitted tau range, is dropped.
//! Residuals are taken in the log domain, `(ln avar_i - ln model_i) / (2 rel_err_i)` (relative
//! error of the ADEV from [`crate::charact::allan`]), minimised by Gauss-Newton from a linear WLS
//! start. Non-negativity by an active set (a term whose coefficient goes negative is dropped and
//! reported absent). The covariance is
//! `(A^T W A)^{-1}` scaled by the reduced chi^2 when that exceeds 1 (the octave points are
//! correlated and the model is approximate); uncertainties are 1 sigma.

use nalgebra::{DMatrix, DVector};

use crate::charact::CharactError;
use crate::charact::allan::AllanPoint;

/// Which terms the model may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermSet {
    /// Quantisation Q (slope -1).
    pub quantization: bool,
    /// White noise N (slope -1/2).
    pub white: bool,
    /// Bias instability B (slope 0).
    pub bias_instability: bool,
    /// Random walk K (slope +1/2).
    pub random_walk: bool,
    /// First-order Gauss-Markov.
    pub gauss_markov: bool,
}

impl Default for TermSet {
    fn default() -> Self {
        Self { quantization: false, white: true, bias_instability: true, random_walk: true, gauss_markov: false }
    }
}

/// Fit options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyConfig {
    /// Terms allowed.
    pub terms: TermSet,
    /// Smallest averaging factor used (the continuous-time shapes are poor at m = 1, 2).
    pub min_m: u64,
    /// Only taus with at least this many clusters N/m (the longest taus are very uncertain).
    pub min_clusters: f64,
}

impl Default for IdentifyConfig {
    fn default() -> Self {
        Self { terms: TermSet::default(), min_m: 4, min_clusters: 8.0 }
    }
}

/// The noise terms, in IEEE 952 form (u = unit of the rate signal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Term {
    /// Q, u*s.
    Quantization,
    /// N, u/sqrt(Hz).
    White,
    /// B, u.
    BiasInstability,
    /// K, u/s/sqrt(Hz).
    RandomWalk,
    /// Gauss-Markov sigma, u.
    GaussMarkovSigma,
    /// Gauss-Markov correlation time, s.
    GaussMarkovTau,
}

/// One identified term with its 1-sigma uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TermEstimate {
    /// Which term.
    pub term: Term,
    /// Value (units in [`Term`]).
    pub value: f64,
    /// 1-sigma uncertainty, same unit.
    pub sigma: f64,
}

/// Result of the fit.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NoiseFit {
    /// Terms found (absent ones omitted).
    pub terms: Vec<TermEstimate>,
    /// Weighted sum of squared residuals.
    pub chi2: f64,
    /// Degrees of freedom (points - parameters).
    pub dof: usize,
    /// Number of Allan points used and their tau range, s.
    pub n_points: usize,
    /// Smallest tau used, s.
    pub tau_min_s: f64,
    /// Largest tau used, s.
    pub tau_max_s: f64,
}

impl NoiseFit {
    /// The estimate of one term, if found.
    pub fn get(&self, term: Term) -> Option<TermEstimate> {
        self.terms.iter().copied().find(|t| t.term == term)
    }

    /// Allan variance contribution of one term at tau (for plotting the fitted lines).
    pub fn term_avar(&self, term: Term, tau_s: f64) -> Option<f64> {
        let v = self.get(term)?.value;
        Some(match term {
            Term::Quantization => 3.0 * v * v / (tau_s * tau_s),
            Term::White => v * v / tau_s,
            Term::BiasInstability => B_FACTOR * v * v,
            Term::RandomWalk => v * v * tau_s / 3.0,
            Term::GaussMarkovSigma => v * v * gm_shape(tau_s, self.get(Term::GaussMarkovTau)?.value),
            Term::GaussMarkovTau => return None,
        })
    }

    /// Total model Allan variance at tau.
    pub fn model_avar(&self, tau_s: f64) -> f64 {
        [Term::Quantization, Term::White, Term::BiasInstability, Term::RandomWalk, Term::GaussMarkovSigma]
            .iter()
            .filter_map(|t| self.term_avar(*t, tau_s))
            .sum()
    }
}

const B_FACTOR: f64 = 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI;

/// Gauss-Markov Allan variance per unit variance (see module docs).
pub fn gm_shape(tau_s: f64, t_s: f64) -> f64 {
    let x = tau_s / t_s;
    if x < 1e-3 {
        // series: 2x/3 (1 - x/4 + ...) -> random walk limit
        2.0 * x / 3.0 * (1.0 - x / 4.0)
    } else {
        (2.0 / x) * (1.0 - (3.0 - 4.0 * (-x).exp() + (-2.0 * x).exp()) / (2.0 * x))
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Col {
    Q,
    N,
    B,
    K,
    Gm(f64),
}

fn basis(col: Col, tau: f64) -> f64 {
    match col {
        Col::Q => 3.0 / (tau * tau),
        Col::N => 1.0 / tau,
        Col::B => B_FACTOR,
        Col::K => tau / 3.0,
        Col::Gm(t) => gm_shape(tau, t),
    }
}

struct Lsq {
    cols: Vec<Col>,
    coef: Vec<f64>,
    cov: DMatrix<f64>,
    chi2: f64,
}

/// Linear WLS in the variance domain with weights from the observed values (start point), then a
/// Gauss-Newton refinement of the log-domain residuals `(ln avar_i - ln model_i) / (2 rel_err_i)`
/// (symmetric in over- and under-shoot, unlike model-weighted variance residuals). A coefficient
/// that goes negative drops its term and the fit restarts without it.
fn fit_cols(taus: &[f64], avar: &[f64], relvar: &[f64], cols_in: &[Col]) -> Option<Lsq> {
    let mut cols = cols_in.to_vec();
    let n = taus.len();
    'restart: loop {
        let p = cols.len();
        if p == 0 || p > n {
            return None;
        }
        // 1. linear start
        let mut a = DMatrix::zeros(n, p);
        let mut b = DVector::zeros(n);
        for i in 0..n {
            let w = 1.0 / (avar[i] * relvar[i].sqrt());
            for (j, c) in cols.iter().enumerate() {
                a[(i, j)] = basis(*c, taus[i]) * w;
            }
            b[i] = avar[i] * w;
        }
        let scales: Vec<f64> = (0..p).map(|j| a.column(j).norm().max(1e-300)).collect();
        for (j, sc) in scales.iter().enumerate() {
            a.column_mut(j).scale_mut(1.0 / sc);
        }
        let x = (a.transpose() * &a).try_inverse()? * a.transpose() * &b;
        let mut coef: Vec<f64> = (0..p).map(|j| (x[j] / scales[j]).max(0.0)).collect();
        if coef.iter().all(|c| *c <= 0.0) {
            return None;
        }
        // 2. Gauss-Newton on log residuals
        let sig: Vec<f64> = relvar.iter().map(|v| v.sqrt()).collect();
        let eval = |coef: &[f64]| -> (Vec<f64>, f64) {
            let m: Vec<f64> = (0..n).map(|i| cols.iter().zip(coef).map(|(c, k)| basis(*c, taus[i]) * k).sum::<f64>().max(1e-300)).collect();
            let chi2 = (0..n).map(|i| ((avar[i].ln() - m[i].ln()) / sig[i]).powi(2)).sum();
            (m, chi2)
        };
        let (mut model, mut chi2) = eval(&coef);
        let mut cov = DMatrix::zeros(p, p);
        for iter in 0..60 {
            let mut jac = DMatrix::zeros(n, p);
            let mut r = DVector::zeros(n);
            for i in 0..n {
                r[i] = (avar[i].ln() - model[i].ln()) / sig[i];
                for (j, c) in cols.iter().enumerate() {
                    jac[(i, j)] = basis(*c, taus[i]) / model[i] / sig[i] * scales[j];
                }
            }
            let jtj = jac.transpose() * &jac;
            let inv = jtj.try_inverse()?;
            cov = inv.clone();
            for ii in 0..p {
                for jj in 0..p {
                    cov[(ii, jj)] *= scales[ii] * scales[jj];
                }
            }
            if iter == 59 {
                break;
            }
            let step = inv * jac.transpose() * r;
            let mut lambda = 1.0;
            let mut improved = false;
            while lambda > 1e-6 {
                let trial: Vec<f64> = (0..p).map(|j| coef[j] + lambda * step[j] * scales[j]).collect();
                if trial.iter().any(|c| *c < 0.0) {
                    // the minimum is beyond the boundary of a term: drop the term that went negative
                    if let (true, Some(j)) = (lambda < 1e-3, trial.iter().position(|c| *c < 0.0)) {
                        cols.remove(j);
                        continue 'restart;
                    }
                    lambda *= 0.5;
                    continue;
                }
                let (m2, c2) = eval(&trial);
                if c2 < chi2 {
                    coef = trial;
                    model = m2;
                    improved = chi2 - c2 > 1e-10 * chi2.max(1e-300);
                    chi2 = c2;
                    break;
                }
                lambda *= 0.5;
            }
            if !improved {
                // converged; a term stuck at zero is removed
                if let Some(j) = coef.iter().position(|c| *c <= 0.0) {
                    cols.remove(j);
                    continue 'restart;
                }
                break;
            }
        }
        return Some(Lsq { cols, coef, cov, chi2 });
    }
}

/// Fits the noise terms to an Allan curve (points from [`crate::charact::allan`]).
pub fn identify(points: &[AllanPoint], config: &IdentifyConfig) -> Result<NoiseFit, CharactError> {
    let used: Vec<&AllanPoint> = points
        .iter()
        .filter(|p| p.m >= config.min_m && p.rel_err.is_finite() && 1.0 / (2.0 * p.rel_err * p.rel_err) + 1.0 >= config.min_clusters && p.adev > 0.0)
        .collect();
    let taus: Vec<f64> = used.iter().map(|p| p.tau_s).collect();
    let avar: Vec<f64> = used.iter().map(|p| p.avar()).collect();
    let relvar: Vec<f64> = used.iter().map(|p| 4.0 * p.rel_err * p.rel_err).collect();
    let t = config.terms;
    let mut base = Vec::new();
    if t.quantization {
        base.push(Col::Q);
    }
    if t.white {
        base.push(Col::N);
    }
    if t.bias_instability {
        base.push(Col::B);
    }
    if t.random_walk {
        base.push(Col::K);
    }
    let too_few = || CharactError::Invalid(format!("identify: {} usable Allan points are too few for the model", taus.len()));
    if taus.len() < 3 {
        return Err(too_few());
    }
    let (tau_lo, tau_hi) = (taus[0], taus[taus.len() - 1]);
    let mut best: Option<(Lsq, Option<f64>)> = None;
    let mut profile: Vec<(f64, f64, bool)> = Vec::new();
    if t.gauss_markov {
        let n_grid = 80;
        for g in 0..n_grid {
            let tc = (tau_lo / 4.0) * ((tau_hi / (tau_lo / 4.0)).powf(g as f64 / (n_grid - 1) as f64));
            let mut cols = base.clone();
            cols.push(Col::Gm(tc));
            if let Some(fit) = fit_cols(&taus, &avar, &relvar, &cols) {
                let has_gm = fit.cols.iter().any(|c| matches!(c, Col::Gm(_)));
                profile.push((tc, fit.chi2, has_gm));
                if best.as_ref().is_none_or(|(b, _)| fit.chi2 < b.chi2) {
                    best = Some((fit, has_gm.then_some(tc)));
                }
            }
        }
    } else if let Some(fit) = fit_cols(&taus, &avar, &relvar, &base) {
        best = Some((fit, None));
    }
    let (mut fit, mut gm_tau) = best.ok_or_else(too_few)?;
    // A Gauss-Markov term that is not significant (sigma^2 below 2 of its standard errors) or whose
    // correlation time lies outside the fitted tau range is not identified: refit without it.
    if let Some(tc) = gm_tau {
        let j = fit.cols.iter().position(|c| matches!(c, Col::Gm(_)));
        let insignificant = j.is_none_or(|j| {
            let dof = taus.len().saturating_sub(fit.cols.len() + 1).max(1);
            let birge = (fit.chi2 / dof as f64).max(1.0);
            fit.coef[j] < 2.0 * (fit.cov[(j, j)] * birge).sqrt()
        });
        let refit = if insignificant || tc < tau_lo || tc > tau_hi { fit_cols(&taus, &avar, &relvar, &base) } else { None };
        if let Some(f) = refit {
            fit = f;
            gm_tau = None;
            profile.clear();
        }
    }
    let n_par = fit.cols.len() + usize::from(gm_tau.is_some());
    let dof = taus.len().saturating_sub(n_par).max(1);
    let birge = (fit.chi2 / dof as f64).max(1.0);
    let mut terms = Vec::new();
    for (j, c) in fit.cols.iter().enumerate() {
        let var_c = fit.cov[(j, j)] * birge;
        let v = fit.coef[j].max(0.0);
        let value = v.sqrt();
        // sigma of sqrt(c): sigma_c / (2 sqrt c)
        let sigma = if value > 0.0 { var_c.sqrt() / (2.0 * value) } else { var_c.sqrt().sqrt() };
        let term = match c {
            Col::Q => Term::Quantization,
            Col::N => Term::White,
            Col::B => Term::BiasInstability,
            Col::K => Term::RandomWalk,
            Col::Gm(_) => Term::GaussMarkovSigma,
        };
        terms.push(TermEstimate { term, value, sigma });
    }
    if let Some(tc) = gm_tau {
        // profile-chi2 interval (delta chi2 = birge) over the grid points that kept the GM term
        let chi_min = fit.chi2;
        let inside: Vec<f64> = profile.iter().filter(|(_, c, g)| *g && *c <= chi_min + birge).map(|(t, _, _)| *t).collect();
        let lo = inside.iter().copied().fold(tc, f64::min);
        let hi = inside.iter().copied().fold(tc, f64::max);
        // at least the grid spacing
        let step = (tau_hi / (tau_lo / 4.0)).powf(1.0 / 79.0);
        let sigma = ((hi - lo) / 2.0).max(tc * (step - 1.0));
        terms.push(TermEstimate { term: Term::GaussMarkovTau, value: tc, sigma });
    }
    Ok(NoiseFit { terms, chi2: fit.chi2, dof, n_points: taus.len(), tau_min_s: tau_lo, tau_max_s: tau_hi })
}
