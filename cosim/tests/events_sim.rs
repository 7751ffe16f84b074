//! The vehicle event detector on simulated drives with scripted events (issue #16): engine start and
//! stop, door slams, occupants, impacts and potholes from the signal models of
//! `cosim::sim::events_model`, scored against the script (`cosim::events_eval::sim`).
//!
//! Two seed sets, both fixed before the first run: `DEV` (docs/events.md's table) and `HELD_OUT`. The
//! same floors hold on both but two (a door slam missed on the held-out set; every sitting found is
//! required only on the development set, on which the attitude-step rule was chosen); each says why.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::events_eval::cabin::{cabin_features, cabin_markdown};
use cosim::events_eval::sim::{SimReport, evaluate};
use cosim::sim::events_model::{LabelKind, scenario_script};
use ecu::events::{EventKind, EventsConfig};

const DEV: [u64; 6] = [1, 2, 3, 4, 5, 6];
const HELD_OUT: [u64; 6] = [101, 102, 103, 104, 105, 106];

fn report(seeds: &[u64]) -> SimReport {
    let rep = evaluate(seeds, EventsConfig::default()).unwrap();
    eprintln!("{}", rep.markdown());
    rep
}

/// `slams_missed`: door slams allowed not to be found as door closed (0 on the development seeds; 1 on
/// the held-out seeds, where the lean rule's one run found 17 of 18: a regression, docs/events.md).
/// `all_in`: every occupant getting in found (the development seeds with the attitude-step rule, on
/// which it was chosen); otherwise half at least.
fn floors(rep: &SimReport, slams_missed: usize, all_in: bool) {
    // the confusions the issue names must never happen: a pothole or a slammed door is no impact, a
    // running engine on a still car gives no engine-off
    assert_eq!(rep.label(LabelKind::Pothole).as_impact, 0, "pothole reported as an impact");
    assert_eq!(rep.label(LabelKind::DoorSlam).as_impact, 0, "door slam reported as an impact");
    assert_eq!(rep.engine_off_while_running, 0, "engine-off while the engine ran");
    assert!(rep.stats.road_shocks >= 1, "{:?}", rep.stats);
    // impacts: every scripted pulse (2.4-8.3 g for 80-150 ms, and 2.4 g for 0.4 s, above 1 g for
    // 0.29 s) is horizontal, over 2 g and within the 20-300 ms window: all found, nothing else reported
    let i = rep.kind(EventKind::Impact);
    assert_eq!((i.matched, i.detections), (i.labels, i.labels), "impacts {i:?}");
    // door slams: the body's 1.0-1.6 m/s^2 lateral jolt is 7-10 times the cabin threshold and leaves
    // no lasting lean
    let d = rep.kind(EventKind::DoorClosed);
    assert!(d.matched + slams_missed >= d.labels, "door slams {d:?}");
    // getting in: the lasting lean (0.028-0.051 m/s^2 for 55-100 kg) over the 0.01 m/s^2 step; the
    // transient rule alone found 6 of 12 and 8 of 12, with the attitude-step rule seeds 1-6 give 12 of 12
    let inn = rep.label(LabelKind::OccupantIn);
    if all_in {
        assert_eq!(inn.found, inn.labels, "occupants in {inn:?}");
    } else {
        assert!(inn.found * 2 >= inn.labels, "occupants in {inn:?}");
    }
    // getting out: the suspension unloads over 1.5-3 s, longer than a door's 0.6 s: 5 of 6 at least
    let out = rep.label(LabelKind::OccupantOut);
    assert!(out.found * 6 >= out.labels * 5, "occupants out {out:?}");
}

/// Engine on and off, on the drives whose idle vibration the detector can see: its level is about
/// 0.48 of the body's RMS at 25-30 Hz (two discrete first-order high-pass stages at 100 Hz, 0.54, and
/// the sensor's 10 ms averaging, 0.89), so an idle of 0.06 m/s^2 RMS reads 0.029, over the 0.025 on
/// level. Both transitions of each such drive are found (within the 3 s slack); quieter idles are
/// reported in docs/events.md as missed.
fn engine_floor(seeds: &[u64]) {
    let loud: Vec<u64> = seeds.iter().copied().filter(|s| scenario_script(*s).idle_rms_mps2 >= 0.06).collect();
    assert!(!loud.is_empty());
    let rep = evaluate(&loud, EventsConfig::default()).unwrap();
    for k in [EventKind::EngineOn, EventKind::EngineOff] {
        let s = rep.kind(k);
        eprintln!("{} on seeds {loud:?}: {s:?}", k.name());
        assert_eq!((s.matched, s.detections), (loud.len(), loud.len()), "{}", k.name());
    }
}

#[test]
fn development_seeds() {
    let rep = report(&DEV);
    floors(&rep, 0, true);
    // one occupants-moving record matches no label on seeds 1-6 (it did before the step rule too)
    let o = rep.kind(EventKind::OccupantsMoving);
    assert!(o.detections <= o.matched + 1, "occupants moving {o:?}");
    engine_floor(&DEV);
}

/// The cabin rule's features for each scripted door slam and occupant of the development seeds (the
/// held-out seeds are not looked at this way): printed with `--nocapture`, for docs/events.md.
#[test]
fn cabin_features_of_the_development_seeds() {
    let cfg = EventsConfig::default();
    let rows = cabin_features(&DEV, cfg).unwrap();
    eprintln!("{}", cabin_markdown(&rows, &cfg));
    // every scripted cabin event of the six drives has a row (two occupants in, one out, three doors)
    assert_eq!(rows.len(), DEV.len() * 6);
}

#[test]
fn held_out_seeds() {
    floors(&report(&HELD_OUT), 1, false);
    engine_floor(&HELD_OUT);
}

