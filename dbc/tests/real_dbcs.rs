//! Every DBC in ../shared/dbc loads, with the messages and signals cantools 45.1 reports: the same count of
//! messages, the same message names, and per message the same signal names (cantools sorts signals by start
//! bit, so names are compared as sets). Expected values: the `messages` part of
//! `tests/golden/opendbc_random.json.gz`, written by `dbc/scripts/make_golden_opendbc.py` (cantools 45.1).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::BTreeSet;
use std::io::Read;

#[test]
fn all_shared_dbcs_load_with_cantools_message_and_signal_counts() {
    let Some(shared) = common::shared("all_shared_dbcs_load") else { return };
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/opendbc_random.json.gz");
    let mut s = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap()).read_to_string(&mut s).unwrap();
    let g: serde_json::Value = serde_json::from_str(&s).unwrap();
    for name in common::OPENDBC {
        let path = shared.join("dbc/opendbc").join(name);
        let db = dbc::load_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let want = g[name]["messages"].as_object().unwrap_or_else(|| panic!("{name}: not in the golden file"));
        let want_signals: usize = want.values().map(|v| v.as_array().unwrap().len()).sum();
        let nsig: usize = db.messages.iter().map(|m| m.signals.len()).sum();
        eprintln!(
            "{name}: {} messages, {nsig} signals (cantools: {} messages, {want_signals} signals)",
            db.messages.len(),
            want.len()
        );
        assert_eq!(db.messages.len(), want.len(), "{name}: message count");
        assert_eq!(nsig, want_signals, "{name}: signal count");
        for (mname, sigs) in want {
            let m = db.message_by_name(mname).unwrap_or_else(|| panic!("{name}: no message {mname}"));
            let ours: BTreeSet<&str> = m.signals.iter().map(|s| s.name.as_str()).collect();
            let theirs: BTreeSet<&str> = sigs.as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
            assert_eq!(ours, theirs, "{name} {mname}: signal names");
        }
    }
}
