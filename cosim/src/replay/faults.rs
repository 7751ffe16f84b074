//! Fault injection on a recorded drive's frames, seeded and deterministic (sans-IO: frames in, frames out).
//!
//! Faults, each on one sensor stream (see [`FrameSet`]) and, where it says so, a time window in seconds from
//! the first frame of the log:
//! - `drop`: every frame of the stream inside the window is removed (a sensor or its bus going silent);
//! - `gnss_outage`: `drop` of the `gnss` stream (no GNSS frame at all inside the window);
//! - `corrupt`: each frame of the stream inside the window is, with probability `rate`, damaged:
//!   `bit-flip` flips one payload bit (length kept: the frame decodes to a wrong value), `wrong-dlc`
//!   truncates the payload to a shorter length (navd decodes it zero-padded and counts it as short),
//!   `garbage` replaces it by a frame with an identifier no DBC of its bus defines and random bytes (navd
//!   counts it as an unknown id; the original frame is lost);
//! - `clock`: the stream's receive times become `t + offset_s + drift_ppm 1e-6 (t - t_first)` (a module
//!   whose clock is offset and runs fast or slow); the log is re-sorted by time afterwards.
//!
//! Order of application: clock shifts, then drops and outages (on the shifted times), then corruption.
//! Each fault entry draws from its own ChaCha20 stream, seeded from `seed` and its position, so adding a
//! fault does not change the draws of the others.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use serde::Deserialize;

use crate::drive::frames::{FrameLog, TimedFrame};
use crate::drive::recorded::VehicleBus;
use crate::error::{CosimError, Result};

/// A set of frames a fault applies to: one sensor's messages, the vehicle's bus, or every frame (not the
/// core's `ecu::sample::Stream`, which names the six sample kinds; the TOML and CLI key stays `stream`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrameSet {
    /// IMU_ACCEL and IMU_GYRO.
    Imu,
    /// Every GNSS_* message (time, position, quality, velocity).
    Gnss,
    /// The wheel-speed message (the sensor DBC's WHEEL_SPEEDS or the car's mapped one).
    Wheels,
    /// The yaw-rate message (VEHICLE_MOTION, or the car's mapped one).
    YawRate,
    /// The car's mapped vehicle-speed message.
    Speed,
    /// MAGNETOMETER.
    Mag,
    /// Every frame of the vehicle's own bus.
    VehicleBus,
    /// Every frame.
    All,
}

impl std::str::FromStr for FrameSet {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        toml::Value::String(s.to_string()).try_into().map_err(|_| {
            format!("unknown stream {s:?} (imu, gnss, wheels, yaw-rate, speed, mag, vehicle-bus, all)")
        })
    }
}

/// How a frame is corrupted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Corruption {
    BitFlip,
    WrongDlc,
    Garbage,
}

/// `[[drop]]` / `[[gnss_outage]]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drop {
    /// The stream (for `gnss_outage` it must be absent or `gnss`).
    #[serde(default = "all")]
    pub stream: FrameSet,
    /// Window start, s from the first frame (default 0).
    #[serde(default)]
    pub start_s: f64,
    /// Window end, s from the first frame (default: the end of the log).
    #[serde(default)]
    pub end_s: Option<f64>,
}

fn all() -> FrameSet {
    FrameSet::All
}

/// `[[corrupt]]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Corrupt {
    #[serde(default = "all")]
    pub stream: FrameSet,
    pub kind: Corruption,
    /// Probability per frame, in [0, 1].
    pub rate: f64,
    #[serde(default)]
    pub start_s: f64,
    #[serde(default)]
    pub end_s: Option<f64>,
}

/// `[[clock]]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clock {
    pub stream: FrameSet,
    /// Constant offset, s (positive: frames arrive later).
    #[serde(default)]
    pub offset_s: f64,
    /// Rate error, parts per million (positive: the stream's clock runs fast).
    #[serde(default)]
    pub drift_ppm: f64,
}

/// A fault file (TOML; every table optional).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Faults {
    /// Seed of every random draw.
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub drop: Vec<Drop>,
    #[serde(default)]
    pub gnss_outage: Vec<Drop>,
    #[serde(default)]
    pub corrupt: Vec<Corrupt>,
    #[serde(default)]
    pub clock: Vec<Clock>,
}

/// What the injection did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultCounters {
    pub dropped: u64,
    pub bit_flipped: u64,
    pub wrong_dlc: u64,
    pub garbage: u64,
    pub clock_shifted: u64,
}

impl Faults {
    /// Parses a fault file's text.
    pub fn from_toml(text: &str, path: &std::path::Path) -> Result<Self> {
        let f: Faults = toml::from_str(text).map_err(|e| CosimError::Toml { path: path.into(), msg: e.to_string() })?;
        f.validate()?;
        Ok(f)
    }

