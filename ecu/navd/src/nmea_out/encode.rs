//! The sentence encoder, sans-IO: one estimate in, one sentence set out, into a buffer the caller reuses
//! (no clock, no allocation once the buffer has grown to one set, about 340 bytes).
//!
//! What each field carries, and why:
//! - time: `hhmmss.ss` UTC from the caller's `utc_ns` (the epoch on the UTC scale); empty when the caller
//!   does not know UTC. RMC date `ddmmyy` and ZDA likewise; ZDA is left out entirely without a time.
//! - position: degrees and minutes with 7 decimals of minutes (1e-7 min = 0.19 mm of latitude), so the
//!   sentence does not round away what the filter resolves; N/S and E/W hemispheres.
//! - GGA quality: 1 while GNSS-aided, 6 (estimated, dead reckoning) while dead reckoning or degraded, 0
//!   before a position exists (aligning): then the position fields are empty. Satellites and HDOP are
//!   empty: the estimate is a fusion, not a satellite solution, and the 1-sigma is in GST.
//! - altitude: GGA altitude = ellipsoidal height - N, separation = N (the configured geoid undulation), so
//!   altitude + separation is the estimate's WGS-84 ellipsoidal height exactly.
//! - RMC status: `A` while the horizontal 1-sigma `sqrt(sd_n^2 + sd_e^2)` is within `max_h_sigma_m` and
//!   dead reckoning has not lasted longer than `max_dead_reckoning_s`; `V` otherwise, and before a fix.
//!   Mode indicator (RMC, VTG): `A` aided, `E` estimated, `N` no fix.
//! - speed over ground: the estimate's speed in knots (RMC, VTG) and km/h (VTG), 3 decimals; course over
//!   ground (true) from the NED velocity, only at or above `course_min_speed_mps`, else empty.
//! - GST: RMS of range residuals empty (no pseudoranges here); semi-major and semi-minor axes and the
//!   orientation of the error ellipse from the north/east 1-sigmas (the estimate reports the diagonal of
//!   its covariance, so the ellipse is aligned with north or east: orientation 0 or 90 deg); latitude,
//!   longitude and altitude 1-sigma, m. Left out when the estimator has no position covariance.
//! - checksum: XOR of every byte between `$` and `*`, two capital hex digits; lines end in CR LF.

use std::io::Write;

use ecu::estimate::{Estimate, Mode};

use super::config::{NmeaOutConfig, SentenceKind};

/// Metres per second in one knot (1852 m per hour).
pub const KNOT_MPS: f64 = 1852.0 / 3600.0;

/// What the encoder reported for an epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixStatus {
    /// No position yet (aligning): quality 0, RMC `V`, mode `N`.
    NoFix,
    /// GNSS-aided: quality 1, mode `A`.
    Aided {
        /// RMC status `A` (within the sigma limit).
        valid: bool,
    },
    /// Dead reckoning or degraded: quality 6, mode `E`.
    Estimated {
        /// RMC status `A` (within the sigma and time limits).
        valid: bool,
    },
}

impl FixStatus {
    /// GGA fix quality.
    pub fn quality(self) -> u8 {
        match self {
            Self::NoFix => 0,
            Self::Aided { .. } => 1,
            Self::Estimated { .. } => 6,
        }
    }
    /// RMC status is `A`.
    pub fn valid(self) -> bool {
        matches!(self, Self::Aided { valid: true } | Self::Estimated { valid: true })
    }
    /// RMC/VTG mode indicator.
    pub fn mode_char(self) -> char {
        match self {
            Self::NoFix => 'N',
            Self::Aided { .. } => 'A',
            Self::Estimated { .. } => 'E',
        }
    }
}

