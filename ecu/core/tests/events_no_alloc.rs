//! No heap allocation per step of the event detector: 70 s of a stopped car at 100 Hz with door-slam
//! jolts, sitting-down bumps, lasting leans and soft lean steps (the cabin detector's transients,
//! windows, attitude history and step rule), each sample through `on_sample` and an estimate through
//! `on_estimate`, records popped, allocate nothing (the shared counting allocator, tests/alloc-count).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use ecu::events::{EventDetector, EventsConfig};
use ecu::{Estimate, ImuSample, Mode, Sample};

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

const G: f64 = ecu::sample::STANDARD_GRAVITY_MPS2;

/// The raw specific force at `t` s: every 20 s a 0.1 s jolt, 3 s later a 0.25 s bump and a lean that
/// stays for 7 s, then goes away over 2 s without a bump (the attitude-step rule's record).
fn force(t: f64) -> [f64; 3] {
    let s = t % 20.0;
    let jolt = if s < 0.1 { 1.5 } else { 0.0 };
    let bump = if (3.0..3.25).contains(&s) { 0.4 } else { 0.0 };
    let lean = if (3.0..10.0).contains(&s) {
        0.04
    } else if (10.0..12.0).contains(&s) {
        0.04 * (12.0 - s) / 2.0
    } else {
        0.0
    };
    [0.0, jolt + lean, -G - bump]
}

#[test]
fn event_detector_step_allocates_nothing() {
    let mut det = EventDetector::new(EventsConfig::default()).unwrap();
    let (warm_up, measured) = (1000, 6000);
    let mut before = 0;
    let mut records = 0;
    for k in 0..warm_up + measured {
        if k == warm_up {
            before = alloc_count::allocations();
        }
        let t_ns = (k + 1) * 10_000_000;
        let f = force(t_ns as f64 * 1e-9);
        det.on_sample(&Sample::Imu(ImuSample { t_ns, accel_frd_mps2: f, gyro_frd_radps: [0.0; 3] }));
        let e = Estimate { t_ns, mode: Mode::GnssAided, still: Some(true), ..Estimate::default() };
        det.on_estimate(&e);
        while det.pop().is_some() {
            records += 1;
        }
    }
    let allocs = alloc_count::allocations() - before;
    let probe = alloc_count::allocations();
    std::hint::black_box(Box::new(std::hint::black_box(1_u64)));
    assert!(alloc_count::allocations() > probe, "the counting allocator is not installed");
    eprintln!("event detector: {allocs} allocations in {measured} steps of 10 ms, {records} records");
    assert!(records >= 5, "the cabin detector ran ({records} records; the rate limit allows 6 per kind a minute)");
    assert!(det.stats().cabin_lean_steps >= 2, "the step rule reported: {:?}", det.stats());
    assert_eq!(allocs, 0, "the event detector allocated during its steps");
}
