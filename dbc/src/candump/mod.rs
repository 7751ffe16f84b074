//! Reading and writing the `candump -L` log format that `canplayer` replays.
//!
//! One frame per line: `(SSSSSSSSSS.uuuuuu) iface ID#DATA`, where
//! - the timestamp has 6 (microseconds, what candump writes) or 9 (nanoseconds) fractional digits; any count
//!   from 1 to 9 is accepted and scaled, the result is integer nanoseconds on the log's clock;
//! - `ID` is 3 hex digits for an 11-bit id or 8 hex digits for a 29-bit id; an 8-digit id with
//!   `CAN_ERR_FLAG` (0x2000_0000) set is an error frame;
//! - `DATA` is pairs of hex digits (a `.` between bytes is allowed, as can-utils allows), or `R` with an
//!   optional length digit for a remote frame, optionally followed by `_X` (a classic DLC 9..=F for an
//!   8-byte frame: "len8_dlc");
//! - `ID##F DATA` is a CAN FD frame with the flags nibble `F` (bit 0 BRS, bit 1 ESI, bit 2 FDF);
//! - an optional trailing ` R` or ` T` gives the direction (candump `-x` style);
//! - blank lines, `#` comments and `DROPCOUNT` lines are skipped.
//!
//! Whitespace between fields may be any run of spaces or tabs. A malformed line is an
//! [`Error::CandumpLine`] with its line number; [`Reader::skip_bad_lines`] counts and skips them instead.
//! Nothing here panics on any input (see the fuzz target).

use std::io::{BufRead, Write};
use std::path::PathBuf;

use crate::error::Error;
use crate::frame::{Frame, FrameKind, MAX_DATA};

/// `CAN_ERR_FLAG` of SocketCAN: marks an error frame in the id word.
pub const CAN_ERR_FLAG: u32 = 0x2000_0000;

/// Direction of a frame as printed by `candump -x` (`R` received, `T` transmitted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Received.
    Rx,
    /// Transmitted by this host.
    Tx,
}

/// One frame of a log: when, on which interface, and the frame itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Record<'a> {
    /// Timestamp in integer nanoseconds on the log's clock.
    pub t_ns: i64,
    /// Interface name (`can0`, `vcan1`, ...), borrowed from the line.
    pub iface: &'a str,
    /// The frame.
    pub frame: Frame,
    /// Direction, when the line carries one.
    pub direction: Option<Direction>,
}

fn hex_val(b: u8) -> Option<u8> {
    match b {
        b'0'..=b'9' => Some(b - b'0'),
        b'a'..=b'f' => Some(b - b'a' + 10),
        b'A'..=b'F' => Some(b - b'A' + 10),
        _ => None,
    }
}

fn parse_hex_u32(s: &str) -> Option<u32> {
    if s.is_empty() || s.len() > 8 {
        return None;
    }
    let mut v: u32 = 0;
    for &b in s.as_bytes() {
        v = (v << 4) | u32::from(hex_val(b)?);
    }
    Some(v)
}

/// `(SSSS.ffffff)` to nanoseconds.
fn parse_timestamp(tok: &str) -> Result<i64, &'static str> {
    let inner = tok
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or("timestamp must be in parentheses")?;
    let (sec, frac) = inner.split_once('.').ok_or("timestamp has no fractional part")?;
    if sec.is_empty() || sec.len() > 12 || !sec.bytes().all(|b| b.is_ascii_digit()) {
        return Err("timestamp seconds are not 1 to 12 digits");
    }
    if frac.is_empty() || frac.len() > 9 || !frac.bytes().all(|b| b.is_ascii_digit()) {
        return Err("timestamp fraction is not 1 to 9 digits");
    }
    let mut s: i64 = 0;
    for b in sec.bytes() {
        s = s * 10 + i64::from(b - b'0');
    }
    let mut f: i64 = 0;
    for b in frac.bytes() {
        f = f * 10 + i64::from(b - b'0');
    }
    for _ in frac.len()..9 {
        f *= 10;
    }
    // i64 nanoseconds reach about 9.2e9 s (year 2262): a later timestamp is an error, not a wrap.
    s.checked_mul(1_000_000_000).and_then(|ns| ns.checked_add(f)).ok_or("timestamp beyond the year 2262")
}