/// Encoder settings (validated `[outputs.nmea]`).
#[derive(Debug, Clone, PartialEq)]
pub struct EncoderSettings {
    /// Two-letter talker id.
    pub talker: [u8; 2],
    /// Sentences, in order.
    pub sentences: Vec<SentenceKind>,
    /// Horizontal 1-sigma limit for status `A`, m.
    pub max_h_sigma_m: f64,
    /// Dead-reckoning time limit for status `A`, ns.
    pub max_dead_reckoning_ns: i64,
    /// Course only at or above this speed, m/s.
    pub course_min_speed_mps: f64,
    /// Geoid undulation N, m.
    pub geoid_separation_m: f64,
}

impl EncoderSettings {
    /// From a validated configuration.
    pub fn from_config(c: &NmeaOutConfig) -> Self {
        let t = c.talker.as_bytes();
        Self {
            talker: [t.first().copied().unwrap_or(b'G'), t.get(1).copied().unwrap_or(b'N')],
            sentences: c.sentences.clone(),
            max_h_sigma_m: c.max_h_sigma_m,
            max_dead_reckoning_ns: ecu::time::s_to_ns_trunc(c.max_dead_reckoning_s),
            course_min_speed_mps: c.course_min_speed_mps,
            geoid_separation_m: c.geoid_separation_m,
        }
    }
}

/// UTC broken down for the time fields.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Utc {
    pub(crate) h: u32,
    pub(crate) m: u32,
    pub(crate) s: u32,
    /// Hundredths of a second (truncated).
    pub(crate) cs: u32,
    pub(crate) day: u32,
    pub(crate) month: u32,
    pub(crate) year: i32,
}

/// `utc_ns` broken down (`None` outside chrono's range).
pub(crate) fn utc_parts(utc_ns: i64) -> Option<Utc> {
    use chrono::{Datelike, Timelike};
    let cs_total = utc_ns.div_euclid(10_000_000);
    let secs = cs_total.div_euclid(100);
    let cs = cs_total.rem_euclid(100) as u32;
    let t = chrono::DateTime::from_timestamp(secs, 0)?;
    Some(Utc { h: t.hour(), m: t.minute(), s: t.second(), cs, day: t.day(), month: t.month(), year: t.year() })
}

/// The sentence encoder. Keeps the time of the last GNSS-aided epoch (for the dead-reckoning time of a
/// degraded estimate, which does not carry it).
#[derive(Debug, Clone)]
pub struct Encoder {
    s: EncoderSettings,
    last_aided_ns: Option<i64>,
}

/// The horizontal 1-sigma of an estimate, m (radial: `sqrt(sd_n^2 + sd_e^2)`), when it has one.
pub fn h_sigma_m(e: &Estimate) -> Option<f64> {
    e.std.pos_ned_m.map(|s| s[0].hypot(s[1])).filter(|s| s.is_finite())
}

impl Encoder {
    /// An encoder with these settings.
    pub fn new(s: EncoderSettings) -> Self {
        Self { s, last_aided_ns: None }
    }

    /// Classifies the estimate at epoch time `t_ns`.
    pub fn status(&mut self, t_ns: i64, e: &Estimate) -> FixStatus {
        let sigma_ok = |limit: f64| h_sigma_m(e).is_some_and(|s| s <= limit);
        if e.lat_lon_alt.is_none() {
            return FixStatus::NoFix;
        }
        match e.mode {
            Mode::Aligning => FixStatus::NoFix,
            Mode::GnssAided => {
                self.last_aided_ns = Some(t_ns);
                // Without a covariance an aided estimate is taken as valid; with one, the limit applies.
                FixStatus::Aided { valid: h_sigma_m(e).is_none_or(|s| s <= self.s.max_h_sigma_m) }
            }
            Mode::DeadReckoning { since_ns } => {
                let dr_ok = t_ns.saturating_sub(since_ns) <= self.s.max_dead_reckoning_ns;
                FixStatus::Estimated { valid: dr_ok && sigma_ok(self.s.max_h_sigma_m) }
            }
            Mode::Degraded => {
                let dr_ok = self.last_aided_ns.is_some_and(|a| t_ns.saturating_sub(a) <= self.s.max_dead_reckoning_ns);
                FixStatus::Estimated { valid: dr_ok && sigma_ok(self.s.max_h_sigma_m) }
            }
        }
    }

