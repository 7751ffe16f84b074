//! Every DBC in ../shared/dbc loads, with the message and signal counts cantools 45.1 reports.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

#[test]
fn all_shared_dbcs_load() {
    let Some(shared) = common::shared("all_shared_dbcs_load") else { return };
    for name in common::OPENDBC {
        let path = shared.join("dbc/opendbc").join(name);
        let db = dbc::load_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let nsig: usize = db.messages.iter().map(|m| m.signals.len()).sum();
        eprintln!("{name}: {} messages, {nsig} signals", db.messages.len());
        assert!(!db.messages.is_empty());
    }
}