/// Hex byte pairs, optionally separated by `.`, into `out`; returns the count.
fn parse_data(s: &str, out: &mut [u8; MAX_DATA]) -> Result<usize, &'static str> {
    let b = s.as_bytes();
    let mut i = 0;
    let mut n = 0;
    while i < b.len() {
        if b[i] == b'.' {
            i += 1;
            continue;
        }
        if i + 1 >= b.len() {
            return Err("odd number of hex digits in data");
        }
        let hi = hex_val(b[i]).ok_or("bad hex digit in data")?;
        let lo = hex_val(b[i + 1]).ok_or("bad hex digit in data")?;
        if n >= MAX_DATA {
            return Err("more than 64 data bytes");
        }
        out[n] = (hi << 4) | lo;
        n += 1;
        i += 2;
    }
    Ok(n)
}

/// Splits off a `_X` len8_dlc suffix.
fn split_len8(s: &str) -> Result<(&str, Option<u8>), &'static str> {
    match s.split_once('_') {
        None => Ok((s, None)),
        Some((body, dlc)) => {
            let d = match dlc.as_bytes() {
                [c] => hex_val(*c).ok_or("bad len8_dlc digit")?,
                _ => return Err("len8_dlc suffix must be one hex digit"),
            };
            if !(9..=15).contains(&d) {
                return Err("len8_dlc must be 9 to F");
            }
            Ok((body, Some(d)))
        }
    }
}

/// Parses `ID#DATA`, `ID#R...`, `ID##FDATA` into a frame.
pub fn parse_frame(tok: &str) -> Result<Frame, &'static str> {
    let (id_s, rest) = tok.split_once('#').ok_or("frame has no '#'")?;
    let id_raw = parse_hex_u32(id_s).ok_or("frame id is not hex")?;
    let (id, extended, is_err) = match id_s.len() {
        3 => {
            if id_raw > 0x7FF {
                return Err("11-bit id above 0x7FF");
            }
            (id_raw, false, false)
        }
        8 => {
            if id_raw & CAN_ERR_FLAG != 0 {
                (id_raw & 0x1FFF_FFFF & !CAN_ERR_FLAG, true, true)
            } else if id_raw > 0x1FFF_FFFF {
                return Err("29-bit id above 0x1FFFFFFF");
            } else {
                (id_raw, true, false)
            }
        }
        _ => return Err("frame id must have 3 or 8 hex digits"),
    };
    let mut buf = [0u8; MAX_DATA];
    if let Some(fd) = rest.strip_prefix('#') {
        if fd.starts_with('#') {
            return Err("CAN XL frames are not supported");
        }
        let mut chars = fd.chars();
        let flags = chars.next().and_then(|c| c.to_digit(16)).ok_or("CAN FD frame has no flags nibble")?;
        let n = parse_data(chars.as_str(), &mut buf)?;
        if !crate::frame::FD_LENGTHS.contains(&n) {
            return Err("CAN FD length is not one of 0-8, 12, 16, 20, 24, 32, 48, 64");
        }
        let kind = FrameKind::Fd { brs: flags & 1 != 0, esi: flags & 2 != 0 };
        return Frame::from_parts(id, extended, kind, &buf[..n], None).ok_or("invalid CAN FD frame");
    }
    if let Some(r) = rest.strip_prefix(['R', 'r']) {
        let (len_s, len8) = split_len8(r)?;
        let len = match len_s.as_bytes() {
            [] => 0,
            [c] => hex_val(*c).filter(|&d| d <= 8).ok_or("remote frame length must be 0 to 8")?,
            _ => return Err("remote frame length must be one digit"),
        };
        if len8.is_some() && len != 8 {
            return Err("len8_dlc needs a length of 8");
        }
        let mut f = Frame::remote(id, extended, len).ok_or("invalid remote frame")?;
        f.len8_dlc = len8;
        return Ok(f);
    }
    let (data_s, len8) = split_len8(rest)?;
    let n = parse_data(data_s, &mut buf)?;
    if is_err {
        if n > 8 {
            return Err("error frame longer than 8 bytes");
        }
        return Frame::from_parts(id, true, FrameKind::Error, &buf[..n], None).ok_or("invalid error frame");
    }
    if n > 8 {
        return Err("classic CAN frame longer than 8 bytes (CAN FD needs '##')");
    }
    if len8.is_some() && n != 8 {
        return Err("len8_dlc needs 8 data bytes");
    }
    Frame::from_parts(id, extended, FrameKind::Classic, &buf[..n], len8).ok_or("invalid frame")
}

