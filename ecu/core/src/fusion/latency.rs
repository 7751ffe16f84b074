//! Online estimate of the GNSS latency (time of validity before the time stamp) from the wheel speeds
//! (issue #19 item 3): what `docs/fusion/configs/comma2k19-rav4-seg40.toml` set by hand from an offline
//! cross-correlation, learned while driving.
//!
//! Model: the receiver's ground speed stamped at `t` is the vehicle's speed at `t - L`, and the wheels
//! measure it (at arrival) up to a scale: `g(t) = s |w(t - L)| + e`. For each candidate lag
//! `L_i = i LAG_STEP_S` on the configuration's range 0..1 s the least-squares scale leaves the residual
//! `J_i = sum g^2 - (sum g w_i)^2 / sum w_i^2`, so only three sums per lag are kept (fixed arrays, no
//! history of epochs); the estimate is the minimum over the lags refined by a parabola through its
//! neighbours. The wheel speeds are kept in a ring buffer (`RING` entries at least `RING_MIN_DT_S`
//! apart: over 5 s of history at any CAN rate) and interpolated linearly at `t - L_i` (the newest one
//! held for up to 0.1 s: a fix arrives between two wheel samples).
//!
//! Gates (physics, not tuning): an epoch counts only while the car moves (GNSS and wheels above
//! `MIN_SPEED_MPS`, where a receiver's speed is no longer floored by its noise) with a receiver velocity,
//! and the wheel history spans the lag range. The speed carries information about the lag only through
//! its rate of change: with the GNSS speed noise `sigma_g` the lag's 1-sigma is
//! `sigma_g / sqrt(sum a^2)` (a = the wheel acceleration at the epochs), so the estimate is used once
//! that is at most `LAG_STD_MAX_S` = 0.02 s (0.6 m along track at 30 m/s, below a consumer fix's sigma)
//! and at least `MIN_EPOCHS` epochs are in. Memory: once `sum a^2` exceeds `MEMORY` times the gate the
//! sums are scaled down, so the estimate follows a receiver change.
//! A configured non-zero `gnss.latency_s` is a measured fact and wins; without wheels nothing is learned.
//!
//! Uncompensated latency (issue #19 item 6): a fix valid `L` before its stamp, compared with the state
//! moved back by the latency in use `L_u`, is off by `v (L - L_u)` in position and `a (L - L_u)` in
//! velocity (v, a = the NED velocity and acceleration). With `L` uncertain (mean `m`, variance `s^2`) the
//! GNSS update adds `E[(L - L_u)^2] v v^T = ((m - L_u)^2 + s^2) v v^T` to the position R (along track
//! only) and the same times `a a^T` to the velocity R. `m, s` are the prior `gnss.latency_prior_max_s`
//! (uniform on 0..max: `m = max / 2`, `s^2 = max^2 / 12`), combined by inverse variance with the online
//! estimate (whatever its 1-sigma; once it is applied, `L_u` is it and what remains is about its
//! sigma). A configured latency is taken as measured: nothing is added.
//!
//! Restore (navd's state file, [`crate::calibration::LearnedGnssLatency`], saved only once an online
//! estimate was applied): with `gnss.restore_latency` (off by default: measured, it made the position
//! less consistent, see its doc) and when a learned latency may be used (learning on, wheels, no
//! configured latency: a configured non-zero `gnss.latency_s` wins), the restored latency is the one in use from the
//! first sample, and in the uncompensated-latency term the restored (mean, 1-sigma) takes the place of
//! the uniform prior (still combined with the online estimate by inverse variance) until the online
//! learner's own estimate is applied; from then on the term is as without a restore. The learner's sums
//! start empty (a restore holds no sums): it learns this drive's latency as on a cold start. A save before
//! the online estimate is applied passes the restored latency through; on a re-learn
//! (`relearn_calibration`) the restored latency is dropped: the one in use goes back to the configured
//! one (or this drive's own applied estimate) and the term back to the prior.
//!
//! Latency state (`gnss.latency_state`, off by default; docs/fusion.md "Attempt 3" under "Integrity of the
//! reported sigmas"): instead of the term above and the switched compensation, the position's and the
//! velocity's latency are error states ([`super::state::GLAT`], `GLAT + 1`; a receiver's velocity may be
//! valid at another time than its position, RTKLIB's backward difference is 0.125 s earlier at 4 Hz),
//! prior the uniform `0..gnss.latency_prior_max_s` (nominal `max / 2`, variance `max^2 / 12`), random
//! walk `state::GLAT_RW`, kept within 0..1 s after every update. The GNSS update compares the fix
//! with the state moved back by the nominal latencies and sees their errors through `H = -v` (position)
//! and `H = -a` (velocity). The learner above still runs (its estimate is reported) but is not applied,
//! and the states are not persisted. A configured non-zero `gnss.latency_s` is no state.

