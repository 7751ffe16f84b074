//! Estimates to the project's output frames (`dbc/data/navecu_output.dbc`, documented in
//! docs/output-frames.md), each protected by a rolling counter and a CRC.
//!
//! Profile (the same for every output message, 8 bytes):
//! - byte 0: CRC-8/SAE-J1850 (polynomial 0x1D, initial 0xFF, final XOR 0xFF; check value 0x4B for the ASCII
//!   string "123456789") over the message id as two little-endian bytes, then bytes 1 to 7;
//! - bits 8-11: a counter, one step (mod 16) per output epoch; every message of one epoch carries the same
//!   value, so a receiver pairs NAV_POS_LAT with NAV_POS_LON by it and sees a lost frame as a jump.
//!
//! Values out of a signal's range are clamped, and a quantity the estimator does not know (no position yet,
//! no heading covariance) is sent as the signal's documented "unknown" value rather than a made-up number.
//! Nothing is ever sent as NaN.

use dbc::Frame;
use dbc::codec::{EncodeOptions, Missing, OutOfRange};
use dbc::model::Database;
use ecu::estimate::{Estimate, Mode};
use ecu::sample::Stream;

use crate::Error;

/// The output DBC, embedded so the service and its receivers agree on one file.
pub use crate::dbc_text::OUTPUT_DBC;

/// CRC-8/SAE-J1850.
pub fn crc8_j1850(bytes: impl IntoIterator<Item = u8>) -> u8 {
    let mut crc: u8 = 0xFF;
    for b in bytes {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 { (crc << 1) ^ 0x1D } else { crc << 1 };
        }
    }
    crc ^ 0xFF
}

/// The CRC byte for a payload of message `id` (bytes 1.. of `data`).
pub fn frame_crc(id: u32, data: &[u8]) -> u8 {
    let idb = (id as u16).to_le_bytes();
    crc8_j1850(idb.into_iter().chain(data.iter().skip(1).copied()))
}

/// An encoded 8-byte output frame with its CRC byte (byte 0, a placeholder from the encoder) filled in:
/// the one place every output message (the epoch's six, NAV_EVENT*, NAV_CALIB) is sealed. A frame that
/// is not 8 bytes long is returned as it is (the output DBC has none).
pub(crate) fn sealed(f: Frame) -> Frame {
    let Some(bytes) = f.data().get(..8) else { return f };
    let mut data = [0u8; 8];
    data.copy_from_slice(bytes);
    data[0] = frame_crc(f.id, &data);
    Frame::new(f.id, f.extended, &data, false).unwrap_or(f)
}

/// Whether a received output frame's CRC is right.
pub fn check_crc(frame: &Frame) -> bool {
    frame.data().first().is_some_and(|&c| c == frame_crc(frame.id, frame.data()))
}

/// Health of one input, as sent in NAV_STATUS.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Health {
    /// Arriving and plausible.
    #[default]
    Ok = 0,
    /// Not in the configuration.
    NotConfigured = 1,
    /// No sample within its timeout.
    Stopped = 2,
    /// Out of range or frozen (repeating the same value).
    Implausible = 3,
}

/// Health of every input, indexed by [`Stream`] (`health[Stream::Gnss as usize]`), like every other
/// per-input array; NAV_STATUS sends them in its own order, [`HEALTH_ORDER`].
pub type HealthBits = [Health; Stream::COUNT];

/// NAV_STATUS's health signals in their wire order (signals 4 to 9 of the message), each with the stream it
/// reports. The wire format is fixed (docs/output-frames.md); this table is the only place that order
/// exists, and [`OutputEncoder::new`] checks it against the embedded DBC's signal names.
pub const HEALTH_ORDER: [(Stream, &str); Stream::COUNT] = [
    (Stream::Imu, "HEALTH_IMU"),
    (Stream::Gnss, "HEALTH_GNSS"),
    (Stream::WheelSpeed, "HEALTH_WHEELS"),
    (Stream::YawRate, "HEALTH_YAW_RATE"),
    (Stream::VehicleSpeed, "HEALTH_SPEED"),
    (Stream::Mag, "HEALTH_MAG"),
];

