//! Decoding frames to physical values and encoding values to frames, in f64.
//!
//! Decode of one signal: take its raw bits through the precomputed [`crate::layout::Layout`], interpret
//! them (unsigned, two's complement at the signal's length, or IEEE float/double per `SIG_VALTYPE_`),
//! then `physical = raw * factor + offset`, computed exactly as cantools does it (one f64 multiply and one
//! add, no fused multiply-add), so results are bit-identical in practice. A payload shorter than the
//! message's DBC size is padded with zero bytes; longer payloads are cut to the DBC size (cantools'
//! `allow_excess`). The whole decode touches no heap: the caller owns a [`DecodeBuf`].
//!
//! Encode is the inverse: `raw = round_half_even((physical - offset) / factor)` (Python's `round`, as
//! cantools), with values outside `[min, max]` or outside the raw range of the bit width either rejected
//! or clamped ([`OutOfRange`]); a signal the caller leaves out takes its `GenSigStartValue` (raw).

use crate::error::Error;
use crate::frame::{FD_LENGTHS, Frame, FrameKind, MAX_DATA, len_to_dlc};
use crate::layout::sign_extend;
use crate::model::{Database, Message, Signal, ValueKind};

/// A raw signal value, before factor and offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Raw {
    /// Unsigned integer (up to 64 bits, kept exact).
    Unsigned(u64),
    /// Two's complement integer (up to 64 bits, kept exact).
    Signed(i64),
    /// IEEE float or double.
    Float(f64),
}

impl Raw {
    /// As f64 (may round for integers above 2^53).
    #[inline]
    pub fn as_f64(self) -> f64 {
        match self {
            Raw::Unsigned(u) => u as f64,
            Raw::Signed(i) => i as f64,
            Raw::Float(f) => f,
        }
    }

    /// As an integer key for value tables (`None` for floats).
    #[inline]
    pub fn as_i64(self) -> Option<i64> {
        match self {
            Raw::Unsigned(u) => i64::try_from(u).ok(),
            Raw::Signed(i) => Some(i),
            Raw::Float(_) => None,
        }
    }
}

/// Caller-owned space for the decoded values of one frame; reuse it across frames (no allocation once
/// it has grown to the largest message).
#[derive(Debug, Clone, Default)]
pub struct DecodeBuf {
    values: Vec<f64>,
    raws: Vec<Raw>,
    active: Vec<bool>,
    /// Switch value per signal as cantools computes it: `int(physical)`.
    mux_int: Vec<i64>,
    n: usize,
}

impl DecodeBuf {
    /// A buffer with room for `n` signals.
    pub fn with_capacity(n: usize) -> Self {
        Self { values: vec![0.0; n], raws: vec![Raw::Unsigned(0); n], active: vec![false; n], mux_int: vec![0; n], n: 0 }
    }

    fn reset(&mut self, n: usize) {
        if self.values.len() < n {
            self.values.resize(n, 0.0);
            self.raws.resize(n, Raw::Unsigned(0));
            self.active.resize(n, false);
            self.mux_int.resize(n, 0);
        }
        self.active[..n].fill(false);
        self.n = n;
    }

    /// Physical value of signal `i` if it was present in the last decoded frame.
    #[inline]
    pub fn value(&self, i: usize) -> Option<f64> {
        if i < self.n && self.active[i] { Some(self.values[i]) } else { None }
    }

    /// Raw value of signal `i` if present.
    #[inline]
    pub fn raw(&self, i: usize) -> Option<Raw> {
        if i < self.n && self.active[i] { Some(self.raws[i]) } else { None }
    }

    /// `(signal index, physical value)` of every signal present, in signal order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.active[..self.n].iter().enumerate().filter(|(_, a)| **a).map(|(i, _)| (i, self.values[i]))
    }
}

#[inline]
fn raw_of(s: &Signal, data: &[u8]) -> Raw {
    let bits = s.layout.extract(data);
    match s.kind {
        ValueKind::Integer if s.signed => Raw::Signed(sign_extend(bits, s.length)),
        ValueKind::Integer => Raw::Unsigned(bits),
        ValueKind::Float32 => Raw::Float(f64::from(f32::from_bits(bits as u32))),
        ValueKind::Float64 => Raw::Float(f64::from_bits(bits)),
    }
}

