//! Throughput of candump parsing + DBC decoding on the RAV4 log (../shared), and the ratio to cantools
//! 45.1 measured in the same run.
//!
//! `cargo bench -p dbc --bench decode` runs:
//! - criterion `rav4/parse_decode` (every line parsed by `candump::Reader`, every defined frame decoded),
//!   `rav4/parse_line_decode` (the same calling `candump::parse_line` per line),
//!   `rav4/parse_only` (the candump reader alone) and `rav4/decode_only` (pre-parsed frames), in frames
//!   (log lines) per second;
//! - then the baselines: `dbc/scripts/bench_cantools.py` doing the same loop in Python with cantools
//!   (best of 3, DBC load excluded) against the same loop here (best of 10 with `Instant`).
//!
//! The end-to-end comparison of the `dbc decode` command with `cantools decode` lives with the binary:
//! `dbc/scripts/bench_cli.sh` (the library carries no CLI).
//!
//! Without ../shared it prints a loud SKIPPED and measures nothing.

use std::hint::black_box;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput};
use dbc::candump::{Reader, parse_line};
use dbc::{Database, DecodeBuf, Frame};

fn shared() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared");
    if p.is_dir() {
        Some(p)
    } else {
        eprintln!("SKIPPED: dbc decode bench: ../shared not found (looked at {})", p.display());
        None
    }
}

/// Parse every line, decode every frame the DBC defines; returns (lines, decoded) to keep it honest.
fn parse_decode(db: &Database, log: &[u8], buf: &mut DecodeBuf) -> (u64, u64) {
    let mut r = Reader::new(Cursor::new(log), "vehicle_can.log");
    let (mut n, mut dec) = (0u64, 0u64);
    while let Some(rec) = r.next_record() {
        let Ok(rec) = rec else { continue };
        n += 1;
        if let Some(Ok(_)) = db.decode(&rec.frame, buf) {
            dec += 1;
            black_box(buf.value(0));
        }
    }
    (n, dec)
}

/// The same with [`dbc::candump::parse_line`] on each line directly (one parse per line).
fn parse_line_decode(db: &Database, log: &[u8], buf: &mut DecodeBuf) -> (u64, u64) {
    let (mut n, mut dec) = (0u64, 0u64);
    for line in log.split(|&b| b == b'\n') {
        let Ok(s) = std::str::from_utf8(line) else { continue };
        let Ok(Some(rec)) = parse_line(s) else { continue };
        n += 1;
        if let Some(Ok(_)) = db.decode(&rec.frame, buf) {
            dec += 1;
            black_box(buf.value(0));
        }
    }
    (n, dec)
}

fn best_of(n: usize, mut f: impl FnMut()) -> Duration {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn baselines(shared: &Path, db: &Database, log: &[u8], lines: u64) {
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let rust = best_of(10, || {
        black_box(parse_decode(db, log, &mut buf));
    });
    let rust_fps = lines as f64 / rust.as_secs_f64();
    println!("rust  Reader + decode: {lines} lines in {:.2} ms = {:.2} M frames/s", rust.as_secs_f64() * 1e3, rust_fps / 1e6);
    let single = best_of(10, || {
        black_box(parse_line_decode(db, log, &mut buf));
    });
    let single_fps = lines as f64 / single.as_secs_f64();
    println!("rust  parse_line + decode: {lines} lines in {:.2} ms = {:.2} M frames/s", single.as_secs_f64() * 1e3, single_fps / 1e6);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/bench_cantools.py");
    let out = Command::new("python3").arg(&script).arg(shared).arg("3").output();
    match out {
        Ok(o) if o.status.success() => {
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_default();
            let (frames, secs) = (v["frames"].as_f64().unwrap_or(0.0), v["seconds"].as_f64().unwrap_or(f64::NAN));
            let py_fps = frames / secs;
            println!("cantools parse+decode (python loop): {frames} lines in {:.1} ms = {:.0} frames/s", secs * 1e3, py_fps);
            println!("RATIO library loop rust/cantools = {:.0}x (Reader), {:.0}x (parse_line)", rust_fps / py_fps, single_fps / py_fps);
        }
        _ => println!("SKIPPED: cantools baseline: python3 {} failed (is cantools 45.1 installed?)", script.display()),
    }
}

fn main() {
    let Some(shared) = shared() else { return };
    let db = match dbc::load_file(shared.join("dbc/opendbc/toyota_2017.dbc")) {
        Ok(db) => db,
        Err(e) => {
            eprintln!("cannot load toyota_2017.dbc: {e}");
            return;
        }
    };
    let log = match std::fs::read(shared.join("drives/comma2k19-rav4-seg40/vehicle_can.log")) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("cannot read vehicle_can.log: {e}");
            return;
        }
    };
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let (lines, decoded) = parse_decode(&db, &log, &mut buf);
    let frames: Vec<Frame> = {
        let mut r = Reader::new(Cursor::new(&log[..]), "vehicle_can.log");
        let mut v = Vec::new();
        while let Some(rec) = r.next_record() {
            if let Ok(rec) = rec {
                v.push(rec.frame);
            }
        }
        v
    };
    println!("RAV4 log: {lines} lines, {decoded} frames defined by toyota_2017.dbc");
    let mut c = Criterion::default().configure_from_args().measurement_time(Duration::from_secs(5));
    {
        let mut g = c.benchmark_group("rav4");
        g.throughput(Throughput::Elements(lines));
        g.bench_function("parse_decode", |b| b.iter(|| parse_decode(&db, black_box(&log), &mut buf)));
        g.bench_function("parse_line_decode", |b| b.iter(|| parse_line_decode(&db, black_box(&log), &mut buf)));
        g.bench_function("parse_only", |b| {
            b.iter(|| {
                let mut r = Reader::new(Cursor::new(black_box(&log[..])), "vehicle_can.log");
                let mut n = 0u64;
                while let Some(rec) = r.next_record() {
                    if rec.is_ok() {
                        n += 1;
                    }
                }
                n
            })
        });
        g.bench_function("decode_only", |b| {
            b.iter(|| {
                let mut n = 0u64;
                for f in &frames {
                    if let Some(Ok(_)) = db.decode(black_box(f), &mut buf) {
                        n += 1;
                    }
                }
                n
            })
        });
        g.finish();
    }
    c.final_summary();
    baselines(&shared, &db, &log, lines);
}
