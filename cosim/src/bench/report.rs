//! Summaries over windows (median and maximum), the JSON of the benchmark note (exactly its keys) and the
//! Markdown tables (the note's layout and the thesis's Tables 6.2/6.3 layout).

use std::collections::BTreeMap;

use serde::Serialize;

use super::consistency::median;
use super::metrics::{DriveMetrics, WindowMetrics};
use super::{LENGTHS_S, Outage};

/// Median and maximum of a metric over the windows where it is defined (null if none).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Stat {
    pub median: Option<f64>,
    pub max: Option<f64>,
}

impl Stat {
    /// Median (mean of the two middle values for an even count) and maximum.
    pub fn of(values: impl IntoIterator<Item = Option<f64>>) -> Self {
        let v: Vec<f64> = values.into_iter().flatten().filter(|x| x.is_finite()).collect();
        Self { median: median(&v), max: v.iter().copied().max_by(f64::total_cmp) }
    }
}

/// Median and minimum over the windows of a share (the integrity keys: the worst window is the lowest).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ShareStat {
    pub median: Option<f64>,
    pub min: Option<f64>,
}

impl ShareStat {
    /// Median (as [`Stat::of`]) and minimum.
    pub fn of(values: impl IntoIterator<Item = Option<f64>>) -> Self {
        let v: Vec<f64> = values.into_iter().flatten().filter(|x| x.is_finite()).collect();
        Self { median: median(&v), min: v.iter().copied().min_by(f64::total_cmp) }
    }
}

/// The per-length block of the JSON.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct LengthStats {
    pub windows: usize,
    pub vel_rmse_speed_kmh: Stat,
    pub vel_rmse_vector_kmh: Stat,
    pub max_dv_kmh: Stat,
    pub end_error_m: Stat,
    pub end_error_pct: Stat,
    pub heading_rmse_deg: Stat,
    /// Integrity (docs/cosim.md): share of a window's epochs inside the 95 % bound, median / min.
    pub pos_in_95: ShareStat,
    pub vel_in_95: ShareStat,
    /// A window's median horizontal 1-sigma, median / max over the windows (m; velocity m/s).
    pub pos_sigma_m: Stat,
    pub vel_sigma_mps: Stat,
}

/// `no_outage` of the JSON.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct NoOutage {
    pub pos_rmse_m: Option<f64>,
    pub distance_m: Option<f64>,
    pub distance_true_m: Option<f64>,
    pub distance_error_pct: Option<f64>,
    /// Over the whole drive: shares inside the 95 % bound and median horizontal 1-sigmas.
    pub pos_in_95: Option<f64>,
    pub vel_in_95: Option<f64>,
    pub pos_sigma_m: Option<f64>,
    pub vel_sigma_mps: Option<f64>,
}

/// One drive and estimator: exactly the JSON object of the benchmark note.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    pub drive: String,
    pub estimator: String,
    pub no_outage: NoOutage,
    /// Keyed by the length in seconds ("30", "60", "90"; only lengths with at least one window).
    pub outages: BTreeMap<String, LengthStats>,
}

/// Builds the report from the per-window metrics.
pub fn summarise(drive: &str, estimator: &str, no: &DriveMetrics, w: &[(Outage, WindowMetrics)]) -> BenchReport {
    let mut outages = BTreeMap::new();
    for &l in &LENGTHS_S {
        let ws: Vec<&WindowMetrics> = w.iter().filter(|(o, _)| o.length_s == l).map(|(_, m)| m).collect();
        if ws.is_empty() {
            continue;
        }
        outages.insert(
            l.to_string(),
            LengthStats {
                windows: ws.len(),
                vel_rmse_speed_kmh: Stat::of(ws.iter().map(|m| m.vel_rmse_speed_kmh)),
                vel_rmse_vector_kmh: Stat::of(ws.iter().map(|m| m.vel_rmse_vector_kmh)),
                max_dv_kmh: Stat::of(ws.iter().map(|m| m.max_dv_kmh)),
                end_error_m: Stat::of(ws.iter().map(|m| m.end_error_m)),
                end_error_pct: Stat::of(ws.iter().map(|m| m.end_error_pct)),
                heading_rmse_deg: Stat::of(ws.iter().map(|m| m.heading_rmse_deg)),
                pos_in_95: ShareStat::of(ws.iter().map(|m| m.integrity.pos_in_95)),
                vel_in_95: ShareStat::of(ws.iter().map(|m| m.integrity.vel_in_95)),
                pos_sigma_m: Stat::of(ws.iter().map(|m| m.integrity.pos_sigma_m)),
                vel_sigma_mps: Stat::of(ws.iter().map(|m| m.integrity.vel_sigma_mps)),
            },
        );
    }
    BenchReport {
        drive: drive.to_string(),
        estimator: estimator.to_string(),
        no_outage: NoOutage {
            pos_rmse_m: no.pos_rmse_m,
            distance_m: no.distance_m,
            distance_true_m: no.distance_true_m,
            distance_error_pct: no.distance_error_pct,
            pos_in_95: no.integrity.pos_in_95,
            vel_in_95: no.integrity.vel_in_95,
            pos_sigma_m: no.integrity.pos_sigma_m,
            vel_sigma_mps: no.integrity.vel_sigma_mps,
        },
        outages,
    }
}