/// Lag step of the search, s.
pub const LAG_STEP_S: f64 = 0.02;
/// Lags 0, 0.02, .., 1.0 s (the range of `gnss.latency_s`).
pub const LAGS: usize = 51;
/// Wheel-speed history entries.
pub const RING: usize = 512;
/// Smallest spacing of stored wheel speeds, s (512 x 0.01 s = 5.1 s of history).
pub const RING_MIN_DT_S: f64 = 0.01;
/// Both speeds above this for an epoch to count, m/s.
pub const MIN_SPEED_MPS: f64 = 2.0;
/// Largest 1-sigma of the lag at which the estimate is used, s.
pub const LAG_STD_MAX_S: f64 = 0.02;
/// Fewest epochs before the estimate is used.
pub const MIN_EPOCHS: u32 = 30;
/// Forgetting: the sums keep at most this many times the acceleration content of the gate.
pub const MEMORY: f64 = 20.0;
/// Longest hold of the newest wheel speed past its time, s.
const HOLD_S: f64 = 0.1;
/// Interval of the wheel acceleration taken at an epoch, s.
const ACCEL_DT_S: f64 = 0.5;

/// The latency estimate ([`super::FusionEkf::learned_gnss_latency`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnedLatency {
    /// GNSS time of validity before its stamp, s.
    pub latency_s: f64,
    /// Its 1-sigma, `sigma_g / sqrt(sum a^2)`, s.
    pub std_s: f64,
    /// Least-squares scale GNSS / wheels at that lag (the odometer scale error shows as 1/(1+k)).
    pub scale: f64,
    /// Epochs behind it (after forgetting).
    pub epochs: f64,
    /// Whether the filter uses it (gates passed, learning on, no configured latency).
    pub applied: bool,
}

/// The cross-correlation state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatencyLearner {
    ring: [(i64, f64); RING],
    head: usize,
    len: usize,
    s_gw: [f64; LAGS],
    s_ww: [f64; LAGS],
    s_gg: f64,
    s_aa: f64,
    epochs: f64,
}

impl Default for LatencyLearner {
    fn default() -> Self {
        Self { ring: [(0, 0.0); RING], head: 0, len: 0, s_gw: [0.0; LAGS], s_ww: [0.0; LAGS], s_gg: 0.0, s_aa: 0.0, epochs: 0.0 }
    }
}

impl LatencyLearner {
    /// One wheel or vehicle speed (its magnitude is used) at its arrival time.
    pub fn on_speed(&mut self, t_ns: i64, speed_mps: f64) {
        if self.len > 0 {
            let last = self.ring[(self.head + RING - 1) % RING].0;
            if t_ns <= last || crate::time::ns_to_s(t_ns - last) < RING_MIN_DT_S {
                return;
            }
        }
        self.ring[self.head] = (t_ns, speed_mps.abs());
        self.head = (self.head + 1) % RING;
        self.len = (self.len + 1).min(RING);
    }

