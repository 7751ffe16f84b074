//! NMEA 0183 *output*: navd as a dead-reckoning GNSS receiver for gpsd, trackers and chart plotters.
//!
//! Each output epoch of the pipeline (the same [`Epoch`] whose estimate the CAN output frames carry) is
//! decimated to `rate_hz`, encoded by the sans-IO [`encode::Encoder`] into GGA, RMC, VTG, GST and ZDA, and
//! handed to the configured sinks ([`sinks`]: pty, TCP server, UDP, serial), none of which can make the
//! filter wait.
//!
//! # Time
//! The time fields are the epoch's time on the UTC scale. When the receiver gives its time (the CAN GNSS
//! input's `[inputs.gnss.time]` mapping of GNSS_TIME, or a valid RMC of the NMEA input), the pipeline puts
//! every epoch on UTC from it ([`Epoch::utc_ns`]: the receiver's last UTC plus the time elapsed on navd's
//! clock since; see `frames::gnss_time`), and that is the time sent. Until the receiver's first time, and
//! with a receiver that never sends one, the label is what it was before: in `navd run` the host's
//! real-time clock (which stamps every received frame), in a replay the log's own time stamps; the issue's
//! "no host-clock time on the wire unless configured" is not done yet (ecu/navd/README.md says so).
//! Before the first GNSS-aided epoch, and whenever the time is not a plausible UTC (before 2000-01-01: a
//! replayed log on a boot clock), the time and date fields are empty and ZDA is not sent; RMC status is
//! `V` and GGA quality 0 until a position exists. The output is not a time source: do not discipline a
//! clock from it.
//!
//! # Vehicle events
//! With `events = true`, every vehicle event record of an epoch (`Epoch::events`) is also sent, as the
//! proprietary sentence `$PNVEV` ([`event`]), right after that epoch's set (or alone when no set is due):
//! records are not decimated to `rate_hz`. Its times follow the rule above.

pub mod config;
pub mod encode;
pub mod event;
pub mod sinks;
#[cfg(test)]
mod tests;

pub use config::{NmeaOutConfig, Outputs};
pub use encode::{Encoder, EncoderSettings, FixStatus};

use ecu::estimate::Mode;

use crate::Error;
use crate::pipeline::Epoch;
use sinks::{PtyOut, SerialOut, SinkCounters, TcpOut, UdpOut};

/// 2000-01-01T00:00:00Z in ns since 1970: earlier epoch times are not taken as UTC.
pub const UTC_PLAUSIBLE_FROM_NS: i64 = 946_684_800 * 1_000_000_000;

/// Decides, epoch by epoch, whether a set is due and which UTC it carries (sans-IO).
#[derive(Debug, Clone, Copy)]
pub struct Schedule {
    period_ns: i64,
    next_ns: Option<i64>,
    gnss_seen: bool,
}

impl Schedule {
    /// One set per `1 / rate_hz` on the epoch clock, at whole multiples of the period.
    pub fn new(rate_hz: f64) -> Self {
        Self { period_ns: ecu::time::period_ns(rate_hz).max(1), next_ns: None, gnss_seen: false }
    }

    /// `Some(utc)` if a set is due at `t_ns` (the inner option: the UTC to send, when known), when the
    /// epoch clock is also the UTC label (a replayed log).
    pub fn due(&mut self, t_ns: i64, mode: &Mode) -> Option<Option<i64>> {
        self.due_at(t_ns, t_ns, mode)
    }

    /// As [`Schedule::due`], with the UTC label `utc_ns` given apart from the epoch clock `t_ns`: the live
    /// service's epochs are on the monotonic clock, and the wall clock only labels them.
    pub fn due_at(&mut self, t_ns: i64, utc_ns: i64, mode: &Mode) -> Option<Option<i64>> {
        self.gnss_seen |= matches!(mode, Mode::GnssAided);
        if self.next_ns.is_some_and(|n| t_ns < n) {
            return None;
        }
        self.next_ns = Some((t_ns.div_euclid(self.period_ns) + 1) * self.period_ns);
        Some(self.utc_known(utc_ns).then_some(utc_ns))
    }

    /// Whether `utc_ns` (the label of the epoch last given to [`Schedule::due_at`]) goes out as UTC: a
    /// GNSS-aided epoch has been seen and it is a plausible UTC.
    pub fn utc_known(&self, utc_ns: i64) -> bool {
        self.gnss_seen && utc_ns >= UTC_PLAUSIBLE_FROM_NS
    }
}

