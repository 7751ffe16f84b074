//! A recorded drive's frames in memory: every frame with its receive time and the index of the bus it was
//! seen on, in time order. Read from and written to a `candump -L` log (microsecond stamps, as candump
//! writes them); the bus index maps to the log's interface names.

use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::{CosimError, Result};

/// One frame of a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimedFrame {
    /// Receive time, ns on the drive clock.
    pub t_ns: i64,
    /// Index into [`FrameLog::ifaces`].
    pub bus: usize,
    /// The frame.
    pub frame: dbc::Frame,
}

/// A log: interface names (index = bus) and the frames, sorted by time (stable: the order of frames with
/// one time stamp is kept).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FrameLog {
    pub ifaces: Vec<String>,
    pub frames: Vec<TimedFrame>,
}

impl FrameLog {
    /// Reads the frames of the interfaces `ifaces` from a candump `-L` log; frames of other interfaces are
    /// left out (they are not on a bus of the drive). A malformed line is an error naming its line.
    pub fn read(path: &Path, ifaces: &[String]) -> Result<Self> {
        // One read of the whole file and a line parser over it: about twice as fast as a line reader,
        // and the log is needed in memory anyway.
        let text = std::fs::read_to_string(path).map_err(|e| CosimError::io(path, e))?;
        let mut frames = Vec::with_capacity(text.len() / 36 + 16);
        // The interface of the previous line, tried first: logs come in runs of one interface.
        let mut last: Option<(&str, usize)> = None;
        for (k, line) in text.lines().enumerate() {
            let rec = dbc::candump::parse_line(line)
                .map_err(|reason| CosimError::Invalid(format!("{}:{}: {reason}", path.display(), k + 1)))?;
            let Some(rec) = rec else { continue };
            let bus = match last {
                Some((name, b)) if name == rec.iface => Some(b),
                _ => ifaces.iter().position(|i| i == rec.iface),
            };
            if let Some(bus) = bus {
                last = Some((rec.iface, bus));
                frames.push(TimedFrame { t_ns: rec.t_ns, bus, frame: rec.frame });
            }
        }
        let mut log = Self { ifaces: ifaces.to_vec(), frames };
        if !log.frames.windows(2).all(|w| (w[0].t_ns, w[0].bus) <= (w[1].t_ns, w[1].bus)) {
            log.sort();
        }
        Ok(log)
    }

    /// Writes the log as candump `-L` (times truncated to the microsecond).
    pub fn write(&self, path: &Path) -> Result<()> {
        let f = std::fs::File::create(path).map_err(|e| CosimError::io(path, e))?;
        let mut w = BufWriter::new(f);
        for tf in &self.frames {
            let iface = self.ifaces.get(tf.bus).map_or("can0", String::as_str);
            dbc::candump::write_record(&mut w, tf.t_ns, iface, &tf.frame).map_err(|e| CosimError::io(path, e))?;
        }
        w.flush().map_err(|e| CosimError::io(path, e))
    }

    /// Sorts by time then bus, keeping the order of frames of one bus with one time.
    pub fn sort(&mut self) {
        self.frames.sort_by_key(|f| (f.t_ns, f.bus));
    }

    /// Duration from the first to the last frame, s.
    pub fn duration_s(&self) -> f64 {
        match (self.frames.first(), self.frames.last()) {
            (Some(a), Some(b)) => ecu::time::ns_to_s(b.t_ns - a.t_ns),
            _ => 0.0,
        }
    }
}
