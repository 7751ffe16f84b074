//! The drive's events ([`ecu::events`], docs/events.md) to the NAV_EVENT and NAV_EVENT_DETAIL output frames
//! (docs/output-frames.md) and to words for `navd replay` (the service's log line with fields is
//! `navd::events::log`).
//!
//! Each record is one NAV_EVENT and one NAV_EVENT_DETAIL frame with the same COUNTER value; the counter
//! steps per record, not per output epoch (events are sporadic), so a receiver sees a lost record as a
//! jump. The CRC is that of every output frame ([`crate::output::frame_crc`]).
//!
//! The receiver's side is [`EventDecoder`] (frames back to records, CRC and counter checked), and
//! [`EventList`] the one table of a drive's records that `navd replay`, `cosim replay` and `cosim eval
//! --events` print.

use dbc::codec::{DecodeBuf, EncodeOptions, Missing, OutOfRange, Raw};
use dbc::model::Database;
use dbc::Frame;
use ecu::events::{Event, EventKind, EventStats};

use crate::Error;
use crate::output::OUTPUT_DBC;

/// Records carried by one output epoch at most; the rest wait in the detector's queue for the next one.
pub const MAX_PER_EPOCH: usize = 8;

/// PEAK's "none" value (raw 65535).
const PEAK_NONE: f64 = 327.675;
/// DIRECTION's "none" value (raw 255).
const DIRECTION_NONE: f64 = 202.5;
/// The two messages of a record, in sending order.
const MESSAGES: [&str; 2] = ["NAV_EVENT", "NAV_EVENT_DETAIL"];

/// The embedded output DBC and the indices of NAV_EVENT and NAV_EVENT_DETAIL in it.
fn event_messages() -> Result<(Database, [usize; 2]), Error> {
    let db = dbc::load::load_str(OUTPUT_DBC, "navecu_output.dbc (embedded)")
        .map_err(|e| Error::Config { key: "output dbc".into(), reason: e.to_string() })?;
    let mut msgs = [0; 2];
    for (k, name) in MESSAGES.iter().enumerate() {
        msgs[k] = db
            .message_index(name)
            .ok_or_else(|| Error::Config { key: "output dbc".into(), reason: format!("has no message {name}") })?;
    }
    Ok((db, msgs))
}

/// The records of one output epoch with their two frames each.
#[derive(Debug, Clone, Copy, Default)]
pub struct EpochEvents {
    items: [Option<(Event, [Frame; 2])>; MAX_PER_EPOCH],
    len: usize,
}

impl EpochEvents {
    /// Adds a record; false (and nothing added) when full.
    pub fn push(&mut self, e: Event, frames: [Frame; 2]) -> bool {
        if self.len == MAX_PER_EPOCH {
            return false;
        }
        self.items[self.len] = Some((e, frames));
        self.len += 1;
        true
    }

    /// Whether the epoch can take another record.
    pub fn is_full(&self) -> bool {
        self.len == MAX_PER_EPOCH
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No records.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The records and their frames, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &(Event, [Frame; 2])> {
        self.items[..self.len].iter().flatten()
    }

    /// All frames, in sending order (NAV_EVENT, then NAV_EVENT_DETAIL, per record).
    pub fn frames(&self) -> Vec<Frame> {
        self.iter().flat_map(|(_, f)| f.iter().copied()).collect()
    }
}

/// Encodes event records into NAV_EVENT and NAV_EVENT_DETAIL.
#[derive(Debug)]
pub struct EventEncoder {
    db: Database,
    msgs: [usize; 2],
    counter: u8,
}

impl EventEncoder {
    /// Loads the embedded output DBC.
    pub fn new() -> Result<Self, Error> {
        let (db, msgs) = event_messages()?;
        Ok(Self { db, msgs, counter: 0 })
    }

