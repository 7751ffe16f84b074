//! GNSS as NMEA 0183, sans-IO: bytes in, [`GnssSample`]s out.
//!
//! Three stages, each counting what it drops, by reason ([`NmeaCounters`]):
//! 1. [`framer`]: bytes to complete sentences (half, overlong and binary-noise lines dropped);
//! 2. the `nmea` crate: checksum and fields of GGA, RMC, VTG and GST (a wrong checksum, a malformed
//!    sentence and every other sentence type dropped);
//! 3. the epoch: the sentences of one receiver epoch are gathered until the configured *trigger* sentence
//!    (the last one the receiver sends per epoch) completes it, and one sample goes to the filter.
//!
//! # What goes into the sample
//! - position: GGA latitude and longitude (WGS-84, degrees to radians); height = GGA altitude above mean
//!   sea level + GGA geoid separation, i.e. the WGS-84 ellipsoidal height the core uses (a receiver that
//!   leaves the separation empty is taken to report ellipsoidal height already);
//! - fix: GGA quality 1 (autonomous) and 3 (PPS) -> `fix3d` (GGA does not say 2-D or 3-D), 2 -> `dgnss`,
//!   4 -> `rtk-fixed`, 5 -> `rtk-float`; 0 (invalid), 6 (dead reckoning), 7 (manual) and 8 (simulation)
//!   are not measurements: the epoch is dropped and counted as `invalid_fix`;
//! - quality: GGA satellites and HDOP; GST latitude and longitude 1-sigma errors give the horizontal
//!   accuracy `h_acc_m = sqrt(sd_lat^2 + sd_lon^2)` (the radial 1-sigma the core's `h_acc_m` means; the
//!   filter takes `h_acc_m / sqrt(2)` per axis). Without GST the filter scales its per-fix sigma by HDOP;
//! - velocity: RMC (when its status is valid), else VTG: speed over ground (knots) and true course over
//!   ground give `v_N = sog cos(cog)`, `v_E = sog sin(cog)`; NMEA has no vertical velocity, so `v_D = 0`
//!   (a land vehicle; the core's GNSS velocity update is horizontal). At standstill receivers often leave
//!   the course empty: a speed below 0.05 m/s without a course is a zero velocity.
//!
//! # Time
//! The sample's `t_ns` is the service's receive clock (integer ns, the same clock that stamps CAN frames)
//! at the moment the trigger sentence's bytes arrived, minus the configured `latency_ms` (the receiver's
//! output delay plus the line's transmission time: at 9600 baud an 80-character sentence takes 83 ms).
//! The sentence's own UTC time of day (`hhmmss.ss`) is not the sample time: GGA carries no date and the
//! receiver's clock is not the host's. It is used to group sentences into one epoch (GGA, RMC and GST of
//! an epoch carry the same time of day; a part with another time is from another epoch and not used) and
//! to refuse an epoch whose time of day equals the previous one (a receiver repeating itself).
//!
//! UTC: a valid RMC's date and time of day is the receiver's UTC at the sentence's receive time less the
//! latency ([`NmeaDecoder::receiver_time`]); the pipeline puts its output epochs on UTC from it (see
//! [`crate::gnss_time`]). An RMC with status `V` (not valid), or without a date, gives no time.
//!
//! A reader that stalls (a loaded host, a TCP segment holding two epochs, a USB serial adapter's buffer)
//! receives several epochs in one read, all with one receive time. Only the newest of them is a sample:
//! the receive time is its time (less the latency); the older ones are a second or more stale by then,
//! and a filter that took them at that time would put the vehicle where it was a second ago. They are
//! counted as `superseded`. Sample times are strictly increasing: a time at or before the previous
//! sample's (two reads on one clock tick) becomes that time plus 1 ns.

pub mod framer;
#[cfg(test)]
mod tests;

use chrono::NaiveTime;
use ecu::geodesy::Geodetic;
use ecu::sample::{GnssFix, GnssSample};
use nmea::ParseResult;
use nmea::sentences::FixType;
use nmea::sentences::rmc::RmcStatusOfFix;

use framer::{Framer, FramerCounters};

