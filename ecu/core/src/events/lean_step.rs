//! The attitude-step rule of the cabin detector: a lasting change of the still body's attitude found
//! from the level change itself, with no transient needed (a light person sits down too softly to
//! start one).
//!
//! Each time a block of the attitude history completes, five windows of it are looked at, oldest first:
//! B0, B (`lean_window_s` each, B starting `step_hold_s` after B0), the transition (`step_transition_s`:
//! the weight coming on), A (`lean_window_s`), and A2, the last `lean_window_s`, which starts
//! `step_hold_s` after A. With the quiet means of the windows (m/s^2, per axis), the step is
//! `S = |A - B|`. It is a lasting step when
//!
//! - `S >= max(lean_step_mps2, step_noise_factor * sigma_d)`, where `sigma_d` is the noise of a
//!   difference of two window means measured on the still car itself: the scatter of the 0.25 s block
//!   means about their window's mean, pooled over B, A and A2 and the three axes (`sigma_b`), times
//!   `sqrt(1/n_A + 1/n_B)` for windows of `n` blocks;
//! - `|A2 - A| <= step_lasting_fraction * S` and `|B - B0| <= step_lasting_fraction * S`: the levels
//!   hold after and before. A slow drift (wind, a settling suspension, a warming sensor) of rate r gives
//!   `S = r (T + W)` and `|A2 - A| = |B - B0| = r L`: with the hold L equal to the transition T, the
//!   ratio is `T / (T + W)` = 0.75 for the defaults, over the fraction; a drift that starts or stops
//!   fails on one side. B0 is skipped when it would start before the judging did (the first seconds
//!   after a stop): there a drift that stops can pass.
//!
//! Its time: the transition's first quiet block where a quarter of the step (projected on A - B) has
//! come on, to the first where three quarters have.

use super::config::CabinConfig;
use super::lean::{LeanHistory, Window, diff, norm};

/// A lasting attitude step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LeanStep {
    /// First sample of the block where a quarter of the step had come on, ns.
    pub(super) start_ns: i64,
    /// Last sample of the block where three quarters had, ns.
    pub(super) end_ns: i64,
    /// The windows' span: from the start of B to the end of A2, ns.
    pub(super) span_ns: (i64, i64),
    /// |A - B|, m/s^2.
    pub(super) step_mps2: f64,
}

/// Noise of the difference of the means of A and B per axis, m/s^2, from the block scatter of the
/// windows (0 when no window has two blocks).
fn sigma_d(b: &Window, a: &Window, a2: &Window) -> f64 {
    let ws = [b, a, a2];
    let dof: u32 = ws.iter().map(|w| 3 * w.blocks.saturating_sub(1)).sum();
    if dof == 0 {
        return 0.0;
    }
    let var_b = ws.iter().map(|w| w.sq_dev).sum::<f64>() / f64::from(dof);
    (var_b * (1.0 / f64::from(a.blocks) + 1.0 / f64::from(b.blocks))).sqrt()
}

/// The lasting step whose windows end at `now_ns` (a block just completed), if there is one; B must
/// start at or after `earliest_ns`.
pub(super) fn find(h: &LeanHistory, c: &CabinConfig, now_ns: i64, earliest_ns: i64) -> Option<LeanStep> {
    let ns = crate::time::s_to_ns;
    let (w, t, l) = (ns(c.lean_window_s), ns(c.step_transition_s), ns(c.step_hold_s));
    let a_from = now_ns - l - w;
    let gap_from = a_from - t;
    let b_from = gap_from - w;
    if b_from < earliest_ns {
        return None;
    }
    let b = h.quiet_window(b_from, gap_from)?;
    let a = h.quiet_window(a_from, a_from + w)?;
    let a2 = h.quiet_window(now_ns - w, now_ns)?;
    let b0 = (b_from - l >= earliest_ns).then(|| h.quiet_window(b_from - l, b_from - l + w)).flatten();
    let d = diff(&a.mean, &b.mean);
    let s = norm(&d);
    let level = c.lean_step_mps2.max(c.step_noise_factor * sigma_d(&b, &a, &a2));
    let moves = |x: &Window, y: &Window| norm(&diff(&x.mean, &y.mean)) > c.step_lasting_fraction * s;
    if s < level || moves(&a2, &a) || b0.is_some_and(|b0| moves(&b, &b0)) {
        return None;
    }
    let (mut start, mut end) = (None, None);
    for (first, last, m) in h.quiet_blocks(gap_from, a_from + w) {
        let p = diff(&m, &b.mean).iter().zip(&d).map(|(x, y)| x * y).sum::<f64>() / (s * s);
        if start.is_none() && p >= 0.25 {
            start = Some(first);
        }
        if p >= 0.75 {
            end = Some(last);
            break;
        }
    }
    let start_ns = start.unwrap_or(gap_from);
    Some(LeanStep {
        start_ns,
        end_ns: end.unwrap_or(a_from).max(start_ns),
        span_ns: (b_from, now_ns),
        step_mps2: s,
    })
}