    /// The two frames of one record.
    pub fn encode(&mut self, e: &Event) -> Result<[Frame; 2], Error> {
        let c = f64::from(self.counter);
        self.counter = (self.counter + 1) % 16;
        let start_ms = e.start_ns.div_euclid(1_000_000).rem_euclid(1 << 32) as f64 * 1e-3;
        let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
        let direction = finite(e.direction_rad).map_or(DIRECTION_NONE, |d| {
            // -180..180 in 1.5 deg steps; 180 itself is -180 (the same direction)
            let deg = ecu::estimate::wrap_pi(d).to_degrees();
            if deg >= 179.25 { -180.0 } else { deg }
        });
        let values: [&[Option<f64>]; 2] = [
            &[
                None,
                Some(c),
                Some(f64::from(e.kind.code())),
                Some(start_ms),
                Some(finite(Some(e.speed_at_start_mps)).unwrap_or(0.0).max(0.0)),
                Some(if e.end_ns.is_none() { 1.0 } else { 0.0 }),
            ],
            &[
                None,
                Some(c),
                Some(e.duration_s().max(0.0)),
                Some(finite(e.peak_mps2).map_or(PEAK_NONE, |p| p.clamp(0.0, PEAK_NONE - 0.005))),
                Some(direction),
            ],
        ];
        let opts = EncodeOptions { out_of_range: OutOfRange::Clamp, missing: Missing::RawZero };
        let mut out = Vec::with_capacity(2);
        for (k, v) in values.iter().enumerate() {
            let m = &self.db.messages[self.msgs[k]];
            let f = m.encode(v, opts).map_err(|err| Error::Config { key: "output dbc".into(), reason: format!("encoding {}: {err}", m.name) })?;
            out.push(crate::output::sealed(f));
        }
        Ok([out[0], out[1]])
    }
}

/// What a receiver of the event frames found, by reason (see [`EventDecoder`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EventRxCounters {
    /// Records decoded (a NAV_EVENT and its NAV_EVENT_DETAIL, both with a right CRC).
    pub records: u64,
    /// Event frames whose CRC was wrong (dropped; the record they belong to is lost).
    pub bad_crc: u64,
    /// Frames that did not pair: a NAV_EVENT_DETAIL without the NAV_EVENT of its counter just before it,
    /// or a NAV_EVENT followed by another NAV_EVENT.
    pub unpaired: u64,
    /// Records whose counter was not the previous record's plus one (mod 16).
    pub counter_jumps: u64,
    /// Records missing, summed over the jumps (counting at most 15 per jump: the counter has 16 values).
    pub lost: u64,
    /// Records with an EVENT_TYPE of no kind (11-15, reserved).
    pub unknown_type: u64,
}

/// A NAV_EVENT waiting for its NAV_EVENT_DETAIL.
#[derive(Debug, Clone, Copy)]
struct Head {
    counter: u8,
    kind: Option<EventKind>,
    /// START_TIME as sent: the low 32 bits of the start in ms.
    start_ms_low: u64,
    speed_mps: f64,
    started: bool,
}

/// Index of every signal the decoder reads, per message.
#[derive(Debug, Clone, Copy)]
struct Signals {
    counter: [usize; 2],
    kind: usize,
    start: usize,
    speed: usize,
    phase: usize,
    duration: usize,
    peak: usize,
    direction: usize,
}

/// Decodes NAV_EVENT and NAV_EVENT_DETAIL frames back into records, as a telematics unit on the bus does:
/// each frame's CRC checked ([`crate::output::check_crc`]), the two frames of a record paired by their
/// COUNTER, and the counter's step from record to record checked (a jump is a lost record). Values come
/// back within the frames' resolution: start 1 ms, duration 10 ms, speed 0.05 m/s, peak 0.005 m/s^2,
/// direction 1.5 deg (a braking's 180 deg comes back as -180 deg: the same direction). START_TIME carries
/// the low 32 bits of the start in ms; the decoder takes the start nearest the frame's receive time.
#[derive(Debug)]
pub struct EventDecoder {
    db: Database,
    msgs: [usize; 2],
    sig: Signals,
    buf: DecodeBuf,
    head: Option<Head>,
    last_counter: Option<u8>,
    counters: EventRxCounters,
}