/// Three significant digits, like the note's tables ("-" for undefined).
pub fn fmt3(x: Option<f64>) -> String {
    match x {
        None => "-".into(),
        Some(v) if !v.is_finite() => "-".into(),
        Some(v) => {
            let a = v.abs();
            if a >= 100.0 {
                format!("{v:.0}")
            } else if a >= 10.0 {
                format!("{v:.1}")
            } else if a >= 1.0 {
                format!("{v:.2}")
            } else {
                format!("{v:.3}")
            }
        }
    }
}

fn mm(s: &Stat) -> String {
    format!("{} / {}", fmt3(s.median), fmt3(s.max))
}

fn mmin(s: &ShareStat) -> String {
    format!("{} / {}", fmt3(s.median), fmt3(s.min))
}

/// The integrity table of one drive: per estimator and length, the shares inside the 95 % bound
/// (median / min) beside the sigmas behind them (median / max), then the no-outage figures.
fn integrity_markdown(rs: &[&BenchReport]) -> String {
    let mut s = String::from(
        "Integrity of the reported sigmas: share of a window's epochs whose horizontal error is inside the \
         estimator's own 95 % bound (NEES <= 5.991, 2 dof), median / min over windows, beside the window's \
         median horizontal 1-sigma, median / max over windows (\"-\": no sigma reported).\n\n\
         | estimator | L s | pos in 95 % | vel in 95 % | pos sigma m | vel sigma m/s |\n|---|---|---|---|---|---|\n",
    );
    for r in rs {
        let n = &r.no_outage;
        s += &format!(
            "| {} | none | {} | {} | {} | {} |\n",
            r.estimator,
            fmt3(n.pos_in_95),
            fmt3(n.vel_in_95),
            fmt3(n.pos_sigma_m),
            fmt3(n.vel_sigma_mps)
        );
        for (l, st) in &r.outages {
            s += &format!(
                "| {} | {l} | {} | {} | {} | {} |\n",
                r.estimator,
                mmin(&st.pos_in_95),
                mmin(&st.vel_in_95),
                mm(&st.pos_sigma_m),
                mm(&st.vel_sigma_mps)
            );
        }
    }
    s + "\n"
}

