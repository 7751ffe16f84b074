//! The estimator's calibration to the NAV_CALIB output frame (id 1032, docs/output-frames.md): where the
//! calibration in use comes from (`ecu::calibration::CalibrationSource`), how many restored calibrations
//! were dropped since start, and the learned values' uncertainty, so a telematics unit sees a restored
//! calibration that no longer fits (issue #19) being detected and re-learned.
//!
//! Profile as every output message ([`crate::output`]): byte 0 the CRC ([`crate::output::frame_crc`]),
//! bits 8-11 a COUNTER of its own that steps by one (mod 16) per NAV_CALIB frame, as the DBC's profile
//! says of every message ("steps by one per transmission of that message") and as NAV_EVENT's does. Not
//! the epoch's counter: NAV_CALIB is sent with every tenth epoch, so the epoch's counter would jump by about
//! ten between two of them, and a receiver's per-message rolling-counter check (navd's own
//! [`crate::rolling`], which checks every message with a COUNTER on a bus it reads, navd's own output
//! looped back included) would count every NAV_CALIB as lost frames. A receiver pairs NAV_CALIB with its
//! epoch by time: it is the last frame of that epoch ([`crate::pipeline::Epoch::all_frames`]).
//!
//! Rate ([`CalibEncoder::on_epoch`]): with the first output epoch, then with the first epoch at least 1 s
//! (output time) after the previous NAV_CALIB, and at once in the epoch where `SOURCE` or `RELEARNS`
//! changes. The pipeline also starts the schedule anew ([`CalibEncoder::restart`]) where it starts the
//! output phase anew (the first input, and the first after a silence of the inputs): from there the
//! epochs follow the input stamps alone, and so does NAV_CALIB, so a live run and the offline replay of
//! its recording send it in the same epochs (the status-only epochs of the service's tick before, on its
//! own clock, cannot be replayed to the nanosecond). The rule is the DBC's `GenMsgCycleTime` of 1000 ms: a receiver calls the message stale after
//! 2 s without one.
//!
//! Unknown values (the DBC's comments): a 1-sigma the estimator does not give (`sigma: None`, as in a
//! state file of version 2, or an estimator that learns no calibration) is sent as the signal's maximum
//! raw 255, which also means "this or more"; an unknown ODO_SCALE as raw -32768. `SOURCE` 0 says the
//! estimator learns no calibration, and then every other signal is unknown and `RELEARNS` 0.

use dbc::Frame;
use dbc::codec::{EncodeOptions, Missing, OutOfRange};
use dbc::model::Database;
use ecu::calibration::{Calibration, CalibrationSource, CalibrationStatus};

use crate::Error;
use crate::output::{OUTPUT_DBC, sealed, unreachable_frame};

/// The message name in the output DBC.
pub const MESSAGE_NAME: &str = "NAV_CALIB";
/// The message id.
pub const MESSAGE_ID: u32 = 1032;
/// Period of NAV_CALIB while nothing changes, ns of output time (the DBC's `GenMsgCycleTime`, 1000 ms).
pub const PERIOD_NS: i64 = 1_000_000_000;

/// GYRO_BIAS_STD: 0.005 deg/s per bit, raw 255 (1.275 deg/s) = unknown or above.
const GYRO_STD_STEP_DEGPS: f64 = 0.005;
const GYRO_STD_MAX_DEGPS: f64 = 255.0 * GYRO_STD_STEP_DEGPS;
/// ODO_SCALE: 1e-5 per bit, signed 16 bits; raw -32768 = unknown, known values clamped to +-32767 raw.
const ODO_STEP: f64 = 1e-5;
const ODO_UNKNOWN: f64 = -32768.0 * ODO_STEP;
const ODO_MAX: f64 = 32767.0 * ODO_STEP;
/// ODO_SCALE_STD: 1e-4 per bit, raw 255 (0.0255) = unknown or above.
const ODO_STD_STEP: f64 = 1e-4;
const ODO_STD_MAX: f64 = 255.0 * ODO_STD_STEP;
/// MOUNT_STD: 0.05 deg per bit, raw 255 (12.75 deg) = unknown or above.
const MOUNT_STD_STEP_DEG: f64 = 0.05;
const MOUNT_STD_MAX_DEG: f64 = 255.0 * MOUNT_STD_STEP_DEG;
/// RELEARNS saturates here (8 bits).
pub const RELEARNS_MAX: u64 = 255;

