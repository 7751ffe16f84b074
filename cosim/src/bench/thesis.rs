//! The thesis's GNSS-outage tables (Section 6.2, Tables 6.2 and 6.3) on the simulated thesis profile.
//!
//! Scenario: `Profile::thesis()` (still 0-82 s, high dynamics 82-115 s, near-constant speed 115-137 s,
//! high dynamics 137-175 s, still 175-198 s), simulated with `SimConfig::default()` (MotionNode Allan
//! terms) for several seeds. For each window of Tables 6.2 and 6.3 and each estimator: one replay of the
//! drive from its start (the benchmark's [`replay`]: GNSS thinned to 1 Hz by [`input_stream`], no GNSS
//! sample with `start <= t <= end` reaches the estimator, the replay stops at the window's end). The
//! metrics are the benchmark's own ([`metrics::window_metrics`]) over the truth epochs in the window:
//! speed RMSE `sqrt(mean((|v_est,h| - |v_true,h|)^2))` (km/h), the thesis's "RMSE of velocity", and max
//! |dV| = `max |v_est,h - v_true,h|` (km/h), the thesis's "absolute maximal estimated velocity error". Our
//! dV is of the horizontal velocity vector, so it includes heading errors the thesis's 1-D dV cannot
//! have (for the 1-D filters the two coincide up to their planar track's heading).
//!
//! Each cell is the median over seeds ([`Stat::of`]: the mean of the two middle values for an even
//! count); the JSON keeps every seed's value too. The particle filter may be run on fewer seeds (it
//! costs about 30 times the rest); its cells say how many.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::Serialize;

use super::metrics::{self, TruthCtx, WindowMetrics};
use super::report::Stat;
use super::{NavFactory, Outage, Sample, input_stream, replay};
use crate::drive::Drive;
use crate::error::{CosimError, Result};
use crate::sim::{Profile, SimConfig, simulate};

/// One (RMSE, max |dV|) pair of the thesis, km/h.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThesisCell {
    pub rmse_kmh: f64,
    pub dv_kmh: f64,
}

/// One row of Table 6.2 or 6.3: the window (s on the drive clock) and the thesis's KF, EKF, UKF cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThesisWindow {
    /// "6.2" or "6.3".
    pub table: &'static str,
    pub start_s: u32,
    pub end_s: u32,
    pub kf: ThesisCell,
    pub ekf: ThesisCell,
    pub ukf: ThesisCell,
}

impl ThesisWindow {
    /// The window as a benchmark outage (both ends inclusive, ns).
    pub fn outage(&self) -> Outage {
        let s = ecu::time::NS_PER_S;
        Outage { length_s: self.end_s - self.start_s, start_ns: i64::from(self.start_s) * s, end_ns: i64::from(self.end_s) * s }
    }

    /// `"20-80 s"`.
    pub fn label(&self) -> String {
        format!("{}-{} s", self.start_s, self.end_s)
    }
}

const fn c(rmse_kmh: f64, dv_kmh: f64) -> ThesisCell {
    ThesisCell { rmse_kmh, dv_kmh }
}

const fn w(table: &'static str, start_s: u32, end_s: u32, kf: ThesisCell, ekf: ThesisCell, ukf: ThesisCell) -> ThesisWindow {
    ThesisWindow { table, start_s, end_s, kf, ekf, ukf }
}

/// Tables 6.2 and 6.3 of the thesis summary, as printed (KF, EKF, UKF: RMSE km/h, dV km/h).
pub const WINDOWS: [ThesisWindow; 11] = [
    w("6.2", 5, 65, c(20.7, 36.0), c(19.0, 33.0), c(24.3, 41.0)),
    w("6.2", 6, 66, c(9.2, 16.0), c(17.6, 31.0), c(22.0, 37.0)),
    w("6.2", 10, 70, c(6.6, 11.0), c(15.2, 26.0), c(13.1, 22.0)),
    w("6.2", 15, 75, c(13.9, 26.0), c(9.0, 18.0), c(8.0, 13.5)),
    w("6.2", 20, 80, c(6.7, 13.5), c(6.8, 13.0), c(3.5, 5.7)),
    w("6.2", 21, 81, c(15.8, 27.0), c(5.4, 10.7), c(3.3, 5.4)),
    w("6.3", 20, 120, c(40.8, 95.0), c(20.2, 41.0), c(3.3, 5.7)),
    w("6.3", 120, 180, c(33.3, 74.0), c(18.2, 33.0), c(7.3, 11.0)),
    w("6.3", 20, 180, c(60.1, 103.0), c(23.6, 41.0), c(8.1, 20.0)),
    w("6.3", 116, 136, c(3.24, 7.0), c(5.9, 10.0), c(5.4, 7.0)),
    w("6.3", 120, 130, c(3.1, 5.0), c(1.7, 2.8), c(2.1, 2.5)),
];