/// Counters of the whole NMEA output.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NmeaOutCounters {
    /// Sets encoded.
    pub sets: u64,
    /// Sets by status: no fix, GNSS-aided, estimated (dead reckoning) valid, estimated not valid.
    pub by_status: [u64; 4],
    /// `$PNVEV` event sentences encoded.
    pub events: u64,
    /// pty sink.
    pub pty: SinkCounters,
    /// serial sink.
    pub serial: SinkCounters,
    /// UDP sink.
    pub udp: SinkCounters,
    /// TCP sink (sets handed to the clients' channel).
    pub tcp: SinkCounters,
    /// TCP clients connected now.
    pub tcp_clients: usize,
    /// TCP clients refused (over `max_clients`).
    pub tcp_refused: u64,
    /// Sets TCP clients lost by falling behind (summed over clients).
    pub tcp_lagged: u64,
}

/// The NMEA output: schedule, encoder, reused buffer and sinks. Disabled (does nothing) without
/// `[outputs.nmea]`.
#[derive(Debug, Default)]
pub struct NmeaOut {
    inner: Option<Active>,
}

#[derive(Debug)]
struct Active {
    schedule: Schedule,
    encoder: Encoder,
    buf: Vec<u8>,
    /// Send `$PNVEV` for the event records (`events`).
    events_on: bool,
    /// Records numbered so far.
    event_count: u32,
    pty: Option<PtyOut>,
    serial: Option<SerialOut>,
    udp: Option<UdpOut>,
    tcp: Option<TcpOut>,
    counters: NmeaOutCounters,
    /// Sinks whose last write failed (logged once per failure run, not per epoch): pty, serial, UDP.
    failing: [bool; 3],
}

impl NmeaOut {
    /// Opens every configured sink (inside a tokio runtime, for the TCP server); `None` is disabled.
    pub async fn open(cfg: Option<&NmeaOutConfig>) -> Result<Self, Error> {
        let Some(c) = cfg else { return Ok(Self::default()) };
        c.validate()?;
        let pty = c.pty.as_ref().map(PtyOut::open).transpose()?;
        let serial = c.serial.as_ref().map(SerialOut::open).transpose()?;
        let udp = c.udp.as_ref().map(UdpOut::open).transpose()?;
        let tcp = match &c.tcp {
            Some(t) => Some(TcpOut::open(t).await?),
            None => None,
        };
        if let Some(p) = &pty {
            tracing::info!(link = %p_link(c), slave = %p.slave_path().display(), "NMEA output on a pty");
        }
        if let Some(t) = &tcp {
            tracing::info!(addr = %t.local_addr(), "NMEA output TCP server listening");
        }
        if let Some(u) = &c.udp {
            tracing::info!(target = %u.target, "NMEA output over UDP");
        }
        if let Some(s) = &c.serial {
            tracing::info!(path = %s.path.display(), baud = s.baud, "NMEA output on a serial device");
        }
        let inner = Active {
            schedule: Schedule::new(c.rate_hz),
            encoder: Encoder::new(EncoderSettings::from_config(c)),
            buf: Vec::with_capacity(2 * config::MAX_EPOCH_BYTES),
            events_on: c.events,
            event_count: 0,
            pty,
            serial,
            udp,
            tcp,
            counters: NmeaOutCounters::default(),
            failing: [false; 3],
        };
        Ok(Self { inner: Some(inner) })
    }

    /// One pipeline epoch whose time is also its UTC label (a replay): see [`NmeaOut::on_epoch_at`].
    pub fn on_epoch(&mut self, e: &Epoch) {
        self.on_epoch_at(e, e.t_ns);
    }

    /// The UTC an epoch's sentences carry: the receiver's ([`Epoch::utc_ns`]) when known, else `label_ns`.
    fn utc_of(e: &Epoch, label_ns: i64) -> i64 {
        e.utc_ns.unwrap_or(label_ns)
    }