impl Message {
    /// Decodes a payload into `buf` (see the module docs for padding and multiplexing).
    pub fn decode_into(&self, data: &[u8], buf: &mut DecodeBuf) -> Result<(), Error> {
        let mut pad = [0u8; MAX_DATA];
        let k = data.len().min(self.size).min(MAX_DATA);
        pad[..k].copy_from_slice(&data[..k]);
        buf.reset(self.signals.len());
        for &i in &self.decode_order {
            let s = &self.signals[i];
            if let Some(c) = &s.mux
                && !(buf.active[c.multiplexer] && c.matches(buf.mux_int[c.multiplexer])) {
                    continue;
                }
            let raw = raw_of(s, &pad);
            let phys = raw.as_f64() * s.factor + s.offset;
            buf.raws[i] = raw;
            buf.values[i] = phys;
            buf.active[i] = true;
            if s.is_multiplexer {
                let v = phys as i64;
                buf.mux_int[i] = v;
                if let Some(valid) = self.mux_valid.iter().find(|sv| sv.switch == i)
                    && !valid.accepts(v) {
                        return Err(Error::Decode {
                            message: self.name.clone(),
                            id: self.id,
                            reason: format!("multiplexer {} = {v} selects no signal", s.name),
                        });
                    }
            }
        }
        Ok(())
    }
}

/// What to do with a value outside the signal's `[min, max]` or its raw range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutOfRange {
    /// Refuse to encode (the default).
    #[default]
    Error,
    /// Clamp to the nearest valid value.
    Clamp,
}

/// What to do with a signal the caller gives no value for and the DBC gives no `GenSigStartValue`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Missing {
    /// Refuse to encode (the default, as cantools).
    #[default]
    Error,
    /// Send raw 0.
    RawZero,
}

/// Encoding options.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EncodeOptions {
    /// Out-of-range policy.
    pub out_of_range: OutOfRange,
    /// Missing-value policy.
    pub missing: Missing,
}

/// Encoding keeps its per-signal state on the stack: at most this many signals per message (a 64-byte
/// payload holds at most 512 one-bit signals; more is only possible with multiplexing).
pub const MAX_SIGNALS_ENCODE: usize = 512;

fn raw_limits(s: &Signal) -> (f64, f64) {
    let len = i32::from(s.length);
    if s.signed { (-pow2(len - 1), pow2(len - 1) - 1.0) } else { (0.0, pow2(len) - 1.0) }
}

/// `2^k` for `k` in -1022..=1023, exactly (the IEEE 754 exponent field set directly: the value `powi`
/// gives, without its call, which the encode paid twice per signal).
fn pow2(k: i32) -> f64 {
    f64::from_bits(((1023 + k) as u64) << 52)
}

impl Signal {
    /// The payload bits for physical value `phys` (see the module docs); `message` names errors.
    pub fn encode_bits(&self, phys: f64, message: &str, opts: EncodeOptions) -> Result<u64, Error> {
        let err = |reason: String| Error::Encode { message: message.to_string(), signal: self.name.clone(), reason };
        if phys.is_nan() && self.kind == ValueKind::Integer {
            return Err(err("value is NaN".into()));
        }
        let mut phys = phys;
        let lo = self.min.unwrap_or(f64::NEG_INFINITY);
        let hi = self.max.unwrap_or(f64::INFINITY);
        // A value decoded from an in-range raw value may exceed [min, max] by a rounding error
        // (raw 1021 * 0.04 - 20.4 = 20.440000000000005 for max 20.44): tolerate 1e-9 relative.
        let tol = 1e-9 * lo.abs().max(hi.abs()).max(self.factor.abs()).min(f64::MAX);
        if phys < lo - tol || phys > hi + tol {
            match opts.out_of_range {
                OutOfRange::Error => return Err(err(format!("{phys} is outside [{lo}, {hi}]"))),
                OutOfRange::Clamp => phys = phys.clamp(lo, hi),
            }
        }
        self.raw_to_bits((phys - self.offset) / self.factor, &err, opts)
    }

    /// The payload bits for a raw value (no `[min, max]` check; the bit width's range still applies):
    /// how a `GenSigStartValue`, which is raw, is sent.
    pub fn encode_raw_bits(&self, raw: f64, message: &str, opts: EncodeOptions) -> Result<u64, Error> {
        let err = |reason: String| Error::Encode { message: message.to_string(), signal: self.name.clone(), reason };
        if raw.is_nan() && self.kind == ValueKind::Integer {
            return Err(err("raw value is NaN".into()));
        }
        self.raw_to_bits(raw, &err, opts)
    }

    fn raw_to_bits(&self, scaled: f64, err: &dyn Fn(String) -> Error, opts: EncodeOptions) -> Result<u64, Error> {
        match self.kind {
            ValueKind::Float32 => Ok(u64::from((scaled as f32).to_bits())),
            ValueKind::Float64 => Ok(scaled.to_bits()),
            ValueKind::Integer => {
                let mut r = scaled.round_ties_even();
                let (rlo, rhi) = raw_limits(self);
                if !(r >= rlo && r <= rhi) {
                    match opts.out_of_range {
                        OutOfRange::Error => {
                            return Err(err(format!(
                                "raw {r} is outside the {}-bit {} range",
                                self.length,
                                if self.signed { "signed" } else { "unsigned" }
                            )));
                        }
                        OutOfRange::Clamp => r = r.clamp(rlo, rhi),
                    }
                }
                let bits = if self.signed { (r as i64) as u64 } else { r as u64 };
                Ok(if self.length >= 64 { bits } else { bits & ((1u64 << self.length) - 1) })
            }
        }
    }

