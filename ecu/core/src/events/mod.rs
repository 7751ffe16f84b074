//! Vehicle events for telematics (issue 16): harsh acceleration, braking and cornering, impacts, trips,
//! standstills, idling, engine on/off, door closing and occupants moving.
//!
//! Sans-IO and deterministic like the estimators: raw samples go to [`EventDetector::on_sample`], each
//! new [`Estimate`] to [`EventDetector::on_estimate`], finished (and, for long ones, started) events come
//! out of [`EventDetector::pop`]. Fixed-size state, no allocation per step.
//!
//! - [`config`]: the `[events]` TOML section (units in every key) and its validation.
//! - `harsh`: thresholds with hysteresis on the filter's vehicle-frame acceleration.
//! - `impact`: short high-g pulses of the raw accelerometer, told from road shocks and glitches.
//! - `engine`: the still vehicle's vibration level and dominant frequency, engine on/off.
//! - `trip`: standstill, trip and idle from the still detector and the speed.
//! - `cabin`: door closing and occupants moving from the still body's low-frequency transients and the
//!   lasting attitude step they leave (`lean`: the attitude history, a fixed ring of block means;
//!   `lean_step`: a lasting attitude step found from the level change alone, without a transient).
//! - `outbox`: the bounded queue and the per-kind rate limit (a noisy accelerometer must not storm).
//!
//! Physics, rules and the sources of every default: `docs/events.md`.

mod cabin;
pub mod config;
mod engine;
mod harsh;
mod impact;
mod lean;
mod lean_step;
mod outbox;
mod trip;

pub use config::EventsConfig;
pub use cabin::CabinDecision;

use crate::estimate::Estimate;
use crate::sample::Sample;
use serde::{Deserialize, Serialize};

/// What happened. The discriminant is the code of the CAN events frame's value table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EventKind {
    /// Forward acceleration above `harsh.acceleration_mps2`.
    HarshAcceleration = 0,
    /// Deceleration above `harsh.braking_mps2`.
    HarshBraking = 1,
    /// Lateral acceleration above `harsh.cornering_mps2`.
    HarshCornering = 2,
    /// A short high-g pulse (collision).
    Impact = 3,
    /// A trip: from the departure to the start of the standstill that ended it.
    Trip = 4,
    /// The vehicle stopped.
    Standstill = 5,
    /// Stopped with the engine running.
    Idle = 6,
    /// The engine's vibration appeared while stopped.
    EngineOn = 7,
    /// The engine's vibration went away while stopped.
    EngineOff = 8,
    /// A short jolt of the stopped body (a door slammed shut).
    DoorClosed = 9,
    /// A longer shift or rocking of the stopped body (people getting in, out, or moving).
    OccupantsMoving = 10,
}

impl EventKind {
    /// Number of kinds.
    pub const COUNT: usize = 11;
    /// Every kind, in code order.
    pub const ALL: [EventKind; Self::COUNT] = [
        EventKind::HarshAcceleration,
        EventKind::HarshBraking,
        EventKind::HarshCornering,
        EventKind::Impact,
        EventKind::Trip,
        EventKind::Standstill,
        EventKind::Idle,
        EventKind::EngineOn,
        EventKind::EngineOff,
        EventKind::DoorClosed,
        EventKind::OccupantsMoving,
    ];

    /// The kind in words, for people.
    pub const fn name(self) -> &'static str {
        match self {
            EventKind::HarshAcceleration => "harsh acceleration",
            EventKind::HarshBraking => "harsh braking",
            EventKind::HarshCornering => "harsh cornering",
            EventKind::Impact => "impact",
            EventKind::Trip => "trip",
            EventKind::Standstill => "standstill",
            EventKind::Idle => "idle",
            EventKind::EngineOn => "engine on",
            EventKind::EngineOff => "engine off",
            EventKind::DoorClosed => "door closed",
            EventKind::OccupantsMoving => "occupants moving",
        }
    }

    /// The code of the CAN value table.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The kind of a code.
    pub fn from_code(c: u8) -> Option<Self> {
        Self::ALL.get(usize::from(c)).copied()
    }
}

/// One event record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// What happened.
    pub kind: EventKind,
    /// Start, ns (the recording's clock).
    pub start_ns: i64,
    /// End, ns; None in the record that announces a long event (trip, standstill, idle) at its start.
    pub end_ns: Option<i64>,
    /// Peak, m/s^2: the acceleration for harsh events and impacts, the transient for door and occupant
    /// events, the vibration RMS for engine on/off; None for trips, standstills and idles.
    pub peak_mps2: Option<f64>,
    /// Direction of the peak acceleration in the vehicle's horizontal plane, rad, clockwise from
    /// forward (`atan2(y, x)` in FRD: 0 forward, pi/2 right, +-pi backward); for harsh and impact events.
    pub direction_rad: Option<f64>,
    /// Speed at the start, m/s.
    pub speed_at_start_mps: f64,
}

impl Event {
    /// Duration, s (0 for a start record).
    pub fn duration_s(&self) -> f64 {
        self.end_ns
            .map_or(0.0, |e| crate::time::ns_to_s(e - self.start_ns))
    }
}