    /// Encodes the configured sentences for the estimate `e` at epoch time `t_ns` into `out` (cleared
    /// first). `utc_ns` is the epoch on the UTC scale (ns since 1970), `None` when not known.
    pub fn encode(&mut self, t_ns: i64, e: &Estimate, utc_ns: Option<i64>, out: &mut Vec<u8>) -> FixStatus {
        out.clear();
        let st = self.status(t_ns, e);
        let utc = utc_ns.and_then(utc_parts);
        for k in 0..self.s.sentences.len() {
            let start = out.len();
            let ok = match self.s.sentences[k] {
                SentenceKind::Gga => self.gga(e, st, utc, out),
                SentenceKind::Rmc => self.rmc(e, st, utc, out),
                SentenceKind::Vtg => self.vtg(e, st, out),
                SentenceKind::Gst => self.gst(e, st, utc, out),
                SentenceKind::Zda => zda(self.s.talker, utc, out),
            };
            match ok {
                Ok(true) => finish(out, start),
                // Left out this epoch (ZDA without time, GST without covariance); io errors on a Vec do not
                // happen, but a half sentence must never go out.
                Ok(false) | Err(_) => out.truncate(start),
            }
        }
        st
    }

    fn gga(&self, e: &Estimate, st: FixStatus, utc: Option<Utc>, out: &mut Vec<u8>) -> std::io::Result<bool> {
        head(out, self.s.talker, b"GGA")?;
        time_field(out, utc)?;
        match (st, e.lat_lon_alt) {
            (FixStatus::NoFix, _) | (_, None) => out.extend_from_slice(b",,,,,0,,,,,,,,"),
            (_, Some(p)) => {
                lat_lon(out, p.lat_rad.to_degrees(), p.lon_rad.to_degrees())?;
                let n = self.s.geoid_separation_m;
                write!(out, ",{},,,{:.2},M,{:.2},M,,", st.quality(), p.alt_m - n, n)?;
            }
        }
        Ok(true)
    }

    fn rmc(&self, e: &Estimate, st: FixStatus, utc: Option<Utc>, out: &mut Vec<u8>) -> std::io::Result<bool> {
        head(out, self.s.talker, b"RMC")?;
        time_field(out, utc)?;
        out.extend_from_slice(if st.valid() { b",A" } else { b",V" });
        match (st, e.lat_lon_alt) {
            (FixStatus::NoFix, _) | (_, None) => out.extend_from_slice(b",,,,,,"),
            (_, Some(p)) => {
                lat_lon(out, p.lat_rad.to_degrees(), p.lon_rad.to_degrees())?;
                write!(out, ",{:.3},", e.speed_mps.abs() / KNOT_MPS)?;
                self.course(out, e)?;
            }
        }
        match utc {
            Some(u) => write!(out, ",{:02}{:02}{:02}", u.day, u.month, u.year.rem_euclid(100))?,
            None => out.push(b','),
        }
        write!(out, ",,,{}", st.mode_char())?;
        Ok(true)
    }

    fn vtg(&self, e: &Estimate, st: FixStatus, out: &mut Vec<u8>) -> std::io::Result<bool> {
        head(out, self.s.talker, b"VTG")?;
        if st == FixStatus::NoFix {
            out.extend_from_slice(b",,T,,M,,N,,K,N");
            return Ok(true);
        }
        out.push(b',');
        self.course(out, e)?;
        let v = e.speed_mps.abs();
        write!(out, ",T,,M,{:.3},N,{:.3},K,{}", v / KNOT_MPS, v * 3.6, st.mode_char())?;
        Ok(true)
    }