    /// Physical value of a raw value (the decode formula).
    pub fn physical(&self, raw: Raw) -> f64 {
        raw.as_f64() * self.factor + self.offset
    }
}

impl Message {
    /// Encodes one value per signal (`values[i]` for `signals[i]`, `None` = use `GenSigStartValue`).
    ///
    /// Multiplexed signals are written only when their switch selects them; a missing value for a
    /// written signal without a start value is an error.
    pub fn encode(&self, values: &[Option<f64>], opts: EncodeOptions) -> Result<Frame, Error> {
        // The per-signal state is sized for the message: zeroing 512 entries per frame cost more than
        // encoding a typical 1-8 signal message.
        match self.signals.len() {
            n if n <= 32 => self.encode_with::<32>(values, opts),
            n if n <= MAX_SIGNALS_ENCODE => self.encode_with::<MAX_SIGNALS_ENCODE>(values, opts),
            _ => Err(Error::Encode { message: self.name.clone(), signal: String::new(), reason: format!("more than {MAX_SIGNALS_ENCODE} signals") }),
        }
    }

    /// [`Message::encode`] with room for `N >= signals.len()` signals.
    fn encode_with<const N: usize>(&self, values: &[Option<f64>], opts: EncodeOptions) -> Result<Frame, Error> {
        let mut data = [0u8; MAX_DATA];
        let mut active = [false; N];
        let mut mux_int = [0i64; N];
        for &i in &self.decode_order {
            let s = &self.signals[i];
            if let Some(c) = &s.mux
                && !(active[c.multiplexer] && c.matches(mux_int[c.multiplexer])) {
                    continue;
                }
            let bits = match (values.get(i).copied().flatten(), s.start_value_raw) {
                (Some(v), _) => s.encode_bits(v, &self.name, opts)?,
                (None, Some(r)) => s.encode_raw_bits(r, &self.name, opts)?,
                (None, None) if opts.missing == Missing::RawZero => 0,
                (None, None) => {
                    return Err(Error::Encode {
                        message: self.name.clone(),
                        signal: s.name.clone(),
                        reason: "no value given and no GenSigStartValue".into(),
                    });
                }
            };
            s.layout.insert(&mut data, bits);
            active[i] = true;
            if s.is_multiplexer {
                mux_int[i] = s.physical(raw_of(s, &data)) as i64;
            }
        }
        let fd = self.is_fd || self.size > 8;
        let len = if fd { len_to_dlc(self.size).map_or(self.size, |d| FD_LENGTHS[d as usize]) } else { self.size };
        Frame::new(self.id, self.extended, &data[..len], fd).ok_or_else(|| Error::Encode {
            message: self.name.clone(),
            signal: String::new(),
            reason: format!("cannot build a frame of {len} bytes with id 0x{:X}", self.id),
        })
    }

    /// Encodes `name = value` pairs; unnamed signals take their start values.
    pub fn encode_named(&self, pairs: &[(&str, f64)], opts: EncodeOptions) -> Result<Frame, Error> {
        let mut values = vec![None; self.signals.len()];
        for (name, v) in pairs {
            let i = self
                .signal_index(name)
                .ok_or_else(|| Error::UnknownSignal { message: self.name.clone(), signal: (*name).to_string() })?;
            values[i] = Some(*v);
        }
        self.encode(&values, opts)
    }
}

impl Database {
    /// Decodes a frame if the database defines its id: `None` for unknown ids and for remote and error
    /// frames, else the message index (values in `buf`) or the decode error.
    #[inline]
    pub fn decode(&self, frame: &Frame, buf: &mut DecodeBuf) -> Option<Result<usize, Error>> {
        if matches!(frame.kind, FrameKind::Remote | FrameKind::Error) {
            return None;
        }
        let idx = self.lookup(frame.id, frame.extended)?;
        Some(self.messages[idx].decode_into(frame.data(), buf).map(|()| idx))
    }
}

#[cfg(test)]
mod tests {
    use super::pow2;

    #[test]
    fn pow2_equals_powi_to_the_bit_for_every_signal_length() {
        // Signal lengths are 1..=64 bits (raw limits use k = length - 1 and length); 0 and 255 bound it.
        for k in -1..=255 {
            assert_eq!(pow2(k).to_bits(), 2f64.powi(k).to_bits(), "2^{k}");
        }
    }
}