/// Index of NAV_STATUS's first health signal in its message (after CRC, COUNTER, MODE, SINCE_GNSS).
const FIRST_HEALTH_SIGNAL: usize = 4;

/// What NAV_STATUS says besides the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Status {
    /// Per-input health.
    pub health: HealthBits,
    /// Samples rejected since start.
    pub rejected: u64,
}

/// What NAV_STATUS says that only the live service knows (`SAVE_FAILING`, `INPUT_FAULTS`); all zero in
/// replays, so replayed frames are unchanged by it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ServiceStatus {
    /// The latest state save failed.
    pub save_failing: bool,
    /// Frames, datagrams and NMEA sentences dropped or found faulty at the inputs since start (sent mod 8).
    pub input_faults: u64,
}

/// A health state in words, for logs.
pub fn health_word(h: Health) -> &'static str {
    match h {
        Health::Ok => "ok",
        Health::NotConfigured => "not configured",
        Health::Stopped => "stopped",
        Health::Implausible => "implausible",
    }
}

/// Frames of one output epoch (NAV_EVENT frames come on their own).
pub const FRAMES_PER_EPOCH: usize = 6;
const N: usize = FRAMES_PER_EPOCH;
/// The messages of one epoch, in the order [`OutputEncoder::encode`] returns their frames.
pub const MESSAGE_NAMES: [&str; N] = ["NAV_POS_LAT", "NAV_POS_LON", "NAV_VELOCITY", "NAV_HEADING", "NAV_DISTANCE", "NAV_STATUS"];

/// Encodes estimates into the six output frames.
#[derive(Debug)]
pub struct OutputEncoder {
    db: Database,
    msgs: [usize; N],
    counter: u8,
    service: ServiceStatus,
}

/// The NAV_STATUS `MODE` code of a mode (0 aligning, 1 GNSS-aided, 2 dead reckoning, 3 degraded): the one table, also the FMU's `mode` output.
pub fn mode_code(m: Mode) -> f64 {
    match m {
        Mode::Aligning => 0.0,
        Mode::GnssAided => 1.0,
        Mode::DeadReckoning { .. } => 2.0,
        Mode::Degraded => 3.0,
    }
}

/// `v` if finite, else `unknown`.
fn or(v: Option<f64>, unknown: f64) -> f64 {
    v.filter(|x| x.is_finite()).unwrap_or(unknown)
}

impl OutputEncoder {
    /// Loads the embedded output DBC.
    pub fn new() -> Result<Self, Error> {
        let db = dbc::load::load_str(OUTPUT_DBC, "navecu_output.dbc (embedded)")
            .map_err(|e| Error::Config { key: "output dbc".into(), reason: e.to_string() })?;
        let mut msgs = [0; N];
        for (k, name) in MESSAGE_NAMES.iter().enumerate() {
            msgs[k] = db
                .message_index(name)
                .ok_or_else(|| Error::Config { key: "output dbc".into(), reason: format!("has no message {name}") })?;
        }
        let status = &db.messages[msgs[N - 1]];
        for (k, (_, name)) in HEALTH_ORDER.iter().enumerate() {
            if status.signal_index(name) != Some(FIRST_HEALTH_SIGNAL + k) {
                let reason = format!("NAV_STATUS signal {} is not {name}", FIRST_HEALTH_SIGNAL + k);
                return Err(Error::Config { key: "output dbc".into(), reason });
            }
        }
        Ok(Self { db, msgs, counter: 0, service: ServiceStatus::default() })
    }

    /// Sets what the next epochs' NAV_STATUS says of the live service.
    pub fn set_service(&mut self, s: ServiceStatus) {
        self.service = s;
    }

    /// The output database (for receivers and tests).
    pub fn database(&self) -> &Database {
        &self.db
    }