/// Markdown: for each drive, the note's layout (median / max per metric, one row per estimator and
/// length), the thesis's layout (one row per length, an RMSE/dV column pair per estimator, medians) and
/// the no-outage figures.
pub fn markdown(reports: &[BenchReport]) -> String {
    let mut drives: Vec<&str> = reports.iter().map(|r| r.drive.as_str()).collect();
    drives.dedup();
    let mut s = String::new();
    for d in drives {
        let rs: Vec<&BenchReport> = reports.iter().filter(|r| r.drive == d).collect();
        s += &format!("### {d}\n\nMedian / max over the outage windows (GNSS 1 Hz, one outage per run).\n\n");
        s += "| estimator | L s | windows | speed RMSE km/h | vector vel RMSE km/h | max dV km/h | end error m | end error % | heading RMSE deg |\n";
        s += "|---|---|---|---|---|---|---|---|---|\n";
        for r in &rs {
            for (l, st) in &r.outages {
                s += &format!(
                    "| {} | {l} | {} | {} | {} | {} | {} | {} | {} |\n",
                    r.estimator,
                    st.windows,
                    mm(&st.vel_rmse_speed_kmh),
                    mm(&st.vel_rmse_vector_kmh),
                    mm(&st.max_dv_kmh),
                    mm(&st.end_error_m),
                    mm(&st.end_error_pct),
                    mm(&st.heading_rmse_deg)
                );
            }
        }
        s += "\nIn the layout of the thesis's Tables 6.2/6.3 (medians over the windows):\n\n";
        s += "| Period of GPS outage |";
        for r in &rs {
            s += &format!(" {} RMSE km/h | {} dV km/h |", r.estimator, r.estimator);
        }
        s += "\n|---|";
        for _ in &rs {
            s += "---|---|";
        }
        s += "\n";
        let mut lengths: Vec<&String> = rs.iter().flat_map(|r| r.outages.keys()).collect();
        lengths.sort_by_key(|l| l.parse::<u32>().unwrap_or(0));
        lengths.dedup();
        for l in lengths {
            s += &format!("| {l} s |");
            for r in &rs {
                let st = r.outages.get(l).copied().unwrap_or_default();
                s += &format!(" {} | {} |", fmt3(st.vel_rmse_vector_kmh.median), fmt3(st.max_dv_kmh.median));
            }
            s += "\n";
        }
        s += "\nWith GNSS throughout:\n\n| estimator | pos RMSE m | distance m | distance true m | distance error % |\n|---|---|---|---|---|\n";
        for r in &rs {
            let n = &r.no_outage;
            s += &format!(
                "| {} | {} | {} | {} | {} |\n",
                r.estimator,
                fmt3(n.pos_rmse_m),
                fmt3(n.distance_m),
                fmt3(n.distance_true_m),
                fmt3(n.distance_error_pct)
            );
        }
        s += "\n";
        s += &integrity_markdown(&rs);
    }
    s
}

