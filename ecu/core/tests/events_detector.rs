//! The event detector on synthetic signals: one test per event type, the storm case, the config.

use ecu::events::{Event, EventDetector, EventKind, EventsConfig};
use ecu::rng::Xoshiro256pp;
use ecu::{Estimate, ImuSample, Mode, Sample};

const G: f64 = ecu::sample::STANDARD_GRAVITY_MPS2;

/// Drives the detector: an IMU sample and an estimate at each step.
struct Rig {
    det: EventDetector,
    t_ns: i64,
    dt_ns: i64,
    events: Vec<Event>,
}

impl Rig {
    fn new(rate_hz: i64) -> Self {
        Self::with(EventsConfig::default(), rate_hz)
    }
    fn with(cfg: EventsConfig, rate_hz: i64) -> Self {
        Self {
            det: EventDetector::new(cfg).unwrap(),
            t_ns: 1_000_000_000,
            dt_ns: 1_000_000_000 / rate_hz,
            events: Vec::new(),
        }
    }
    fn t(&self) -> f64 {
        self.t_ns as f64 * 1e-9
    }
    /// One step: raw specific force `f`, the filter's vehicle-frame acceleration `a`, speed, still.
    fn step(&mut self, f: [f64; 3], a: Option<[f64; 3]>, speed: f64, still: bool) {
        self.t_ns += self.dt_ns;
        self.det.on_sample(&Sample::Imu(ImuSample {
            t_ns: self.t_ns,
            accel_frd_mps2: f,
            gyro_frd_radps: [0.0; 3],
        }));
        let e = Estimate {
            t_ns: self.t_ns,
            mode: Mode::GnssAided,
            speed_mps: speed,
            accel_frd_mps2: a,
            still: Some(still),
            ..Estimate::default()
        };
        self.det.on_estimate(&e);
        while let Some(ev) = self.det.pop() {
            self.events.push(ev);
        }
    }
    /// `secs` of driving at `speed` with the filter's acceleration `a` (raw = a + gravity).
    fn drive(&mut self, secs: f64, a: [f64; 3], speed: f64) {
        for _ in 0..(secs * 1e9 / self.dt_ns as f64).round() as i64 {
            self.step([a[0], a[1], a[2] - G], Some(a), speed, false);
        }
    }
    /// `secs` stopped with raw specific force from `f(t)`.
    fn still(&mut self, secs: f64, f: &mut dyn FnMut(f64) -> [f64; 3]) {
        for _ in 0..(secs * 1e9 / self.dt_ns as f64).round() as i64 {
            let v = f(self.t() + self.dt_ns as f64 * 1e-9);
            self.step(v, Some([0.0; 3]), 0.0, true);
        }
    }
    fn of(&self, k: EventKind) -> Vec<Event> {
        self.events
            .iter()
            .filter(|e| e.kind == k)
            .copied()
            .collect()
    }
}

