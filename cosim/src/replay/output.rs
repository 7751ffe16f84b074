//! The receiver's side of the ECU's output: frames of dbc/data/navecu_output.dbc decoded back into values
//! (as any other ECU on the bus would), one row per output epoch, with the CRC of every frame checked;
//! and the vehicle event records of the NAV_EVENT and NAV_EVENT_DETAIL frames, decoded by the frames
//! layer's one decoder ([`frames::events::EventDecoder`]: CRC, pairing and counter checked).

use std::io::Write;
use std::path::Path;

use dbc::Frame;
use ecu::events::{Event, EventStats};
use frames::events::{EventDecoder, EventList, EventRxCounters};

use crate::drive::dbc_ref::OUTPUT_DBC;
use crate::error::{CosimError, Result};

/// One output epoch as received: the receive time of its first frame, every signal of the six messages in
/// [`OutputDecoder::columns`] order (NaN where a frame was missing), and whether every CRC was right.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRow {
    pub t_ns: i64,
    pub values: Vec<f64>,
    pub crc_ok: bool,
}

/// Decodes output frames.
#[derive(Debug)]
pub struct OutputDecoder {
    db: dbc::Database,
    /// Message indices in output order (NAV_POS_LAT first).
    msgs: Vec<usize>,
    /// First column of each message.
    offsets: Vec<usize>,
    columns: Vec<String>,
}

/// The output messages of one epoch (the frames layer's one list).
const NAMES: [&str; frames::output::FRAMES_PER_EPOCH] = frames::output::MESSAGE_NAMES;

impl OutputDecoder {
    /// From the project's output DBC.
    pub fn new() -> Result<Self> {
        let db = dbc::load_str(OUTPUT_DBC, "navecu_output.dbc").map_err(|e| CosimError::Invalid(format!("output DBC: {e}")))?;
        let mut msgs = Vec::new();
        let mut offsets = Vec::new();
        let mut columns = Vec::new();
        for n in NAMES {
            let m = db.message_index(n).ok_or_else(|| CosimError::Invalid(format!("output DBC has no {n}")))?;
            offsets.push(columns.len());
            columns.extend(db.messages[m].signals.iter().map(|s| format!("{n}.{}", s.name)));
            msgs.push(m);
        }
        Ok(Self { db, msgs, offsets, columns })
    }

    /// Column names, `MESSAGE.SIGNAL`.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Whether `f` is one of the output messages.
    pub fn is_output(&self, f: &Frame) -> bool {
        self.db.lookup(f.id, f.extended).is_some_and(|m| self.msgs.contains(&m))
    }

    /// Groups received frames into epochs (a new epoch starts at each NAV_POS_LAT) and decodes them; frames
    /// of other messages are skipped.
    pub fn decode(&self, frames: &[(i64, Frame)]) -> Vec<OutputRow> {
        let mut rows: Vec<OutputRow> = Vec::new();
        let mut buf = dbc::DecodeBuf::with_capacity(self.db.max_signals());
        for (t, f) in frames {
            let Some(Ok(m)) = self.db.decode(f, &mut buf) else { continue };
            let Some(k) = self.msgs.iter().position(|x| *x == m) else { continue };
            if k == 0 || rows.is_empty() {
                rows.push(OutputRow { t_ns: *t, values: vec![f64::NAN; self.columns.len()], crc_ok: true });
            }
            let Some(row) = rows.last_mut() else { continue };
            row.crc_ok &= frames::output::check_crc(f);
            for (i, _) in self.db.messages[m].signals.iter().enumerate() {
                row.values[self.offsets[k] + i] = buf.value(i).unwrap_or(f64::NAN);
            }
        }
        rows
    }

    /// Writes rows as CSV: `t_s,crc_ok,` then the columns.
    pub fn write_csv(&self, rows: &[OutputRow], path: &Path) -> Result<()> {
        let io = |e| CosimError::io(path, e);
        let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        writeln!(w, "t_s,crc_ok,{}", self.columns.join(",")).map_err(io)?;
        for r in rows {
            write!(w, "{},{}", crate::drive::ns_to_s_text(r.t_ns), u8::from(r.crc_ok)).map_err(io)?;
            for v in &r.values {
                write!(w, ",{v}").map_err(io)?;
            }
            writeln!(w).map_err(io)?;
        }
        w.flush().map_err(io)
    }
}

