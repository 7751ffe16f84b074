//! Property: for every message of every DBC in ../shared/dbc (and the project's own DBCs in dbc/data),
//! random valid signal values encode and decode back to themselves.
//!
//! "Valid": a raw value inside the signal's bit width and, when the DBC gives `[min|max]`, inside it;
//! multiplexer switches take values that select something. Signals whose bits overlap another signal
//! written in the same frame (a few opendbc messages have such overlaps) are not compared.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::cell::{Cell, RefCell};

use dbc::{Database, DecodeBuf, EncodeOptions, Message, Signal, ValueKind};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// A small deterministic generator driven by the proptest seed.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        // splitmix64
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn in_range(&mut self, lo: f64, hi: f64) -> f64 {
        // Integer raw in [lo, hi] (both integral).
        let span = hi - lo;
        if span <= 0.0 {
            return lo;
        }
        if span < 9.0e15 {
            lo + (self.next() % (span as u64 + 1)) as f64
        } else {
            (lo + (self.next() >> 11) as f64 / (1u64 << 53) as f64 * span).round().clamp(lo, hi)
        }
    }
}

/// A random physical value of `s` that encodes without clamping.
fn random_value(s: &Signal, rng: &mut Rng) -> Option<f64> {
    let (lo, hi) = (s.min.unwrap_or(f64::NEG_INFINITY), s.max.unwrap_or(f64::INFINITY));
    // The encoder's tolerance on [min, max] (a decoded in-range raw value may exceed max by rounding).
    let tol = 1e-9 * lo.abs().max(hi.abs()).max(s.factor.abs()).min(f64::MAX);
    let (pmin, pmax) = (lo - tol, hi + tol);
    match s.kind {
        ValueKind::Float32 | ValueKind::Float64 => {
            let x = (rng.next() >> 11) as f64 / (1u64 << 53) as f64;
            let (lo, hi) = (pmin.max(-1e6), pmax.min(1e6));
            let v = if lo <= hi { lo + x * (hi - lo) } else { return None };
            let v = if s.kind == ValueKind::Float32 { f64::from(v as f32) } else { v };
            Some(v * s.factor + s.offset).filter(|p| *p >= pmin && *p <= pmax)
        }
        ValueKind::Integer => {
            let len = i32::from(s.length);
            let (mut rlo, mut rhi) =
                if s.signed { (-(2f64.powi(len - 1)), 2f64.powi(len - 1) - 1.0) } else { (0.0, 2f64.powi(len) - 1.0) };
            // Raw values whose physical value lies in [min, max].
            let (a, b) = ((pmin - s.offset) / s.factor, (pmax - s.offset) / s.factor);
            let (a, b) = if a <= b { (a, b) } else { (b, a) };
            rlo = rlo.max(a.ceil());
            rhi = rhi.min(b.floor());
            if rlo > rhi {
                return None;
            }
            let raw = rng.in_range(rlo, rhi);
            Some(raw * s.factor + s.offset).filter(|p| *p >= pmin && *p <= pmax)
        }
    }
}

fn check_message(m: &Message, rng: &mut Rng, buf: &mut DecodeBuf) -> Result<usize, TestCaseError> {
    let mut values: Vec<Option<f64>> = Vec::with_capacity(m.signals.len());
    for (i, s) in m.signals.iter().enumerate() {
        let v = match m.multiplexer_values(i) {
            Some(ranges) => {
                let (lo, hi) = ranges[(rng.next() % ranges.len() as u64) as usize];
                Some((rng.in_range(lo as f64, hi as f64) - s.offset) / s.factor * s.factor + s.offset)
            }
            None => random_value(s, rng),
        };
        values.push(v);
    }
    if values.iter().zip(&m.signals).any(|(v, s)| v.is_none() && s.start_value_raw.is_none()) {
        // A signal whose [min|max] admits no raw value: nothing valid to send.
        return Ok(0);
    }
    let frame = m.encode(&values, EncodeOptions::default()).map_err(|e| TestCaseError::fail(format!("{}: {e}", m.name)))?;
    m.decode_into(frame.data(), buf).map_err(|e| TestCaseError::fail(format!("{}: {e}", m.name)))?;
    let active: Vec<usize> = buf.iter().map(|(i, _)| i).collect();
    let mut checked = 0;
    for &i in &active {
        let s = &m.signals[i];
        let overlaps = active.iter().any(|&j| {
            j != i
                && s.layout().byte_masks().any(|(b, mk)| m.signals[j].layout().byte_masks().any(|(b2, mk2)| b == b2 && mk & mk2 != 0))
        });
        if overlaps {
            continue;
        }
        let (Some(want), Some(got)) = (values[i], buf.value(i)) else { continue };
        let tol = 1e-9 * want.abs().max(got.abs()) + 1e-12 * s.factor.abs();
        prop_assert!((want - got).abs() <= tol, "{}.{}: sent {want}, decoded {got}", m.name, s.name);
        checked += 1;
    }
    Ok(checked)
}

fn run_db(label: &str, db: &Database) {
    let mut runner = TestRunner::new(Config { cases: 48, failure_persistence: None, ..Config::default() });
    let buf = RefCell::new(DecodeBuf::with_capacity(db.max_signals()));
    let total = Cell::new(0usize);
    runner
        .run(&any::<u64>(), |seed| {
            let mut rng = Rng(seed);
            for m in &db.messages {
                total.set(total.get() + check_message(m, &mut rng, &mut buf.borrow_mut())?);
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{label}: {e}"));
    let total = total.get();
    eprintln!("{label}: {} messages, {total} signal values round-tripped", db.messages.len());
    assert!(total > 0);
}

#[test]
fn shared_dbcs_round_trip() {
    let Some(shared) = common::shared("round-trip property on shared DBCs") else { return };
    for name in common::OPENDBC {
        run_db(name, &dbc::load_file(shared.join("dbc/opendbc").join(name)).unwrap());
    }
}

#[test]
fn project_dbcs_round_trip() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "dbc") {
            run_db(&p.display().to_string(), &dbc::load_file(&p).unwrap());
            n += 1;
        }
    }
    run_db("tests/dbc/layouts.dbc", &dbc::load_file(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/dbc/layouts.dbc")).unwrap());
    assert!(n >= 1, "no DBC in dbc/data");
}
