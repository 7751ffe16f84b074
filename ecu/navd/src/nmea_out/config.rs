//! `[outputs.nmea]`: which sentences, how often, how dead reckoning is flagged, and where they go.
//!
//! ```toml
//! [outputs.nmea]
//! talker = "GN"                  # two letters before the sentence type ($GNGGA)
//! rate_hz = 1.0                  # sentence sets per second (at most the estimate rate)
//! max_h_sigma_m = 15.0           # RMC status V once the horizontal 1-sigma exceeds this, m
//! max_dead_reckoning_s = 60.0    # ... or dead reckoning has lasted longer than this, s
//! pty = { link = "/run/navd/gnss0" }              # what gpsd opens
//! tcp = { bind = "127.0.0.1:10110", max_clients = 4 }
//! udp = { target = "127.0.0.1:10110" }
//! serial = { path = "/dev/ttyS1", baud = 9600 }
//! events = true                  # also $PNVEV, one per vehicle event record (default false)
//! ```

use std::net::SocketAddr;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::Error;

/// The `[outputs]` table (the NMEA 0183 output is its only member here).
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Outputs {
    /// NMEA 0183 sentences for gpsd and other position consumers; off when absent.
    #[serde(default)]
    pub nmea: Option<NmeaOutConfig>,
}

impl Outputs {
    /// Checks every configured output against the estimate rate (`output.rate_hz`, default 10 Hz); errors
    /// name the key.
    pub fn validate(&self, estimate_rate_hz: f64) -> Result<(), Error> {
        let Some(n) = &self.nmea else { return Ok(()) };
        n.validate()?;
        if n.rate_hz > estimate_rate_hz {
            return Err(Error::Config {
                key: "outputs.nmea.rate_hz".into(),
                reason: format!("{} Hz is faster than the estimates ({} Hz, output.rate_hz): at most that", n.rate_hz, estimate_rate_hz),
            });
        }
        Ok(())
    }
}

/// A pseudo-terminal whose slave side is reachable at a stable path.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PtySink {
    /// The symlink to the pty slave (`/run/navd/gnss0`); an existing symlink there is replaced, any other
    /// file there is an error.
    pub link: PathBuf,
}

/// A TCP server: every connected client gets every sentence.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TcpSink {
    /// Listening address (default loopback only, port 10110, the IANA port for NMEA 0183).
    #[serde(default = "default_tcp_bind")]
    pub bind: SocketAddr,
    /// Clients served at once; more are refused.
    #[serde(default = "default_max_clients")]
    pub max_clients: usize,
}

/// UDP datagrams, one sentence set each, to one address (unicast or broadcast).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct UdpSink {
    /// Destination.
    pub target: SocketAddr,
}

/// A serial device (RS-232/RS-422 to a chart plotter or a telematics unit).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SerialSink {
    /// Device path (`/dev/ttyS1`, `/dev/ttyUSB0`).
    pub path: PathBuf,
    /// Baud rate (4800 ... 921600); NMEA 0183 proper is 4800.
    #[serde(default = "default_baud")]
    pub baud: u32,
}

/// Which sentence types to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SentenceKind {
    /// Fix data: time, position, quality, altitude.
    Gga,
    /// Recommended minimum: time, status, position, speed (knots), course, date, mode.
    Rmc,
    /// Course and speed (knots and km/h), mode.
    Vtg,
    /// Position error statistics (the filter's own 1-sigma).
    Gst,
    /// Date and time (only while the time is known).
    Zda,
}

/// `[outputs.nmea]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NmeaOutConfig {
    /// Talker id, two capital letters (`GN` multi-constellation, `GP` GPS, `II` integrated instrument).
    #[serde(default = "default_talker")]
    pub talker: String,
    /// Sentence sets per second, in (0, 10]; not more than the estimate rate (`output.rate_hz`, default 10).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Sentences sent each epoch, in this order.
    #[serde(default = "default_sentences")]
    pub sentences: Vec<SentenceKind>,
    /// RMC status `V` (not valid) once the horizontal position 1-sigma exceeds this, m.
    #[serde(default = "default_max_h_sigma")]
    pub max_h_sigma_m: f64,
    /// RMC status `V` once dead reckoning (no GNSS update used) has lasted longer than this, s.
    #[serde(default = "default_max_dr")]
    pub max_dead_reckoning_s: f64,
    /// Course over ground is sent only above this speed, m/s (empty below: a still vehicle has no course).
    #[serde(default = "default_course_speed")]
    pub course_min_speed_mps: f64,
    /// Geoid undulation N (geoid above the WGS-84 ellipsoid), m: GGA altitude = ellipsoidal height - N and
    /// GGA separation = N. navd has no geoid model: set the local value (EGM96/EGM2008) for the area.
    #[serde(default)]
    pub geoid_separation_m: f64,
    /// Also send the proprietary `$PNVEV` sentence for every vehicle event record (`super::event`).
    #[serde(default)]
    pub events: bool,
    /// Pseudo-terminal sink.
    #[serde(default)]
    pub pty: Option<PtySink>,
    /// TCP server sink.
    #[serde(default)]
    pub tcp: Option<TcpSink>,
    /// UDP sink.
    #[serde(default)]
    pub udp: Option<UdpSink>,
    /// Serial device sink.
    #[serde(default)]
    pub serial: Option<SerialSink>,
}