/// Our estimator compared with each thesis column.
pub const THESIS_COUNTERPART: [(&str, &str); 3] = [("KF", "lkf"), ("EKF", "ekf"), ("UKF", "ukf")];

/// A factory under another name (for configured variants of a core estimator).
#[derive(Debug)]
pub struct Named<F> {
    pub name: &'static str,
    pub inner: F,
}

impl<F: NavFactory> NavFactory for Named<F> {
    fn name(&self) -> &str {
        self.name
    }
    fn build(&self, meta: &crate::drive::DriveToml) -> Result<Box<dyn super::Nav>> {
        self.inner.build(meta)
    }
}

/// Name of the non-thesis UKF variant of the table.
pub const UKF_TR_ROT: &str = "ukf-tr-rot";

/// Estimators `all` leaves out of the thesis table: the production fusion filter with its default
/// configuration (and its UKF variant, and their `/vehicle` forms, which are the defaults on a drive
/// without a per-vehicle file) publishes no position until its heading is aligned, which on this profile
/// happens only once the car moves at 82 s, so the still windows would have nothing to score. They are
/// in the table as the `/still-align` variants of [`variants`].
pub const NOT_IN_TABLE: &[&str] = &["fusion-ekf", "fusion-ukf", "fusion-ekf/vehicle", "fusion-ukf/vehicle"];

/// Variants beyond the thesis shown as extra columns: `ukf-tr-rot` = the UKF with the options
/// `ukf.model.transport_rate = true` and `ukf.model.velocity_model = "rotation"` (ecu/core/README.md), which
/// separate the thesis model's two known weaknesses (centripetal acceleration integrated into v_y in
/// turns; the Eq. 5.20-5.21 norm cannot tell how |v| splits between v_x and v_y); `fusion-ekf/still-align`
/// and `fusion-ukf/still-align` = the production fusion filter (EKF and UKF variants) with
/// `fusion.align.still_unknown_heading = true` (levelled at the first still fix, heading from the course
/// once moving), otherwise default.
pub fn variants() -> Result<Vec<Box<dyn NavFactory>>> {
    let mut cfg = ecu::EstimatorConfig::default();
    cfg.ukf.model.transport_rate = true;
    cfg.ukf.model.velocity_model = ecu::estimators::planar_model::VelocityModel::Rotation;
    let f = super::ecu_adapter::EcuFactory::new(ecu::EstimatorKind::Ukf, cfg)?;
    let mut v: Vec<Box<dyn NavFactory>> = vec![Box::new(Named { name: UKF_TR_ROT, inner: f })];
    for (name, variant) in [(FUSION_EKF_STILL, ecu::fusion::FilterVariant::Ekf), (FUSION_UKF_STILL, ecu::fusion::FilterVariant::Ukf)] {
        let mut c = ecu::EstimatorConfig::default();
        c.fusion.align.still_unknown_heading = true;
        c.fusion.variant = variant;
        v.push(Box::new(Named { name, inner: super::ecu_adapter::EcuFactory::new(ecu::EstimatorKind::FusionEkf, c)? }));
    }
    Ok(v)
}

/// Names of the fusion filter's thesis-table variants (see [`variants`]).
pub const FUSION_EKF_STILL: &str = "fusion-ekf/still-align";
/// See [`FUSION_EKF_STILL`].
pub const FUSION_UKF_STILL: &str = "fusion-ukf/still-align";

/// What to run.
pub struct TableConfig {
    /// Seeds `first_seed .. first_seed + seeds`.
    pub first_seed: u64,
    pub seeds: usize,
    /// Seeds for the estimators of `slow` (the first `slow_seeds` of the seeds).
    pub slow_seeds: usize,
    pub slow: Vec<String>,
    pub windows: Vec<ThesisWindow>,
    pub estimators: Vec<Box<dyn NavFactory>>,
}

impl std::fmt::Debug for TableConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TableConfig")
            .field("first_seed", &self.first_seed)
            .field("seeds", &self.seeds)
            .field("slow_seeds", &self.slow_seeds)
            .field("slow", &self.slow)
            .field("windows", &self.windows)
            .field("estimators", &self.estimators.iter().map(|e| e.name()).collect::<Vec<_>>())
            .finish()
    }
}

