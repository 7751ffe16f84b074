//! The vehicle event detector (`ecu::events`, docs/events.md) on recorded drives, scored
//! against labels computed from the drive's reference trajectory (issue #16, item 3).
//!
//! Detections: the production fusion filter (`fusion-ekf`, default configuration) runs over the drive's
//! input stream (`cosim::bench::input_stream`: IMU, GNSS at 1 Hz, wheels, yaw rate, magnetometer); the
//! detector sees every accepted sample and the estimate after each IMU sample, as in navd.
//! Labels: the same rules with the same thresholds applied to the reference: its speed |v_h| and
//! along-track acceleration d|v_h|/dt, its lateral acceleration |v_h| d(course)/dt (course from the
//! reference velocity, above 1 m/s), by central differences between reference epochs. Nobody chose them
//! by looking at the detector's output.
//!
//! A detection matches a label of the same kind when their intervals overlap (for start records of trips:
//! starts within 5 s); one to one, in time order. Printed: a Markdown table per drive and threshold set.
//!
//! The command: `cargo run -p cosim --bin events_eval -- --drive /tmp/ev-rtk --drive /tmp/ev-comma`.

pub mod cabin;
pub mod sim;

use crate::bench::input_stream;
use crate::drive::{Drive, TruthSample};
use crate::error::{CosimError, Result};
use ecu::events::{Event, EventDetector, EventKind, EventStats, EventsConfig};
use ecu::{Estimate, EstimatorConfig, EstimatorKind, Mode};

fn invalid(e: ecu::Error) -> CosimError {
    CosimError::Invalid(e.to_string())
}

/// The drive's input stream as the core's samples (vehicle frame, GNSS at 1 Hz, time ordered).
pub fn drive_samples(d: &Drive) -> Vec<ecu::Sample> {
    input_stream(d)
}

/// The event kinds scored against the reference.
pub const KINDS: [EventKind; 5] = [
    EventKind::HarshAcceleration,
    EventKind::HarshBraking,
    EventKind::HarshCornering,
    EventKind::Standstill,
    EventKind::Trip,
];

/// The default configuration with the harsh thresholds scaled by `s`.
pub fn scaled(s: f64) -> EventsConfig {
    let mut c = EventsConfig::default();
    c.harsh.acceleration_mps2 *= s;
    c.harsh.braking_mps2 *= s;
    c.harsh.cornering_mps2 *= s;
    c
}

/// Ended records of the scored kinds (trips: their start records, a drive rarely ends a trip).
fn keep(e: &Event) -> bool {
    KINDS.contains(&e.kind) && (e.end_ns.is_some() != (e.kind == EventKind::Trip))
}

fn drain(d: &mut EventDetector, out: &mut Vec<Event>) {
    while let Some(e) = d.pop() {
        if keep(&e) {
            out.push(e);
        }
    }
}

/// What the detector did over a drive.
#[derive(Debug, Clone, Default)]
pub struct Run {
    /// Every record, in the order they came out.
    pub events: Vec<Event>,
    /// The engine state the vibration told at the end (None: never decided, e.g. never stopped).
    pub engine_running: Option<bool>,
    /// Vibration RMS (m/s^2) and dominant frequency (Hz) at the last standstill.
    pub stopped_vibration: Option<(f64, f64)>,
    /// The detector's counters at the end.
    pub stats: EventStats,
}

/// The detector fed by the fusion filter (default configuration) over a drive's samples, as in navd:
/// each accepted sample, and the estimate after each IMU sample.
pub fn run_detector(samples: &[ecu::Sample], cfg: EventsConfig) -> Result<Run> {
    run_detector_with(samples, cfg, |_, _| {})
}

/// As [`run_detector`], calling `on_imu(t_ns, detector)` after each accepted IMU sample has reached the
/// detector (to read its diagnostics).
pub fn run_detector_with(
    samples: &[ecu::Sample],
    cfg: EventsConfig,
    mut on_imu: impl FnMut(i64, &EventDetector),
) -> Result<Run> {
    let mut est =
        ecu::build(EstimatorKind::FusionEkf, &EstimatorConfig::default()).map_err(invalid)?;
    let mut det = EventDetector::new(cfg).map_err(invalid)?;
    let mut run = Run::default();
    for s in samples {
        if est.process(s).is_ok() {
            det.on_sample(s);
            if matches!(s, ecu::Sample::Imu(_)) {
                let e = est.estimate();
                det.on_estimate(&e);
                if e.still == Some(true) {
                    run.stopped_vibration = Some(det.vibration());
                }
                on_imu(e.t_ns, &det);
            }
        }
        while let Some(e) = det.pop() {
            run.events.push(e);
        }
    }
    run.engine_running = det.engine_running();
    run.stats = det.stats();
    Ok(run)
}