impl EventDecoder {
    /// From the embedded output DBC.
    pub fn new() -> Result<Self, Error> {
        let (db, msgs) = event_messages()?;
        let find = |k: usize, name: &str| {
            db.messages[msgs[k]]
                .signal_index(name)
                .ok_or_else(|| Error::Config { key: "output dbc".into(), reason: format!("{} has no signal {name}", MESSAGES[k]) })
        };
        let sig = Signals {
            counter: [find(0, "COUNTER")?, find(1, "COUNTER")?],
            kind: find(0, "EVENT_TYPE")?,
            start: find(0, "START_TIME")?,
            speed: find(0, "SPEED_AT_START")?,
            phase: find(0, "PHASE")?,
            duration: find(1, "DURATION")?,
            peak: find(1, "PEAK")?,
            direction: find(1, "DIRECTION")?,
        };
        let buf = DecodeBuf::with_capacity(db.max_signals());
        Ok(Self { db, msgs, sig, buf, head: None, last_counter: None, counters: EventRxCounters::default() })
    }

    /// Whether `f` is a NAV_EVENT or NAV_EVENT_DETAIL frame.
    pub fn is_event(&self, f: &Frame) -> bool {
        self.which(f).is_some()
    }

    fn which(&self, f: &Frame) -> Option<usize> {
        let m = self.db.lookup(f.id, f.extended)?;
        self.msgs.iter().position(|x| *x == m)
    }

    /// What was found so far.
    pub fn counters(&self) -> EventRxCounters {
        self.counters
    }

    fn raw(&self, i: usize) -> u64 {
        match self.buf.raw(i) {
            Some(Raw::Unsigned(v)) => v,
            Some(Raw::Signed(v)) => v.max(0).unsigned_abs(),
            Some(Raw::Float(v)) => v.max(0.0) as u64,
            None => 0,
        }
    }

    /// One received frame, `t_ns` its receive time on the clock the records are timed on; the record when
    /// `f` completes one. Frames of other messages are ignored.
    pub fn on_frame(&mut self, t_ns: i64, f: &Frame) -> Option<Event> {
        let k = self.which(f)?;
        if !crate::output::check_crc(f) {
            self.counters.bad_crc += 1;
            return None;
        }
        let m = &self.db.messages[self.msgs[k]];
        if m.decode_into(f.data(), &mut self.buf).is_err() {
            self.counters.unpaired += 1;
            return None;
        }
        let counter = (self.raw(self.sig.counter[k]) & 0xF) as u8;
        if k == 0 {
            if self.head.is_some() {
                self.counters.unpaired += 1;
            }
            let code = self.raw(self.sig.kind);
            self.head = Some(Head {
                counter,
                kind: u8::try_from(code).ok().and_then(EventKind::from_code),
                start_ms_low: self.raw(self.sig.start),
                speed_mps: self.raw(self.sig.speed) as f64 * 0.05,
                started: self.raw(self.sig.phase) == 1,
            });
            return None;
        }
        let h = match self.head.take() {
            Some(h) if h.counter == counter => h,
            // the head waited for another detail, and this detail has no head: both are lost
            Some(_) => {
                self.counters.unpaired += 2;
                return None;
            }
            None => {
                self.counters.unpaired += 1;
                return None;
            }
        };
        if let Some(last) = self.last_counter {
            let step = (counter + 16 - last) % 16;
            if step != 1 {
                self.counters.counter_jumps += 1;
                self.counters.lost += u64::from((step + 15) % 16);
            }
        }
        self.last_counter = Some(counter);
        let Some(kind) = h.kind else {
            self.counters.unknown_type += 1;
            return None;
        };
        self.counters.records += 1;
        Some(self.record(t_ns, h, kind))
    }