/// The baud rates a serial NMEA source may be configured with (`[inputs.nmea] source.baud`); the service
/// opens the device at one of these.
pub const BAUD_RATES: [u32; 9] = [4800, 9600, 19_200, 38_400, 57_600, 115_200, 230_400, 460_800, 921_600];

/// The sentence that completes an epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Trigger {
    /// GGA.
    Gga,
    /// RMC.
    Rmc,
    /// VTG.
    Vtg,
    /// GST.
    Gst,
}

/// Decoder settings (from `[inputs.nmea]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NmeaSettings {
    /// The sentence that completes an epoch.
    pub trigger: Trigger,
    /// Parts received longer than this before the trigger belong to an earlier epoch, ns.
    pub epoch_window_ns: i64,
    /// Subtracted from the receive time to give the time of validity, ns.
    pub latency_ns: i64,
}

impl Default for NmeaSettings {
    fn default() -> Self {
        Self { trigger: Trigger::Gga, epoch_window_ns: 200_000_000, latency_ns: 0 }
    }
}

/// Every drop by reason, and what got through.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NmeaCounters {
    /// The framer's counters (bytes, noise, half, overlong, bad characters).
    pub framer: FramerCounters,
    /// Complete sentences framed.
    pub sentences: u64,
    /// Sentences whose checksum is wrong.
    pub bad_checksum: u64,
    /// Sentences of a supported type whose fields do not parse.
    pub malformed: u64,
    /// Sentences of other types (GSA, GSV, TXT, proprietary...).
    pub unsupported: u64,
    /// GGA, RMC, VTG and GST sentences used.
    pub used: u64,
    /// Sentences with a non-finite or impossible value (HDOP, accuracy, speed, course out of range).
    pub implausible: u64,
    /// Epochs with an invalid, estimated, manual or simulated fix.
    pub invalid_fix: u64,
    /// Triggers without a recent GGA, or with a GGA that has a fix but no position or height.
    pub incomplete: u64,
    /// Epochs with the same UTC time of day as the previous one.
    pub repeated: u64,
    /// Epochs followed by a newer one in the same read (a stalled reader): only the newest is used.
    pub superseded: u64,
    /// Samples produced.
    pub samples: u64,
}