/// The NAV_CALIB `SOURCE` code: 0 no calibration learned, else the [`CalibrationSource`]'s own code
/// (1 cold start, 2 restored, 3 re-learned).
pub fn source_code(s: Option<CalibrationSource>) -> u8 {
    s.map_or(0, |s| s as u8)
}

/// A 1-sigma on an 8-bit "raw 255 = unknown or above" signal of `step` per bit: unknown (None, NaN,
/// negative) and values of `max` or more are `max`; a known value below `max` stays below it (at most raw
/// 254), so raw 255 never hides a value that was known to be smaller.
fn std_value(v: Option<f64>, step: f64, max: f64) -> f64 {
    match v.filter(|x| x.is_finite() && *x >= 0.0) {
        Some(x) if x < max => x.min(max - step),
        _ => max,
    }
}

/// Encodes NAV_CALIB and decides when it is sent.
#[derive(Debug)]
pub struct CalibEncoder {
    db: Database,
    msg: usize,
    /// Output time of the last NAV_CALIB, with the `SOURCE` and `RELEARNS` it carried.
    last: Option<(i64, u8, u64)>,
    /// COUNTER of the next NAV_CALIB (0..15).
    counter: u8,
}

impl CalibEncoder {
    /// Loads the embedded output DBC.
    pub fn new() -> Result<Self, Error> {
        let db = dbc::load::load_str(OUTPUT_DBC, "navecu_output.dbc (embedded)")
            .map_err(|e| Error::Config { key: "output dbc".into(), reason: e.to_string() })?;
        let msg = db
            .message_index(MESSAGE_NAME)
            .ok_or_else(|| Error::Config { key: "output dbc".into(), reason: format!("has no message {MESSAGE_NAME}") })?;
        if db.messages[msg].id != MESSAGE_ID {
            return Err(Error::Config { key: "output dbc".into(), reason: format!("{MESSAGE_NAME} is not id {MESSAGE_ID}") });
        }
        Ok(Self { db, msg, last: None, counter: 0 })
    }

    /// Starts the schedule anew: the next epoch sends NAV_CALIB (its COUNTER goes on stepping).
    pub fn restart(&mut self) {
        self.last = None;
    }

    /// The output epoch at `t_ns` (output time): the NAV_CALIB frame when one is due (the first epoch, 1 s
    /// after the last one, or `SOURCE` / `RELEARNS` changed; module doc), its COUNTER one step on from the
    /// previous NAV_CALIB's; else None.
    pub fn on_epoch(&mut self, t_ns: i64, status: Option<CalibrationStatus>, cal: Option<&Calibration>) -> Option<Frame> {
        let key = (source_code(status.map(|s| s.source)), status.map_or(0, |s| s.relearns.min(RELEARNS_MAX)));
        let due = match self.last {
            None => true,
            Some((t, s, r)) => t_ns.saturating_sub(t) >= PERIOD_NS || (s, r) != key,
        };
        if !due {
            return None;
        }
        self.last = Some((t_ns, key.0, key.1));
        let counter = self.counter;
        self.counter = (self.counter + 1) % 16;
        Some(self.encode(counter, status, cal))
    }

