//! Door closing and occupants moving (the thesis's conclusion 10): transients of the stopped body's
//! specific force, low-passed at `cabin.low_pass_hz` (the engine's 20-30 Hz vibration removed), about
//! its resting value (low-passed over `cabin.baseline_tau_s`), and the lasting change of the body's
//! attitude they leave.
//!
//! A transient starts when the residual magnitude reaches `threshold_mps2` and ends after `quiet_s`
//! under half of it. Then the detector waits `lean_window_s` and compares the mean low-passed specific
//! force over that window with the mean over the `lean_window_s` that ended `lean_lookback_s` before
//! the transient started (quiet blocks only, [`super::lean::LeanHistory`]). A person's weight on the
//! suspension rolls the still body and leaves that change (gravity carried into x and y); a slammed
//! door jolts the body and leaves it where it was. So: a transient longer than `door_max_duration_s`
//! (start to the last loud sample), or one whose attitude step reaches `lean_step_mps2`, is occupants
//! moving (getting in or out, shifting); a shorter one without that step is a door closed. A transient
//! without a quiet window before it (the history starts at the stop) is judged by its length alone and
//! counted (`EventStats::cabin_without_lean`). Peak: the largest residual. Only while stopped, from
//! `settle_s` after the stop (the end of the last braking and the body's pitch back on its suspension
//! are not occupants); on the move the resting value follows the signal and the history is dropped.
//!
//! With `step_rule`, a lasting attitude step found from the level change alone ([`super::lean_step`])
//! is occupants moving too (peak: the step), unless an occupants-moving transient lies in its windows
//! (then it is that record's lean, reported already; a transient not yet judged there is waited for);
//! counted in `EventStats::cabin_lean_steps`.

use super::config::CabinConfig;
use super::lean::{LeanHistory, diff, norm};
use super::lean_step;
use super::outbox::Outbox;
use super::{Event, EventKind, EventStats, lp_gain, step_s, tau_of_hz};

/// How the detector judged its latest transient: the features of the rule (diagnostics for the
/// evaluation, docs/events.md; nothing here is sent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CabinDecision {
    /// First sample at the threshold, ns.
    pub start_ns: i64,
    /// Last sample at half the threshold or more, ns.
    pub last_loud_ns: i64,
    /// Largest residual, m/s^2.
    pub peak_mps2: f64,
    /// Magnitude of the change of the mean low-passed specific force from the window before to the
    /// window after, m/s^2 (None: no quiet window before, or none after).
    pub step_mps2: Option<f64>,
    /// The window after, s (shorter than `lean_window_s` when a new transient cut it short).
    pub after_s: f64,
    /// What was reported.
    pub kind: EventKind,
}

#[derive(Debug, Clone, Copy)]
struct Transient {
    start_ns: i64,
    last_loud_ns: i64,
    peak: f64,
    /// Mean low-passed specific force before the transient (None: no quiet history).
    before: Option<[f64; 3]>,
}

/// A finished transient waiting for the window after it.
#[derive(Debug, Clone, Copy)]
struct Pending {
    tr: Transient,
    until_ns: i64,
    /// First and last sample time of the window after.
    from_ns: i64,
    to_ns: i64,
    sum: [f64; 3],
    n: u32,
}

#[derive(Debug, Clone)]
pub(super) struct Cabin {
    cfg: CabinConfig,
    last_ns: Option<i64>,
    lp: Option<[f64; 3]>,
    rest: [f64; 3],
    tr: Option<Transient>,
    pending: Option<Pending>,
    history: LeanHistory,
    /// Start of the current stop (the first `settle_s` of it only re-seed the resting value).
    stopped_since: Option<i64>,
    without_lean: u64,
    /// Transients judged, and the latest decision.
    decisions: u64,
    last: Option<CabinDecision>,
    /// The residual magnitude of the latest sample, while the detector judges (stopped and settled).
    residual: Option<f64>,
    /// The step rule's window before starts at or after this, ns (the end of the last step's windows).
    step_after_ns: i64,
    /// The latest occupants-moving record of a transient: start and end, ns.
    last_moving: Option<(i64, i64)>,
    /// Occupants moving reported by the step rule alone.
    lean_steps: u64,
}

impl Cabin {
    pub(super) fn new(cfg: CabinConfig) -> Self {
        Self {
            cfg,
            last_ns: None,
            lp: None,
            rest: [0.0; 3],
            tr: None,
            pending: None,
            history: LeanHistory::new(),
            stopped_since: None,
            without_lean: 0,
            decisions: 0,
            last: None,
            residual: None,
            step_after_ns: i64::MIN,
            last_moving: None,
            lean_steps: 0,
        }
    }

    /// Transients judged so far, and the latest decision.
    pub(super) fn last_decision(&self) -> (u64, Option<CabinDecision>) {
        (self.decisions, self.last)
    }

    /// The residual magnitude of the latest sample, m/s^2; None while not judging (moving, settling).
    pub(super) fn residual(&self) -> Option<f64> {
        self.residual
    }

    pub(super) fn count_into(&self, s: &mut EventStats) {
        s.cabin_without_lean = self.without_lean;
        s.cabin_lean_steps = self.lean_steps;
    }