    /// The record of a paired NAV_EVENT (`h`) and the NAV_EVENT_DETAIL in the buffer.
    fn record(&self, t_ns: i64, h: Head, kind: EventKind) -> Event {
        let start_ns = unwrap_ms(h.start_ms_low, t_ns) * 1_000_000;
        let end_ns = (!h.started).then(|| start_ns + self.raw(self.sig.duration) as i64 * 10_000_000);
        let peak = self.raw(self.sig.peak);
        let dir = self.raw(self.sig.direction);
        Event {
            kind,
            start_ns,
            end_ns,
            peak_mps2: (peak != 0xFFFF).then(|| peak as f64 * 0.005),
            direction_rad: (dir != 0xFF).then(|| (dir as f64 * 1.5 - 180.0).to_radians()),
            speed_at_start_mps: h.speed_mps,
        }
    }
}

/// The start in ms whose low 32 bits are `low` nearest the receive time `t_ns` (START_TIME wraps every
/// 2^32 ms, 49.7 days; a record is sent after it started, so its start lies before the receive time).
fn unwrap_ms(low: u64, t_ns: i64) -> i64 {
    const WRAP: i64 = 1 << 32;
    let rx_ms = t_ns.div_euclid(1_000_000);
    let low = (low as i64).rem_euclid(WRAP);
    let base = rx_ms - rx_ms.rem_euclid(WRAP);
    [base - WRAP, base, base + WRAP]
        .into_iter()
        .map(|b| b + low)
        .min_by_key(|s| (s - rx_ms).abs())
        .unwrap_or(base + low)
}

/// The records of a drive as `navd replay`, `cosim replay` and `cosim eval --events` list them: every
/// record that ended, and long events (trips, standstills, idles) still going at the end of the log.
#[derive(Debug, Default, Clone)]
pub struct EventList {
    ended: Vec<Event>,
    open: Vec<Event>,
}

impl EventList {
    /// Adds one record (a start record of a long event is replaced by its end record when that comes).
    pub fn push(&mut self, e: &Event) {
        match e.end_ns {
            None => self.open.push(*e),
            Some(_) => {
                self.open.retain(|o| !(o.kind == e.kind && o.start_ns == e.start_ns));
                self.ended.push(*e);
            }
        }
    }

    /// The records, by start time: the ended ones and those still going.
    pub fn records(&self) -> Vec<Event> {
        let mut all: Vec<Event> = self.ended.iter().chain(&self.open).copied().collect();
        all.sort_by_key(|e| e.start_ns);
        all
    }

    /// The Markdown table of the drive's events, by start time, in words and units (empty when none),
    /// with the detector's counters of what it did not report.
    pub fn table(&self, stats: Option<&EventStats>) -> String {
        let mut s = String::new();
        let all = self.records();
        if !all.is_empty() {
            s.push_str("| event | start | duration | peak | direction | speed at start |\n|---|---|---|---|---|---|\n");
            for e in &all {
                let dur = if e.end_ns.is_none() { "still going at the end".to_owned() } else { format!("{:.2} s", e.duration_s()) };
                let peak = e.peak_mps2.map_or("-".to_owned(), |p| match e.kind {
                    EventKind::EngineOn | EventKind::EngineOff => format!("{p:.3} m/s^2 RMS"),
                    _ => format!("{p:.2} m/s^2 ({:.2} g)", p / ecu::events::config::G0_MPS2),
                });
                let dir = e.direction_rad.map_or("-".to_owned(), |d| format!("{:.0} deg", direction_deg(d)));
                s.push_str(&format!(
                    "| {} | {:.3} s | {dur} | {peak} | {dir} | {:.1} km/h |\n",
                    e.kind.name(),
                    ecu::time::ns_to_s(e.start_ns),
                    e.speed_at_start_mps * 3.6
                ));
            }
        }
        if let Some(st) = stats {
            let suppressed: u64 = st.suppressed.iter().sum();
            if suppressed + st.road_shocks + st.short_pulses + st.long_pulses + st.queue_overflows > 0 {
                s.push_str(&format!(
                    "\nnot reported: {suppressed} events over the rate limit, {} road shocks (potholes, kerbs), {} spikes shorter than an impact, \
                     {} pulses longer than an impact, {} records lost in a full queue\n",
                    st.road_shocks, st.short_pulses, st.long_pulses, st.queue_overflows
                ));
            }
        }
        s
    }
}