    /// The NAV_CALIB frame for `status` and the learned values `cal` (the estimator's
    /// `calibration_status()` and `calibration()`), with COUNTER `counter` (mod 16).
    pub fn encode(&self, counter: u8, status: Option<CalibrationStatus>, cal: Option<&Calibration>) -> Frame {
        // Without a status the estimator learns no calibration: whatever it returns is not sent.
        let cal = cal.filter(|_| status.is_some());
        let sigma = cal.and_then(|c| c.sigma);
        let gyro_std = sigma.map(|s| s.gyro_bias_radps.iter().fold(0.0f64, |m, v| m.max(v.abs())).to_degrees());
        let odo = cal.map(|c| c.odometer_scale_error).filter(|k| k.is_finite()).map_or(ODO_UNKNOWN, |k| k.clamp(-ODO_MAX, ODO_MAX));
        let mount_std = sigma.map(|s| s.mount_pitch_rad.abs().max(s.mount_yaw_rad.abs()).to_degrees());
        let values = [
            None,
            Some(f64::from(counter % 16)),
            Some(f64::from(source_code(status.map(|s| s.source)))),
            Some(status.map_or(0, |s| s.relearns.min(RELEARNS_MAX)) as f64),
            Some(std_value(gyro_std, GYRO_STD_STEP_DEGPS, GYRO_STD_MAX_DEGPS)),
            Some(odo),
            Some(std_value(sigma.map(|s| s.odometer_scale_error), ODO_STD_STEP, ODO_STD_MAX)),
            Some(std_value(mount_std, MOUNT_STD_STEP_DEG, MOUNT_STD_MAX_DEG)),
        ];
        let opts = EncodeOptions { out_of_range: OutOfRange::Clamp, missing: Missing::RawZero };
        let m = &self.db.messages[self.msg];
        // Every value is finite and within its signal's range, and the CRC (index 0) is a placeholder:
        // encoding cannot fail (an empty frame of id 0 would be sent if it did, and fail every check).
        let Ok(f) = m.encode(&values, opts) else { return unreachable_frame() };
        sealed(f)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::output::check_crc;
    use ecu::calibration::CalibrationSigma;

    /// Every signal of a NAV_CALIB frame, by name, decoded with the dbc crate.
    fn decode(enc: &CalibEncoder, f: &Frame) -> std::collections::HashMap<String, f64> {
        let mut buf = dbc::codec::DecodeBuf::with_capacity(enc.db.max_signals());
        let m = enc.db.decode(f, &mut buf).unwrap().unwrap();
        enc.db.messages[m].signals.iter().enumerate().map(|(k, s)| (s.name.clone(), buf.value(k).unwrap())).collect()
    }

    fn calibration() -> Calibration {
        let sigma = CalibrationSigma {
            gyro_bias_radps: [1e-4, (-0.25f64).to_radians(), 2e-4],
            odometer_scale_error: 3.2e-3,
            mount_pitch_rad: 0.5f64.to_radians(),
            mount_yaw_rad: 1.5f64.to_radians(),
            ..CalibrationSigma::default()
        };
        Calibration { odometer_scale_error: -0.01234, sigma: Some(sigma), ..Calibration::default() }
    }

    #[test]
    fn frame_carries_values_counter_and_crc() {
        let enc = CalibEncoder::new().unwrap();
        let st = CalibrationStatus { source: CalibrationSource::Relearned, relearns: 2 };
        let f = enc.encode(13, Some(st), Some(&calibration()));
        assert_eq!((f.id, f.data().len()), (MESSAGE_ID, 8));
        assert!(check_crc(&f));
        let v = decode(&enc, &f);
        assert_eq!((v["COUNTER"], v["SOURCE"], v["RELEARNS"]), (13.0, 3.0, 2.0));
        assert!((v["GYRO_BIAS_STD"] - 0.25).abs() < 1e-9, "largest axis, deg/s: {v:?}");
        assert!((v["ODO_SCALE"] - -0.01234).abs() < 1e-9, "{v:?}");
        assert!((v["ODO_SCALE_STD"] - 0.0032).abs() < 1e-9, "{v:?}");
        assert!((v["MOUNT_STD"] - 1.5).abs() < 1e-9, "larger of pitch and yaw, deg: {v:?}");
        // A flipped bit, or the same bytes under another id, fails the CRC.
        let mut bad = f.data().to_vec();
        bad[4] ^= 0x01;
        assert!(!check_crc(&Frame::new(f.id, false, &bad, false).unwrap()));
        assert!(!check_crc(&Frame::new(1029, false, f.data(), false).unwrap()));
        // COUNTER is taken mod 16.
        assert_eq!(decode(&enc, &enc.encode(17, Some(st), Some(&calibration())))["COUNTER"], 1.0);
    }

    #[test]
    fn unknowns_saturation_and_clamping() {
        let enc = CalibEncoder::new().unwrap();
        // An estimator that learns no calibration: SOURCE 0, every value unknown (even if it returned one).
        let raw = |f: &Frame| f.data().to_vec();
        let none = enc.encode(0, None, Some(&calibration()));
        assert!(check_crc(&none));
        assert_eq!(&raw(&none)[1..], &[0x00, 0x00, 0xFF, 0x00, 0x80, 0xFF, 0xFF], "SOURCE 0, RELEARNS 0, raw 255 / -32768");
        // Cold start without sigmas (a version-2 state file): values known, sigmas unknown; RELEARNS saturates.
        let st = CalibrationStatus { source: CalibrationSource::Cold, relearns: 1000 };
        let c = Calibration { sigma: None, odometer_scale_error: 0.5, ..calibration() };
        let f = enc.encode(0, Some(st), Some(&c));
        let v = decode(&enc, &f);
        assert_eq!((v["SOURCE"], v["RELEARNS"]), (1.0, 255.0), "saturating at 255");
        assert_eq!((f.data()[3], f.data()[6], f.data()[7]), (255, 255, 255), "unknown sigmas: {v:?}");
        assert!((v["ODO_SCALE"] - 0.32767).abs() < 1e-12, "clamped to +32767 raw, never the unknown raw: {v:?}");
        let v = decode(&enc, &enc.encode(0, Some(st), Some(&Calibration { odometer_scale_error: -0.5, ..c })));
        assert!((v["ODO_SCALE"] - -0.32767).abs() < 1e-12, "{v:?}");
        let v = decode(&enc, &enc.encode(0, Some(st), Some(&Calibration { odometer_scale_error: f64::NAN, ..c })));
        assert!((v["ODO_SCALE"] - ODO_UNKNOWN).abs() < 1e-12, "NaN is unknown: {v:?}");
        // Sigmas at or above the range say so with raw 255; just below it they stay at raw 254.
        let mut big = calibration();
        let s = big.sigma.as_mut().unwrap();
        (s.gyro_bias_radps[0], s.odometer_scale_error, s.mount_pitch_rad) = (1.0, f64::NAN, 1.274f64.to_radians() * 10.0);
        let f = enc.encode(0, Some(st), Some(&big));
        assert_eq!((f.data()[3], f.data()[6], f.data()[7]), (255, 255, 254), "{:?}", decode(&enc, &f));
        let s = big.sigma.as_mut().unwrap();
        s.gyro_bias_radps = [1.274f64.to_radians(), 0.0, 0.0];
        assert!((decode(&enc, &enc.encode(0, Some(st), Some(&big)))["GYRO_BIAS_STD"] - 1.27).abs() < 1e-9);
        // A status without values: SOURCE and RELEARNS, every value unknown.
        let none_values = enc.encode(0, Some(CalibrationStatus { source: CalibrationSource::Restored, relearns: 0 }), None);
        assert_eq!(&raw(&none_values)[1..], &[0x20, 0x00, 0xFF, 0x00, 0x80, 0xFF, 0xFF]);
    }

    #[test]
    fn sent_at_one_hertz_and_on_change() {
        let mut enc = CalibEncoder::new().unwrap();
        let st = |source, relearns| Some(CalibrationStatus { source, relearns });
        let restored = st(CalibrationSource::Restored, 0);
        let mut sent = Vec::new();
        // 10 Hz epochs for 3.05 s; at 1.25 s the restored calibration is dropped.
        for k in 0..31i64 {
            let t = 5_000_000_000 + k * 100_000_000;
            let s = if k < 12 { restored } else { st(CalibrationSource::Relearned, 1) };
            if let Some(f) = enc.on_epoch(t, s, Some(&calibration())) {
                let v = decode(&enc, &f);
                sent.push((k, v["COUNTER"], v["SOURCE"], v["RELEARNS"]));
            }
        }
        // First, 1 s, the change, 1 s after it; COUNTER one step per NAV_CALIB.
        assert_eq!(sent, [(0, 0.0, 2.0, 0.0), (10, 1.0, 2.0, 0.0), (12, 2.0, 3.0, 1.0), (22, 3.0, 3.0, 1.0)]);
        // An epoch grid that misses the second (a gap): the first epoch at least 1 s after the last one.
        let mut enc = CalibEncoder::new().unwrap();
        let got: Vec<i64> = [0, 700, 1300, 1900, 2400].iter().filter(|&&ms| enc.on_epoch(ms * 1_000_000, restored, None).is_some()).copied().collect();
        assert_eq!(got, [0, 1300, 2400]);
        // A restart (the pipeline's new output phase) sends it with the next epoch.
        enc.restart();
        assert!(enc.on_epoch(2500 * 1_000_000, restored, None).is_some());
        assert!(enc.on_epoch(2600 * 1_000_000, restored, None).is_none());
        // The counter wraps at 16.
        let mut enc = CalibEncoder::new().unwrap();
        let frames: Vec<Frame> = (0..18i64).filter_map(|k| enc.on_epoch(k * PERIOD_NS, restored, None)).collect();
        let counters: Vec<f64> = frames.iter().map(|f| decode(&enc, f)["COUNTER"]).collect();
        assert_eq!(counters, (0..18).map(|k| f64::from(k % 16)).collect::<Vec<_>>());
    }
}