/// Hex digit values by byte (`0xFF`: not a hex digit), for the fast path's per-digit lookup.
const HEX: [u8; 256] = {
    let mut t = [0xFFu8; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = match i as u8 {
            c @ b'0'..=b'9' => c - b'0',
            c @ b'a'..=b'f' => c - b'a' + 10,
            c @ b'A'..=b'F' => c - b'A' + 10,
            _ => 0xFF,
        };
        i += 1;
    }
    t
};

/// [`hex_val`] by table lookup.
#[inline]
fn hex_lut(c: u8) -> Option<u8> {
    let v = HEX[usize::from(c)];
    (v != 0xFF).then_some(v)
}

/// Powers of ten that scale a fraction of 1..=9 digits to nanoseconds (`POW10[9 - digits]`).
const POW10: [i64; 9] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000, 100_000_000];

/// Reads a run of at most `max` decimal digits of `b` from `i`; returns (value, end). `None` when the run
/// is longer than `max` (the caller then declines the line).
#[inline]
fn digits(b: &[u8], mut i: usize, max: usize) -> Option<(i64, usize)> {
    let start = i;
    let mut v: i64 = 0;
    while let Some(&c) = b.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        if i - start == max {
            return None;
        }
        v = v * 10 + i64::from(d);
        i += 1;
    }
    Some((v, i))
}

/// The line as candump writes it, `(SECONDS.FRACTION) IFACE ID#DATA` with single spaces and a classic data
/// frame with plain hex data, parsed in one forward pass over the bytes; `None` for anything else (any other
/// form, and every malformed line), which [`parse_line`]'s general parser then handles. For a line it
/// accepts, the result is the general parser's, field for field: the fields it takes are exactly the
/// tokens the general parser would split, checked by the same rules (the tests compare the two).
fn parse_line_canonical(line: &str) -> Option<Record<'_>> {
    let b = line.as_bytes();
    if b.first() != Some(&b'(') {
        return None;
    }
    // (SECONDS.FRACTION): 1 to 12 and 1 to 9 digits
    let (sec, sec_end) = digits(b, 1, 12)?;
    if sec_end == 1 || b.get(sec_end) != Some(&b'.') {
        return None;
    }
    let (frac, frac_end) = digits(b, sec_end + 1, 9)?;
    let frac_len = frac_end - sec_end - 1;
    if frac_len == 0 || b.get(frac_end..frac_end + 2) != Some(b") ") {
        return None;
    }
    let t_ns = sec.checked_mul(1_000_000_000)?.checked_add(frac * POW10[9 - frac_len])?;
    // IFACE: printable ASCII other than '#' up to one space
    let if_start = frac_end + 2;
    let mut i = if_start;
    loop {
        match *b.get(i)? {
            b' ' => break,
            c if c.is_ascii_graphic() && c != b'#' => i += 1,
            _ => return None,
        }
    }
    let if_end = i;
    if if_end == if_start {
        return None;
    }
    // ID#DATA up to the end of the line: 3 or 8 hex digits, '#', an even count of at most 16 hex digits
    let tok = &b[if_end + 1..];
    let id_len = match tok {
        [_, _, _, b'#', ..] => 3,
        [_, _, _, _, _, _, _, _, b'#', ..] => 8,
        _ => return None,
    };
    let mut id: u32 = 0;
    for &c in &tok[..id_len] {
        id = (id << 4) | u32::from(hex_lut(c)?);
    }
    let extended = match id_len {
        3 if id <= 0x7FF => false,
        8 if id & CAN_ERR_FLAG == 0 && id <= 0x1FFF_FFFF => true,
        _ => return None,
    };
    let data_s = &tok[id_len + 1..];
    if data_s.len() % 2 != 0 || data_s.len() > 16 {
        return None;
    }
    let mut data = [0u8; 8];
    for (k, pair) in data_s.chunks_exact(2).enumerate() {
        data[k] = (hex_lut(pair[0])? << 4) | hex_lut(pair[1])?;
    }
    let frame = Frame::from_parts(id, extended, FrameKind::Classic, &data[..data_s.len() / 2], None)?;
    // `if_start..if_end` is ASCII, so it lies on char boundaries of `line`.
    Some(Record { t_ns, iface: line.get(if_start..if_end)?, frame, direction: None })
}

