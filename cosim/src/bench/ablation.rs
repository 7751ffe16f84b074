//! The ablation of the fusion filter on the outage benchmark itself (issue #18 item 4; `cosim ablation`,
//! docs/fusion/benchmark.md): on each drive, the production fusion filter with the drive's per-vehicle
//! configuration (`docs/fusion/configs/<drive>.toml`, the `[filter]` table of a navd configuration; no file
//! = the defaults), its UKF variant, the same configuration with one aiding feature switched off at a time,
//! and the thesis filters and dr-hold with the same configuration (the per-vehicle files set only
//! `[filter.fusion]`, so for those four it is their default). Every variant runs through this crate's
//! benchmark ([`super::run_with_progress`]: the input stream `cosim eval` builds, the protocol and metrics of
//! docs/contracts/outage-benchmark.md), so the ablation's figures are the benchmark's.
//!
//! Beyond the benchmark report, per fusion variant, the measurement consistency of its replay without
//! outage: for each aiding kind the number of updates tested, gated, the share whose NIS lies in the
//! two-sided 95 % chi-square interval of the kind's dimension, and the mean NIS (its expectation is that
//! dimension); and the filter's counters (alignments, glitch resets, still steps, UKF fallbacks) and its
//! estimated odometer scale error and mounting angles at the end of the drive. This replay feeds the
//! concrete `FusionEkf` the same samples as the benchmark's no-outage replay (every sample up to the last
//! truth epoch), since the benchmark's estimator trait does not expose the filter's statistics.
//!
//! Row names: every row uses the per-vehicle configuration, so `fusion-ekf` here is `cosim eval`'s
//! `fusion-ekf/vehicle` (same configuration, same figures), not its default-configuration `fusion-ekf`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::ecu_adapter::EcuFactory;
use super::estimators::FusionVehicleFactory;
use super::metrics::TruthCtx;
use super::thesis::Named;
use super::{BenchReport, Sample, Track, report};
use crate::drive::Drive;
use crate::error::{CosimError, Result};

use ecu::fusion::aiding::MeasKind;
use ecu::{EstimatorConfig, EstimatorKind};

/// One row of the ablation: a name and the estimator with its configuration.
#[derive(Debug)]
pub struct Variant {
    factory: Named<EcuFactory>,
    kind: EstimatorKind,
    cfg: EstimatorConfig,
}

impl Variant {
    fn new(name: &'static str, kind: EstimatorKind, cfg: EstimatorConfig) -> Result<Self> {
        Ok(Self { factory: Named { name, inner: EcuFactory::new(kind, cfg)? }, kind, cfg })
    }

    /// The row name.
    pub fn name(&self) -> &'static str {
        self.factory.name
    }
}

/// The switches of the ablation: row name and what it changes in the per-vehicle configuration.
type Switch = (&'static str, fn(&mut EstimatorConfig));

const FUSION_SWITCHES: [Switch; 8] = [
    ("fusion-ekf", |_| {}),
    ("fusion-ukf", |c| c.fusion.variant = ecu::fusion::FilterVariant::Ukf),
    ("fusion-ekf/no-wheels", |c| c.fusion.wheels.enabled = false),
    ("fusion-ekf/no-nhc", |c| c.fusion.nhc.enabled = false),
    ("fusion-ekf/no-zupt", |c| c.fusion.zupt.enabled = false),
    ("fusion-ekf/no-adaptive-r", |c| c.fusion.integrity.adaptive_r = false),
    ("fusion-ekf/no-mounting-est", |c| c.fusion.mounting.estimate = false),
    ("fusion-ekf/no-yaw-rate", |c| c.fusion.yaw_rate.enabled = false),
];

/// The baselines run beside the fusion rows.
const BASELINES: [EstimatorKind; 4] = [EstimatorKind::Ekf, EstimatorKind::Aekf, EstimatorKind::Ukf, EstimatorKind::DrHold];

/// Every row name, in report order.
pub fn names() -> Vec<&'static str> {
    FUSION_SWITCHES.iter().map(|(n, _)| *n).chain(BASELINES.iter().map(|k| k.as_str())).collect()
}

/// The rows on the configuration `base`, in report order; `only` (row names) keeps those listed.
pub fn variants(base: &EstimatorConfig, only: Option<&[String]>) -> Result<Vec<Variant>> {
    if let Some(o) = only
        && let Some(bad) = o.iter().find(|n| !names().contains(&n.as_str()))
    {
        return Err(CosimError::UnknownEstimator(bad.clone(), names().join(", ")));
    }
    let keep = |n: &str| only.is_none_or(|o| o.iter().any(|x| x == n));
    let mut v = Vec::new();
    for (name, switch) in FUSION_SWITCHES.iter().filter(|(n, _)| keep(n)) {
        let mut c = *base;
        switch(&mut c);
        v.push(Variant::new(name, EstimatorKind::FusionEkf, c)?);
    }
    for k in BASELINES.into_iter().filter(|k| keep(k.as_str())) {
        v.push(Variant::new(k.as_str(), k, *base)?);
    }
    Ok(v)
}