/// The result for one estimator in one window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellResult {
    pub estimator: String,
    /// Seeds that ran, and per seed the speed RMSE and max |dV| (km/h; null = no estimate in the window).
    pub seeds: Vec<u64>,
    pub rmse_kmh_per_seed: Vec<Option<f64>>,
    pub dv_kmh_per_seed: Vec<Option<f64>>,
    /// Median over the seeds (and the maximum).
    pub rmse_kmh: Stat,
    pub dv_kmh: Stat,
}

/// One window row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RowResult {
    pub window: ThesisWindow,
    /// In the order of the estimators of the run.
    pub cells: Vec<CellResult>,
}

/// The whole table (this is the JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThesisTable {
    pub profile: String,
    pub seeds: Vec<u64>,
    pub slow_seeds: BTreeMap<String, usize>,
    pub metric: &'static str,
    pub rows: Vec<RowResult>,
}

/// One simulated seed prepared for replays.
struct SeedRun {
    seed: u64,
    drive: Drive,
    stream: Vec<Sample>,
    truth_t: Vec<i64>,
    ctx: TruthCtx,
}

/// Runs every (seed, window, estimator) replay in parallel and takes the medians over seeds.
pub fn run(cfg: &TableConfig) -> Result<ThesisTable> {
    if cfg.seeds == 0 || cfg.windows.is_empty() || cfg.estimators.is_empty() {
        return Err(CosimError::Invalid("thesis table: need at least one seed, window and estimator".into()));
    }
    let profile = Profile::thesis();
    let seeds: Vec<u64> = (0..cfg.seeds as u64).map(|k| cfg.first_seed + k).collect();
    let runs: Vec<SeedRun> = seeds
        .par_iter()
        .map(|&seed| {
            let drive = simulate(&profile, &SimConfig::default(), seed);
            let stream = input_stream(&drive);
            let truth_t = drive.truth.iter().map(|t| t.t_ns).collect();
            let ctx = TruthCtx::new(&drive.truth);
            SeedRun { seed, drive, stream, truth_t, ctx }
        })
        .collect();
    let n_seeds_of = |f: &dyn NavFactory| {
        if cfg.slow.iter().any(|s| s == f.name()) { cfg.slow_seeds.clamp(1, cfg.seeds) } else { cfg.seeds }
    };
    // jobs: (window, estimator, seed index); the slow ones first so the pool stays busy to the end
    let mut jobs: Vec<(usize, usize, usize)> = Vec::new();
    for (e, f) in cfg.estimators.iter().enumerate() {
        for wi in 0..cfg.windows.len() {
            for si in 0..n_seeds_of(f.as_ref()) {
                jobs.push((wi, e, si));
            }
        }
    }
    jobs.sort_by_key(|&(wi, e, _)| {
        let slow = cfg.slow.iter().any(|s| s == cfg.estimators[e].name());
        (!slow, std::cmp::Reverse(cfg.windows[wi].end_s))
    });
    let results: Vec<((usize, usize, usize), WindowMetrics)> = jobs
        .par_iter()
        .map(|&(wi, e, si)| {
            let r = &runs[si];
            let o = cfg.windows[wi].outage();
            let track = replay(cfg.estimators[e].as_ref(), &r.drive.meta, &r.stream, &r.truth_t, Some(&o), Some(o.end_ns))?;
            Ok(((wi, e, si), metrics::window_metrics(&r.ctx, &track, &o)))
        })
        .collect::<Result<_>>()?;
    let mut by_key: BTreeMap<(usize, usize, usize), WindowMetrics> = results.into_iter().collect();
    let rows = cfg
        .windows
        .iter()
        .enumerate()
        .map(|(wi, win)| RowResult {
            window: *win,
            cells: cfg
                .estimators
                .iter()
                .enumerate()
                .map(|(e, f)| {
                    let n = n_seeds_of(f.as_ref());
                    let m: Vec<WindowMetrics> =
                        (0..n).map(|si| by_key.remove(&(wi, e, si)).unwrap_or_default()).collect();
                    let rmse: Vec<Option<f64>> = m.iter().map(|x| x.vel_rmse_speed_kmh).collect();
                    let dv: Vec<Option<f64>> = m.iter().map(|x| x.max_dv_kmh).collect();
                    CellResult {
                        estimator: f.name().to_string(),
                        seeds: runs[..n].iter().map(|r| r.seed).collect(),
                        rmse_kmh: Stat::of(rmse.iter().copied()),
                        dv_kmh: Stat::of(dv.iter().copied()),
                        rmse_kmh_per_seed: rmse,
                        dv_kmh_per_seed: dv,
                    }
                })
                .collect(),
        })
        .collect();
    let slow_seeds = cfg
        .estimators
        .iter()
        .filter(|f| cfg.slow.iter().any(|s| s == f.name()))
        .map(|f| (f.name().to_string(), n_seeds_of(f.as_ref())))
        .collect();
    Ok(ThesisTable {
        profile: profile.name,
        seeds,
        slow_seeds,
        metric: "median over seeds of: speed RMSE over the window (km/h); max |v_est,h - v_true,h| (km/h)",
        rows,
    })
}

