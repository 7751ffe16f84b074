//! The `[events]` configuration: thresholds with units in every key, validated once
//! ([`EventsConfig::validate`]). Defaults and their sources: `docs/events.md`.

use crate::error::{Result, ensure};
use serde::{Deserialize, Serialize};

/// Standard gravity, m/s^2 (the "g" of the telematics thresholds quoted in g).
pub const G0_MPS2: f64 = crate::sample::STANDARD_GRAVITY_MPS2;

/// Harsh acceleration, braking and cornering on the filter's vehicle-frame acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HarshConfig {
    /// Forward acceleration that starts a harsh acceleration, m/s^2.
    pub acceleration_mps2: f64,
    /// Deceleration (magnitude of the negative forward acceleration) that starts a harsh braking, m/s^2.
    pub braking_mps2: f64,
    /// Lateral acceleration (either side) that starts a harsh cornering, m/s^2.
    pub cornering_mps2: f64,
    /// The event ends when the acceleration falls below this fraction of its threshold (hysteresis).
    pub end_fraction: f64,
    /// Time above the threshold before it counts, s (shorter excursions are dropped).
    pub min_duration_s: f64,
    /// Minimum speed at the start of a harsh acceleration or braking, m/s.
    pub min_speed_mps: f64,
    /// Minimum speed at the start of a harsh cornering, m/s.
    pub cornering_min_speed_mps: f64,
}

impl Default for HarshConfig {
    fn default() -> Self {
        Self {
            acceleration_mps2: 2.5,
            braking_mps2: 2.7,
            cornering_mps2: 3.4,
            end_fraction: 0.8,
            min_duration_s: 0.2,
            min_speed_mps: 10.0 / 3.6,
            cornering_min_speed_mps: 30.0 / 3.6,
        }
    }
}

/// Impact: a short high-g pulse of the raw accelerometer about its slow mean.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImpactConfig {
    /// Peak of the horizontal pulse that makes an impact, m/s^2.
    pub threshold_mps2: f64,
    /// Shortest pulse (time above half the threshold) that is an impact, s.
    pub min_duration_s: f64,
    /// Longest pulse that is an impact, s (longer: a manoeuvre, not a shock).
    pub max_duration_s: f64,
    /// Time constant of the slow mean (gravity and driving acceleration) the pulse is measured from, s.
    pub baseline_tau_s: f64,
}

impl Default for ImpactConfig {
    fn default() -> Self {
        Self {
            threshold_mps2: 2.0 * G0_MPS2,
            min_duration_s: 0.02,
            max_duration_s: 0.3,
            baseline_tau_s: 1.0,
        }
    }
}

/// Standstill, trip and idle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TripConfig {
    /// Speed under which the vehicle counts as stopped when the estimator has no still detector, m/s.
    pub still_speed_mps: f64,
    /// Time stopped before a standstill is reported, s.
    pub standstill_min_s: f64,
    /// Speed that starts a trip, m/s.
    pub start_speed_mps: f64,
    /// Time above `start_speed_mps` before a trip starts, s.
    pub start_min_s: f64,
    /// Time stopped that ends a trip (the trip ends at the start of that standstill), s.
    pub stop_min_s: f64,
    /// Time stopped with the engine running before an idle is reported, s.
    pub idle_min_s: f64,
}

impl Default for TripConfig {
    fn default() -> Self {
        Self {
            still_speed_mps: 0.2,
            standstill_min_s: 3.0,
            start_speed_mps: 5.0 / 3.6,
            start_min_s: 5.0,
            stop_min_s: 180.0,
            idle_min_s: 120.0,
        }
    }
}

/// Engine on and off from the still vehicle's vibration (the raw accelerometer above `high_pass_hz`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EngineConfig {
    /// Corner of the high-pass that keeps the engine's vibration and drops body motion, Hz.
    pub high_pass_hz: f64,
    /// Time constant of the vibration level (RMS) and of its dominant frequency, s.
    pub level_tau_s: f64,
    /// Vibration RMS above which the engine runs, m/s^2 (of the high-passed signal: at a 100 Hz IMU rate
    /// about 0.48 of the body's RMS at a 25-30 Hz idle, docs/events.md).
    pub on_level_mps2: f64,
    /// Vibration RMS under which the engine is off, m/s^2 (hysteresis: below `on_level_mps2`).
    pub off_level_mps2: f64,
    /// Lowest dominant vibration frequency of a running engine (zero crossings of the high-passed
    /// signal), Hz: slower shaking (a person moving) does not turn the engine on.
    pub min_frequency_hz: f64,
    /// Time the level must stay across a threshold before the state changes, s.
    pub hold_s: f64,
}

impl Default for EngineConfig {
    fn default() -> Self {
        Self {
            high_pass_hz: 8.0,
            level_tau_s: 0.25,
            on_level_mps2: 0.025,
            off_level_mps2: 0.015,
            min_frequency_hz: 8.0,
            hold_s: 2.0,
        }
    }
}