    /// The `k`-th stored wheel speed, oldest first.
    fn entry(&self, k: usize) -> (i64, f64) {
        self.ring[(self.head + RING - self.len + k) % RING]
    }

    /// The wheel speed at `t_ns` by linear interpolation in the history (None outside it). `cursor` makes
    /// a run of queries going back in time one walk down the ring instead of a search each: it holds the
    /// interval the previous query found (None before the first), and no query may be later than the one
    /// before it. The interval found is the one a binary search finds (the last entry at or before `t_ns`
    /// and the next: the times are strictly increasing), so the speed is the same to the bit.
    fn at_going_back(&self, t_ns: i64, cursor: &mut Option<usize>) -> Option<f64> {
        if self.len < 2 || t_ns < self.entry(0).0 {
            return None;
        }
        // a GNSS epoch arrives between two wheel samples: the newest speed is held for up to
        // `HOLD_S` (a 0.02 s lag step is below that only at CAN rates under 10 Hz)
        let newest = self.entry(self.len - 1);
        if t_ns >= newest.0 {
            return (crate::time::ns_to_s(t_ns - newest.0) <= HOLD_S).then_some(newest.1);
        }
        // the last entry at or before t: entry(lo + 1) is after every earlier (later in time) query, so
        // after t; entry(0) is at or before t, which ends the walk
        let mut lo = cursor.unwrap_or(self.len - 2);
        while self.entry(lo).0 > t_ns {
            lo -= 1;
        }
        *cursor = Some(lo);
        let ((t0, v0), (t1, v1)) = (self.entry(lo), self.entry(lo + 1));
        let u = if t1 > t0 { (t_ns - t0) as f64 / (t1 - t0) as f64 } else { 0.0 };
        Some(v0 + (v1 - v0) * u.clamp(0.0, 1.0))
    }

    /// One GNSS epoch stamped `t_ns` with its horizontal ground speed; `sigma_g` its 1-sigma (m/s) for
    /// the gate. Returns true when the epoch was used.
    pub fn on_gnss(&mut self, t_ns: i64, gnss_speed_mps: f64, sigma_g: f64) -> bool {
        if gnss_speed_mps < MIN_SPEED_MPS {
            return false;
        }
        let step_ns = crate::time::s_to_ns(LAG_STEP_S);
        // the lags go back in time, and the acceleration's older speed (0.5 s back) is within them: one walk
        let mut w = [0.0; LAGS];
        let mut cursor = None;
        for (i, wi) in w.iter_mut().enumerate() {
            match self.at_going_back(t_ns - i as i64 * step_ns, &mut cursor) {
                Some(v) if v >= MIN_SPEED_MPS => *wi = v,
                _ => return false,
            }
        }
        let Some(w_back) = self.at_going_back(t_ns - crate::time::s_to_ns_trunc(ACCEL_DT_S), &mut None) else { return false };
        let a = (w[0] - w_back) / ACCEL_DT_S;
        for i in 0..LAGS {
            self.s_gw[i] += gnss_speed_mps * w[i];
            self.s_ww[i] += w[i] * w[i];
        }
        self.s_gg += gnss_speed_mps * gnss_speed_mps;
        self.s_aa += a * a;
        self.epochs += 1.0;
        let keep = MEMORY * (sigma_g / LAG_STD_MAX_S).powi(2);
        if self.s_aa > keep {
            let f = keep / self.s_aa;
            self.s_gw.iter_mut().chain(self.s_ww.iter_mut()).for_each(|x| *x *= f);
            self.s_gg *= f;
            self.s_aa = keep;
            self.epochs *= f;
        }
        true
    }