impl NmeaCounters {
    /// Everything dropped, over all reasons.
    pub fn dropped(&self) -> u64 {
        let f = &self.framer;
        f.half + f.overlong + f.bad_chars + self.bad_checksum + self.malformed + self.implausible + self.invalid_fix + self.incomplete + self.repeated + self.superseded
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Gga {
    time: Option<NaiveTime>,
    fix: Option<GnssFix>,
    /// Position with its ellipsoidal height (altitude above the geoid plus the geoid separation), when the
    /// sentence has it.
    pos: Option<Geodetic>,
    num_sats: Option<u8>,
    hdop: Option<f64>,
}

/// Speed over ground (m/s) and true course (rad), when known.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Motion {
    time: Option<NaiveTime>,
    sog_mps: f64,
    cog_rad: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Gst {
    time: Option<NaiveTime>,
    h_acc_m: f64,
}

/// A part of the epoch and when it arrived.
type Part<T> = Option<(i64, T)>;

/// The decoder: one per NMEA source.
#[derive(Debug, Clone, Default)]
pub struct NmeaDecoder {
    settings: NmeaSettings,
    framer: Framer,
    gga: Part<Gga>,
    rmc: Part<Motion>,
    vtg: Part<Motion>,
    gst: Part<Gst>,
    last_time: Option<NaiveTime>,
    /// The newest epoch completed in the current read.
    pending: Option<GnssSample>,
    /// Time of the last sample given out, ns.
    last_t_ns: Option<i64>,
    /// The last valid RMC's date and time as UTC, at its receive time less the latency.
    time: Option<crate::gnss_time::ReceiverTime>,
    counters_: NmeaCounters,
}

const KNOT_MPS: f64 = 1852.0 / 3600.0;

fn fix_of(f: FixType) -> Option<GnssFix> {
    match f {
        FixType::Gps | FixType::Pps => Some(GnssFix::Fix3d),
        FixType::DGps => Some(GnssFix::Dgnss),
        FixType::Rtk => Some(GnssFix::RtkFixed),
        FixType::FloatRtk => Some(GnssFix::RtkFloat),
        FixType::Invalid | FixType::Estimated | FixType::Manual | FixType::Simulation => None,
    }
}

/// `Some(v)` if finite and within `[lo, hi]`; `Err(())` if present but not; `None` if absent.
fn bounded(v: Option<f32>, lo: f64, hi: f64) -> Result<Option<f64>, ()> {
    match v.map(f64::from) {
        None => Ok(None),
        Some(x) if x.is_finite() && (lo..=hi).contains(&x) => Ok(Some(x)),
        Some(_) => Err(()),
    }
}

fn motion(time: Option<NaiveTime>, sog_kn: Option<f32>, cog_deg: Option<f32>) -> Result<Option<Motion>, ()> {
    let sog = bounded(sog_kn, 0.0, 600.0)?;
    let cog = bounded(cog_deg, -360.0, 360.0)?;
    Ok(sog.map(|s| Motion { time, sog_mps: s * KNOT_MPS, cog_rad: cog.map(f64::to_radians) }))
}

impl NmeaDecoder {
    /// A decoder with these settings.
    pub fn new(settings: NmeaSettings) -> Self {
        Self { settings, ..Self::default() }
    }

    /// The receiver's UTC from its last valid RMC (date and time of the fix), with the receive time of
    /// that sentence less the configured latency; `None` before the first (module doc, # Time).
    pub fn receiver_time(&self) -> Option<crate::gnss_time::ReceiverTime> {
        self.time
    }

    /// The counters.
    pub fn counters(&self) -> NmeaCounters {
        NmeaCounters { framer: self.framer.counters, ..self.counters_ }
    }

    /// Bytes received at `rx_ns` (the service's receive clock); every completed epoch's sample goes to `out`.
    /// At most one sample per read: the newest epoch it completes (module doc, # Time).
    pub fn push(&mut self, rx_ns: i64, bytes: &[u8], out: &mut impl FnMut(GnssSample)) {
        let mut framer = std::mem::take(&mut self.framer);
        framer.push(bytes, &mut |s| self.on_sentence(rx_ns, s));
        self.framer = framer;
        if let Some(mut sample) = self.pending.take() {
            if let Some(p) = self.last_t_ns
                && sample.t_ns <= p
            {
                sample.t_ns = p.saturating_add(1);
            }
            self.last_t_ns = Some(sample.t_ns);
            self.counters_.samples += 1;
            out(sample);
        }
    }

    fn on_sentence(&mut self, rx_ns: i64, s: &str) {
        let c = &mut self.counters_;
        c.sentences += 1;
        let kind = match nmea::parse_str(s) {
            Err(nmea::Error::ChecksumMismatch { .. }) => {
                c.bad_checksum += 1;
                return;
            }
            Err(nmea::Error::Unknown(_) | nmea::Error::Unsupported(_) | nmea::Error::DisabledSentence) | Ok(ParseResult::Unsupported(_)) => {
                c.unsupported += 1;
                return;
            }
            Err(_) => {
                c.malformed += 1;
                return;
            }
            Ok(p) => p,
        };
        let parsed: Result<Trigger, ()> = match kind {
            ParseResult::GGA(g) => (|| {
                let alt = bounded(g.altitude, -1e4, 1e5)?;
                let sep = bounded(g.geoid_separation, -200.0, 200.0)?.unwrap_or(0.0);
                let hdop = bounded(g.hdop, 0.0, 100.0)?;
                let pos = match (g.latitude, g.longitude, alt) {
                    (Some(lat), Some(lon), Some(a)) => {
                        if !(lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0) {
                            return Err(());
                        }
                        Some(Geodetic::from_deg(lat, lon, a + sep))
                    }
                    _ => None,
                };
                Ok(Gga {
                    time: g.fix_time,
                    fix: g.fix_type.and_then(fix_of),
                    pos,
                    num_sats: g.fix_satellites.map(|n| n.min(255) as u8),
                    hdop,
                })
            })()
            .map(|g| {
                self.gga = Some((rx_ns, g));
                Trigger::Gga
            }),
            ParseResult::RMC(r) => {
                let valid = r.status_of_fix != RmcStatusOfFix::Invalid;
                if valid
                    && let (Some(d), Some(t)) = (r.fix_date, r.fix_time)
                    && let Some(utc_ns) = d.and_time(t).and_utc().timestamp_nanos_opt()
                {
                    let rx = rx_ns.saturating_sub(self.settings.latency_ns);
                    self.time = Some(crate::gnss_time::ReceiverTime { utc_ns, rx_ns: rx });
                }
                motion(r.fix_time, r.speed_over_ground, r.true_course).map(|m| {
                    self.rmc = m.filter(|_| valid).map(|m| (rx_ns, m));
                    Trigger::Rmc
                })
            }
            ParseResult::VTG(v) => motion(None, v.speed_over_ground, v.true_course).map(|m| {
                self.vtg = m.map(|m| (rx_ns, m));
                Trigger::Vtg
            }),
            ParseResult::GST(g) => (|| Ok(match (bounded(g.lat_sd, 0.0, 1e4)?, bounded(g.long_sd, 0.0, 1e4)?) {
                (Some(a), Some(b)) => Some(Gst { time: g.time, h_acc_m: a.hypot(b) }),
                _ => None,
            }))()
            .map(|g| {
                self.gst = g.map(|g| (rx_ns, g));
                Trigger::Gst
            }),
            _ => {
                self.counters_.unsupported += 1;
                return;
            }
        };
        match parsed {
            Err(()) => self.counters_.implausible += 1,
            Ok(t) => {
                self.counters_.used += 1;
                if t == self.settings.trigger
                    && let Some(sample) = self.complete(rx_ns)
                    && self.pending.replace(sample).is_some()
                {
                    self.counters_.superseded += 1;
                }
            }
        }
    }

    /// The trigger arrived at `rx_ns`: assemble the epoch from the fresh parts of the same time of day.
    fn complete(&mut self, rx_ns: i64) -> Option<GnssSample> {
        let window = self.settings.epoch_window_ns;
        let fresh = |t: i64| rx_ns - t <= window && t <= rx_ns;
        let (gga, rmc, vtg, gst) = (self.gga.take(), self.rmc.take(), self.vtg.take(), self.gst.take());
        let Some(g) = gga.filter(|(t, _)| fresh(*t)).map(|(_, g)| g) else {
            self.counters_.incomplete += 1;
            return None;
        };
        let same_epoch = |time: Option<NaiveTime>| time.is_none() || g.time.is_none() || time == g.time;
        let Some(fix) = g.fix else {
            self.counters_.invalid_fix += 1;
            return None;
        };
        let Some(Geodetic { lat_rad, lon_rad, alt_m }) = g.pos else {
            self.counters_.incomplete += 1;
            return None;
        };
        if g.time.is_some() && g.time == self.last_time {
            self.counters_.repeated += 1;
            return None;
        }
        self.last_time = g.time;
        let m = rmc
            .filter(|(t, m)| fresh(*t) && same_epoch(m.time))
            .or_else(|| vtg.filter(|(t, _)| fresh(*t)))
            .map(|(_, m)| m);
        let vel_ned_mps = m.and_then(|m| match m.cog_rad {
            Some(c) => Some([m.sog_mps * c.cos(), m.sog_mps * c.sin(), 0.0]),
            None if m.sog_mps < 0.05 => Some([0.0; 3]),
            None => None,
        });
        let h_acc_m = gst.filter(|(t, s)| fresh(*t) && same_epoch(s.time)).map(|(_, s)| s.h_acc_m);
        Some(GnssSample {
            t_ns: rx_ns.saturating_sub(self.settings.latency_ns),
            lat_rad,
            lon_rad,
            alt_m,
            vel_ned_mps,
            fix,
            num_sats: g.num_sats,
            hdop: g.hdop,
            h_acc_m,
            speed_acc_mps: None,
        })
    }
}

/// `$body*hh` with CR LF: the checksum is the XOR of every byte between `$` and `*` (NMEA 0183). For
/// simulators and tests that write NMEA.
pub fn sentence(body: &str) -> String {
    let sum = body.bytes().fold(0u8, |c, b| c ^ b);
    format!("${body}*{sum:02X}\r\n")
}
