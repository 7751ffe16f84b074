//! The vehicle event detector on the real drives (issue #16, item 3): both drives' engines run
//! throughout (comma2k19 segment 40 drives; drive0708 stops with the engine running), so no engine-off
//! may be reported; the standstills the reference trajectory shows are found. Needs ../shared; says
//! SKIPPED without it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::drive::{import_comma, import_rtk};
use cosim::events_eval::{detect, drive_samples, label, run_detector, scaled, score};
use ecu::events::{EventKind, EventsConfig};

#[test]
fn real_drives_report_no_engine_off_and_find_the_reference_standstills() {
    let what = "the real-drive event test";
    let Some(rtk) = shared_data::path(what, "drives/rtklibexplorer-drive0708") else {
        return;
    };
    let Some(comma) = shared_data::path(what, "drives/comma2k19-rav4-seg40") else {
        return;
    };
    for d in [
        import_rtk::import(&rtk).unwrap(),
        import_comma::import(&comma).unwrap(),
    ] {
        let (det, engine_off) = detect(&drive_samples(&d), EventsConfig::default()).unwrap();
        let lab = label(&d.truth, scaled(1.0)).unwrap();
        let st = score(EventKind::Standstill, &det, &lab);
        eprintln!(
            "{}: {engine_off} engine-off records; standstills: {} labelled, {} detected, {} matched",
            d.meta.name, st.labels, st.detections, st.matched
        );
        assert_eq!(
            engine_off, 0,
            "{}: the engine runs throughout the drive",
            d.meta.name
        );
        if st.labels > 0 {
            // stopped with the engine idling: the vibration says so (drive0708: 0.05-0.08 m/s^2 at 27-31 Hz)
            let run = run_detector(&drive_samples(&d), EventsConfig::default()).unwrap();
            eprintln!(
                "{}: engine running {:?}, vibration at the last standstill {:?}",
                d.meta.name, run.engine_running, run.stopped_vibration
            );
            assert_eq!(run.engine_running, Some(true), "{}", d.meta.name);
        }
        assert_eq!(
            st.matched, st.labels,
            "{}: every standstill of the reference is found",
            d.meta.name
        );
        // the cabin records on the real standstills, with and without the attitude-step rule (nothing
        // labels them: docs/events.md reports the counts)
        let mut off = EventsConfig::default();
        off.cabin.step_rule = false;
        let cabin = |cfg: EventsConfig| -> (usize, usize, u64) {
            let run = run_detector(&drive_samples(&d), cfg).unwrap();
            let n = |k: EventKind| run.events.iter().filter(|e| e.kind == k).count();
            (n(EventKind::OccupantsMoving), n(EventKind::DoorClosed), run.stats.cabin_lean_steps)
        };
        let (with, without) = (cabin(EventsConfig::default()), cabin(off));
        eprintln!(
            "{}: occupants moving / door closed / step-rule records: {with:?} with the step rule, {without:?} without",
            d.meta.name
        );
        // measured: the step rule adds no record on either drive (drive0708's 4 occupants moving are
        // the transient rule's, comma2k19 has none)
        assert_eq!((with.0, with.1, with.2), (without.0, without.1, 0), "{}", d.meta.name);
    }
}