    pub(super) fn on_imu(&mut self, t_ns: i64, f: &[f64; 3], stopped: bool, out: &mut Outbox) {
        let dt = step_s(&mut self.last_ns, t_ns);
        let Some(lp) = self.lp.as_mut() else {
            self.lp = Some(*f);
            self.rest = *f;
            return;
        };
        let g = lp_gain(dt, tau_of_hz(self.cfg.low_pass_hz));
        let b = lp_gain(dt, self.cfg.baseline_tau_s);
        let mut sq = 0.0;
        for k in 0..3 {
            lp[k] += g * (f[k] - lp[k]);
            sq += (lp[k] - self.rest[k]).powi(2);
            self.rest[k] += b * (lp[k] - self.rest[k]);
        }
        let lp = *lp;
        if !stopped {
            self.stopped_since = None;
            self.history.clear();
        }
        let since = stopped.then(|| *self.stopped_since.get_or_insert(t_ns));
        // on the move, and while the body settles after a stop (the last braking ends, the body pitches
        // back on its suspension), the resting value follows the signal and nothing is reported
        if since.is_none_or(|s| crate::time::ns_to_s(t_ns - s) < self.cfg.settle_s) {
            self.residual = None;
            self.rest = lp;
            self.tr = None;
            if let Some(p) = self.pending.take() {
                self.decide(&p, out);
            }
            if stopped {
                self.history.push(t_ns, &lp, false);
            }
            return;
        }
        let m = sq.sqrt();
        self.residual = Some(m);
        self.transient(t_ns, m, &lp, out);
        let loud = self.tr.is_some() || m >= 0.5 * self.cfg.threshold_mps2;
        let opened = self.history.push(t_ns, &lp, loud);
        if opened && self.cfg.step_rule {
            let judged_from = since.map_or(t_ns, |s| s + crate::time::s_to_ns(self.cfg.settle_s));
            self.lean_step(t_ns, judged_from, out);
        }
    }

    /// The step rule at a completed block (a step whose windows hold the start of a transient not yet
    /// judged waits for that judgement).
    fn lean_step(&mut self, t_ns: i64, judged_from_ns: i64, out: &mut Outbox) {
        let earliest = judged_from_ns.max(self.step_after_ns);
        let Some(st) = lean_step::find(&self.history, &self.cfg, t_ns, earliest) else {
            return;
        };
        let (from, to) = st.span_ns;
        let open = self.tr.map(|t| t.start_ns).or(self.pending.map(|p| p.tr.start_ns));
        if open.is_some_and(|s| s <= to) {
            return;
        }
        self.step_after_ns = to;
        if self.last_moving.is_some_and(|(s, e)| s <= to && from <= e) {
            // the lean of an occupants-moving transient, reported already
            return;
        }
        self.lean_steps += 1;
        out.push(Event {
            kind: EventKind::OccupantsMoving,
            start_ns: st.start_ns,
            end_ns: Some(st.end_ns),
            peak_mps2: Some(st.step_mps2),
            direction_rad: None,
            speed_at_start_mps: 0.0,
        });
    }

    /// Starts, extends and ends transients; fills and closes the window after one.
    fn transient(&mut self, t_ns: i64, m: f64, lp: &[f64; 3], out: &mut Outbox) {
        let c = self.cfg;
        if let Some(mut p) = self.pending.take() {
            if m >= c.threshold_mps2 || t_ns > p.until_ns {
                // the window is over, or a new transient cuts it short: judge on what it holds
                self.decide(&p, out);
            } else {
                p.n += 1;
                p.to_ns = t_ns;
                for (s, x) in p.sum.iter_mut().zip(lp) {
                    *s += x;
                }
                self.pending = Some(p);
                return;
            }
        }
        match &mut self.tr {
            None if m >= c.threshold_mps2 => {
                let back = crate::time::s_to_ns(c.lean_lookback_s);
                let win = crate::time::s_to_ns(c.lean_window_s);
                self.tr = Some(Transient {
                    start_ns: t_ns,
                    last_loud_ns: t_ns,
                    peak: m,
                    before: self.history.quiet_mean(t_ns - back - win, t_ns - back),
                });
            }
            None => {}
            Some(tr) => {
                tr.peak = tr.peak.max(m);
                if m >= 0.5 * c.threshold_mps2 {
                    tr.last_loud_ns = t_ns;
                } else if crate::time::ns_to_s(t_ns - tr.last_loud_ns) >= c.quiet_s {
                    self.pending = Some(Pending {
                        tr: *tr,
                        until_ns: t_ns + crate::time::s_to_ns(c.lean_window_s),
                        from_ns: t_ns,
                        to_ns: t_ns,
                        sum: [0.0; 3],
                        n: 0,
                    });
                    self.tr = None;
                }
            }
        }
    }

    /// Door closed or occupants moving, from the transient's length and the attitude step it left.
    fn decide(&mut self, p: &Pending, out: &mut Outbox) {
        let c = self.cfg;
        let d = p.tr;
        let long = crate::time::ns_to_s(d.last_loud_ns - d.start_ns) > c.door_max_duration_s;
        let after = (p.n > 0).then(|| p.sum.map(|s| s / f64::from(p.n)));
        let step = match (d.before, after) {
            (Some(b), Some(a)) => Some(norm(&diff(&a, &b))),
            _ => None,
        };
        if step.is_none() {
            self.without_lean += 1;
        }
        let lean = step.is_some_and(|s| s >= c.lean_step_mps2);
        let kind = if long || lean {
            self.last_moving = Some((d.start_ns, d.last_loud_ns));
            EventKind::OccupantsMoving
        } else {
            EventKind::DoorClosed
        };
        self.decisions += 1;
        self.last = Some(CabinDecision {
            start_ns: d.start_ns,
            last_loud_ns: d.last_loud_ns,
            peak_mps2: d.peak,
            step_mps2: step,
            after_s: crate::time::ns_to_s(p.to_ns - p.from_ns),
            kind,
        });
        out.push(Event {
            kind,
            start_ns: d.start_ns,
            end_ns: Some(d.last_loud_ns),
            peak_mps2: Some(d.peak),
            direction_rad: None,
            speed_at_start_mps: 0.0,
        });
    }
}