    /// The six frames of one output epoch. `yaw_rate_radps` is the bias-corrected rate about FRD z;
    /// `total_distance_m` the persisted lifetime distance including this trip; `t_ns` the output time.
    pub fn encode(&mut self, t_ns: i64, e: &Estimate, yaw_rate_radps: f64, total_distance_m: f64, status: &Status) -> [Frame; N] {
        let c = f64::from(self.counter);
        self.counter = (self.counter + 1) % 16;
        let (lat, lon) = e.lat_lon_alt.map_or((None, None), |p| (Some(p.lat_rad.to_degrees()), Some(p.lon_rad.to_degrees())));
        let pos_std = e.std.pos_ned_m;
        let since_gnss = match e.mode {
            Mode::GnssAided => Some(0.0),
            Mode::DeadReckoning { since_ns } => Some(ecu::time::ns_to_s(t_ns - since_ns)),
            Mode::Aligning | Mode::Degraded => None,
        };
        let h = HEALTH_ORDER.map(|(s, _)| status.health[s as usize] as u8 as f64);
        let values: [&[Option<f64>]; N] = [
            &[None, Some(c), Some(or(lat, 0.0)), Some(or(pos_std.map(|p| p[0]), 655.35))],
            &[None, Some(c), Some(or(lon, 0.0)), Some(or(pos_std.map(|p| p[1]), 655.35))],
            &[None, Some(c), Some(or(Some(e.speed_mps), 0.0)), Some(or(Some(e.vel_ned_mps[0]), 0.0)), Some(or(Some(e.vel_ned_mps[1]), 0.0))],
            &[
                None,
                Some(c),
                Some(or(Some(e.heading_rad.to_degrees().rem_euclid(360.0)), 0.0).min(359.99)),
                Some(or(Some(yaw_rate_radps), 0.0)),
                Some(or(e.std.heading_rad.map(f64::to_degrees), 12.7)),
                Some(or(Some(e.std.speed_mps), 2.54)),
            ],
            &[None, Some(c), Some(or(Some(e.distance_m), 0.0)), Some(or(Some(total_distance_m / 1000.0), 0.0))],
            &[
                None,
                Some(c),
                Some(mode_code(e.mode)),
                Some(or(since_gnss, 6553.5)),
                Some(h[0]),
                Some(h[1]),
                Some(h[2]),
                Some(h[3]),
                Some(h[4]),
                Some(h[5]),
                Some((status.rejected % 256) as f64),
                Some(or(Some(e.std.distance_m), 25.4)),
                Some(f64::from(u8::from(self.service.save_failing))),
                Some((self.service.input_faults % 8) as f64),
            ],
        ];
        let opts = EncodeOptions { out_of_range: OutOfRange::Clamp, missing: Missing::RawZero };
        let mut frames = [unreachable_frame(); N];
        for k in 0..N {
            let m = &self.db.messages[self.msgs[k]];
            // Every value is finite and clamped, and the CRC (index 0) is a placeholder: encoding cannot fail.
            frames[k] = sealed(m.encode(values[k], opts).unwrap_or_else(|_| unreachable_frame()));
        }
        frames
    }
}

