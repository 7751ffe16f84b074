//! One run of the full replay chain on a recorded drive, for a profiler (callgrind counts instructions,
//! which the load of a shared machine does not change): `open_recorded` -> `prepare_owned` ->
//! `run_virtual` -> output decode. The timed figures are the `full_chain` bench's.
//!
//! Run: `cargo build --release -p cosim --example full_chain_once` and then
//! `valgrind --tool=callgrind target/release/examples/full_chain_once DRIVE_DIR [ESTIMATOR] [STAGE]`,
//! STAGE one of `full` (default), `parse` (open_recorded only), `virtual` (buses + pipeline only).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::PathBuf;

use cosim::drive::recorded;
use cosim::replay::output::OutputDecoder;
use cosim::replay::{ReplayOptions, prepare_owned, run_virtual};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().expect("usage: full_chain_once DRIVE_DIR [ESTIMATOR] [full|parse|virtual]"));
    let estimator = args.next().unwrap_or_else(|| "ekf".into());
    let stage = args.next().unwrap_or_else(|| "full".into());
    let opts = ReplayOptions { estimator, ..ReplayOptions::default() };
    match stage.as_str() {
        "parse" => {
            black_box(recorded::open_recorded(&dir).unwrap());
        }
        "virtual" => {
            let p = prepare_owned(recorded::open_recorded(&dir).unwrap(), &opts).unwrap();
            black_box(run_virtual(&p).unwrap());
        }
        _ => {
            let dec = OutputDecoder::new().unwrap();
            let p = prepare_owned(recorded::open_recorded(&dir).unwrap(), &opts).unwrap();
            let r = run_virtual(&p).unwrap();
            black_box(dec.decode(&r.outputs));
        }
    }
}