    /// Reads a fault file.
    pub fn load(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| CosimError::io(path, e))?;
        Self::from_toml(&text, path)
    }

    /// Checks rates, windows and finite numbers.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(CosimError::Invalid(format!("faults: {m}")));
        for (k, d) in self.drop.iter().chain(&self.gnss_outage).enumerate() {
            if !d.start_s.is_finite() || d.end_s.is_some_and(|e| e.is_nan() || e < d.start_s) {
                return bad(format!("window {k}: end must be after start"));
            }
        }
        if self.gnss_outage.iter().any(|d| !matches!(d.stream, FrameSet::Gnss | FrameSet::All)) {
            return bad("gnss_outage takes no other stream than gnss".into());
        }
        for c in &self.corrupt {
            if !(0.0..=1.0).contains(&c.rate) {
                return bad(format!("corrupt rate {} is not in [0, 1]", c.rate));
            }
        }
        for c in &self.clock {
            if !c.offset_s.is_finite() || !c.drift_ppm.is_finite() {
                return bad("clock offset and drift must be finite".into());
            }
        }
        Ok(())
    }

    /// Whether there is nothing to inject.
    pub fn is_empty(&self) -> bool {
        self.drop.is_empty() && self.gnss_outage.is_empty() && self.corrupt.is_empty() && self.clock.is_empty()
    }
}

/// The stream of each frame, from the bus's DBC message names.
#[derive(Debug, Clone)]
pub struct Classifier {
    /// Per bus: (id, extended) -> stream.
    table: Vec<Vec<((u32, bool), FrameSet)>>,
    /// Per bus: every defined id (for garbage ids).
    defined: Vec<Vec<u32>>,
}

fn sensor_stream(name: &str) -> Option<FrameSet> {
    Some(match name {
        "IMU_ACCEL" | "IMU_GYRO" => FrameSet::Imu,
        n if n.starts_with("GNSS_") => FrameSet::Gnss,
        "WHEEL_SPEEDS" => FrameSet::Wheels,
        "VEHICLE_MOTION" => FrameSet::YawRate,
        "MAGNETOMETER" => FrameSet::Mag,
        _ => return None,
    })
}

impl Classifier {
    /// For a drive's databases (bus 0 sensor, bus 1 vehicle with its mapping).
    pub fn new(dbs: &[dbc::Database], vehicle: Option<&VehicleBus>) -> Self {
        let mut table = Vec::new();
        let mut defined = Vec::new();
        for (b, db) in dbs.iter().enumerate() {
            let mut t = Vec::new();
            for m in &db.messages {
                let s = if b == 0 {
                    sensor_stream(&m.name)
                } else {
                    vehicle.and_then(|v| {
                        if v.wheels.as_ref().is_some_and(|w| w.message == m.name) {
                            Some(FrameSet::Wheels)
                        } else if v.yaw_rate.as_ref().is_some_and(|w| w.message == m.name) {
                            Some(FrameSet::YawRate)
                        } else if v.speed.as_ref().is_some_and(|w| w.message == m.name) {
                            Some(FrameSet::Speed)
                        } else {
                            None
                        }
                    })
                };
                if let Some(s) = s {
                    t.push(((m.id, m.extended), s));
                }
            }
            table.push(t);
            defined.push(db.messages.iter().map(|m| m.id).collect());
        }
        Self { table, defined }
    }

    /// Whether frame `f` belongs to `s`.
    pub fn is(&self, f: &TimedFrame, s: FrameSet) -> bool {
        match s {
            FrameSet::All => true,
            FrameSet::VehicleBus => f.bus == 1,
            s => self
                .table
                .get(f.bus)
                .and_then(|t| t.iter().find(|(k, _)| *k == (f.frame.id, f.frame.extended)))
                .is_some_and(|(_, x)| *x == s),
        }
    }

    /// A standard id in 0x700..0x7FF that bus `bus`'s DBC does not define.
    fn garbage_id(&self, bus: usize, rng: &mut ChaCha20Rng) -> u32 {
        let defined = self.defined.get(bus).map_or(&[][..], Vec::as_slice);
        for _ in 0..64 {
            let id = rng.random_range(0x700..0x800u32);
            if !defined.contains(&id) {
                return id;
            }
        }
        (0x700..0x800u32).find(|id| !defined.contains(id)).unwrap_or(0x7FF)
    }
}

