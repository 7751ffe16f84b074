//! The benchmark's metrics (docs/contracts/outage-benchmark.md), horizontal, in the local level frame at
//! the drive's first truth fix.
//!
//! Per window `[start, end]`, over the truth epochs `t` with `start <= t <= end`:
//! - speed RMSE: `sqrt(mean((|v_est,h| - |v_true,h|)^2))`, vector RMSE: `sqrt(mean(|v_est,h - v_true,h|^2))`,
//!   max |dV| = `max |v_est,h - v_true,h|` (all in km/h);
//! - end error: `|p_est,h - p_true,h|` at the last truth epoch of the window (m), and as % of the
//!   horizontal distance the truth travelled in the window (sum over consecutive truth epochs);
//! - heading RMSE (deg) over the epochs with truth speed > 2 m/s; the truth heading is the truth's
//!   `heading_deg` or else the course of its velocity; the estimate's is its heading or else its course;
//!   differences wrapped to [-180, 180).
//!
//! - integrity (issue #19 item 6, [`super::consistency`]): share of the window's epochs whose horizontal
//!   position / velocity error is inside the estimate's own 95 % bound, and the median horizontal 1-sigma.
//!
//! Epochs where the estimator gives no estimate are skipped; a metric with no epoch is `None` (JSON null).
//!
//! Whole drive without outage: horizontal position RMSE; distance travelled by the estimate and by the
//! truth over the epochs that have an estimate, and the signed error `100 (d_est - d_true) / d_true` %.
//! The estimate's distance is its own integrated distance when it reports one (the thesis's distance
//! estimate, Eq. 5.3), else the horizontal path length of its positions at the truth epochs (which counts
//! the GNSS noise in the position jumps).

use nalgebra::Vector3;

use super::consistency::Consistency;
use super::{NavEstimate, Outage};
use crate::drive::TruthSample;
use crate::geo::{self, Lla, LocalLevel};

const KMH: f64 = 3.6;

/// The truth resolved once in the local level frame.
#[derive(Debug, Clone)]
pub struct TruthCtx {
    pub ll: LocalLevel,
    pub t_ns: Vec<i64>,
    /// Horizontal position (north, east) in m.
    pub pos_h: Vec<[f64; 2]>,
    /// Horizontal velocity (north, east) in m/s in the reference axes.
    pub vel_h: Vec<[f64; 2]>,
    /// Truth heading (deg), where defined.
    pub heading_deg: Vec<Option<f64>>,
}

fn lla(t: &TruthSample) -> Lla {
    Lla::from_deg(t.lat_deg, t.lon_deg, t.alt_m)
}

impl TruthCtx {
    /// Resolves the truth; a truth without velocity gets it by central differences of its positions.
    pub fn new(truth: &[TruthSample]) -> Self {
        let ll = LocalLevel::new(&truth.first().map_or(Lla::from_deg(0.0, 0.0, 0.0), lla));
        let ned: Vec<Vector3<f64>> = truth.iter().map(|t| ll.ned(&lla(t))).collect();
        let n = truth.len();
        let mut vel_h = Vec::with_capacity(n);
        for (i, t) in truth.iter().enumerate() {
            let v = match t.vel_ned_mps {
                Some(v) => ll.vel(&lla(t), &Vector3::from(v)),
                None => {
                    let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                    let dt = ecu::time::ns_to_s(truth[b].t_ns - truth[a].t_ns);
                    if dt > 0.0 { (ned[b] - ned[a]) / dt } else { Vector3::zeros() }
                }
            };
            vel_h.push([v.x, v.y]);
        }
        let heading_deg = truth
            .iter()
            .zip(&vel_h)
            .map(|(t, v)| {
                t.heading_deg.or_else(|| (v[0].hypot(v[1]) > 0.5).then(|| v[1].atan2(v[0]).to_degrees()))
            })
            .collect();
        Self { ll, t_ns: truth.iter().map(|t| t.t_ns).collect(), pos_h: ned.iter().map(|p| [p.x, p.y]).collect(), vel_h, heading_deg }
    }

    fn est_h(&self, e: &NavEstimate) -> ([f64; 2], [f64; 2]) {
        let p = self.ll.ned(&e.pos);
        let v = self.ll.vel(&e.pos, &e.vel_ned_mps);
        ([p.x, p.y], [v.x, v.y])
    }
}

/// Metrics of one window (None = not defined).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WindowMetrics {
    pub vel_rmse_speed_kmh: Option<f64>,
    pub vel_rmse_vector_kmh: Option<f64>,
    pub max_dv_kmh: Option<f64>,
    pub end_error_m: Option<f64>,
    pub end_error_pct: Option<f64>,
    pub heading_rmse_deg: Option<f64>,
    /// Horizontal distance the truth travelled in the window (m).
    pub distance_true_m: f64,
    pub integrity: Integrity,
}