/// The per-vehicle configuration of a drive, read from `dir/<drive>.toml` when given, else as `cosim
/// eval`'s `fusion-ekf/vehicle` reads it (`docs/fusion/configs/`); and the file it came from (None: the
/// defaults, no file for this drive).
pub fn vehicle_config(dir: Option<&Path>, drive: &str) -> Result<(EstimatorConfig, Option<PathBuf>)> {
    let Some(dir) = dir else {
        return FusionVehicleFactory { name: "fusion-ekf/vehicle", variant: ecu::fusion::FilterVariant::Ekf }.config(drive);
    };
    let path = dir.join(format!("{drive}.toml"));
    match std::fs::read_to_string(&path) {
        Ok(text) => {
            let c: ecu::FilterFile = toml::from_str(&text).map_err(|e| CosimError::Toml { path: path.clone(), msg: e.to_string() })?;
            Ok((c.filter, Some(path)))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok((EstimatorConfig::default(), None)),
        Err(e) => Err(CosimError::io(&path, e)),
    }
}

/// One aiding kind's consistency on the no-outage replay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KindNis {
    pub tested: u64,
    pub gated: u64,
    /// Share of the tested updates whose NIS is inside the two-sided 95 % interval.
    pub nis_in_95_share: f64,
    pub mean_nis: f64,
}

/// The fusion filter's statistics at the end of the no-outage replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FusionStats {
    /// By aiding kind (`MeasKind::as_str`), only kinds with at least one tested update.
    #[serde(flatten)]
    pub kinds: BTreeMap<String, KindNis>,
    pub glitch_resets: u64,
    pub alignments: u64,
    pub still_steps: u64,
    pub ukf_fallbacks: u64,
    /// Estimated odometer scale error (dimensionless, 0 = the wheels are right).
    pub odo_scale: f64,
    /// Estimated IMU-to-vehicle residual mounting pitch and yaw, deg.
    pub mount_pitch_deg: f64,
    pub mount_yaw_deg: f64,
}

/// Replays the drive without outage into the concrete fusion filter (every sample up to the last truth
/// epoch, as the benchmark's no-outage replay) and reads its statistics.
pub fn fusion_stats(cfg: &EstimatorConfig, stream: &[Sample], last_truth_ns: i64) -> FusionStats {
    let mut f = ecu::fusion::FusionEkf::new(cfg.fusion, cfg.common);
    for s in stream.iter().take_while(|s| s.t_ns() <= last_truth_ns) {
        // a rejection is counted by the filter itself, as in the benchmark
        let _ = ecu::Estimator::process(&mut f, s);
    }
    let st = f.stats();
    let mut kinds = BTreeMap::new();
    for k in MeasKind::ALL {
        let m = st.meas[k as usize];
        let n = m.tested();
        if n > 0 {
            let share = m.nis_in_95 as f64 / n as f64;
            kinds.insert(k.as_str().to_string(), KindNis { tested: n, gated: m.gated, nis_in_95_share: share, mean_nis: m.nis_sum / n as f64 });
        }
    }
    let nom = f.nominal();
    FusionStats {
        kinds,
        glitch_resets: st.glitch_resets,
        alignments: st.alignments,
        still_steps: st.still_steps,
        ukf_fallbacks: st.ukf_fallbacks,
        odo_scale: nom.odo_scale,
        mount_pitch_deg: nom.mount_pitch_rad.to_degrees(),
        mount_yaw_deg: nom.mount_yaw_rad.to_degrees(),
    }
}

/// `100 (sum |v_est,h| / sum |v_true,h| - 1)` over the truth epochs of a track that have an estimate, %:
/// the mean speed error with GNSS throughout (an odometer scale error shows here; None without estimates).
pub fn mean_speed_error_pct(ctx: &TruthCtx, track: &Track) -> Option<f64> {
    let (mut est, mut truth) = (0.0, 0.0);
    for (e, v_t) in track.iter().zip(&ctx.vel_h) {
        let Some(e) = e else { continue };
        let v = ctx.ll.vel(&e.pos, &e.vel_ned_mps);
        est += v.x.hypot(v.y);
        truth += v_t[0].hypot(v_t[1]);
    }
    (truth > 0.0).then(|| 100.0 * (est / truth - 1.0))
}