/// Parses one log line. `Ok(None)` for blank, comment (`#`, `;`) and `DROPCOUNT` lines.
///
/// Lines in candump's own layout take a single-pass fast path (about 5 times fewer instructions, see
/// `parse_line_canonical`); every other line goes through the general tokenizer below.
pub fn parse_line(line: &str) -> Result<Option<Record<'_>>, &'static str> {
    if let Some(r) = parse_line_canonical(line) {
        return Ok(Some(r));
    }
    parse_line_general(line)
}

/// The general parser: any whitespace between fields, every frame form, the error messages.
fn parse_line_general(line: &str) -> Result<Option<Record<'_>>, &'static str> {
    let line = line.trim_matches(|c: char| c.is_ascii_whitespace());
    if line.is_empty() || line.starts_with('#') || line.starts_with(';') || line.starts_with("DROPCOUNT") {
        return Ok(None);
    }
    let mut toks = line.split([' ', '\t']).filter(|t| !t.is_empty());
    let ts = toks.next().ok_or("empty line")?;
    let t_ns = parse_timestamp(ts)?;
    let iface = toks.next().ok_or("no interface name")?;
    if iface.contains('#') {
        return Err("no interface name before the frame");
    }
    let frame = parse_frame(toks.next().ok_or("no frame")?)?;
    let direction = match toks.next() {
        None => None,
        Some("R") => Some(Direction::Rx),
        Some("T") => Some(Direction::Tx),
        Some(_) => return Err("unexpected text after the frame"),
    };
    if toks.next().is_some() {
        return Err("unexpected text after the direction");
    }
    Ok(Some(Record { t_ns, iface, frame, direction }))
}

/// A tolerant streaming reader over any `BufRead`, reusing one line buffer (no allocation per line once the
/// buffer has grown to the longest line).
#[derive(Debug)]
pub struct Reader<R> {
    inner: R,
    name: PathBuf,
    buf: Vec<u8>,
    line_no: u64,
    skip_bad: bool,
    bad: u64,
    done: bool,
}

impl<R: BufRead> Reader<R> {
    /// A reader of `inner`; `name` is used in error messages (a path, or `-` for stdin).
    pub fn new(inner: R, name: impl Into<PathBuf>) -> Self {
        Self { inner, name: name.into(), buf: Vec::with_capacity(256), line_no: 0, skip_bad: false, bad: 0, done: false }
    }

    /// With `yes`, malformed lines are skipped and counted ([`Reader::bad_lines`]) instead of returned as
    /// errors. Lines that are not UTF-8 count as malformed too.
    pub fn skip_bad_lines(mut self, yes: bool) -> Self {
        self.skip_bad = yes;
        self
    }

    /// Malformed lines skipped so far.
    pub fn bad_lines(&self) -> u64 {
        self.bad
    }

    /// The 1-based number of the line last read.
    pub fn line_number(&self) -> u64 {
        self.line_no
    }

