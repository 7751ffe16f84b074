//! The runtime database: messages and signals with everything the codec needs resolved once
//! (bit layouts, multiplexer conditions, value tables, attributes), indexed by id and name.
//!
//! Built from the `can-dbc` AST by [`crate::build`]; decoding and encoding live in [`crate::codec`].

use std::collections::HashMap;

pub use can_dbc::ByteOrder;

use crate::frame::Frame;
use crate::layout::Layout;

/// How a signal's raw bits are interpreted (`SIG_VALTYPE_`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// An integer of the signal's length (signed: two's complement at that length).
    Integer,
    /// IEEE 754 single precision (the signal is 32 bits long).
    Float32,
    /// IEEE 754 double precision (the signal is 64 bits long).
    Float64,
}

/// The condition under which a multiplexed signal is present in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MuxCondition {
    /// Index (in the message's signal list) of the multiplexer switch signal.
    pub multiplexer: usize,
    /// Inclusive ranges of multiplexer values (as cantools: the scaled value truncated to an integer)
    /// for which the signal is present. `mN` gives `N..=N`; `SG_MUL_VAL_` gives its ranges.
    pub ranges: Vec<(u64, u64)>,
}

impl MuxCondition {
    /// Whether the multiplexer value `v` selects this signal.
    #[inline]
    pub fn matches(&self, v: i64) -> bool {
        v >= 0 && self.ranges.iter().any(|&(lo, hi)| (v as u64) >= lo && (v as u64) <= hi)
    }
}

/// One signal of a message.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// Name as in the DBC.
    pub name: String,
    /// DBC start bit (Intel: LSB; Motorola: MSB in sawtooth numbering).
    pub start_bit: u16,
    /// Length in bits, 1..=64.
    pub length: u8,
    /// Intel (little endian) or Motorola (big endian).
    pub byte_order: ByteOrder,
    /// Whether the integer raw value is two's complement signed.
    pub signed: bool,
    /// Integer or IEEE float.
    pub kind: ValueKind,
    /// physical = raw * factor + offset.
    pub factor: f64,
    /// physical = raw * factor + offset.
    pub offset: f64,
    /// Physical minimum; `None` when the DBC says `[0|0]` (as cantools: no limit).
    pub min: Option<f64>,
    /// Physical maximum; `None` when the DBC says `[0|0]`.
    pub max: Option<f64>,
    /// Unit string (may be empty).
    pub unit: String,
    /// Value table (raw value -> label), sorted by raw value.
    pub choices: Vec<(i64, String)>,
    /// `GenSigStartValue`: the raw value to send when the caller gives none.
    pub start_value_raw: Option<f64>,
    /// Receiving nodes.
    pub receivers: Vec<String>,
    /// `CM_ SG_` comment.
    pub comment: Option<String>,
    /// Whether this signal is a multiplexer switch (`M` or `mNM`).
    pub is_multiplexer: bool,
    /// When present only for some multiplexer values.
    pub mux: Option<MuxCondition>,
    pub(crate) layout: Layout,
}

impl Signal {
    /// The label of raw value `raw`, if the value table has one.
    pub fn choice(&self, raw: i64) -> Option<&str> {
        self.choices.binary_search_by_key(&raw, |(k, _)| *k).ok().map(|i| self.choices[i].1.as_str())
    }

    /// The raw value of a label.
    pub fn choice_raw(&self, label: &str) -> Option<i64> {
        self.choices.iter().find(|(_, l)| l == label).map(|(k, _)| *k)
    }

    /// The precomputed bit layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
}