fn rng_for(seed: u64, kind: u64, k: usize) -> ChaCha20Rng {
    ChaCha20Rng::seed_from_u64(seed ^ (kind << 56) ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

fn in_window(t_rel_s: f64, start_s: f64, end_s: Option<f64>) -> bool {
    t_rel_s >= start_s && end_s.is_none_or(|e| t_rel_s <= e)
}

/// Applies `faults` to `log` in place and returns what was done.
pub fn apply(faults: &Faults, log: &mut FrameLog, cls: &Classifier) -> FaultCounters {
    let mut c = FaultCounters::default();
    let Some(t0) = log.frames.first().map(|f| f.t_ns) else { return c };
    let rel = |t: i64| ecu::time::ns_to_s(t - t0);
    if !faults.clock.is_empty() {
        for f in &mut log.frames {
            for ck in &faults.clock {
                if cls.is(f, ck.stream) {
                    let dt_ns = ck.offset_s * ecu::time::NS_PER_S as f64 + ck.drift_ppm * 1e-6 * (f.t_ns - t0) as f64;
                    f.t_ns += dt_ns.round() as i64;
                    c.clock_shifted += 1;
                }
            }
        }
        log.sort();
    }
    let drops: Vec<&Drop> = faults.drop.iter().chain(&faults.gnss_outage).collect();
    let n = log.frames.len();
    log.frames.retain(|f| {
        let t = rel(f.t_ns);
        let gone = drops.iter().enumerate().any(|(k, d)| {
            let s = if k >= faults.drop.len() { FrameSet::Gnss } else { d.stream };
            in_window(t, d.start_s, d.end_s) && cls.is(f, s)
        });
        !gone
    });
    c.dropped = (n - log.frames.len()) as u64;
    for (k, cr) in faults.corrupt.iter().enumerate() {
        let mut rng = rng_for(faults.seed, 1, k);
        for f in &mut log.frames {
            if !(in_window(rel(f.t_ns), cr.start_s, cr.end_s) && cls.is(f, cr.stream)) {
                continue;
            }
            // One draw per candidate frame whatever happens, so the sequence only depends on the stream.
            if rng.random::<f64>() >= cr.rate {
                continue;
            }
            let data = f.frame.data().to_vec();
            match cr.kind {
                Corruption::BitFlip if !data.is_empty() => {
                    let mut d = data;
                    let bit = rng.random_range(0..d.len() * 8);
                    d[bit / 8] ^= 1 << (bit % 8);
                    if let Some(nf) = dbc::Frame::new(f.frame.id, f.frame.extended, &d, f.frame.is_fd()) {
                        f.frame = nf;
                        c.bit_flipped += 1;
                    }
                }
                Corruption::WrongDlc if !data.is_empty() => {
                    let len = rng.random_range(0..data.len());
                    if let Some(nf) = dbc::Frame::new(f.frame.id, f.frame.extended, &data[..len], false) {
                        f.frame = nf;
                        c.wrong_dlc += 1;
                    }
                }
                Corruption::Garbage => {
                    let id = cls.garbage_id(f.bus, &mut rng);
                    let len = rng.random_range(0..=8usize);
                    let bytes: Vec<u8> = (0..len).map(|_| rng.random()).collect();
                    if let Some(nf) = dbc::Frame::new(id, false, &bytes, false) {
                        f.frame = nf;
                        c.garbage += 1;
                    }
                }
                Corruption::BitFlip | Corruption::WrongDlc => {}
            }
        }
    }
    c
}

/// Parses `START:END` (s) for a window flag.
fn window(s: &str) -> std::result::Result<(f64, Option<f64>), String> {
    let (a, b) = s.split_once(':').ok_or("expected START:END (s from the first frame; END may be empty)")?;
    let start: f64 = a.parse().map_err(|_| format!("bad start {a:?}"))?;
    let end = if b.is_empty() { None } else { Some(b.parse::<f64>().map_err(|_| format!("bad end {b:?}"))?) };
    Ok((start, end))
}

/// `--drop STREAM:START:END`.
pub fn parse_drop(s: &str) -> std::result::Result<Drop, String> {
    let (st, w) = s.split_once(':').ok_or("expected STREAM:START:END")?;
    let (start_s, end_s) = window(w)?;
    Ok(Drop { stream: st.parse()?, start_s, end_s })
}

/// `--gnss-outage START:END`.
pub fn parse_outage(s: &str) -> std::result::Result<Drop, String> {
    let (start_s, end_s) = window(s)?;
    Ok(Drop { stream: FrameSet::Gnss, start_s, end_s })
}

/// `--corrupt STREAM:KIND:RATE` (KIND bit-flip, wrong-dlc or garbage).
pub fn parse_corrupt(s: &str) -> std::result::Result<Corrupt, String> {
    let p: Vec<&str> = s.split(':').collect();
    let [st, kind, rate] = p[..] else { return Err("expected STREAM:KIND:RATE".into()) };
    let kind: Corruption =
        toml::Value::String(kind.into()).try_into().map_err(|_| format!("unknown corruption {kind:?} (bit-flip, wrong-dlc, garbage)"))?;
    Ok(Corrupt { stream: st.parse()?, kind, rate: rate.parse().map_err(|_| format!("bad rate {rate:?}"))?, start_s: 0.0, end_s: None })
}

/// `--clock STREAM:OFFSET_S[:DRIFT_PPM]`.
pub fn parse_clock(s: &str) -> std::result::Result<Clock, String> {
    let p: Vec<&str> = s.split(':').collect();
    let (st, off, drift) = match p[..] {
        [st, off] => (st, off, "0"),
        [st, off, drift] => (st, off, drift),
        _ => return Err("expected STREAM:OFFSET_S[:DRIFT_PPM]".into()),
    };
    Ok(Clock {
        stream: st.parse()?,
        offset_s: off.parse().map_err(|_| format!("bad offset {off:?}"))?,
        drift_ppm: drift.parse().map_err(|_| format!("bad drift {drift:?}"))?,
    })
}