/// Counters of the detector (what it dropped and why).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct EventStats {
    /// Events reported, per kind (indexed by [`EventKind::code`]); start records not counted.
    pub reported: [u64; EventKind::COUNT],
    /// Events over the rate limit, per kind (not reported).
    pub suppressed: [u64; EventKind::COUNT],
    /// Records lost because nobody popped the queue.
    pub queue_overflows: u64,
    /// Pulses above the impact threshold that were mostly vertical (potholes, kerbs, speed bumps).
    pub road_shocks: u64,
    /// Pulses above the impact threshold shorter than `impact.min_duration_s` (spikes, glitches).
    pub short_pulses: u64,
    /// Pulses above the impact threshold longer than `impact.max_duration_s`.
    pub long_pulses: u64,
    /// Cabin transients judged by their length alone: no quiet attitude window before them (they
    /// started within `cabin.lean_lookback_s` plus `cabin.lean_window_s` of the stop, or of a transient).
    pub cabin_without_lean: u64,
    /// Occupants moving found by the attitude-step rule alone (`cabin.step_rule`: a lasting lean with no
    /// occupants-moving transient in its windows).
    pub cabin_lean_steps: u64,
}

/// The detector.
#[derive(Debug, Clone)]
pub struct EventDetector {
    harsh: harsh::Harsh,
    impact: impact::Impact,
    engine: engine::Engine,
    trip: trip::Trip,
    cabin: cabin::Cabin,
    out: outbox::Outbox,
    speed_mps: f64,
}

impl EventDetector {
    /// A detector with a validated configuration.
    pub fn new(cfg: EventsConfig) -> crate::Result<Self> {
        cfg.validate()?;
        Ok(Self {
            harsh: harsh::Harsh::new(cfg.harsh),
            impact: impact::Impact::new(cfg.impact),
            engine: engine::Engine::new(cfg.engine),
            trip: trip::Trip::new(cfg.trip),
            cabin: cabin::Cabin::new(cfg.cabin),
            out: outbox::Outbox::new(cfg.rate_limit),
            speed_mps: 0.0,
        })
    }

    /// A raw sample (the accelerometer feeds impacts, engine vibration and cabin transients).
    pub fn on_sample(&mut self, s: &Sample) {
        if let Sample::Imu(i) = s {
            let stopped = self.trip.is_stopped();
            self.impact
                .on_imu(i.t_ns, &i.accel_frd_mps2, self.speed_mps, &mut self.out);
            self.engine
                .on_imu(i.t_ns, &i.accel_frd_mps2, stopped, &mut self.out);
            self.cabin
                .on_imu(i.t_ns, &i.accel_frd_mps2, stopped, &mut self.out);
        }
    }

    /// The estimator's output after a sample (harsh events, standstill, trip, idle).
    pub fn on_estimate(&mut self, e: &Estimate) {
        self.speed_mps = e.speed_mps;
        if let Some(a) = e.accel_frd_mps2 {
            self.harsh.on_accel(e.t_ns, &a, e.speed_mps, &mut self.out);
        }
        let aligned = e.mode != crate::estimate::Mode::Aligning;
        self.trip.on_estimate(e.t_ns, e.speed_mps, e.still, aligned, self.engine.running(), &mut self.out);
    }

    /// The next event record, oldest first.
    pub fn pop(&mut self) -> Option<Event> {
        self.out.pop()
    }

    /// Counters.
    pub fn stats(&self) -> EventStats {
        let mut s = self.out.stats();
        self.impact.count_into(&mut s);
        self.cabin.count_into(&mut s);
        s
    }

    /// The still vehicle's engine vibration: RMS m/s^2 and dominant frequency Hz.
    pub fn vibration(&self) -> (f64, f64) {
        self.engine.vibration()
    }

    /// Whether the engine runs, as far as the vibration tells (None: not decided yet).
    pub fn engine_running(&self) -> Option<bool> {
        self.engine.running()
    }

    /// The cabin detector's transients judged so far and the features of the latest judgement
    /// (diagnostics for the evaluation).
    pub fn cabin_decision(&self) -> (u64, Option<CabinDecision>) {
        self.cabin.last_decision()
    }

    /// The cabin detector's residual (low-passed specific force minus its resting value) at the latest
    /// sample, m/s^2; None while it does not judge (moving, or within `cabin.settle_s` of the stop).
    pub fn cabin_residual(&self) -> Option<f64> {
        self.cabin.residual()
    }
}

/// Gain of a first-order low-pass with time constant `tau_s` over a step of `dt_s`.
pub(crate) fn lp_gain(dt_s: f64, tau_s: f64) -> f64 {
    if dt_s <= 0.0 {
        0.0
    } else {
        1.0 - (-dt_s / tau_s).exp()
    }
}

/// Time constant of a first-order filter with corner `hz`, s.
pub(crate) fn tau_of_hz(hz: f64) -> f64 {
    1.0 / (core::f64::consts::TAU * hz)
}

/// Step from the last time, s (0 for the first sample or a step back).
pub(crate) fn step_s(last_ns: &mut Option<i64>, t_ns: i64) -> f64 {
    let dt = last_ns.map_or(0.0, |l| crate::time::ns_to_s((t_ns - l).max(0)));
    *last_ns = Some(t_ns);
    dt
}