/// A direction in the vehicle's horizontal plane for people, deg clockwise from forward in (-180, 180]
/// (a braking is 180, not -180).
pub fn direction_deg(rad: f64) -> f64 {
    let d = ecu::estimate::wrap_pi(rad).to_degrees();
    if d <= -179.5 { d + 360.0 } else { d }
}

/// The record in words and units, e.g. `harsh braking at 12.300 s for 1.20 s, peak 4.10 m/s^2 (0.42 g),
/// toward 180 deg, from 54.0 km/h`.
pub fn describe(e: &Event) -> String {
    let mut s = format!("{} ", e.kind.name());
    match e.end_ns {
        None => s.push_str(&format!("started at {:.3} s", ecu::time::ns_to_s(e.start_ns))),
        Some(_) if e.duration_s() == 0.0 => s.push_str(&format!("at {:.3} s", ecu::time::ns_to_s(e.start_ns))),
        Some(_) => s.push_str(&format!("at {:.3} s for {:.2} s", ecu::time::ns_to_s(e.start_ns), e.duration_s())),
    }
    if let Some(p) = e.peak_mps2 {
        match e.kind {
            EventKind::EngineOn | EventKind::EngineOff => s.push_str(&format!(", vibration {p:.3} m/s^2 RMS")),
            _ => s.push_str(&format!(", peak {p:.2} m/s^2 ({:.2} g)", p / ecu::events::config::G0_MPS2)),
        }
    }
    if let Some(d) = e.direction_rad {
        s.push_str(&format!(", toward {:.0} deg", direction_deg(d)));
    }
    if e.speed_at_start_mps > 0.0 {
        s.push_str(&format!(", from {:.1} km/h", e.speed_at_start_mps * 3.6));
    }
    s
}