/// One drive and row: the benchmark's JSON object (docs/contracts/outage-benchmark.md, its keys as
/// they are) plus the ablation's own keys.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AblationRow {
    #[serde(flatten)]
    pub report: BenchReport,
    /// See [`mean_speed_error_pct`] (the no-outage replay).
    pub mean_speed_error_pct: Option<f64>,
    /// Fusion rows only (null for the baselines).
    pub fusion_stats: Option<FusionStats>,
}

/// Runs the ablation's rows on one drive (rows in parallel, each row's windows too); `progress` is called
/// after each replay, `done` after each row with its name.
pub fn run(
    drive: &Drive,
    stream: &[Sample],
    rows: &[Variant],
    progress: &(dyn Fn() + Sync),
    done: &(dyn Fn(&str) + Sync),
) -> Result<Vec<AblationRow>> {
    let ctx = TruthCtx::new(&drive.truth);
    let last_truth_ns = ctx.t_ns.last().copied().unwrap_or(i64::MIN);
    rows.par_iter()
        .map(|v| {
            let (report, tracks) = super::run_with_progress(drive, stream, &v.factory, progress)?;
            let fusion_stats = (v.kind == EstimatorKind::FusionEkf).then(|| fusion_stats(&v.cfg, stream, last_truth_ns));
            done(v.name());
            Ok(AblationRow { report, mean_speed_error_pct: mean_speed_error_pct(&ctx, &tracks.no_outage), fusion_stats })
        })
        .collect()
}

/// The Markdown: the benchmark's tables ([`report::markdown`], per drive), then the NIS table of the fusion
/// rows.
pub fn markdown(rows: &[AblationRow]) -> String {
    let reports: Vec<BenchReport> = rows.iter().map(|r| r.report.clone()).collect();
    let mut s = String::from(
        "Every row uses the drive's per-vehicle configuration (docs/fusion/configs/<drive>.toml): `fusion-ekf` \
         here is `cosim eval`'s `fusion-ekf/vehicle`. `/no-X` switches one feature off.\n\n",
    );
    s += &report::markdown(&reports);
    s += "### Fusion filter: measurement NIS (no-outage run)\n\n\
          Per aiding kind: updates tested and gated (chi-square gate), the share of tested updates whose NIS \
          is inside the two-sided 95 % interval of the kind's dimension, and the mean NIS (expected: the \
          dimension, 3 for GNSS position and ZUPT/ZARU, 2 for GNSS velocity and NHC, 1 for wheel and yaw rate).\n\n\
          | drive | estimator | kind | tested | gated | NIS in two-sided 95 % | mean NIS |\n|---|---|---|---|---|---|---|\n";
    for r in rows {
        let Some(f) = &r.fusion_stats else { continue };
        for (k, n) in &f.kinds {
            s += &format!(
                "| {} | {} | {k} | {} | {} | {} | {} |\n",
                r.report.drive,
                r.report.estimator,
                n.tested,
                n.gated,
                report::fmt3(Some(n.nis_in_95_share)),
                report::fmt3(Some(n.mean_nis))
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_switch_exactly_one_feature_each() {
        let base = EstimatorConfig::default();
        let v = variants(&base, None).unwrap_or_default();
        assert_eq!(v.iter().map(Variant::name).collect::<Vec<_>>(), names());
        let fusion = |n: &str| v.iter().find(|x| x.name() == n).map(|x| x.cfg.fusion);
        let f0 = fusion("fusion-ekf").unwrap_or_default();
        assert_eq!(f0, base.fusion);
        let nhc = fusion("fusion-ekf/no-nhc").unwrap_or_default();
        assert!(!nhc.nhc.enabled && base.fusion.nhc.enabled);
        let mut back = nhc;
        back.nhc.enabled = true;
        assert_eq!(back, base.fusion, "no-nhc changes nothing else");
        assert_eq!(fusion("fusion-ukf").map(|f| f.variant), Some(ecu::fusion::FilterVariant::Ukf));
        // the baselines are the core's estimators under their own names
        assert!(v.iter().any(|x| x.name() == "dr-hold" && x.kind == EstimatorKind::DrHold));
    }

    #[test]
    fn only_keeps_the_named_rows_and_refuses_unknown_names() {
        let base = EstimatorConfig::default();
        let only = ["ekf".to_string(), "fusion-ekf/no-zupt".to_string()];
        let v = variants(&base, Some(&only)).unwrap_or_default();
        assert_eq!(v.iter().map(Variant::name).collect::<Vec<_>>(), vec!["fusion-ekf/no-zupt", "ekf"]);
        let bad = variants(&base, Some(&["fusion-ekf/no-nothing".to_string()]));
        assert!(matches!(bad, Err(CosimError::UnknownEstimator(n, _)) if n == "fusion-ekf/no-nothing"));
    }
}