/// One message (frame definition).
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// 11- or 29-bit id (without the DBC's bit 31 flag).
    pub id: u32,
    /// Whether `id` is a 29-bit id (bit 31 set in the DBC).
    pub extended: bool,
    /// Name as in the DBC.
    pub name: String,
    /// Payload length in bytes from the DBC (up to 64 for CAN FD).
    pub size: usize,
    /// Transmitting node, if any.
    pub transmitter: Option<String>,
    /// `GenMsgCycleTime` in milliseconds (`None` when absent or 0).
    pub cycle_time_ms: Option<u64>,
    /// `VFrameFormat` label (e.g. `StandardCAN`, `ExtendedCAN_FD`, `J1939PG`), when defined.
    pub frame_format: Option<String>,
    /// Whether the frame is CAN FD (`VFrameFormat` ends in `CAN_FD`).
    pub is_fd: bool,
    /// Whether frames match this message by J1939 PGN rather than by full id.
    pub j1939: bool,
    /// `CM_ BO_` comment.
    pub comment: Option<String>,
    /// Signals in DBC order.
    pub signals: Vec<Signal>,
    /// Signal indices ordered so every multiplexer comes before the signals it selects.
    pub(crate) decode_order: Vec<usize>,
    /// For each multiplexer signal: the values cantools accepts (children's ids and value-table keys);
    /// a frame with any other value is a decode error, as in cantools.
    pub(crate) mux_valid: Vec<SwitchValues>,
}

impl Message {
    /// Index of the signal called `name`.
    pub fn signal_index(&self, name: &str) -> Option<usize> {
        self.signals.iter().position(|s| s.name == name)
    }

    /// For a multiplexer switch signal: the non-negative values it accepts, its children's ids and its
    /// value-table keys (a decode with any other value fails, as in cantools; a signed switch also accepts
    /// its negative value-table keys, see [`Message::multiplexer_accepts`]); `None` when it has no
    /// children and no non-negative value-table key.
    pub fn multiplexer_values(&self, switch: usize) -> Option<&[(u64, u64)]> {
        self.mux_valid.iter().find(|v| v.switch == switch && !v.ranges.is_empty()).map(|v| v.ranges.as_slice())
    }

    /// Whether switch signal `switch` accepts the value `v` (its physical value truncated to an integer,
    /// as cantools computes it): one of its children's ids or value-table keys, or any value when it has
    /// neither. A value named only in the value table selects no multiplexed signal, and the frame still
    /// decodes (the switch and the plain signals), as in cantools.
    pub fn multiplexer_accepts(&self, switch: usize, v: i64) -> bool {
        self.mux_valid.iter().find(|s| s.switch == switch).is_none_or(|s| s.accepts(v))
    }

    /// Whether any signal is multiplexed.
    pub fn is_multiplexed(&self) -> bool {
        self.signals.iter().any(|s| s.mux.is_some())
    }
}

/// The values one multiplexer switch accepts.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SwitchValues {
    /// Index of the switch signal.
    pub(crate) switch: usize,
    /// Non-negative accepted values as inclusive ranges (children's ids, value-table keys).
    pub(crate) ranges: Vec<(u64, u64)>,
    /// Negative value-table keys (a signed switch's named values; no child can be multiplexed on them).
    pub(crate) negative: Vec<i64>,
}

impl SwitchValues {
    #[inline]
    pub(crate) fn accepts(&self, v: i64) -> bool {
        if v < 0 {
            return self.negative.contains(&v);
        }
        self.ranges.iter().any(|&(lo, hi)| (v as u64) >= lo && (v as u64) <= hi)
    }
}

/// J1939 parameter group number of a 29-bit id: PDU1 (PF < 240) drops the destination address byte.
pub fn j1939_pgn(id: u32) -> u32 {
    let pf = (id >> 16) & 0xFF;
    let pgn = (id >> 8) & 0x3FFFF;
    if pf < 240 { pgn & 0x3FF00 } else { pgn }
}

/// A loaded DBC (or several merged): the messages with lookups by id and by name.
#[derive(Debug, Clone, Default)]
pub struct Database {
    /// All messages, in load order.
    pub messages: Vec<Message>,
    /// Whether the DBC declares J1939 (`BA_ "ProtocolType" "J1939"`).
    pub j1939: bool,
    pub(crate) by_key: HashMap<u32, usize, IdHash>,
    /// Direct table for 11-bit ids: `std_table[id]` = message index + 1 (0 = none).
    pub(crate) std_table: Vec<u32>,
    pub(crate) by_pgn: HashMap<u32, usize, IdHash>,
    pub(crate) by_name: HashMap<String, usize>,
}