/// Integrity of the reported sigmas over a set of epochs ([`super::consistency`]; None where the
/// estimator reports no sigma).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Integrity {
    /// Share of the epochs whose horizontal position error is inside the 95 % bound.
    pub pos_in_95: Option<f64>,
    /// The same for the horizontal velocity error.
    pub vel_in_95: Option<f64>,
    /// Median horizontal position 1-sigma, m.
    pub pos_sigma_m: Option<f64>,
    /// Median horizontal velocity 1-sigma, m/s.
    pub vel_sigma_mps: Option<f64>,
}

/// Position and velocity [`Consistency`] accumulated over epochs.
#[derive(Debug, Clone, Default)]
struct IntegrityAcc {
    pos: Consistency,
    vel: Consistency,
}

impl IntegrityAcc {
    /// Adds one epoch: the estimate's horizontal position and velocity against the truth's.
    fn add(&mut self, e: &NavEstimate, p_err: [f64; 2], v_err: [f64; 2]) {
        if let Some(s) = e.pos_sigma_ned_m {
            self.pos.add(p_err, [s.x, s.y]);
        }
        if let Some(s) = e.vel_sigma_ned_mps {
            self.vel.add(v_err, [s.x, s.y]);
        }
    }

    fn result(&self) -> Integrity {
        Integrity {
            pos_in_95: self.pos.share_in_95(),
            vel_in_95: self.vel.share_in_95(),
            pos_sigma_m: self.pos.median_sigma(),
            vel_sigma_mps: self.vel.median_sigma(),
        }
    }
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Whole-drive metrics without outage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveMetrics {
    pub pos_rmse_m: Option<f64>,
    pub distance_m: Option<f64>,
    pub distance_true_m: Option<f64>,
    pub distance_error_pct: Option<f64>,
    pub integrity: Integrity,
}

fn norm2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn hyp(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

/// The estimate's heading (deg): its own, or its course when it moves.
pub fn est_heading_deg(e: &NavEstimate) -> Option<f64> {
    e.heading_deg.or_else(|| {
        let (n, ea) = (e.vel_ned_mps.x, e.vel_ned_mps.y);
        (n.hypot(ea) > 0.5).then(|| ea.atan2(n).to_degrees())
    })
}

fn rms(sum_sq: f64, n: usize) -> Option<f64> {
    (n > 0).then(|| (sum_sq / n as f64).sqrt())
}

/// Metrics of one window from the track (estimates at the truth epochs, from the first one on).
pub fn window_metrics(ctx: &TruthCtx, track: &[Option<NavEstimate>], o: &Outage) -> WindowMetrics {
    let (mut s_speed, mut s_vec, mut n_v) = (0.0, 0.0, 0usize);
    let mut max_dv: Option<f64> = None;
    let (mut s_head, mut n_head) = (0.0, 0usize);
    let mut dist = 0.0;
    let mut prev: Option<usize> = None;
    let mut end: Option<(usize, Option<f64>)> = None;
    let mut integ = IntegrityAcc::default();
    for (i, &t) in ctx.t_ns.iter().enumerate() {
        if t < o.start_ns || t > o.end_ns {
            continue;
        }
        if let Some(p) = prev {
            dist += norm2(ctx.pos_h[i], ctx.pos_h[p]);
        }
        prev = Some(i);
        let est = track.get(i).copied().flatten();
        end = Some((i, None));
        let Some(e) = est else { continue };
        let (p_e, v_e) = ctx.est_h(&e);
        let v_t = ctx.vel_h[i];
        let dv = norm2(v_e, v_t);
        s_speed += (hyp(v_e) - hyp(v_t)).powi(2);
        s_vec += dv * dv;
        n_v += 1;
        max_dv = Some(max_dv.map_or(dv, |m| m.max(dv)));
        end = Some((i, Some(norm2(p_e, ctx.pos_h[i]))));
        integ.add(&e, sub(p_e, ctx.pos_h[i]), sub(v_e, v_t));
        if hyp(v_t) > 2.0
            && let (Some(ht), Some(he)) = (ctx.heading_deg[i], est_heading_deg(&e))
        {
            s_head += geo::wrap_deg_180(he - ht).powi(2);
            n_head += 1;
        }
    }
    let end_error_m = end.and_then(|(_, e)| e);
    WindowMetrics {
        vel_rmse_speed_kmh: rms(s_speed, n_v).map(|x| x * KMH),
        vel_rmse_vector_kmh: rms(s_vec, n_v).map(|x| x * KMH),
        max_dv_kmh: max_dv.map(|x| x * KMH),
        end_error_m,
        end_error_pct: end_error_m.and_then(|e| (dist > 0.0).then(|| 100.0 * e / dist)),
        heading_rmse_deg: rms(s_head, n_head),
        distance_true_m: dist,
        integrity: integ.result(),
    }
}

/// Whole-drive metrics of a no-outage track.
pub fn drive_metrics(ctx: &TruthCtx, track: &[Option<NavEstimate>]) -> DriveMetrics {
    let (mut s2, mut n) = (0.0, 0usize);
    let (mut d_est, mut d_true) = (0.0, 0.0);
    let mut prev: Option<([f64; 2], usize)> = None;
    let mut own: Option<(f64, f64)> = None;
    let mut integ = IntegrityAcc::default();
    for (i, e) in track.iter().enumerate() {
        let Some(e) = e else { continue };
        let (p, v) = ctx.est_h(e);
        s2 += norm2(p, ctx.pos_h[i]).powi(2);
        integ.add(e, sub(p, ctx.pos_h[i]), sub(v, ctx.vel_h[i]));
        n += 1;
        if let Some((pp, pi)) = prev {
            d_est += norm2(p, pp);
            d_true += norm2(ctx.pos_h[i], ctx.pos_h[pi]);
        }
        prev = Some((p, i));
        if let Some(dm) = e.distance_m {
            own = Some((own.map_or(dm, |o| o.0), dm));
        }
    }
    if let Some((first, last)) = own {
        d_est = last - first;
    }
    DriveMetrics {
        pos_rmse_m: rms(s2, n),
        distance_m: (n > 0).then_some(d_est),
        distance_true_m: (n > 0).then_some(d_true),
        distance_error_pct: (d_true > 0.0).then(|| 100.0 * (d_est - d_true) / d_true),
        integrity: integ.result(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 Hz truth due north at 10 m/s from (45 N, 10 E), t = 0..=100 s.
    fn truth() -> Vec<TruthSample> {
        let o = Lla::from_deg(45.0, 10.0, 100.0);
        (0..=100i64)
            .map(|k| {
                let p = geo::displace(&o, &Vector3::new(10.0 * k as f64, 0.0, 0.0));
                TruthSample {
                    t_ns: k * 1_000_000_000,
                    lat_deg: p.lat_rad.to_degrees(),
                    lon_deg: p.lon_rad.to_degrees(),
                    alt_m: p.alt_m,
                    vel_ned_mps: Some([10.0, 0.0, 0.0]),
                    roll_deg: None,
                    pitch_deg: None,
                    heading_deg: Some(0.0),
                }
            })
            .collect()
    }

    /// Estimates at the truth epochs with a position error of 2.0 m north (NEES 4: inside) at even
    /// seconds and 2.5 m (NEES 6.25: outside) at odd ones, sigma 1 m per axis; velocity error 0.3 m/s
    /// east with sigma 0.1 m/s (NEES 9: outside) before 15 s, none after, sigma (0.3, 0.4) m/s.
    fn track(truth: &[TruthSample], sigmas: bool) -> Vec<Option<NavEstimate>> {
        truth
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let dn = if k % 2 == 0 { 2.0 } else { 2.5 };
                let pos = geo::displace(&Lla::from_deg(t.lat_deg, t.lon_deg, t.alt_m), &Vector3::new(dn, 0.0, 0.0));
                let (ve, sv) = if k < 15 { (0.3, Vector3::new(0.1, 0.1, 0.1)) } else { (0.0, Vector3::new(0.3, 0.4, 0.1)) };
                Some(NavEstimate {
                    t_ns: t.t_ns,
                    pos,
                    vel_ned_mps: Vector3::new(10.0, ve, 0.0),
                    heading_deg: Some(0.0),
                    pos_sigma_ned_m: sigmas.then(|| Vector3::new(1.0, 1.0, 1.0)),
                    vel_sigma_ned_mps: sigmas.then_some(sv),
                    heading_sigma_deg: None,
                    distance_m: None,
                })
            })
            .collect()
    }

    fn close(a: Option<f64>, b: f64) {
        let a = a.unwrap_or(f64::NAN);
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }

    #[test]
    fn integrity_counts_every_epoch_of_the_window_both_ends_included() {
        let tr = truth();
        let ctx = TruthCtx::new(&tr);
        let s = 1_000_000_000;
        // [10, 20] s: 11 epochs, 6 of them even (inside); an exclusive end or start would give 5/10
        let m = window_metrics(&ctx, &track(&tr, true), &Outage { length_s: 10, start_ns: 10 * s, end_ns: 20 * s });
        close(m.integrity.pos_in_95, 6.0 / 11.0);
        close(m.integrity.pos_sigma_m, 2f64.sqrt());
        // velocity: 10..=14 outside (5 epochs), 15..=20 inside (6)
        close(m.integrity.vel_in_95, 6.0 / 11.0);
        // horizontal sigmas: 5 x 0.1414, 6 x 0.5: the median is the 6th smallest value, 0.5
        close(m.integrity.vel_sigma_mps, 0.5);
        // whole drive: 51 of 101 epochs even; velocity inside from 15 s on (86 of 101)
        let d = drive_metrics(&ctx, &track(&tr, true));
        close(d.integrity.pos_in_95, 51.0 / 101.0);
        close(d.integrity.vel_in_95, 86.0 / 101.0);
        // an estimator without sigmas has no share at all
        let m = window_metrics(&ctx, &track(&tr, false), &Outage { length_s: 10, start_ns: 10 * s, end_ns: 20 * s });
        assert_eq!(m.integrity, Integrity::default());
    }
}