/// The vehicle event frames a receiver got, and the records decoded from them.
#[derive(Debug, Clone, Default)]
pub struct ReceivedEvents {
    /// NAV_EVENT and NAV_EVENT_DETAIL frames with their receive times, in the order received.
    pub frames: Vec<(i64, Frame)>,
    /// Every record in the order received (start records of trips, standstills and idles, and end
    /// records), each with the receive time of its NAV_EVENT_DETAIL.
    pub records: Vec<(i64, Event)>,
    /// What the decoder found wrong (CRC, pairing, counter jumps).
    pub counters: EventRxCounters,
}

/// Splits the frames a receiver got (receive time, frame) into the epochs' frames and the event frames,
/// and decodes the event records.
pub fn split_events(received: Vec<(i64, Frame)>) -> Result<(Vec<(i64, Frame)>, ReceivedEvents)> {
    let mut dec = EventDecoder::new().map_err(|e| CosimError::Invalid(format!("event frames: {e}")))?;
    let (frames, outputs): (Vec<_>, Vec<_>) = received.into_iter().partition(|(_, f)| dec.is_event(f));
    let records = frames.iter().filter_map(|(t, f)| dec.on_frame(*t, f).map(|e| (*t, e))).collect();
    Ok((outputs, ReceivedEvents { frames, records, counters: dec.counters() }))
}

/// Whether `f` is a NAV_CALIB frame (id 1032, standard).
pub fn is_calib(f: &Frame) -> bool {
    f.id == frames::calib::MESSAGE_ID && !f.extended
}

/// Frames with their receive times, ns.
pub type TimedFrames = Vec<(i64, Frame)>;

/// Splits the epochs' frames into the NAV_CALIB frames and the six navigation messages' frames, each in
/// the order received.
pub fn split_calib(received: TimedFrames) -> (TimedFrames, TimedFrames) {
    received.into_iter().partition(|(_, f)| is_calib(f))
}

impl ReceivedEvents {
    /// The records as one list (a long event's start record replaced by its end record).
    pub fn list(&self) -> EventList {
        let mut l = EventList::default();
        for (_, e) in &self.records {
            l.push(e);
        }
        l
    }

    /// The replay summary's events part: the table `navd replay` prints (with navd's counters of what
    /// it did not report) and what the receiver found wrong with the frames.
    pub fn summary(&self, stats: Option<&EventStats>) -> String {
        let c = &self.counters;
        let mut s = format!(
            "\nvehicle events: {} records decoded from {} NAV_EVENT/NAV_EVENT_DETAIL frames\n\n",
            self.records.len(),
            self.frames.len()
        );
        s.push_str(&self.list().table(stats));
        if *c != (EventRxCounters { records: c.records, ..EventRxCounters::default() }) {
            s.push_str(&format!(
                "\nevent frames lost: {} with a bad CRC, {} unpaired, {} counter jumps ({} records missing), {} of a reserved type\n",
                c.bad_crc, c.unpaired, c.counter_jumps, c.lost, c.unknown_type
            ));
        }
        s
    }

    /// Writes the records as CSV, one row per record as received: `received_s,type,event,phase,start_s,
    /// end_s,duration_s,peak_mps2,direction_deg,speed_at_start_mps` (phase `started` for the record that
    /// announces a long event, `ended` otherwise; empty end, peak and direction where there is none).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let io = |e| CosimError::io(path, e);
        let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        writeln!(w, "received_s,type,event,phase,start_s,end_s,duration_s,peak_mps2,direction_deg,speed_at_start_mps").map_err(io)?;
        let opt = |v: Option<f64>, digits: usize| v.map_or(String::new(), |x| format!("{x:.digits$}"));
        for (t, e) in &self.records {
            writeln!(
                w,
                "{},{},{},{},{},{},{:.2},{},{},{:.2}",
                crate::drive::ns_to_s_text(*t),
                e.kind.code(),
                e.kind.name(),
                if e.end_ns.is_none() { "started" } else { "ended" },
                crate::drive::ns_to_s_text(e.start_ns),
                e.end_ns.map_or(String::new(), crate::drive::ns_to_s_text),
                e.duration_s(),
                opt(e.peak_mps2, 3),
                opt(e.direction_rad.map(frames::events::direction_deg), 1),
                e.speed_at_start_mps,
            )
            .map_err(io)?;
        }
        w.flush().map_err(io)
    }
}