    /// The estimate now (None before any epoch); `applied` is decided by the caller's `usable`.
    pub fn learned(&self, sigma_g: f64, usable: bool) -> Option<LearnedLatency> {
        if self.epochs <= 0.0 {
            return None;
        }
        let j = |i: usize| self.s_gg - self.s_gw[i] * self.s_gw[i] / self.s_ww[i].max(1e-12);
        let best = (0..LAGS).min_by(|a, b| j(*a).total_cmp(&j(*b)))?;
        // parabola through the minimum and its neighbours (not at the ends of the range)
        let frac = if best > 0 && best + 1 < LAGS {
            let (a, b, c) = (j(best - 1), j(best), j(best + 1));
            let den = a - 2.0 * b + c;
            if den > 0.0 { (0.5 * (a - c) / den).clamp(-0.5, 0.5) } else { 0.0 }
        } else {
            0.0
        };
        let latency_s = ((best as f64 + frac) * LAG_STEP_S).clamp(0.0, (LAGS - 1) as f64 * LAG_STEP_S);
        let std_s = sigma_g / self.s_aa.max(1e-12).sqrt();
        let ok = std_s <= LAG_STD_MAX_S && self.epochs >= f64::from(MIN_EPOCHS);
        Some(LearnedLatency {
            latency_s,
            std_s,
            scale: self.s_gw[best] / self.s_ww[best].max(1e-12),
            epochs: self.epochs,
            applied: usable && ok,
        })
    }
}

impl super::FusionEkf {
    /// The GNSS speed noise used by the latency gate, m/s.
    fn latency_sigma_g(&self) -> f64 {
        self.cfg.gnss.vel_std_mps
    }

    /// Whether a learned latency may be used: learning on and no configured (measured) latency.
    fn latency_usable(&self) -> bool {
        !self.learns_latency_state()
            && self.cfg.gnss.learn_latency && self.configured_latency_s == 0.0 && self.cfg.wheels.enabled
    }

    /// A GNSS epoch with a receiver velocity: feed the cross-correlation and apply the estimate.
    pub(super) fn learn_latency_gnss(&mut self, t_ns: i64, speed_mps: f64) {
        if self.still || !self.latency.on_gnss(t_ns, speed_mps, self.latency_sigma_g()) {
            return;
        }
        if let Some(l) = self.latency.learned(self.latency_sigma_g(), self.latency_usable())
            && l.applied {
                self.cfg.gnss.latency_s = l.latency_s;
            }
    }

    /// The latency of the restored calibration (None without one, after a re-learn, or when none was
    /// stored).
    fn restored_latency(&self) -> Option<crate::calibration::LearnedGnssLatency> {
        self.restored.and_then(|c| c.aiding).and_then(|a| a.gnss_latency)
    }

    /// The restored latency when it may be used (`gnss.restore_latency`, module doc "Restore").
    fn restored_latency_in_use(&self) -> Option<crate::calibration::LearnedGnssLatency> {
        self.restored_latency().filter(|_| self.cfg.gnss.restore_latency)
    }

    /// Puts the restored latency in use when a learned one may be (module doc, "Restore").
    pub(super) fn restore_latency(&mut self) {
        if let Some(l) = self.restored_latency_in_use()
            && self.latency_usable()
        {
            self.cfg.gnss.latency_s = l.latency_s;
        }
    }

    /// After a re-learn (the restored calibration dropped): the latency in use is this drive's own
    /// applied estimate, else the configured one.
    pub(super) fn cold_start_latency(&mut self) {
        self.cfg.gnss.latency_s = match self.learned_gnss_latency() {
            Some(l) if l.applied => l.latency_s,
            _ => self.configured_latency_s,
        };
    }

    /// The latency as the state file keeps it: this drive's online estimate once applied, else the
    /// restored one passed through (module doc, "Restore"), else none.
    pub(super) fn latency_to_persist(&self) -> Option<crate::calibration::LearnedGnssLatency> {
        match self.learned_gnss_latency() {
            Some(l) if l.applied => Some(crate::calibration::LearnedGnssLatency { latency_s: l.latency_s, latency_std_s: l.std_s }),
            _ => self.restored_latency(),
        }
    }

