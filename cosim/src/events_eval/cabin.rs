//! The cabin rule's features for each labelled door slam and occupant on the simulated drives
//! (docs/events.md, "Door closed, occupants moving"): what the detector saw of each scripted cabin
//! event, to tell why one is missed. Per label: the attitude step the model leaves (its static roll
//! times g), the largest residual the detector had inside the label (None: it did not judge there,
//! moving or settling), and the transients it judged that overlap the label, each with its length
//! (start to the last loud sample), peak, measured attitude step (None: no quiet window before it) and
//! the window after it.

use ecu::events::{CabinDecision, Event, EventKind, EventsConfig};

use super::run_detector_with;
use super::sim::{simulate, slack_s};
use crate::error::Result;
use crate::sim::events_model::{
    BODY_MASS_KG, Label, LabelKind, ROLL_GYRATION_M, ROLL_HZ, What,
};

const G0: f64 = ecu::sample::STANDARD_GRAVITY_MPS2;

/// One labelled cabin event and what the detector made of it.
#[derive(Debug, Clone)]
pub struct CabinRow {
    pub seed: u64,
    pub label: Label,
    /// Occupant mass, kg (None for a door).
    pub mass_kg: Option<f64>,
    /// The attitude step the model leaves: g times the static roll of the occupant's weight at the
    /// seat's offset on the body's roll stiffness, m/s^2 (0 for a door).
    pub model_step_mps2: f64,
    /// Largest residual inside the label, m/s^2 (None: the detector did not judge there).
    pub max_residual_mps2: Option<f64>,
    /// Seconds of the label (widened by the slack) during which the detector judged.
    pub judged_s: f64,
    /// The transients judged that overlap the label (widened by the slack).
    pub decisions: Vec<CabinDecision>,
    /// The attitude-step rule's records (occupants moving without a transient) that overlap the label
    /// (widened by the slack): start, end, and the step as peak.
    pub steps: Vec<Event>,
}

impl CabinRow {
    /// Whether a decision of the expected kind overlaps the label (the evaluation's match, but not
    /// one to one).
    pub fn found(&self) -> bool {
        let want = self.label.kind.expected();
        self.decisions.iter().any(|d| Some(d.kind) == want)
            || (want == Some(EventKind::OccupantsMoving) && !self.steps.is_empty())
    }
}

/// Roll stiffness of the simulated body, N m/rad: I omega^2.
pub fn roll_stiffness_nm_per_rad() -> f64 {
    BODY_MASS_KG * ROLL_GYRATION_M * ROLL_GYRATION_M * (std::f64::consts::TAU * ROLL_HZ).powi(2)
}

fn is_cabin(k: LabelKind) -> bool {
    matches!(k, LabelKind::DoorSlam | LabelKind::OccupantIn | LabelKind::OccupantOut)
}

/// The rows of the drives of `seeds`, with the detector configuration `cfg`.
pub fn cabin_features(seeds: &[u64], cfg: EventsConfig) -> Result<Vec<CabinRow>> {
    let mut rows = Vec::new();
    for &seed in seeds {
        let (d, script) = simulate(seed);
        let mut residual: Vec<(i64, Option<f64>)> = Vec::new();
        let mut decisions: Vec<CabinDecision> = Vec::new();
        let mut seen = 0u64;
        let run = run_detector_with(&super::drive_samples(&d), cfg, |t, det| {
            residual.push((t, det.cabin_residual()));
            let (n, last) = det.cabin_decision();
            if n > seen {
                seen = n;
                decisions.extend(last);
            }
        })?;
        // the step rule's records: occupants moving that no judged transient started
        let steps: Vec<Event> = run
            .events
            .iter()
            .filter(|e| e.kind == EventKind::OccupantsMoving && !decisions.iter().any(|c| c.start_ns == e.start_ns))
            .copied()
            .collect();
        let slack = ecu::time::s_to_ns(slack_s(EventKind::DoorClosed));
        for (item, label) in script.items.iter().zip(script.labels()) {
            if !is_cabin(label.kind) {
                continue;
            }
            let (from, to) = (label.start_ns - slack, label.end_ns + slack);
            let inside = residual.iter().filter(|(t, _)| (from..=to).contains(t));
            let judged: Vec<f64> = inside.filter_map(|(_, r)| *r).collect();
            let mass_kg = match item.what {
                What::Occupant { mass_kg, .. } => Some(mass_kg),
                _ => None,
            };
            let y = match item.what {
                What::Occupant { y_m, .. } => y_m.abs(),
                _ => 0.0,
            };
            rows.push(CabinRow {
                seed,
                label,
                mass_kg,
                model_step_mps2: G0 * mass_kg.unwrap_or(0.0) * G0 * y / roll_stiffness_nm_per_rad(),
                max_residual_mps2: judged.iter().copied().reduce(f64::max),
                judged_s: judged.len() as f64 * 0.01,
                decisions: decisions.iter().filter(|c| c.start_ns <= to && from <= c.last_loud_ns).copied().collect(),
                steps: steps.iter().filter(|e| e.start_ns <= to && from <= e.end_ns.unwrap_or(e.start_ns)).copied().collect(),
            });
        }
    }
    Ok(rows)
}

/// The rows as a Markdown table, one line per label (and per overlapping decision).
pub fn cabin_markdown(rows: &[CabinRow], cfg: &EventsConfig) -> String {
    let c = cfg.cabin;
    let mut s = format!(
        "Cabin features (threshold {:.2} m/s^2, door at most {:.2} s, step {:.3} m/s^2):\n\n",
        c.threshold_mps2, c.door_max_duration_s, c.lean_step_mps2
    );
    s += "| seed | scripted | at | mass | model step | judged | max residual | transient start | length | peak | step measured | window after | reported | found |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        let head = format!(
            "| {} | {} | {:.2} s | {} | {:.4} m/s^2 | {:.1} s | {} |",
            r.seed,
            r.label.kind.name(),
            ecu::time::ns_to_s(r.label.start_ns),
            r.mass_kg.map_or("-".into(), |m| format!("{m:.0} kg")),
            r.model_step_mps2,
            r.judged_s,
            r.max_residual_mps2.map_or("-".into(), |m| format!("{m:.3} m/s^2")),
        );
        let found = if r.found() { "yes" } else { "NO" };
        if r.decisions.is_empty() && r.steps.is_empty() {
            s += &format!("{head} - | - | - | - | - | - | {found} |\n");
        }
        for e in &r.steps {
            s += &format!(
                "{head} step rule {:.2} s | {:.2} s | - | {:.4} m/s^2 | - | {} | {found} |\n",
                ecu::time::ns_to_s(e.start_ns),
                e.duration_s(),
                e.peak_mps2.unwrap_or(0.0),
                e.kind.name(),
            );
        }
        for d in &r.decisions {
            s += &format!(
                "{head} {:.2} s | {:.2} s | {:.3} m/s^2 | {} | {:.2} s | {} | {found} |\n",
                ecu::time::ns_to_s(d.start_ns),
                ecu::time::ns_to_s(d.last_loud_ns - d.start_ns),
                d.peak_mps2,
                d.step_mps2.map_or("none (no quiet window before)".into(), |x| format!("{x:.4} m/s^2")),
                d.after_s,
                d.kind.name(),
            );
        }
    }
    s
}