    /// The next frame, `None` at the end of input. After an I/O error the reader stops.
    pub fn next_record(&mut self) -> Option<Result<Record<'_>, Error>> {
        let found = loop {
            if self.done {
                return None;
            }
            self.buf.clear();
            match self.inner.read_until(b'\n', &mut self.buf) {
                Ok(0) => {
                    self.done = true;
                    return None;
                }
                Ok(_) => {}
                Err(e) => {
                    self.done = true;
                    return Some(Err(Error::Io { file: self.name.clone(), source: e }));
                }
            }
            self.line_no += 1;
            // Parse once; keep the record's parts and where its interface name lies in the buffer, so the
            // borrow of the buffer can be handed out after the loop.
            // Without its '\n', a line in candump's own layout takes `parse_line`'s fast path.
            let line = self.buf.strip_suffix(b"\n").unwrap_or(&self.buf);
            let outcome = match std::str::from_utf8(line) {
                Err(_) => Err("line is not valid UTF-8"),
                Ok(s) => parse_line(s).map(|r| {
                    r.map(|r| (r.t_ns, r.frame, r.direction, r.iface.as_ptr() as usize - s.as_ptr() as usize, r.iface.len()))
                }),
            };
            match outcome {
                Ok(None) => continue,
                Ok(Some(parts)) => break parts,
                Err(_) if self.skip_bad => self.bad += 1,
                Err(reason) => return Some(Err(self.err(reason))),
            }
        };
        let (t_ns, frame, direction, at, len) = found;
        // The interface name is ASCII-delimited text that was valid UTF-8 a moment ago.
        match std::str::from_utf8(&self.buf[at..at + len]) {
            Ok(iface) => Some(Ok(Record { t_ns, iface, frame, direction })),
            Err(_) => Some(Err(self.err("line is not valid UTF-8"))),
        }
    }

    fn err(&self, reason: &'static str) -> Error {
        Error::CandumpLine { file: self.name.clone(), line: self.line_no, reason }
    }
}

fn write_hex<W: Write>(w: &mut W, data: &[u8]) -> std::io::Result<()> {
    const HEX: &[u8; 16] = b"0123456789ABCDEF";
    let mut buf = [0u8; 2 * MAX_DATA];
    for (i, &b) in data.iter().enumerate() {
        buf[2 * i] = HEX[usize::from(b >> 4)];
        buf[2 * i + 1] = HEX[usize::from(b & 0x0F)];
    }
    w.write_all(&buf[..2 * data.len()])
}

/// Writes the frame part (`ID#DATA` and its variants) as can-utils prints it.
pub fn write_frame<W: Write>(w: &mut W, frame: &Frame) -> std::io::Result<()> {
    match frame.kind {
        FrameKind::Error => write!(w, "{:08X}#", frame.id | CAN_ERR_FLAG)?,
        _ if frame.extended => write!(w, "{:08X}#", frame.id)?,
        _ => write!(w, "{:03X}#", frame.id)?,
    }
    match frame.kind {
        FrameKind::Remote => {
            w.write_all(b"R")?;
            if frame.len > 0 {
                write!(w, "{:X}", frame.len)?;
            }
        }
        FrameKind::Fd { brs, esi } => {
            // FDF (bit 2) is what current can-utils prints for every FD frame.
            let flags = u8::from(brs) | (u8::from(esi) << 1) | 4;
            write!(w, "#{flags:X}")?;
            write_hex(w, frame.data())?;
        }
        FrameKind::Classic | FrameKind::Error => write_hex(w, frame.data())?,
    }
    if let Some(d) = frame.len8_dlc {
        write!(w, "_{d:X}")?;
    }
    Ok(())
}

/// Writes one `candump -L` line with microsecond timestamps (what candump writes and canplayer reads).
/// Nanoseconds below the microsecond are truncated, as the kernel's timeval is.
pub fn write_record<W: Write>(w: &mut W, t_ns: i64, iface: &str, frame: &Frame) -> std::io::Result<()> {
    let t = t_ns.max(0);
    write!(w, "({:010}.{:06}) {} ", t / 1_000_000_000, (t % 1_000_000_000) / 1000, iface)?;
    write_frame(w, frame)?;
    w.write_all(b"\n")
}

/// Like [`write_record`] with nanosecond timestamps (9 fractional digits).
pub fn write_record_ns<W: Write>(w: &mut W, t_ns: i64, iface: &str, frame: &Frame) -> std::io::Result<()> {
    let t = t_ns.max(0);
    write!(w, "({:010}.{:09}) {} ", t / 1_000_000_000, t % 1_000_000_000, iface)?;
    write_frame(w, frame)?;
    w.write_all(b"\n")
}

#[cfg(test)]
mod tests;
