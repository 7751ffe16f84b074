//! Bus load from observed frames, sans-IO: frames in (with their receive times), a report out.
//!
//! The load of a bus over an observation window of `T` seconds is the fraction of that time the bus was
//! busy carrying frames: `sum_i (nominal_bits_i / bitrate + data_bits_i / dbitrate) / T` (see
//! [`crate::bits`] for the bit counts, stuffing and the CAN FD phases). For classic CAN this is the
//! `bits / (bitrate T)` that `canbusload` prints. The window is the caller's: the time the tool listened,
//! not the span between the first and last frame (a quiet bus is a lightly loaded bus).

use std::collections::BTreeMap;

use dbc::frame::Frame;
use serde::Serialize;

use crate::bits::{Stuffing, WireBits, wire_bits};

/// Bit rates and the stuffing model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusParams {
    /// Nominal (arbitration) bit rate, bit/s.
    pub bitrate_bps: f64,
    /// CAN FD data bit rate, bit/s (equal to `bitrate_bps` on a classic bus).
    pub dbitrate_bps: f64,
    /// How stuff bits are counted.
    pub stuffing: Stuffing,
}

/// Counters of one identifier.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct IdAcc {
    frames: u64,
    bits: u64,
    payload_bytes: u64,
    busy_s: f64,
}

/// The accumulator.
#[derive(Debug, Clone)]
pub struct BusLoad {
    params: BusParams,
    per_id: BTreeMap<(u32, bool), IdAcc>,
    error_frames: u64,
}

/// One identifier in a [`Report`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdReport {
    /// Identifier.
    pub id: u32,
    /// 29-bit identifier.
    pub extended: bool,
    /// Frames seen.
    pub frames: u64,
    /// Frames per second over the window.
    pub rate_hz: f64,
    /// Bits on the wire, stuff bits included (both phases).
    pub bits: u64,
    /// Mean bits per frame.
    pub bits_per_frame: f64,
    /// Share of the bus time, percent.
    pub load_pct: f64,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Observation window, s.
    pub window_s: f64,
    /// Nominal bit rate, bit/s.
    pub bitrate_bps: f64,
    /// Data bit rate, bit/s.
    pub dbitrate_bps: f64,
    /// Stuffing model.
    pub stuffing: Stuffing,
    /// Frames on the wire (error frames excluded).
    pub frames: u64,
    /// Error frames reported by the controller (not counted in the load).
    pub error_frames: u64,
    /// Bits on the wire.
    pub bits: u64,
    /// Payload bits.
    pub payload_bits: u64,
    /// Bus load, percent.
    pub load_pct: f64,
    /// Per identifier, by descending load.
    pub per_id: Vec<IdReport>,
}

impl BusLoad {
    /// An empty accumulator.
    pub fn new(params: BusParams) -> Self {
        Self { params, per_id: BTreeMap::new(), error_frames: 0 }
    }

    /// One observed frame; returns its bits (`None` for an error frame).
    pub fn on_frame(&mut self, frame: &Frame) -> Option<WireBits> {
        let Some(w) = wire_bits(frame, self.params.stuffing) else {
            self.error_frames += 1;
            return None;
        };
        let acc = self.per_id.entry((frame.id, frame.extended)).or_default();
        acc.frames += 1;
        acc.bits += u64::from(w.total());
        acc.payload_bytes += u64::from(frame.len);
        acc.busy_s += w.duration_s(self.params.bitrate_bps, self.params.dbitrate_bps);
        Some(w)
    }

    /// The report over a window of `window_s` seconds.
    pub fn report(&self, window_s: f64) -> Report {
        let w = if window_s > 0.0 { window_s } else { f64::NAN };
        let mut per_id: Vec<IdReport> = self
            .per_id
            .iter()
            .map(|(&(id, extended), a)| IdReport {
                id,
                extended,
                frames: a.frames,
                rate_hz: a.frames as f64 / w,
                bits: a.bits,
                bits_per_frame: a.bits as f64 / a.frames as f64,
                load_pct: 100.0 * a.busy_s / w,
            })
            .collect();
        per_id.sort_by(|a, b| b.load_pct.total_cmp(&a.load_pct).then(a.id.cmp(&b.id)));
        let busy: f64 = self.per_id.values().map(|a| a.busy_s).sum();
        Report {
            window_s,
            bitrate_bps: self.params.bitrate_bps,
            dbitrate_bps: self.params.dbitrate_bps,
            stuffing: self.params.stuffing,
            frames: self.per_id.values().map(|a| a.frames).sum(),
            error_frames: self.error_frames,
            bits: self.per_id.values().map(|a| a.bits).sum(),
            payload_bits: self.per_id.values().map(|a| 8 * a.payload_bytes).sum(),
            load_pct: 100.0 * busy / w,
            per_id,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn params(stuffing: Stuffing) -> BusParams {
        BusParams { bitrate_bps: 500_000.0, dbitrate_bps: 2_000_000.0, stuffing }
    }

    /// 100 frames of 8 bytes, 11-bit, worst case 135 bits each, in 1 s at 500 kbit/s: 13 500 bits = 2.7 %.
    #[test]
    fn classic_load_is_bits_over_bitrate() {
        let mut b = BusLoad::new(params(Stuffing::WorstCase));
        let f = Frame::new(0x100, false, &[0; 8], false).unwrap();
        for _ in 0..100 {
            b.on_frame(&f);
        }
        let r = b.report(1.0);
        assert_eq!((r.frames, r.bits, r.payload_bits), (100, 13_500, 6400));
        assert!((r.load_pct - 2.7).abs() < 1e-9, "{}", r.load_pct);
        assert_eq!(r.per_id.len(), 1);
        assert!((r.per_id[0].rate_hz - 100.0).abs() < 1e-9);
        assert!((r.per_id[0].bits_per_frame - 135.0).abs() < 1e-9);
    }

    /// A CAN FD frame with BRS: its data phase counts at the data rate.
    #[test]
    fn fd_data_phase_at_the_data_rate() {
        let mut b = BusLoad::new(params(Stuffing::None));
        let f = Frame::from_parts(0x42, false, dbc::FrameKind::Fd { brs: true, esi: false }, &[0x55; 8], None).unwrap();
        let w = b.on_frame(&f).unwrap();
        let r = b.report(0.001);
        let expect = 100.0 * (f64::from(w.nominal) / 500e3 + f64::from(w.data) / 2e6) / 0.001;
        assert!((r.load_pct - expect).abs() < 1e-9);
        assert!((expect - 100.0 * (29.0 / 500e3 + 91.0 / 2e6) / 0.001).abs() < 1e-9);
    }

    #[test]
    fn per_id_sorted_by_load_and_error_frames_apart() {
        let mut b = BusLoad::new(params(Stuffing::Exact));
        let small = Frame::new(0x200, false, &[1], false).unwrap();
        let big = Frame::new(0x300, false, &[1; 8], false).unwrap();
        b.on_frame(&small);
        b.on_frame(&big);
        b.on_frame(&big);
        b.on_frame(&Frame::from_parts(0x4, true, dbc::FrameKind::Error, &[0; 8], None).unwrap());
        let r = b.report(2.0);
        assert_eq!(r.per_id.iter().map(|i| i.id).collect::<Vec<_>>(), vec![0x300, 0x200]);
        assert_eq!((r.frames, r.error_frames), (3, 1));
        let sum: f64 = r.per_id.iter().map(|i| i.load_pct).sum();
        assert!((sum - r.load_pct).abs() < 1e-9);
    }
}