    /// Mean square of the latency the GNSS update does not compensate, `E[(L - L_used)^2]`, s^2 (see
    /// the module docs, "Uncompensated latency"). 0 for a configured (measured) latency.
    pub(super) fn uncompensated_latency_ms_s2(&self) -> f64 {
        let max = self.cfg.gnss.latency_prior_max_s;
        if self.configured_latency_s != 0.0 || max == 0.0 || self.learns_latency_state() {
            return 0.0;
        }
        // uniform prior on 0..max as a Gaussian of its mean and variance
        let (mut mean, mut var) = (0.5 * max, max * max / 12.0);
        let online = self.latency.learned(self.latency_sigma_g(), true);
        if self.latency_usable()
            && !online.is_some_and(|l| l.applied)
            && let Some(r) = self.restored_latency_in_use()
        {
            // a restored latency (module doc, "Restore") in place of the uniform prior
            (mean, var) = (r.latency_s, r.latency_std_s * r.latency_std_s);
        }
        if self.latency_usable()
            && let Some(l) = online
        {
            let (wp, wl) = (1.0 / var, 1.0 / (l.std_s * l.std_s).max(1e-12));
            mean = (wp * mean + wl * l.latency_s) / (wp + wl);
            var = 1.0 / (wp + wl);
        }
        let bias = mean - self.gnss_latency_in_use_s();
        bias * bias + var
    }

    /// The GNSS latency in use, s (the configured one, or the learned one once applied).
    pub fn gnss_latency_in_use_s(&self) -> f64 {
        if self.learns_latency_state() { self.nom.gnss_latency_s[0] } else { self.cfg.gnss.latency_s }
    }

    /// The GNSS velocity's latency in use, s.
    pub fn gnss_velocity_latency_in_use_s(&self) -> f64 {
        if self.learns_latency_state() { self.nom.gnss_latency_s[1] } else { self.cfg.gnss.latency_s }
    }

    /// Whether the latency is an error state (`gnss.latency_state`, module doc "Latency state").
    pub(super) fn learns_latency_state(&self) -> bool {
        self.cfg.gnss.learns_latency_state(self.configured_latency_s)
    }

    /// The latency state and its 1-sigma, s (None when it is not a state).
    pub fn latency_state(&self) -> Option<[(f64, f64); 2]> {
        use super::state::GLAT;
        self.learns_latency_state().then(|| {
            [0, 1].map(|k| (self.nom.gnss_latency_s[k], self.p[(GLAT + k, GLAT + k)].max(0.0).sqrt()))
        })
    }