/// A multiplicative hash for CAN ids (SipHash is needlessly slow for u32 keys from our own DBCs).
#[derive(Debug, Clone, Copy, Default)]
pub struct IdHash;

/// The hasher of [`IdHash`].
#[derive(Debug, Clone, Copy, Default)]
pub struct IdHasher(u64);

impl std::hash::BuildHasher for IdHash {
    type Hasher = IdHasher;
    fn build_hasher(&self) -> IdHasher {
        IdHasher(0)
    }
}

impl std::hash::Hasher for IdHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.0 = (u64::from(i) ^ self.0).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(29);
    }
}

#[inline]
fn key(id: u32, extended: bool) -> u32 {
    id | (u32::from(extended) << 31)
}

impl Database {
    /// Builds the lookup tables; `messages` later in the list override earlier ones with the same id.
    pub(crate) fn from_messages(messages: Vec<Message>, j1939: bool) -> Self {
        let mut db = Self { messages, j1939, ..Self::default() };
        db.reindex();
        db
    }

    fn reindex(&mut self) {
        self.by_key.clear();
        self.by_pgn.clear();
        self.by_name.clear();
        self.std_table = vec![0; 0x800];
        for (i, m) in self.messages.iter().enumerate() {
            self.by_key.insert(key(m.id, m.extended), i);
            if !m.extended && m.id < 0x800 {
                self.std_table[m.id as usize] = i as u32 + 1;
            }
            if m.j1939 && m.extended {
                self.by_pgn.insert(j1939_pgn(m.id), i);
            }
            self.by_name.insert(m.name.clone(), i);
        }
    }

    /// Adds the messages of `other` (e.g. a second `--dbc`); on an id clash the later file wins.
    pub fn merge(&mut self, other: Database) {
        self.j1939 |= other.j1939;
        self.messages.extend(other.messages);
        self.reindex();
    }

    /// Index of the message a frame belongs to: exact id first, then J1939 PGN for J1939 messages.
    #[inline]
    pub fn lookup(&self, id: u32, extended: bool) -> Option<usize> {
        if !extended {
            return match self.std_table.get(id as usize) {
                Some(&i) if i > 0 => Some(i as usize - 1),
                _ => None,
            };
        }
        if let Some(&i) = self.by_key.get(&key(id, extended)) {
            return Some(i);
        }
        if extended && !self.by_pgn.is_empty() {
            return self.by_pgn.get(&j1939_pgn(id)).copied();
        }
        None
    }

    /// The message a frame belongs to.
    #[inline]
    pub fn message_for(&self, frame: &Frame) -> Option<&Message> {
        self.lookup(frame.id, frame.extended).map(|i| &self.messages[i])
    }

    /// Message by name.
    pub fn message_by_name(&self, name: &str) -> Option<&Message> {
        self.by_name.get(name).map(|&i| &self.messages[i])
    }

    /// Index of a message by name.
    pub fn message_index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// The largest number of signals of any message (size a [`crate::codec::DecodeBuf`] with it).
    pub fn max_signals(&self) -> usize {
        self.messages.iter().map(|m| m.signals.len()).max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pgn_pdu1_drops_destination_pdu2_keeps_group_extension() {
        // EEC1 0x0CF00400: PF 0xF0 (PDU2) -> PGN 0xF004.
        assert_eq!(j1939_pgn(0x0CF0_0400), 0xF004);
        // TSC1 0x0C000003 to DA 0x00 from SA 0x03: PF 0x00 (PDU1) -> PGN 0x0000.
        assert_eq!(j1939_pgn(0x0C00_2A03), 0x0000);
        // Data page bit kept.
        assert_eq!(j1939_pgn(0x19FE_F100), 0x1FEF1);
    }
}
