//! The VSS provider's CPU cost per epoch against the CAN output's, in the same run
//! (`cargo bench -p navd --bench vss`).
//!
//! The epochs of the demo drive (10 Hz) are collected once through the pipeline. Then, interleaved, 15
//! rounds of each over all epochs:
//! - baseline: the CAN output, `OutputEncoder::encode` (the six NAV_* frames with counters and CRCs);
//! - VSS: what the filter loop does per epoch (`VssOut::on_epoch`: mapping, per-signal rate limit, slot)
//!   plus what the provider's task does before the socket (take the slot, build and prost-encode one
//!   `PublishValueRequest` per value), with every signal due every epoch (rate_hz = 10), the worst case.
//!
//! The gRPC/HTTP/2 framing and the socket writes are not in it (they run in the task, off the filter loop).
//! Prints ns per epoch for both (the best round's median) and their ratio.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use navd::config::Config;
use navd::output::{OutputEncoder, Status};
use navd::pipeline::{Epoch, Pipeline};
use navd::vss::{VssConfig, VssOut, client};
use prost::Message;

fn epochs() -> Vec<Epoch> {
    let here = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cfg = Config::load(&here.join("config/demo.toml")).unwrap();
    let dbs = cfg.load_databases().unwrap();
    let mut pipe = Pipeline::with_databases(&cfg, dbs, 10.0).unwrap();
    let log = here.join("../../dbc/data/demo_drive.log");
    let mut r = dbc::candump::Reader::new(std::io::BufReader::new(std::fs::File::open(&log).unwrap()), &log);
    let mut out = Vec::new();
    while let Some(rec) = r.next_record() {
        let rec = rec.unwrap();
        pipe.on_frame(0, rec.t_ns, &rec.frame, &mut |e: &Epoch| out.push(*e));
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut eps = epochs();
    // Host-clock times, as in `navd run` (the demo log's clock is already Unix time from 2023).
    assert!(eps.len() > 50, "the demo drive gave {} epochs", eps.len());
    let vcfg: VssConfig = toml::from_str("release = \"4.0\"\nrate_hz = 10.0").unwrap();
    let mut enc = OutputEncoder::new().unwrap();
    let (mut can_ns, mut vss_ns) = (Vec::new(), Vec::new());
    let mut sink = 0usize;
    let mut values = 0usize;
    for round in 0..15 {
        // CAN output.
        let t = Instant::now();
        for e in &eps {
            let f = enc.encode(e.t_ns, &e.estimate, e.yaw_rate_radps, e.total_distance_m, &Status { health: e.health, rejected: 0 });
            sink = sink.wrapping_add(usize::from(f[0].data()[0]));
        }
        can_ns.push(t.elapsed().as_nanos() as f64 / eps.len() as f64);
        // VSS provider (a fresh one each round: its rate limiter starts empty).
        let mut vss = VssOut::detached(&vcfg, 10.0).unwrap();
        let t = Instant::now();
        for e in &eps {
            vss.on_epoch(e);
            for (sig, t_ns, v) in vss.take_pending() {
                sink = sink.wrapping_add(client::request(sig, t_ns, v).encode_to_vec().len());
                if round == 0 {
                    values += 1;
                }
            }
        }
        vss_ns.push(t.elapsed().as_nanos() as f64 / eps.len() as f64);
        // Keep the epochs' times moving so no round is a replay of the last.
        for e in &mut eps {
            e.t_ns += 1;
        }
    }
    // The GNSS-aided epochs alone: every signal is known and due there.
    let aided: Vec<Epoch> = eps.iter().filter(|e| matches!(e.estimate.mode, ecu::estimate::Mode::GnssAided)).copied().collect();
    let mut aided_ns = Vec::new();
    let mut aided_values = 0usize;
    for round in 0..15 {
        let mut vss = VssOut::detached(&vcfg, 10.0).unwrap();
        let t = Instant::now();
        for e in &aided {
            vss.on_epoch(e);
            for (sig, t_ns, v) in vss.take_pending() {
                sink = sink.wrapping_add(client::request(sig, t_ns, v).encode_to_vec().len());
                aided_values += usize::from(round == 0);
            }
        }
        aided_ns.push(t.elapsed().as_nanos() as f64 / aided.len() as f64);
    }
    let (c, v, a) = (median(can_ns), median(vss_ns), median(aided_ns));
    println!("vss bench: {} epochs of the demo drive, {values} VSS values ({:.1} per epoch); {} GNSS-aided epochs, {aided_values} values", eps.len(), values as f64 / eps.len() as f64, aided.len());
    println!("| per epoch | ns | ratio to CAN |");
    println!("|---|---|---|");
    println!("| CAN output (6 frames) | {c:.0} | 1.00 |");
    println!("| VSS provider, all epochs | {v:.0} | {:.2} |", v / c);
    println!("| VSS provider, GNSS-aided epochs ({:.1} values each) | {a:.0} | {:.2} |", aided_values as f64 / aided.len().max(1) as f64, a / c);
    std::hint::black_box(sink);
}