/// An empty frame with id 0: the placeholder for an encode that cannot fail (its inputs are finite and
/// clamped). Id 0 with no data is always a valid frame.
pub(crate) fn unreachable_frame() -> Frame {
    match Frame::new(0, false, &[], false) {
        Some(f) => f,
        None => unreachable!("id 0 without data is a valid classic frame"),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn crc8_j1850_check_value() {
        assert_eq!(crc8_j1850(*b"123456789"), 0x4B);
        assert_eq!(crc8_j1850([]), 0x00);
    }

    #[test]
    fn frames_carry_values_counter_and_crc() {
        let mut enc = OutputEncoder::new().unwrap();
        let mut e = Estimate::default();
        e.lat_lon_alt = Some(ecu::geodesy::Geodetic::from_deg(56.9496, 24.1052, 10.0));
        e.speed_mps = 12.5;
        e.vel_ned_mps = [12.5, -0.25, 0.0];
        e.heading_rad = 359.999f64.to_radians();
        e.distance_m = 1234.5;
        e.mode = Mode::DeadReckoning { since_ns: 1_000_000_000 };
        e.std.speed_mps = f64::NAN;
        let mut health = [Health::Ok; Stream::COUNT];
        health[Stream::Gnss as usize] = Health::Stopped;
        health[Stream::YawRate as usize] = Health::NotConfigured;
        health[Stream::VehicleSpeed as usize] = Health::Implausible;
        health[Stream::Mag as usize] = Health::NotConfigured;
        let st = Status { health, rejected: 300 };
        let f = enc.encode(31_000_000_000, &e, -0.1, 98_765_432.0, &st);
        let g = enc.encode(31_100_000_000, &e, 0.0, 0.0, &st);
        let db = enc.database();
        let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
        let val = |fr: &Frame, buf: &mut dbc::codec::DecodeBuf, name: &str| {
            let m = db.decode(fr, buf).unwrap().unwrap();
            buf.value(db.messages[m].signal_index(name).unwrap()).unwrap()
        };
        for fr in &f {
            assert!(check_crc(fr));
            assert_eq!(val(fr, &mut buf, "COUNTER"), 0.0);
        }
        assert!((val(&f[0], &mut buf, "LATITUDE") - 56.9496).abs() < 1e-7);
        assert_eq!(val(&f[0], &mut buf, "POS_STD_N"), 655.35, "unknown position sigma");
        assert!((val(&f[1], &mut buf, "LONGITUDE") - 24.1052).abs() < 1e-7);
        assert_eq!(val(&f[2], &mut buf, "SPEED"), 12.5);
        assert_eq!(val(&f[2], &mut buf, "VEL_E"), -0.25);
        assert_eq!(val(&f[3], &mut buf, "HEADING"), 359.99);
        assert_eq!(val(&f[3], &mut buf, "YAW_RATE"), -0.1);
        assert_eq!(val(&f[3], &mut buf, "SPEED_STD"), 2.54, "NaN sigma is sent as unknown");
        assert!((val(&f[4], &mut buf, "TRIP_DISTANCE") - 1234.5).abs() < 1e-9);
        assert!((val(&f[4], &mut buf, "TOTAL_DISTANCE") - 98_765.4).abs() < 1e-6);
        assert_eq!(val(&f[5], &mut buf, "MODE"), 2.0);
        assert_eq!(val(&f[5], &mut buf, "SINCE_GNSS"), 30.0);
        assert_eq!(val(&f[5], &mut buf, "HEALTH_GNSS"), 2.0);
        assert_eq!(val(&f[5], &mut buf, "HEALTH_SPEED"), 3.0);
        for (s, name) in HEALTH_ORDER {
            assert_eq!(val(&f[5], &mut buf, name), f64::from(health[s as usize] as u8), "{name} reports {s}");
        }
        assert_eq!(val(&f[5], &mut buf, "REJECTED"), 44.0);
        assert_eq!((val(&f[5], &mut buf, "SAVE_FAILING"), val(&f[5], &mut buf, "INPUT_FAULTS")), (0.0, 0.0), "replays send 0");
        // The live service's summary: set, it shows; the bytes of every other signal stay as they were.
        let mut live = OutputEncoder::new().unwrap();
        live.counter = 0;
        live.set_service(ServiceStatus { save_failing: true, input_faults: 13 });
        let l = live.encode(31_000_000_000, &e, -0.1, 98_765_432.0, &st);
        assert_eq!((val(&l[5], &mut buf, "SAVE_FAILING"), val(&l[5], &mut buf, "INPUT_FAULTS")), (1.0, 5.0));
        assert_eq!(l[5].data()[5] & 0x0F, f[5].data()[5] & 0x0F, "health bits unchanged");
        assert_eq!((&l[5].data()[1..5], &l[5].data()[6..]), (&f[5].data()[1..5], &f[5].data()[6..]));
        assert!(check_crc(&l[5]));
        assert_eq!(&l[..5], &f[..5]);
        // The next epoch steps the counter; a flipped bit breaks the CRC.
        assert_eq!(val(&g[0], &mut buf, "COUNTER"), 1.0);
        let mut bad = g[2].data().to_vec();
        bad[5] ^= 0x10;
        assert!(!check_crc(&Frame::new(g[2].id, false, &bad, false).unwrap()));
    }

    #[test]
    fn health_order_names_every_stream_once() {
        let mut seen = [0; Stream::COUNT];
        for (s, _) in HEALTH_ORDER {
            seen[s as usize] += 1;
        }
        assert_eq!(seen, [1; Stream::COUNT], "HEALTH_ORDER is a permutation of Stream::ALL");
    }
}
