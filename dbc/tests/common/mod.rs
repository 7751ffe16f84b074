//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// `../shared` next to the workspace root, or `None` (after a loud SKIPPED message) when absent; a
/// failure instead under `NAVECU_REQUIRE_SHARED=1` (the `shared-data` crate's rule).
pub fn shared(what: &str) -> Option<PathBuf> {
    shared_data::path(what, "")
}

/// The six opendbc files under shared/dbc/opendbc.
pub const OPENDBC: [&str; 6] = [
    "ford_lincoln_base_pt.dbc",
    "gm_global_a_powertrain.dbc",
    "honda_common.dbc",
    "hyundai_can.dbc",
    "toyota_2017.dbc",
    "vw_mqb.dbc",
];
