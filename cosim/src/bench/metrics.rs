//! The benchmark's metrics (shared/notes/outage-benchmark.md), horizontal, in the local level frame at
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
//! Epochs where the estimator gives no estimate are skipped; a metric with no epoch is `None` (JSON null).
//!
//! Whole drive without outage: horizontal position RMSE; distance travelled by the estimate and by the
//! truth over the epochs that have an estimate, and the signed error `100 (d_est - d_true) / d_true` %.
//! The estimate's distance is its own integrated distance when it reports one (the thesis's distance
//! estimate, Eq. 5.3), else the horizontal path length of its positions at the truth epochs (which counts
//! the GNSS noise in the position jumps).

use nalgebra::Vector3;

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
                    let dt = (truth[b].t_ns - truth[a].t_ns) as f64 * 1e-9;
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
}

/// Whole-drive metrics without outage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveMetrics {
    pub pos_rmse_m: Option<f64>,
    pub distance_m: Option<f64>,
    pub distance_true_m: Option<f64>,
    pub distance_error_pct: Option<f64>,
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
    }
}

/// Whole-drive metrics of a no-outage track.
pub fn drive_metrics(ctx: &TruthCtx, track: &[Option<NavEstimate>]) -> DriveMetrics {
    let (mut s2, mut n) = (0.0, 0usize);
    let (mut d_est, mut d_true) = (0.0, 0.0);
    let mut prev: Option<([f64; 2], usize)> = None;
    let mut own: Option<(f64, f64)> = None;
    for (i, e) in track.iter().enumerate() {
        let Some(e) = e else { continue };
        let (p, _) = ctx.est_h(e);
        s2 += norm2(p, ctx.pos_h[i]).powi(2);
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
    }
}