fn default_tcp_bind() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 10110))
}
fn default_max_clients() -> usize {
    4
}
fn default_baud() -> u32 {
    4800
}
fn default_talker() -> String {
    "GN".to_owned()
}
fn default_rate() -> f64 {
    1.0
}
fn default_sentences() -> Vec<SentenceKind> {
    vec![SentenceKind::Gga, SentenceKind::Rmc, SentenceKind::Vtg, SentenceKind::Gst, SentenceKind::Zda]
}
fn default_max_h_sigma() -> f64 {
    15.0
}
fn default_max_dr() -> f64 {
    60.0
}
fn default_course_speed() -> f64 {
    0.5
}

/// The longest sentence set navd sends (GGA 82 + RMC 82 + VTG 50 + GST 70 + ZDA 40, rounded up), bytes: the
/// serial bandwidth check uses it.
pub const MAX_EPOCH_BYTES: usize = 340;

impl NmeaOutConfig {
    /// One line in words for `navd check-config`: sentences, rate, talker, limits and sinks.
    pub fn describe(&self) -> String {
        let kinds: Vec<String> = self.sentences.iter().map(|k| format!("{k:?}").to_uppercase()).collect();
        let mut sinks = Vec::new();
        if let Some(p) = &self.pty {
            sinks.push(format!("pty at {}", p.link.display()));
        }
        if let Some(t) = &self.tcp {
            sinks.push(format!("TCP server on {} (at most {} clients)", t.bind, t.max_clients));
        }
        if let Some(u) = &self.udp {
            sinks.push(format!("UDP to {}", u.target));
        }
        if let Some(s) = &self.serial {
            sinks.push(format!("serial {} at {} baud", s.path.display(), s.baud));
        }
        format!(
            "NMEA output: {}{} at {} Hz, talker {}; RMC not valid beyond {} m (1 sigma) or {} s of dead reckoning; to {}",
            kinds.join(" "),
            if self.events { ", and PNVEV per vehicle event," } else { "" },
            self.rate_hz,
            self.talker,
            self.max_h_sigma_m,
            self.max_dead_reckoning_s,
            sinks.join(", ")
        )
    }

    /// Checks the values; errors name the key (`outputs.nmea.talker`).
    pub fn validate(&self) -> Result<(), Error> {
        let err = |key: &str, reason: String| Error::Config { key: format!("outputs.nmea.{key}"), reason };
        if self.talker.len() != 2 || !self.talker.bytes().all(|b| b.is_ascii_uppercase()) {
            return Err(err("talker", format!("must be two capital letters (GN, GP, II), not {:?}", self.talker)));
        }
        if !(self.rate_hz > 0.0 && self.rate_hz <= 10.0) {
            return Err(err("rate_hz", "must be in (0, 10] Hz".into()));
        }
        if self.sentences.is_empty() {
            return Err(err("sentences", "names no sentence (gga, rmc, vtg, gst, zda)".into()));
        }
        if let Some(k) = self.sentences.iter().enumerate().find_map(|(i, s)| self.sentences[..i].contains(s).then_some(s)) {
            return Err(err("sentences", format!("{k:?} is listed twice").to_lowercase()));
        }
        if !(self.max_h_sigma_m > 0.0 && self.max_h_sigma_m <= 10_000.0) {
            return Err(err("max_h_sigma_m", "must be in (0, 10000] m".into()));
        }
        if !(self.max_dead_reckoning_s >= 0.0 && self.max_dead_reckoning_s <= 3600.0) {
            return Err(err("max_dead_reckoning_s", "must be in [0, 3600] s".into()));
        }
        if !(self.course_min_speed_mps >= 0.0 && self.course_min_speed_mps <= 10.0) {
            return Err(err("course_min_speed_mps", "must be in [0, 10] m/s".into()));
        }
        if self.geoid_separation_m.is_nan() || self.geoid_separation_m.abs() > 150.0 {
            return Err(err("geoid_separation_m", "must be in [-150, 150] m (the geoid is within about 110 m of the ellipsoid)".into()));
        }
        if self.pty.is_none() && self.tcp.is_none() && self.udp.is_none() && self.serial.is_none() {
            return Err(err("", "configures no sink: add pty, tcp, udp or serial".into()));
        }
        if let Some(p) = &self.pty
            && p.link.as_os_str().is_empty()
        {
            return Err(err("pty.link", "must not be empty".into()));
        }
        if let Some(t) = &self.tcp
            && !(1..=64).contains(&t.max_clients)
        {
            return Err(err("tcp.max_clients", "must be in [1, 64]".into()));
        }
        if let Some(s) = &self.serial {
            if s.path.as_os_str().is_empty() {
                return Err(err("serial.path", "must not be empty".into()));
            }
            if transport::nmea::baud_rate(s.baud).is_none() {
                return Err(err("serial.baud", "must be one of 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600".into()));
            }
            // 10 bits per byte on the line (start, 8 data, stop).
            let needed = MAX_EPOCH_BYTES as f64 * 10.0 * self.rate_hz;
            if needed > f64::from(s.baud) {
                return Err(err(
                    "serial.baud",
                    format!("{} baud cannot carry {:.0} bit/s ({} bytes per epoch at {} Hz): raise the baud rate or lower rate_hz", s.baud, needed, MAX_EPOCH_BYTES, self.rate_hz),
                ));
            }
        }
        Ok(())
    }
}