    fn gst(&self, e: &Estimate, st: FixStatus, utc: Option<Utc>, out: &mut Vec<u8>) -> std::io::Result<bool> {
        let Some(sd) = e.std.pos_ned_m.filter(|s| s.iter().all(|x| x.is_finite() && *x >= 0.0)) else { return Ok(false) };
        if st == FixStatus::NoFix {
            return Ok(false);
        }
        head(out, self.s.talker, b"GST")?;
        time_field(out, utc)?;
        let (major, minor, orient) = if sd[0] >= sd[1] { (sd[0], sd[1], 0.0) } else { (sd[1], sd[0], 90.0) };
        write!(out, ",,{major:.2},{minor:.2},{orient:.1},{:.2},{:.2},{:.2}", sd[0], sd[1], sd[2])?;
        Ok(true)
    }

    /// True course over ground, degrees, from the NED velocity; empty below the configured speed.
    fn course(&self, out: &mut Vec<u8>, e: &Estimate) -> std::io::Result<()> {
        let [vn, ve, _] = e.vel_ned_mps;
        if e.speed_mps.abs() >= self.s.course_min_speed_mps && vn.hypot(ve) > 0.0 && self.s.course_min_speed_mps.is_finite() {
            let mut c = ve.atan2(vn).to_degrees().rem_euclid(360.0);
            if c >= 359.995 {
                c = 0.0;
            }
            write!(out, "{c:.2}")?;
        }
        Ok(())
    }
}

fn zda(talker: [u8; 2], utc: Option<Utc>, out: &mut Vec<u8>) -> std::io::Result<bool> {
    let Some(u) = utc else { return Ok(false) };
    head(out, talker, b"ZDA")?;
    time_field(out, Some(u))?;
    // Local zone hours and minutes: 00,00 (the time is UTC).
    write!(out, ",{:02},{:02},{:04},00,00", u.day, u.month, u.year)?;
    Ok(true)
}

fn head(out: &mut Vec<u8>, talker: [u8; 2], kind: &[u8; 3]) -> std::io::Result<()> {
    out.push(b'$');
    out.extend_from_slice(&talker);
    out.extend_from_slice(kind);
    Ok(())
}

fn time_field(out: &mut Vec<u8>, utc: Option<Utc>) -> std::io::Result<()> {
    match utc {
        Some(u) => write!(out, ",{:02}{:02}{:02}.{:02}", u.h, u.m, u.s, u.cs),
        None => {
            out.push(b',');
            Ok(())
        }
    }
}

/// `,ddmm.mmmmmmm,N,dddmm.mmmmmmm,E` from degrees.
fn lat_lon(out: &mut Vec<u8>, lat_deg: f64, lon_deg: f64) -> std::io::Result<()> {
    let (d, m, f) = deg_min(lat_deg);
    write!(out, ",{d:02}{m:02}.{f:07},{}", if lat_deg < 0.0 { 'S' } else { 'N' })?;
    let (d, m, f) = deg_min(lon_deg);
    write!(out, ",{d:03}{m:02}.{f:07},{}", if lon_deg < 0.0 { 'W' } else { 'E' })
}

/// Whole degrees, whole minutes and the minutes' 7 decimals of `|deg|`, rounded to 1e-7 minute (the
/// rounding carries into minutes and degrees, so 59.99999999' becomes the next degree, never 60').
pub(crate) fn deg_min(deg: f64) -> (u64, u64, u64) {
    const UNITS_PER_MIN: u64 = 10_000_000;
    let units = (deg.abs() * 60.0 * UNITS_PER_MIN as f64).round() as u64;
    let d = units / (60 * UNITS_PER_MIN);
    let rem = units % (60 * UNITS_PER_MIN);
    (d, rem / UNITS_PER_MIN, rem % UNITS_PER_MIN)
}

/// Appends `*HH\r\n` for the sentence that starts at `start` (its `$`).
fn finish(out: &mut Vec<u8>, start: usize) {
    let cs = checksum(&out[start + 1..]);
    const HEX: &[u8; 16] = b"0123456789ABCDEF";
    out.extend_from_slice(&[b'*', HEX[usize::from(cs >> 4)], HEX[usize::from(cs & 0xF)], b'\r', b'\n']);
}

/// XOR of the bytes (everything between `$` and `*`).
pub fn checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |a, b| a ^ b)
}