/// The compact table `cosim eval` prints on stdout, terminal or not (the full one is [`markdown`],
/// written by `--md`): per drive one row per estimator with the
/// medians over the windows of the vector-velocity RMSE (km/h) and the end position error (m) for each
/// outage length, and the no-outage position RMSE (m), then what the columns mean and what a good number
/// is. At most about 115 characters wide (three outage lengths).
pub fn terminal(reports: &[BenchReport]) -> String {
    let mut drives: Vec<&str> = reports.iter().map(|r| r.drive.as_str()).collect();
    drives.dedup();
    let mut s = String::new();
    for d in drives {
        let rs: Vec<&BenchReport> = reports.iter().filter(|r| r.drive == d).collect();
        let mut lengths: Vec<&String> = rs.iter().flat_map(|r| r.outages.keys()).collect();
        lengths.sort_by_key(|l| l.parse::<u32>().unwrap_or(0));
        lengths.dedup();
        let w = rs.iter().map(|r| r.estimator.len()).max().unwrap_or(9).max(9);
        s += &format!("{d}: medians over the outage windows\n{:<w$}", "estimator");
        for l in &lengths {
            s += &format!(" | {:>4} s: vel km/h  end m", l);
        }
        s += " | GNSS on: pos m\n";
        for r in &rs {
            s += &format!("{:<w$}", r.estimator);
            for l in &lengths {
                let st = r.outages.get(*l).copied().unwrap_or_default();
                s += &format!(" | {:>15} {:>7}", fmt3(st.vel_rmse_vector_kmh.median), fmt3(st.end_error_m.median));
            }
            s += &format!(" | {:>13}\n", fmt3(r.no_outage.pos_rmse_m));
        }
        s += "\n";
    }
    s += concat!(
        "vel km/h: RMSE of the horizontal velocity vector during the outage (GNSS withheld), against the truth;\n",
        "end m: horizontal position error at the end of the outage; pos m: position RMSE with GNSS throughout.\n",
        "Smaller is better. Good on a car: a few km/h, and end errors of a few % of the distance driven in the\n",
        "window (a 60 s outage at 50 km/h covers about 830 m). `/vehicle` rows use the per-vehicle filter file\n",
        "docs/fusion/configs/<drive>.toml; a drive without one (the simulated ones) gets the defaults, so\n",
        "its `/vehicle` rows equal the plain rows. Max values, speed, heading and distance: the full table\n",
        "(--md FILE; `--md -` writes it to stdout instead of this one).\n",
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terminal_table_is_narrow_and_explains_its_columns() {
        let mut outages = BTreeMap::new();
        let st = Stat { median: Some(1.23), max: Some(2.0) };
        for l in ["30", "60", "90"] {
            let ls = LengthStats { windows: 7, vel_rmse_vector_kmh: st, end_error_m: Stat { median: Some(123.4), max: None }, ..LengthStats::default() };
            outages.insert(l.to_string(), ls);
        }
        let r = |e: &str| BenchReport { drive: "sim".into(), estimator: e.into(), no_outage: NoOutage { pos_rmse_m: Some(1.5), ..NoOutage::default() }, outages: outages.clone() };
        let t = terminal(&[r("dr-hold"), r("fusion-ekf/vehicle")]);
        assert!(t.lines().all(|l| l.chars().count() <= 115), "{t}");
        // the columns line up under the header
        let bars = |l: &str| l.char_indices().filter(|(_, c)| *c == '|').map(|(i, _)| i).collect::<Vec<_>>();
        let rows: Vec<&str> = t.lines().filter(|l| l.contains(" | ")).collect();
        assert_eq!(rows.len(), 3, "{t}");
        assert!(rows.iter().all(|l| bars(l) == bars(rows[0])), "{t}");
        assert!(rows[2].starts_with("fusion-ekf/vehicle |") && rows[2].contains(" 1.23     123 |") && rows[2].ends_with(" 1.50"), "{t}");
        assert!(t.contains("Smaller is better") && t.contains("`/vehicle` rows") && t.contains("end m:"), "{t}");
    }

    #[test]
    fn median_and_max() {
        let s = Stat::of([Some(3.0), None, Some(1.0), Some(2.0)]);
        assert_eq!((s.median, s.max), (Some(2.0), Some(3.0)));
        let s = Stat::of([Some(4.0), Some(1.0), Some(2.0), Some(3.0)]);
        assert_eq!((s.median, s.max), (Some(2.5), Some(4.0)));
        assert_eq!(Stat::of([None]), Stat::default());
    }

    #[test]
    fn share_stat_is_median_and_min() {
        let s = ShareStat::of([Some(0.9), None, Some(0.5), Some(1.0), Some(0.7)]);
        assert_eq!((s.median, s.min), (Some(0.8), Some(0.5)));
        assert_eq!(ShareStat::of([None, None]), ShareStat::default());
    }

    #[test]
    fn json_has_exactly_the_keys_of_the_note() {
        let r = summarise("d", "e", &DriveMetrics::default(), &[]);
        let j = serde_json::to_value(&r).unwrap_or_default();
        let keys: Vec<&str> = j.as_object().map(|o| o.keys().map(String::as_str).collect()).unwrap_or_default();
        assert_eq!(keys, vec!["drive", "estimator", "no_outage", "outages"]);
        let st = serde_json::to_value(LengthStats::default()).unwrap_or_default();
        let keys: Vec<&str> = st.as_object().map(|o| o.keys().map(String::as_str).collect()).unwrap_or_default();
        assert_eq!(
            keys,
            vec![
                "end_error_m",
                "end_error_pct",
                "heading_rmse_deg",
                "max_dv_kmh",
                "pos_in_95",
                "pos_sigma_m",
                "vel_in_95",
                "vel_rmse_speed_kmh",
                "vel_rmse_vector_kmh",
                "vel_sigma_mps",
                "windows"
            ]
        );
        // the integrity shares are median / min, the sigmas median / max (the note's layout)
        let st = serde_json::to_value(LengthStats::default()).unwrap_or_default();
        assert!(st["pos_in_95"].get("min").is_some() && st["pos_in_95"].get("max").is_none());
        assert!(st["pos_sigma_m"].get("max").is_some());
        let no = serde_json::to_value(NoOutage::default()).unwrap_or_default();
        let keys: Vec<&str> = no.as_object().map(|o| o.keys().map(String::as_str).collect()).unwrap_or_default();
        assert_eq!(
            keys,
            vec!["distance_error_pct", "distance_m", "distance_true_m", "pos_in_95", "pos_rmse_m", "pos_sigma_m", "vel_in_95", "vel_sigma_mps"]
        );
    }
}