fn f1(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.1}"),
        _ => "-".into(),
    }
}

fn pair(c: &CellResult) -> String {
    format!("{} / {}", f1(c.rmse_kmh.median), f1(c.dv_kmh.median))
}

fn thesis_pair(c: &ThesisCell) -> String {
    format!("**{} / {}**", c.rmse_kmh, c.dv_kmh)
}

/// The Markdown tables: per thesis table, one row per window; the thesis's KF/EKF/UKF cells (bold)
/// then every estimator's median "RMSE / dV" (km/h); then the head-to-head table of each thesis column
/// against its counterpart with our spread over seeds.
pub fn markdown(t: &ThesisTable) -> String {
    let names: Vec<&str> = t.rows.first().map(|r| r.cells.iter().map(|c| c.estimator.as_str()).collect()).unwrap_or_default();
    let mut s = String::new();
    let seeds_note = |name: &str| t.slow_seeds.get(name).map(|n| format!(" ({n} seed{})", if *n == 1 { "" } else { "s" }));
    for table in ["6.2", "6.3"] {
        let rows: Vec<&RowResult> = t.rows.iter().filter(|r| r.window.table == table).collect();
        if rows.is_empty() {
            continue;
        }
        s += &format!("\n### Table {table}: speed RMSE / max |dV|, km/h (thesis in bold; ours: median over seeds)\n\n");
        s += "| GNSS outage | thesis KF | thesis EKF | thesis UKF |";
        for n in &names {
            s += &format!(" {n}{} |", seeds_note(n).unwrap_or_default());
        }
        s += "\n|---|---|---|---|";
        s += &"---|".repeat(names.len());
        s += "\n";
        for r in rows {
            s += &format!(
                "| {} | {} | {} | {} |",
                r.window.label(),
                thesis_pair(&r.window.kf),
                thesis_pair(&r.window.ekf),
                thesis_pair(&r.window.ukf)
            );
            for c in &r.cells {
                s += &format!(" {} |", pair(c));
            }
            s += "\n";
        }
    }
    s += "\n### Head to head: thesis column vs. our counterpart (RMSE km/h; ours: median [min-max over seeds])\n\n";
    s += "| GNSS outage | thesis KF | lkf | thesis EKF | ekf | thesis UKF | ukf |\n|---|---|---|---|---|---|---|\n";
    for r in &t.rows {
        s += &format!("| {} |", r.window.label());
        for (thesis, ours) in THESIS_COUNTERPART {
            let tc = match thesis {
                "KF" => r.window.kf,
                "EKF" => r.window.ekf,
                _ => r.window.ukf,
            };
            s += &format!(" **{}** |", tc.rmse_kmh);
            match r.cells.iter().find(|c| c.estimator == ours) {
                Some(c) => {
                    let v: Vec<f64> = c.rmse_kmh_per_seed.iter().flatten().copied().collect();
                    let lo = v.iter().copied().reduce(f64::min);
                    let hi = v.iter().copied().reduce(f64::max);
                    s += &format!(" {} [{}-{}] |", f1(c.rmse_kmh.median), f1(lo), f1(hi));
                }
                None => s += " - |",
            }
        }
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_are_the_thesis_rows() {
        // Table 6.2: 60 s outages, each starting later in the first still period
        let t62: Vec<&ThesisWindow> = WINDOWS.iter().filter(|w| w.table == "6.2").collect();
        assert_eq!(t62.len(), 6);
        assert!(t62.iter().all(|w| w.end_s - w.start_s == 60 && w.end_s <= 82));
        let t63: Vec<(u32, u32)> = WINDOWS.iter().filter(|w| w.table == "6.3").map(|w| (w.start_s, w.end_s)).collect();
        assert_eq!(t63, vec![(20, 120), (120, 180), (20, 180), (116, 136), (120, 130)]);
        let o = WINDOWS[4].outage();
        assert_eq!((o.start_ns, o.end_ns, o.length_s), (20_000_000_000, 80_000_000_000, 60));
    }
}