fn secs(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

fn rest() -> [f64; 3] {
    [0.0, 0.0, -G]
}

#[test]
fn harsh_braking_has_start_end_peak_direction_and_speed() {
    let mut r = Rig::new(100);
    r.drive(5.0, [0.0; 3], 15.0);
    let t0 = r.t();
    r.drive(1.0, [-4.0, 0.0, 0.0], 15.0);
    let t1 = r.t();
    r.drive(5.0, [0.0; 3], 11.0);
    let b = r.of(EventKind::HarshBraking);
    assert_eq!(b.len(), 1, "{:?}", r.events);
    let e = b[0];
    assert!(
        (secs(e.start_ns) - t0).abs() < 0.02,
        "start {} vs {t0}",
        secs(e.start_ns)
    );
    assert!(
        (secs(e.end_ns.unwrap()) - t1).abs() < 0.02,
        "end {:?} vs {t1}",
        e.end_ns
    );
    assert!((e.peak_mps2.unwrap() - 4.0).abs() < 1e-9);
    assert!((e.direction_rad.unwrap() - std::f64::consts::PI).abs() < 1e-9);
    assert!((e.speed_at_start_mps - 15.0).abs() < 1e-9);
    assert!(r.of(EventKind::HarshAcceleration).is_empty());
}

#[test]
fn harsh_excursions_shorter_than_the_minimum_duration_or_too_slow_are_dropped() {
    let mut r = Rig::new(100);
    r.drive(2.0, [0.0; 3], 15.0);
    r.drive(0.1, [-4.0, 0.0, 0.0], 15.0); // 0.1 s < 0.2 s
    r.drive(2.0, [0.0; 3], 15.0);
    r.drive(1.0, [3.0, 0.0, 0.0], 2.0); // under 10 km/h
    r.drive(2.0, [0.0; 3], 2.0);
    r.drive(1.0, [0.0, 4.0, 0.0], 5.0); // cornering under 30 km/h
    r.drive(2.0, [0.0; 3], 5.0);
    assert!(
        r.events.iter().all(|e| !matches!(
            e.kind,
            EventKind::HarshBraking | EventKind::HarshAcceleration | EventKind::HarshCornering
        )),
        "{:?}",
        r.events
    );
}

#[test]
fn hysteresis_keeps_one_acceleration_event_and_cornering_has_a_side() {
    let mut r = Rig::new(100);
    r.drive(2.0, [0.0; 3], 10.0);
    // 2.6 and 2.3 m/s^2 alternating every 0.3 s: above the end level (0.8 x 2.5 = 2.0) throughout
    for k in 0..6 {
        r.drive(0.3, [if k % 2 == 0 { 2.6 } else { 2.3 }, 0.0, 0.0], 10.0);
    }
    r.drive(2.0, [0.0; 3], 14.0);
    r.drive(1.0, [0.0, -4.5, 0.0], 14.0); // left turn: acceleration points left
    r.drive(2.0, [0.0; 3], 14.0);
    let a = r.of(EventKind::HarshAcceleration);
    assert_eq!(a.len(), 1, "{:?}", r.events);
    assert!(
        (a[0].duration_s() - 1.8).abs() < 0.02,
        "{}",
        a[0].duration_s()
    );
    assert!((a[0].peak_mps2.unwrap() - 2.6).abs() < 1e-9);
    let c = r.of(EventKind::HarshCornering);
    assert_eq!(c.len(), 1);
    assert!((c[0].direction_rad.unwrap() + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    assert!((c[0].peak_mps2.unwrap() - 4.5).abs() < 1e-9);
}

/// A rectangular pulse of `amp` (vector, m/s^2) for `secs` on top of the resting force.
fn pulse(r: &mut Rig, amp: [f64; 3], secs: f64, speed: f64) {
    for _ in 0..(secs * 1e9 / r.dt_ns as f64).round() as i64 {
        let f = rest();
        r.step(
            [f[0] + amp[0], f[1] + amp[1], f[2] + amp[2]],
            Some([0.0; 3]),
            speed,
            false,
        );
    }
}

#[test]
fn impact_is_told_from_a_pothole_a_spike_and_a_door_slam() {
    let mut r = Rig::new(1000);
    r.drive(3.0, [0.0; 3], 13.0);
    let t0 = r.t();
    pulse(&mut r, [-30.0, 10.0, 0.0], 0.06, 13.0); // frontal, a bit from the left side: 3.2 g
    r.drive(3.0, [0.0; 3], 13.0);
    pulse(&mut r, [0.0, 0.0, -35.0], 0.03, 13.0); // pothole: vertical
    r.drive(3.0, [0.0; 3], 13.0);
    pulse(&mut r, [40.0, 0.0, 0.0], 0.005, 13.0); // 5 ms spike
    r.drive(3.0, [0.0; 3], 13.0);
    pulse(&mut r, [3.0, 2.0, 1.0], 0.1, 13.0); // door-slam amplitude (0.4 g): nothing
    r.drive(3.0, [0.0; 3], 13.0);
    let i = r.of(EventKind::Impact);
    assert_eq!(i.len(), 1, "{:?}", r.events);
    let e = i[0];
    assert!((secs(e.start_ns) - t0).abs() < 0.002);
    assert!((e.duration_s() - 0.06).abs() < 0.003, "{}", e.duration_s());
    assert!(
        (e.peak_mps2.unwrap() - 1000f64.sqrt()).abs() < 0.1,
        "{:?}",
        e.peak_mps2
    );
    let dir = e.direction_rad.unwrap().to_degrees();
    assert!((dir - 10f64.atan2(-30.0).to_degrees()).abs() < 1.0, "{dir}");
    assert!((e.speed_at_start_mps - 13.0).abs() < 1e-9);
    let s = r.det.stats();
    assert_eq!((s.road_shocks, s.short_pulses), (1, 1), "{s:?}");
}

fn engine(t: f64, amp: f64, noise: &mut Xoshiro256pp) -> [f64; 3] {
    let v = amp * (std::f64::consts::TAU * 25.0 * t).sin();
    [
        0.002 * noise.normal(),
        v + 0.002 * noise.normal(),
        -G + 0.5 * v + 0.002 * noise.normal(),
    ]
}

#[test]
fn engine_on_and_off_from_the_idle_vibration_and_idle_between() {
    let mut r = Rig::new(200);
    let mut n = Xoshiro256pp::seed(7);
    r.still(10.0, &mut |t| engine(t, 0.0, &mut n));
    let t_on = r.t();
    r.still(130.0, &mut |t| engine(t, 0.1, &mut n)); // 0.079 m/s^2 RMS, 25 Hz
    let t_off = r.t();
    r.still(10.0, &mut |t| engine(t, 0.0, &mut n));
    let on = r.of(EventKind::EngineOn);
    let off = r.of(EventKind::EngineOff);
    assert_eq!((on.len(), off.len()), (1, 1), "{:?}", r.events);
    assert!(
        (secs(on[0].start_ns) - t_on).abs() < 0.5,
        "on at {} vs {t_on}",
        secs(on[0].start_ns)
    );
    assert!(
        (secs(off[0].start_ns) - t_off).abs() < 1.5,
        "off at {} vs {t_off}",
        secs(off[0].start_ns)
    );
    assert!(on[0].peak_mps2.unwrap() > 0.03);
    let (_, hz) = r.det.vibration();
    assert!(hz > 8.0);
    // idle: announced 120 s after the engine was known to run, closed when it stopped
    let idle = r.of(EventKind::Idle);
    assert_eq!(idle.len(), 2, "{idle:?}");
    assert!(idle[0].end_ns.is_none() && idle[1].end_ns.is_some());
    assert!(
        (secs(idle[1].start_ns) - (t_on + 2.0)).abs() < 1.0,
        "{}",
        secs(idle[1].start_ns)
    );
    assert!(idle[1].duration_s() > 120.0);
}

#[test]
fn slow_shaking_does_not_turn_the_engine_on() {
    let mut r = Rig::new(200);
    let mut n = Xoshiro256pp::seed(8);
    r.still(10.0, &mut |t| engine(t, 0.0, &mut n));
    // 2 Hz rocking of 0.3 m/s^2: people moving, not an engine (high-passed at 8 Hz, crossings at 2 Hz)
    r.still(20.0, &mut |t| {
        let mut f = engine(t, 0.0, &mut n);
        f[1] += 0.3 * (std::f64::consts::TAU * 2.0 * t).sin();
        f
    });
    assert!(r.of(EventKind::EngineOn).is_empty(), "{:?}", r.events);
    assert_eq!(r.det.engine_running(), Some(false));
}

#[test]
fn trip_and_standstill_records_with_their_times() {
    let mut r = Rig::new(50);
    r.still(10.0, &mut |_| rest());
    let depart = r.t();
    r.drive(60.0, [0.0; 3], 10.0);
    let stop = r.t();
    r.still(200.0, &mut |_| rest());
    let trip = r.of(EventKind::Trip);
    assert_eq!(trip.len(), 2, "{trip:?}");
    assert!(trip[0].end_ns.is_none());
    let t = trip[1];
    assert!(
        (secs(t.start_ns) - depart).abs() < 0.05,
        "{} vs {depart}",
        secs(t.start_ns)
    );
    assert!((secs(t.end_ns.unwrap()) - stop).abs() < 0.05);
    let st = r.of(EventKind::Standstill);
    // first standstill: start record, end record at the departure; second: start record only (ongoing)
    assert_eq!(st.len(), 3, "{st:?}");
    assert!((secs(st[1].end_ns.unwrap()) - depart).abs() < 0.05);
    assert!((secs(st[2].start_ns) - stop).abs() < 0.05);
}

#[test]
fn door_slam_and_occupant_moving_from_the_still_body() {
    let mut r = Rig::new(100);
    r.still(10.0, &mut |_| rest());
    let t_door = r.t();
    // a slam: 1.5 m/s^2 fore-aft jolt for 0.1 s
    r.still(0.1, &mut |_| [1.5, 0.0, -G]);
    r.still(10.0, &mut |_| rest());
    let t_in = r.t();
    // a person getting in: the body leans 1.5 deg to the right over 1 s and stays there
    r.still(20.0, &mut |t| {
        let lean = (1.5f64.to_radians() * ((t - t_in) / 1.0).min(1.0)).sin();
        [0.0, -G * lean, -G]
    });
    let d = r.of(EventKind::DoorClosed);
    let o = r.of(EventKind::OccupantsMoving);
    assert_eq!((d.len(), o.len()), (1, 1), "{:?}", r.events);
    assert!((secs(d[0].start_ns) - t_door).abs() < 0.05);
    assert!(d[0].peak_mps2.unwrap() > 0.5);
    assert!(
        (secs(o[0].start_ns) - t_in).abs() < 1.0,
        "{}",
        secs(o[0].start_ns)
    );
    assert!(o[0].duration_s() > 0.6);
}

#[test]
fn a_noisy_or_saturated_accelerometer_does_not_storm() {
    let mut r = Rig::new(500);
    let mut n = Xoshiro256pp::seed(9);
    r.drive(2.0, [0.0; 3], 20.0);
    // 120 s of 60 ms pulses every 0.5 s, clipped at the 16 g full scale, random horizontal direction
    for _ in 0..240 {
        let ang = std::f64::consts::TAU * n.uniform();
        pulse(
            &mut r,
            [156.9 * ang.cos(), 156.9 * ang.sin(), 0.0],
            0.06,
            20.0,
        );
        r.drive(0.44, [0.0; 3], 20.0);
    }
    let s = r.det.stats();
    let i = r.of(EventKind::Impact).len();
    assert!(i <= 2 * 6 + 6, "{i} impacts");
    assert!(i >= 6, "{i}: the first ones are real and reported");
    assert_eq!(
        i as u64 + s.suppressed[EventKind::Impact.code() as usize],
        240,
        "{s:?}"
    );
    // and white noise of 3 m/s^2 on the filter's acceleration (a broken filter input) is limited too
    let mut r = Rig::new(100);
    for _ in 0..12_000 {
        let a = [3.0 * n.normal(), 3.0 * n.normal(), 0.0];
        r.step([a[0], a[1], -G], Some(a), 20.0, false);
    }
    let s = r.det.stats();
    for k in [
        EventKind::HarshAcceleration,
        EventKind::HarshBraking,
        EventKind::HarshCornering,
    ] {
        assert!(r.of(k).len() <= 6 * 2 + 6, "{k:?}: {}", r.of(k).len());
        assert_eq!(r.of(k).len() as u64, s.reported[k.code() as usize]);
    }
}

#[test]
fn config_is_toml_with_units_and_validated() {
    let cfg: EventsConfig =
        toml::from_str("[harsh]\nbraking_mps2 = 3.5\n[rate_limit]\nmax_per_window = 3\n").unwrap();
    assert_eq!(cfg.harsh.braking_mps2, 3.5);
    assert_eq!(
        cfg.harsh.acceleration_mps2,
        EventsConfig::default().harsh.acceleration_mps2
    );
    assert!(toml::from_str::<EventsConfig>("[harsh]\nbraking_g = 0.3\n").is_err());
    let mut bad = EventsConfig::default();
    bad.engine.off_level_mps2 = 0.1; // above the on level
    let e = EventDetector::new(bad).unwrap_err().to_string();
    assert!(e.contains("events.engine.off_level_mps2"), "{e}");
    for code in 0..EventKind::COUNT as u8 {
        assert_eq!(EventKind::from_code(code).unwrap().code(), code);
    }
    assert_eq!(EventKind::from_code(EventKind::COUNT as u8), None);
}

#[test]
fn before_alignment_a_brief_still_dropout_is_not_a_departure() {
    let mut r = Rig::new(50);
    let aligning = |r: &mut Rig, secs: f64, still: bool| {
        for _ in 0..(secs * 50.0) as i64 {
            r.t_ns += r.dt_ns;
            let e = Estimate { t_ns: r.t_ns, still: Some(still), ..Estimate::default() };
            r.det.on_estimate(&e);
            while let Some(ev) = r.det.pop() {
                r.events.push(ev);
            }
        }
    };
    aligning(&mut r, 10.0, true);
    aligning(&mut r, 1.0, false); // the IMU shaken for a second: still off, speed unknown (0 m/s)
    aligning(&mut r, 10.0, true);
    let moved = r.t();
    aligning(&mut r, 5.0, false); // driving off before the filter aligned
    let st = r.of(EventKind::Standstill);
    assert_eq!(st.len(), 2, "one standstill, announced and closed: {st:?}");
    assert!((secs(st[1].end_ns.unwrap()) - moved).abs() < 0.05, "dated back to {moved}: {:?}", st[1]);
}

/// 10 s at rest, a 0.25 s half-sine bump of 0.4 m/s^2 (vertical: sitting down, or a door's jolt), the
/// body rolled by `lean_deg` from the bump on (a person's weight; 0 for a door), then 10 s at rest.
fn bump_then_lean(lean_deg: f64) -> Rig {
    let mut r = Rig::new(100);
    r.still(10.0, &mut |_| rest());
    let t0 = r.t();
    let lean = G * lean_deg.to_radians().sin();
    r.still(10.0, &mut |t| {
        let s = t - t0;
        let bump = if s < 0.25 { 0.4 * (std::f64::consts::PI * s / 0.25).sin() } else { 0.0 };
        [0.0, lean * (s / 0.25).clamp(0.0, 1.0), -G - bump]
    });
    r
}

#[test]
fn a_short_bump_is_occupants_moving_when_it_leaves_a_lean() {
    // 0.2 deg: 0.034 m/s^2 across, over the 0.01 m/s^2 attitude step
    let r = bump_then_lean(0.2);
    let o = r.of(EventKind::OccupantsMoving);
    assert_eq!((o.len(), r.of(EventKind::DoorClosed).len()), (1, 0), "{:?}", r.events);
    assert!((secs(o[0].start_ns) - 11.0).abs() < 0.1, "{:?}", o[0]);
    assert!(o[0].duration_s() < 0.6, "short: it is the lean that tells, {:?}", o[0]);
    // the same bump with no lean (a slam), and with a lean under the step (0.04 deg: 0.0068 m/s^2)
    for deg in [0.0, 0.04] {
        let r = bump_then_lean(deg);
        assert_eq!(r.of(EventKind::DoorClosed).len(), 1, "{deg} deg: {:?}", r.events);
        assert!(r.of(EventKind::OccupantsMoving).is_empty(), "{deg} deg: {:?}", r.events);
        assert_eq!(r.det.stats().cabin_without_lean, 0);
    }
    let mut bad = EventsConfig::default();
    bad.cabin.lean_lookback_s = 11.0; // with the 1 s window, more than the 11.75 s kept
    let e = EventDetector::new(bad).unwrap_err().to_string();
    assert!(e.contains("events.cabin.lean_lookback_s"), "{e}");
    assert!(toml::from_str::<EventsConfig>("[cabin]\nlean_step = 0.02\n").is_err());
}

/// The simulated MotionNode's white noise, 0.001 m/s^2/sqrt(Hz), per 100 Hz sample and axis (a 1 s
/// mean then carries 0.001 m/s^2, as docs/events.md counts it).
const NOISE_MPS2: f64 = 0.01;

/// 10 s at rest, then `lean(s)` m/s^2 across (s: seconds from then) with a vertical half-sine bump of
/// `bump_mps2` over 0.25 s ending at 2 s, for `secs` more; white noise on every axis.
fn leaning(cfg: EventsConfig, lean: &dyn Fn(f64) -> f64, bump_mps2: f64, secs: f64) -> Rig {
    let mut r = Rig::with(cfg, 100);
    let mut n = Xoshiro256pp::seed(16);
    let mut noise = move || [NOISE_MPS2 * n.normal(), NOISE_MPS2 * n.normal(), NOISE_MPS2 * n.normal()];
    r.still(10.0, &mut |_| {
        let e = noise();
        [e[0], e[1], -G + e[2]]
    });
    let t0 = r.t();
    r.still(secs, &mut |t| {
        let s = t - t0;
        let bump = if (1.75..2.0).contains(&s) { bump_mps2 * (std::f64::consts::PI * (s - 1.75) / 0.25).sin() } else { 0.0 };
        let e = noise();
        [e[0], lean(s) + e[1], -G - bump + e[2]]
    });
    r
}

/// A 56 kg occupant's weight coming on over 2 s (smooth step) on the simulated body: 0.029 m/s^2 across
/// (0.17 deg of roll, docs/events.md), with a sitting bump of 0.1 m/s^2, under the 0.15 threshold.
fn soft_sitting(s: f64) -> f64 {
    0.029 * 0.5 * (1.0 - (std::f64::consts::PI * (s / 2.0).clamp(0.0, 1.0)).cos())
}

#[test]
fn a_sitting_without_a_transient_is_found_by_its_lasting_lean() {
    let r = leaning(EventsConfig::default(), &soft_sitting, 0.1, 15.0);
    let (judged, _) = r.det.cabin_decision();
    assert_eq!(judged, 0, "no transient reached the threshold: {:?}", r.events);
    let o = r.of(EventKind::OccupantsMoving);
    assert_eq!((o.len(), r.of(EventKind::DoorClosed).len()), (1, 0), "{:?}", r.events);
    assert_eq!(r.det.stats().cabin_lean_steps, 1);
    // timed on the weight coming on (11 s to 13 s): a quarter of it at 11.67 s, three quarters at 12.33 s
    let (start, end) = (secs(o[0].start_ns), secs(o[0].end_ns.unwrap()));
    assert!((11.0..12.0).contains(&start) && (12.0..13.0).contains(&end), "{:?}", o[0]);
    // the step when the rule first held: A may still hold the end of the loading, so between half the
    // lean (the lasting test) and all of it
    let peak = o[0].peak_mps2.unwrap();
    assert!((0.0145..0.033).contains(&peak), "the step, {peak} m/s^2");
    // deterministic: the same input gives the same records
    let again = leaning(EventsConfig::default(), &soft_sitting, 0.1, 15.0);
    assert_eq!(again.events, r.events);
    // without the step rule this sitting is missed (the rule on transients alone)
    let mut off = EventsConfig::default();
    off.cabin.step_rule = false;
    let r = leaning(off, &soft_sitting, 0.1, 15.0);
    assert!(r.of(EventKind::OccupantsMoving).is_empty(), "{:?}", r.events);
}

#[test]
fn a_slow_drift_like_wind_or_a_passing_lean_is_no_step() {
    // a side wind leaning the body on: 0.06 m/s^2 (0.35 deg) at 0.003 and 0.005 m/s^2 per second: over
    // the 4 s from the window before to the window after that is 0.012 and 0.020 m/s^2, over the
    // 0.01 level, but it changes on by 0.009 and 0.015 in the 3 s hold (more than half the step)
    for rate in [0.003, 0.005] {
        let r = leaning(EventsConfig::default(), &|s| (rate * s).min(0.06), 0.0, 30.0);
        assert!(r.events.iter().all(|e| e.kind != EventKind::OccupantsMoving), "{rate}: {:?}", r.events);
        assert_eq!(r.det.stats().cabin_lean_steps, 0);
    }
    // a gust: the same lean as the sitting's, on in 2 s and off in the next 2 (a lean that does not last)
    let gust = |s: f64| if s < 2.0 { soft_sitting(s) } else { soft_sitting(4.0 - s) };
    let r = leaning(EventsConfig::default(), &gust, 0.0, 20.0);
    assert!(r.events.iter().all(|e| e.kind != EventKind::OccupantsMoving), "{:?}", r.events);
    let mut bad = EventsConfig::default();
    bad.cabin.step_hold_s = 4.0; // twice (4 s + 1 s) and 3 s of transition: 13 s, over the 11.75 s kept
    let e = EventDetector::new(bad).unwrap_err().to_string();
    assert!(e.contains("events.cabin.step_hold_s"), "{e}");
}