    /// One pipeline epoch, labelled `utc_ns` (the wall clock's label of the epoch's instant, Unix ns,
    /// `transport::clock::wall_at`: the live service's epochs are on the monotonic clock) until the
    /// receiver's own time is known ([`Epoch::utc_ns`], which then wins): encodes and sends a set when one is due, and the epoch's event sentences. Never waits.
    pub fn on_epoch_at(&mut self, e: &Epoch, utc_ns: i64) {
        let utc_ns = Self::utc_of(e, utc_ns);
        let Some(a) = &mut self.inner else { return };
        a.buf.clear();
        let due = a.schedule.due_at(e.t_ns, utc_ns, &e.estimate.mode);
        if let Some(utc) = due {
            let st = a.encoder.encode(e.t_ns, &e.estimate, utc, &mut a.buf);
            a.counters.sets += 1;
            a.counters.by_status[match st {
                FixStatus::NoFix => 0,
                FixStatus::Aided { .. } => 1,
                FixStatus::Estimated { valid: true } => 2,
                FixStatus::Estimated { valid: false } => 3,
            }] += 1;
        }
        if a.events_on {
            // the records' times are on the epoch's clock: the epoch's label maps them onto UTC
            let offset = a.schedule.utc_known(utc_ns).then(|| utc_ns.saturating_sub(e.t_ns));
            for (ev, _) in e.events.iter() {
                a.event_count = a.event_count.wrapping_add(1);
                event::encode(ev, a.event_count, offset, &mut a.buf);
                a.counters.events += 1;
            }
        }
        // a due set goes out as before (even empty); without one, only event sentences do
        if due.is_none() && a.buf.is_empty() {
            return;
        }
        let bytes = a.buf.as_slice();
        let results = [
            a.pty.as_mut().map(|s| s.send(bytes)),
            a.serial.as_mut().map(|s| s.send(bytes)),
            a.udp.as_mut().map(|s| s.send(bytes)),
        ];
        for (k, r) in results.into_iter().enumerate() {
            let name = ["pty", "serial", "udp"][k];
            match r {
                Some(Err(err)) if !a.failing[k] => {
                    tracing::warn!(sink = name, error = %err, "NMEA output write failed; dropping sets until it works again");
                    a.failing[k] = true;
                }
                Some(Ok(())) if a.failing[k] => {
                    tracing::info!(sink = name, "NMEA output writes again");
                    a.failing[k] = false;
                }
                _ => {}
            }
        }
        if let Some(t) = &mut a.tcp {
            t.send(bytes);
        }
    }

    /// The counters (all zero when disabled).
    pub fn counters(&self) -> NmeaOutCounters {
        let Some(a) = &self.inner else { return NmeaOutCounters::default() };
        let mut c = a.counters;
        c.pty = a.pty.as_ref().map(PtyOut::counters).unwrap_or_default();
        c.serial = a.serial.as_ref().map(SerialOut::counters).unwrap_or_default();
        c.udp = a.udp.as_ref().map(|s| s.counters).unwrap_or_default();
        if let Some(t) = &a.tcp {
            use std::sync::atomic::Ordering::Relaxed;
            c.tcp = t.counters;
            c.tcp_clients = t.shared.clients.load(Relaxed);
            c.tcp_refused = t.shared.refused.load(Relaxed);
            c.tcp_lagged = t.shared.lagged.load(Relaxed);
        }
        c
    }

    /// The TCP server's address, when it runs.
    pub fn tcp_addr(&self) -> Option<std::net::SocketAddr> {
        self.inner.as_ref()?.tcp.as_ref().map(TcpOut::local_addr)
    }

    /// Logs the counters (at shutdown).
    pub fn log_summary(&self) {
        if self.inner.is_none() {
            return;
        }
        let c = self.counters();
        tracing::info!(
            sets = c.sets,
            no_fix = c.by_status[0],
            gnss_aided = c.by_status[1],
            dead_reckoning_valid = c.by_status[2],
            dead_reckoning_not_valid = c.by_status[3],
            events = c.events,
            pty_sent = c.pty.sent,
            pty_flushed = c.pty.flushed,
            pty_dropped = c.pty.dropped,
            pty_no_reader = c.pty.no_reader,
            serial_sent = c.serial.sent,
            serial_dropped = c.serial.dropped,
            udp_sent = c.udp.sent,
            udp_dropped = c.udp.dropped,
            tcp_sent = c.tcp.sent,
            tcp_refused = c.tcp_refused,
            tcp_lagged = c.tcp_lagged,
            "NMEA output stopped"
        );
    }
}

fn p_link(c: &NmeaOutConfig) -> String {
    c.pty.as_ref().map_or_else(String::new, |p| p.link.display().to_string())
}