    /// The GNSS latency learned from the wheel speeds (None before the first usable epoch).
    pub fn learned_gnss_latency(&self) -> Option<LearnedLatency> {
        self.latency.learned(self.latency_sigma_g(), self.latency_usable())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A speed profile with acceleration content: 15 m/s + 5 m/s sin(2 pi t / 20 s).
    fn v(t: f64) -> f64 {
        15.0 + 5.0 * (2.0 * core::f64::consts::PI * t / 20.0).sin()
    }

    #[test]
    fn recovers_a_known_lag_and_scale() {
        let mut l = LatencyLearner::default();
        let true_lag = 0.17;
        let mut used = 0;
        for k in 0..(50 * 200) {
            let t = k as f64 * 0.02; // 50 Hz wheels, scale 1.01
            l.on_speed(crate::time::s_to_ns_trunc(t), 1.01 * v(t));
            if k % 50 == 0 && t > 2.0 {
                // 1 Hz GNSS stamped at t, valid at t - lag
                used += usize::from(l.on_gnss(crate::time::s_to_ns_trunc(t), v(t - true_lag), 0.15));
            }
        }
        assert!(used > 150);
        let r = l.learned(0.15, true).unwrap();
        assert!(r.applied, "{r:?}");
        assert!((r.latency_s - true_lag).abs() < 0.01, "{r:?}");
        assert!((r.scale * 1.01 - 1.0).abs() < 1e-3, "{r:?}");
    }

    /// The lookup by binary search for every query (as before the walk): the last entry at or before t.
    fn at_by_search(l: &LatencyLearner, t_ns: i64) -> Option<f64> {
        if l.len < 2 || t_ns < l.entry(0).0 {
            return None;
        }
        let newest = l.entry(l.len - 1);
        if t_ns >= newest.0 {
            return (crate::time::ns_to_s(t_ns - newest.0) <= HOLD_S).then_some(newest.1);
        }
        let (mut lo, mut hi) = (0usize, l.len - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if l.entry(mid).0 <= t_ns {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let ((t0, v0), (t1, v1)) = (l.entry(lo), l.entry(hi));
        let u = if t1 > t0 { (t_ns - t0) as f64 / (t1 - t0) as f64 } else { 0.0 };
        Some(v0 + (v1 - v0) * u.clamp(0.0, 1.0))
    }

    /// The walk down the ring gives every lag's speed bit for bit as a binary search per lag does: wheel
    /// stamps with jitter and dropped samples, the ring wrapped several times, queries from past the
    /// newest (held or not) to before the oldest.
    #[test]
    fn walk_equals_binary_search_to_the_bit() {
        let mut l = LatencyLearner::default();
        let mut rng = crate::rng::Xoshiro256pp::seed(7);
        let mut t = 1_000_000_000i64;
        let mut checked = 0;
        for k in 0..3000 {
            // 50 Hz with +-3 ms of jitter, every 7th sample lost
            t += 20_000_000 + ((rng.uniform() - 0.5) * 6e6) as i64;
            if k % 7 != 3 {
                l.on_speed(t, v(t as f64 * 1e-9));
            }
            if k % 25 == 0 {
                let t_q = t + ((rng.uniform() - 0.3) * 2e8) as i64;
                let mut cursor = None;
                for i in 0..(2 * LAGS as i64) {
                    let q = t_q - i * crate::time::s_to_ns(LAG_STEP_S) - (rng.uniform() * 1e6) as i64 * i.signum();
                    let (a, b) = (l.at_going_back(q, &mut cursor), at_by_search(&l, q));
                    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "query {i} at {q} ns");
                    checked += usize::from(a.is_some());
                }
            }
        }
        assert!(checked > 5000, "{checked}");
    }

    /// The mean square of the uncompensated latency: 0 without a prior and for a configured latency; the
    /// uniform prior's `max^2 / 4 + max^2 / 12 = max^2 / 3` before any online estimate (the default prior,
    /// 0.2 s, included).
    #[test]
    fn uncompensated_latency_from_the_prior() {
        use crate::estimators::CommonConfig;
        use crate::fusion::{FusionConfig, FusionEkf};
        let ms = |prior: f64, configured: f64| {
            let mut cfg = FusionConfig::default();
            cfg.gnss.latency_prior_max_s = prior;
            cfg.gnss.latency_s = configured;
            FusionEkf::new(cfg, CommonConfig::default()).uncompensated_latency_ms_s2()
        };
        assert_eq!(ms(0.0, 0.0), 0.0);
        assert_eq!(FusionConfig::default().gnss.latency_prior_max_s, 0.2);
        assert!((ms(0.2, 0.0) - 0.04 / 3.0).abs() < 1e-15, "{}", ms(0.2, 0.0));
        assert_eq!(ms(0.2, 0.16), 0.0);
    }

    /// A restored latency is in use at once and its 1-sigma is the whole uncompensated term (no bias: the
    /// one in use is its mean); a configured latency wins over it; a re-learn goes back to the prior.
    #[test]
    fn a_restored_latency_replaces_the_prior() {
        use crate::calibration::{Calibration, LearnedAiding, LearnedGnssLatency};
        use crate::estimators::CommonConfig;
        use crate::fusion::{FusionConfig, FusionEkf};
        let c = Calibration {
            aiding: Some(LearnedAiding {
                gnss_pos_std_floor_m: 0.03,
                gnss_vel_std_floor_mps: 0.02,
                gnss_latency: Some(LearnedGnssLatency { latency_s: 0.15, latency_std_s: 0.01 }),
                ..Default::default()
            }),
            ..Default::default()
        };
        let mut off = FusionEkf::new(FusionConfig::default(), CommonConfig::default());
        assert!(off.restore_learned_calibration(&c));
        assert_eq!(off.gnss_latency_in_use_s(), 0.0, "off by default: not in use");
        assert_eq!(off.learned_calibration().aiding.unwrap().gnss_latency, c.aiding.unwrap().gnss_latency, "but kept");
        let mut on = FusionConfig::default();
        on.gnss.restore_latency = true;
        let mut f = FusionEkf::new(on, CommonConfig::default());
        assert!(f.restore_learned_calibration(&c));
        assert_eq!(f.gnss_latency_in_use_s(), 0.15);
        assert!((f.uncompensated_latency_ms_s2() - 1e-4).abs() < 1e-15, "{}", f.uncompensated_latency_ms_s2());
        assert_eq!(f.learned_calibration().aiding.unwrap().gnss_latency, c.aiding.unwrap().gnss_latency, "passed through");
        f.relearn_calibration();
        assert_eq!(f.gnss_latency_in_use_s(), 0.0);
        assert!((f.uncompensated_latency_ms_s2() - 0.04 / 3.0).abs() < 1e-15);
        let mut cfg = on;
        cfg.gnss.latency_s = 0.3;
        let mut g = FusionEkf::new(cfg, CommonConfig::default());
        assert!(g.restore_learned_calibration(&c));
        assert_eq!((g.gnss_latency_in_use_s(), g.uncompensated_latency_ms_s2()), (0.3, 0.0), "a configured latency wins");
    }

    #[test]
    fn the_latency_state_replaces_the_term_and_a_configured_latency_wins() {
        use crate::fusion::{FusionConfig, FusionEkf};
        use crate::estimators::CommonConfig;
        let make = |state: bool, prior: f64, configured: f64| {
            let mut cfg = FusionConfig::default();
            cfg.gnss.latency_state = state;
            cfg.gnss.latency_prior_max_s = prior;
            cfg.gnss.latency_s = configured;
            FusionEkf::new(cfg, CommonConfig::default())
        };
        let on = make(true, 0.2, 0.0);
        let st = on.latency_state().unwrap();
        assert_eq!((st[0].0, st[1].0), (0.1, 0.1), "nominal at the prior's mean");
        assert_eq!((on.gnss_latency_in_use_s(), on.gnss_velocity_latency_in_use_s()), (0.1, 0.1));
        assert_eq!(on.uncompensated_latency_ms_s2(), 0.0, "the covariance carries it, not R");
        assert!(on.learned_gnss_latency().is_none_or(|l| !l.applied));
        let off = make(false, 0.2, 0.0);
        assert!(off.latency_state().is_none());
        assert!(off.uncompensated_latency_ms_s2() > 0.0);
        // a configured latency is measured, and no prior means no state
        let configured = make(true, 0.2, 0.16);
        assert!(configured.latency_state().is_none());
        assert_eq!((configured.gnss_latency_in_use_s(), configured.gnss_velocity_latency_in_use_s()), (0.16, 0.16));
        assert!(make(true, 0.0, 0.0).latency_state().is_none());
    }

    #[test]
    fn constant_speed_is_not_enough() {
        let mut l = LatencyLearner::default();
        for k in 0..(50 * 100) {
            let t = k as f64 * 0.02;
            l.on_speed(crate::time::s_to_ns_trunc(t), 20.0);
            if k % 50 == 0 && t > 2.0 {
                l.on_gnss(crate::time::s_to_ns_trunc(t), 20.0, 0.15);
            }
        }
        assert!(!l.learned(0.15, true).unwrap().applied);
    }
}