#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn brake(start_ns: i64) -> Event {
        Event { kind: EventKind::HarshBraking, start_ns, end_ns: Some(start_ns + 1_234_000_000), peak_mps2: Some(4.1), direction_rad: Some(std::f64::consts::PI), speed_at_start_mps: 15.02 }
    }

    #[test]
    fn frames_decode_back_to_the_records_within_their_resolution() {
        let t = 1_700_000_123_456_789_000;
        let made = [
            brake(t),
            Event { kind: EventKind::Trip, start_ns: t + 7_000_000, end_ns: None, peak_mps2: None, direction_rad: None, speed_at_start_mps: 1.5 },
            Event { kind: EventKind::EngineOff, start_ns: t + 9_000_000_000, end_ns: Some(t + 9_000_000_000), peak_mps2: Some(0.012), direction_rad: None, speed_at_start_mps: 0.0 },
            Event { kind: EventKind::Impact, start_ns: t + 10_000_000_000, end_ns: Some(t + 10_060_000_000), peak_mps2: Some(31.6), direction_rad: Some(-2.82), speed_at_start_mps: 13.0 },
        ];
        let mut enc = EventEncoder::new().unwrap();
        let mut dec = EventDecoder::new().unwrap();
        let mut got = Vec::new();
        for e in &made {
            for f in enc.encode(e).unwrap() {
                assert!(dec.is_event(&f));
                got.extend(dec.on_frame(e.start_ns + 50_000_000, &f));
            }
        }
        assert_eq!(got.len(), made.len());
        for (g, e) in got.iter().zip(&made) {
            assert_eq!(g.kind, e.kind);
            assert!((g.start_ns - e.start_ns).abs() < 1_000_000, "{g:?} {e:?}");
            assert_eq!(g.end_ns.is_none(), e.end_ns.is_none());
            assert!((g.duration_s() - e.duration_s()).abs() <= 0.011, "{g:?} {e:?}");
            assert!((g.speed_at_start_mps - e.speed_at_start_mps).abs() <= 0.025 + 1e-9, "{g:?} {e:?}");
            assert_eq!(g.peak_mps2.is_some(), e.peak_mps2.is_some());
            if let (Some(a), Some(b)) = (g.peak_mps2, e.peak_mps2) {
                assert!((a - b).abs() <= 0.0025 + 1e-9, "{g:?} {e:?}");
            }
            assert_eq!(g.direction_rad.is_some(), e.direction_rad.is_some());
            if let (Some(a), Some(b)) = (g.direction_rad, e.direction_rad) {
                assert!(ecu::estimate::wrap_pi(a - b).abs() <= 0.75f64.to_radians() + 1e-9, "{g:?} {e:?}");
            }
        }
        assert_eq!(dec.counters(), EventRxCounters { records: 4, ..EventRxCounters::default() });
    }

    #[test]
    fn bad_crc_lost_records_and_unpaired_frames_are_counted() {
        let mut enc = EventEncoder::new().unwrap();
        let mut dec = EventDecoder::new().unwrap();
        let fr: Vec<[Frame; 2]> = (0..5).map(|k| enc.encode(&brake(k * 1_000_000_000)).unwrap()).collect();
        // record 0 whole; record 1's detail corrupted; record 2 not received; record 3's detail alone;
        // record 4 whole (its counter is 4 after 0: a jump over 3 records)
        let mut bad = fr[1][1].data().to_vec();
        bad[3] ^= 0x10;
        let corrupted = Frame::new(fr[1][1].id, false, &bad, false).unwrap();
        let rx = [fr[0][0], fr[0][1], fr[1][0], corrupted, fr[3][1], fr[4][0], fr[4][1]];
        let got: Vec<Event> = rx.iter().filter_map(|f| dec.on_frame(6_000_000_000, f)).collect();
        assert_eq!(got.len(), 2);
        let c = dec.counters();
        assert_eq!((c.records, c.bad_crc, c.counter_jumps, c.lost), (2, 1, 1, 3), "{c:?}");
        // the NAV_EVENT of record 1 waited in vain (its detail was bad); record 3's detail had no head
        assert_eq!(c.unpaired, 2, "{c:?}");
    }

    #[test]
    fn the_start_is_taken_nearest_the_receive_time() {
        let wrap_ms = 1i64 << 32;
        assert_eq!(unwrap_ms(5, 3 * wrap_ms * 1_000_000 + 2_000_000_000), 3 * wrap_ms + 5);
        // sent just after the clock wrapped, started just before
        assert_eq!(unwrap_ms((wrap_ms - 10) as u64, 3 * wrap_ms * 1_000_000 + 20_000_000), 3 * wrap_ms - 10);
        assert_eq!(unwrap_ms(1234, 2_000_000_000), 1234);
    }

    #[test]
    fn events_are_listed_in_words_and_units() {
        use ecu::events::{Event, EventKind};
        let mut l = EventList::default();
        let brake = Event { kind: EventKind::HarshBraking, start_ns: 12_300_000_000, end_ns: Some(13_500_000_000), peak_mps2: Some(4.1), direction_rad: Some(std::f64::consts::PI), speed_at_start_mps: 15.0 };
        let trip = Event { kind: EventKind::Trip, start_ns: 2_000_000_000, end_ns: None, peak_mps2: None, direction_rad: None, speed_at_start_mps: 1.5 };
        l.push(&trip);
        l.push(&brake);
        let t = l.table(None);
        let rows: Vec<&str> = t.lines().collect();
        assert_eq!(rows.len(), 4, "{t}");
        assert_eq!(rows[2], "| trip | 2.000 s | still going at the end | - | - | 5.4 km/h |");
        assert_eq!(rows[3], "| harsh braking | 12.300 s | 1.20 s | 4.10 m/s^2 (0.42 g) | 180 deg | 54.0 km/h |");
        l.push(&Event { end_ns: Some(40_000_000_000), ..trip });
        assert!(l.table(None).contains("| trip | 2.000 s | 38.00 s |"), "{}", l.table(None));
        let mut st = ecu::events::EventStats::default();
        st.road_shocks = 3;
        assert!(l.table(Some(&st)).contains("3 road shocks"));
        assert_eq!(EventList::default().table(None), "");
    }

}