/// The scored records of [`run_detector`], and the number of engine-off records (none may appear on a
/// drive whose engine runs throughout).
pub fn detect(samples: &[ecu::Sample], cfg: EventsConfig) -> Result<(Vec<Event>, usize)> {
    let all = run_detector(samples, cfg)?.events;
    let engine_off = all
        .iter()
        .filter(|e| e.kind == EventKind::EngineOff)
        .count();
    Ok((all.into_iter().filter(keep).collect(), engine_off))
}

/// The labels: the same rules on the reference's speed and acceleration.
pub fn label(truth: &[TruthSample], cfg: EventsConfig) -> Result<Vec<Event>> {
    let mut det = EventDetector::new(cfg).map_err(invalid)?;
    let mut out = Vec::new();
    let v: Vec<(i64, f64, f64)> = truth
        .iter()
        .filter_map(|t| {
            t.vel_ned_mps
                .map(|v| (t.t_ns, v[0].hypot(v[1]), v[1].atan2(v[0])))
        })
        .collect();
    for w in v.windows(3) {
        let ((t0, s0, c0), (t1, s1, _), (t2, s2, c2)) = (w[0], w[1], w[2]);
        let dt = ecu::time::ns_to_s(t2 - t0);
        if dt <= 0.0 || dt > 2.0 {
            continue;
        }
        let along = (s2 - s0) / dt;
        let lateral = if s0 > 1.0 && s2 > 1.0 {
            s1 * ecu::estimate::wrap_pi(c2 - c0) / dt
        } else {
            0.0
        };
        let e = Estimate {
            t_ns: t1,
            mode: Mode::GnssAided,
            speed_mps: s1,
            accel_frd_mps2: Some([along, lateral, 0.0]),
            ..Estimate::default()
        };
        det.on_estimate(&e);
        drain(&mut det, &mut out);
    }
    Ok(out)
}

/// Detections against labels of one kind.
#[derive(Debug, Default, Clone, Copy)]
pub struct Score {
    /// Labels from the reference.
    pub labels: usize,
    /// Detections.
    pub detections: usize,
    /// Detections matched one to one with a label.
    pub matched: usize,
    /// Sum over the matches of |start detected - start labelled|, s.
    pub start_err_s: f64,
    /// Sum over the matches of |end detected - end labelled|, s.
    pub end_err_s: f64,
}

fn overlaps(a: &Event, b: &Event) -> bool {
    match (a.end_ns, b.end_ns) {
        (Some(ae), Some(be)) => a.start_ns <= be && b.start_ns <= ae,
        _ => (a.start_ns - b.start_ns).abs() <= 5_000_000_000,
    }
}

/// Matches detections and labels of `kind` one to one in time order.
pub fn score(kind: EventKind, det: &[Event], lab: &[Event]) -> Score {
    let d: Vec<&Event> = det.iter().filter(|e| e.kind == kind).collect();
    let l: Vec<&Event> = lab.iter().filter(|e| e.kind == kind).collect();
    let mut used = vec![false; l.len()];
    let mut s = Score {
        labels: l.len(),
        detections: d.len(),
        ..Score::default()
    };
    for e in &d {
        if let Some(k) = (0..l.len()).find(|&k| !used[k] && overlaps(e, l[k])) {
            used[k] = true;
            s.matched += 1;
            s.start_err_s += ecu::time::ns_to_s(e.start_ns - l[k].start_ns).abs();
            if let (Some(a), Some(b)) = (e.end_ns, l[k].end_ns) {
                s.end_err_s += ecu::time::ns_to_s(a - b).abs();
            }
        }
    }
    s
}

/// `a / b` with two decimals, `-` when `b` is 0.
pub fn ratio(a: usize, b: usize) -> String {
    if b == 0 {
        "-".into()
    } else {
        format!("{:.2}", a as f64 / b as f64)
    }
}