/// Door closing and occupants moving: transients of the still vehicle's low-passed specific force
/// (attitude of the body on its suspension, and its shaking).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CabinConfig {
    /// Low-pass corner of the transient signal (drops the engine's vibration), Hz.
    pub low_pass_hz: f64,
    /// Time constant of the resting specific force the transient is measured from, s.
    pub baseline_tau_s: f64,
    /// Transient that starts a cabin event, m/s^2.
    pub threshold_mps2: f64,
    /// Longest transient that is a door closing (a slam), s; longer ones are occupants moving.
    pub door_max_duration_s: f64,
    /// Quiet time (below half the threshold) that ends a transient, s.
    pub quiet_s: f64,
    /// Time after a stop before transients count, s (the body settles on its suspension).
    pub settle_s: f64,
    /// Length of the windows before and after a transient whose mean specific forces are compared, s.
    pub lean_window_s: f64,
    /// How long before the transient's start the window before it ends, s (a person loads the
    /// suspension for seconds before the bump of sitting down).
    pub lean_lookback_s: f64,
    /// Change of the mean specific force (the body's attitude) that makes a transient occupants
    /// moving, m/s^2 (0.01 m/s^2 is a roll of 0.06 deg); also the smallest step of the step rule.
    pub lean_step_mps2: f64,
    /// Also report a lasting attitude step found from the level change alone, without a transient.
    pub step_rule: bool,
    /// Step rule: the time the weight takes to come on, between the window before and the window
    /// after, s.
    pub step_transition_s: f64,
    /// Step rule: how long after the window after a second window must still show the new level, s.
    pub step_hold_s: f64,
    /// Step rule: the largest change from the window after to the one `step_hold_s` later, as a
    /// fraction of the step (a drift changes on; a step stays).
    pub step_lasting_fraction: f64,
    /// Step rule: the step must also reach this many times the noise of a difference of two window
    /// means, measured on the still car from the scatter of its 0.25 s block means.
    pub step_noise_factor: f64,
}

impl Default for CabinConfig {
    fn default() -> Self {
        Self {
            low_pass_hz: 5.0,
            baseline_tau_s: 5.0,
            threshold_mps2: 0.15,
            door_max_duration_s: 0.6,
            quiet_s: 0.3,
            settle_s: 3.0,
            lean_window_s: 1.0,
            lean_lookback_s: 3.0,
            lean_step_mps2: 0.01,
            step_rule: true,
            step_transition_s: 3.0,
            step_hold_s: 3.0,
            step_lasting_fraction: 0.5,
            step_noise_factor: 6.0,
        }
    }
}

/// Rate limit per event kind: at most `max_per_window` events in `window_s`; the rest are counted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RateLimitConfig {
    /// Window, s.
    pub window_s: f64,
    /// Events of one kind allowed per window.
    pub max_per_window: u32,
}

impl Default for RateLimitConfig {
    fn default() -> Self {
        Self {
            window_s: 60.0,
            max_per_window: 6,
        }
    }
}

/// The `[events]` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EventsConfig {
    /// Run the detector at all.
    pub enabled: bool,
    /// Harsh driving.
    pub harsh: HarshConfig,
    /// Impacts.
    pub impact: ImpactConfig,
    /// Standstill, trip, idle.
    pub trip: TripConfig,
    /// Engine on/off.
    pub engine: EngineConfig,
    /// Door and occupants.
    pub cabin: CabinConfig,
    /// Rate limit.
    pub rate_limit: RateLimitConfig,
}

impl Default for EventsConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            harsh: HarshConfig::default(),
            impact: ImpactConfig::default(),
            trip: TripConfig::default(),
            engine: EngineConfig::default(),
            cabin: CabinConfig::default(),
            rate_limit: RateLimitConfig::default(),
        }
    }
}

fn pos(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn non_neg(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

impl EventsConfig {
    /// Check every value once; the error names the key.
    pub fn validate(&self) -> Result<()> {
        let h = &self.harsh;
        ensure(
            pos(h.acceleration_mps2),
            "events.harsh.acceleration_mps2",
            "must be > 0 m/s^2",
        )?;
        ensure(
            pos(h.braking_mps2),
            "events.harsh.braking_mps2",
            "must be > 0 m/s^2",
        )?;
        ensure(
            pos(h.cornering_mps2),
            "events.harsh.cornering_mps2",
            "must be > 0 m/s^2",
        )?;
        ensure(
            h.end_fraction.is_finite() && h.end_fraction > 0.0 && h.end_fraction <= 1.0,
            "events.harsh.end_fraction",
            "must be within (0, 1]",
        )?;
        ensure(
            non_neg(h.min_duration_s),
            "events.harsh.min_duration_s",
            "must be >= 0 s",
        )?;
        ensure(
            non_neg(h.min_speed_mps),
            "events.harsh.min_speed_mps",
            "must be >= 0 m/s",
        )?;
        ensure(
            non_neg(h.cornering_min_speed_mps),
            "events.harsh.cornering_min_speed_mps",
            "must be >= 0 m/s",
        )?;
        let i = &self.impact;
        ensure(
            pos(i.threshold_mps2),
            "events.impact.threshold_mps2",
            "must be > 0 m/s^2",
        )?;
        ensure(
            non_neg(i.min_duration_s),
            "events.impact.min_duration_s",
            "must be >= 0 s",
        )?;
        ensure(
            pos(i.max_duration_s) && i.max_duration_s > i.min_duration_s,
            "events.impact.max_duration_s",
            "must be > min_duration_s",
        )?;
        ensure(
            pos(i.baseline_tau_s),
            "events.impact.baseline_tau_s",
            "must be > 0 s",
        )?;
        let t = &self.trip;
        ensure(
            pos(t.still_speed_mps),
            "events.trip.still_speed_mps",
            "must be > 0 m/s",
        )?;
        ensure(
            non_neg(t.standstill_min_s),
            "events.trip.standstill_min_s",
            "must be >= 0 s",
        )?;
        ensure(
            pos(t.start_speed_mps) && t.start_speed_mps > t.still_speed_mps,
            "events.trip.start_speed_mps",
            "must be > still_speed_mps",
        )?;
        ensure(
            non_neg(t.start_min_s),
            "events.trip.start_min_s",
            "must be >= 0 s",
        )?;
        ensure(
            non_neg(t.stop_min_s) && t.stop_min_s >= t.standstill_min_s,
            "events.trip.stop_min_s",
            "must be >= standstill_min_s",
        )?;
        ensure(
            non_neg(t.idle_min_s),
            "events.trip.idle_min_s",
            "must be >= 0 s",
        )?;
        let e = &self.engine;
        ensure(
            pos(e.high_pass_hz),
            "events.engine.high_pass_hz",
            "must be > 0 Hz",
        )?;
        ensure(
            pos(e.level_tau_s),
            "events.engine.level_tau_s",
            "must be > 0 s",
        )?;
        ensure(
            pos(e.on_level_mps2),
            "events.engine.on_level_mps2",
            "must be > 0 m/s^2",
        )?;
        ensure(
            pos(e.off_level_mps2) && e.off_level_mps2 < e.on_level_mps2,
            "events.engine.off_level_mps2",
            "must be > 0 and < on_level_mps2",
        )?;
        ensure(
            non_neg(e.min_frequency_hz),
            "events.engine.min_frequency_hz",
            "must be >= 0 Hz",
        )?;
        ensure(non_neg(e.hold_s), "events.engine.hold_s", "must be >= 0 s")?;
        let c = &self.cabin;
        ensure(
            pos(c.low_pass_hz),
            "events.cabin.low_pass_hz",
            "must be > 0 Hz",
        )?;
        ensure(
            pos(c.baseline_tau_s),
            "events.cabin.baseline_tau_s",
            "must be > 0 s",
        )?;
        ensure(
            pos(c.threshold_mps2),
            "events.cabin.threshold_mps2",
            "must be > 0 m/s^2",
        )?;
        ensure(
            pos(c.door_max_duration_s),
            "events.cabin.door_max_duration_s",
            "must be > 0 s",
        )?;
        ensure(pos(c.quiet_s), "events.cabin.quiet_s", "must be > 0 s")?;
        ensure(non_neg(c.settle_s), "events.cabin.settle_s", "must be >= 0 s")?;
        let room = super::lean::HISTORY_S - super::lean::BLOCK_S;
        ensure(
            pos(c.lean_window_s) && c.lean_window_s >= super::lean::BLOCK_S,
            "events.cabin.lean_window_s",
            "must be >= 0.25 s (one block of the attitude history)",
        )?;
        ensure(
            non_neg(c.lean_lookback_s) && c.lean_lookback_s + c.lean_window_s <= room,
            "events.cabin.lean_lookback_s",
            "must be >= 0 s, and with lean_window_s at most 11.75 s (the attitude history kept)",
        )?;
        ensure(
            pos(c.lean_step_mps2),
            "events.cabin.lean_step_mps2",
            "must be > 0 m/s^2",
        )?;
        ensure(
            pos(c.step_transition_s),
            "events.cabin.step_transition_s",
            "must be > 0 s",
        )?;
        ensure(
            pos(c.step_hold_s)
                && 2.0 * (c.step_hold_s + c.lean_window_s) + c.step_transition_s <= room,
            "events.cabin.step_hold_s",
            "must be > 0 s, and twice it and lean_window_s with step_transition_s at most 11.75 s (the attitude history kept)",
        )?;
        ensure(
            c.step_lasting_fraction.is_finite() && c.step_lasting_fraction > 0.0 && c.step_lasting_fraction < 1.0,
            "events.cabin.step_lasting_fraction",
            "must be within (0, 1)",
        )?;
        ensure(
            non_neg(c.step_noise_factor),
            "events.cabin.step_noise_factor",
            "must be >= 0",
        )?;
        let r = &self.rate_limit;
        ensure(
            pos(r.window_s),
            "events.rate_limit.window_s",
            "must be > 0 s",
        )?;
        ensure(
            r.max_per_window >= 1,
            "events.rate_limit.max_per_window",
            "must be >= 1",
        )?;
        Ok(())
    }
}
