//! From the `can-dbc` AST to the runtime [`Database`]: layouts, multiplexing, value tables, attributes.
//!
//! Rules follow cantools 45 (`cantools/database/can/formats/dbc/dbc_loader.py`) so both decode the same:
//! - a message named `VECTOR__INDEPENDENT_SIG_MSG` is dropped;
//! - multiplexing: with exactly one switch (`M`/`mNM`) in a message, every `mN` signal hangs on it with
//!   id `N` (plus any `SG_MUL_VAL_` ranges); with several switches (extended multiplexing) a signal's
//!   switch and ids come from `SG_MUL_VAL_` only, and an `mN` signal without one is decoded always.
//!   A multiplexer value outside the ids its children and its value table name is a decode error; a
//!   value only its value table names (negative keys of a signed switch included) selects no child and
//!   decodes the switch and the plain signals;
//! - min/max `[0|0]` means no limits; `GenMsgCycleTime` 0 means none; `VFrameFormat` as an `INT`
//!   attribute maps through cantools' fixed list; `GenSigStartValue` is a raw value (explicit `BA_`, else
//!   the `BA_DEF_DEF_` default);
//! - references to unknown messages or signals in `VAL_`, `BA_`, `CM_`, `SG_MUL_VAL_`, `SIG_VALTYPE_`
//!   are ignored.
//!
//! Rejected (with file, message and signal): lengths 0 or above 64, signals that do not fit the message's
//! size, float signals that are not 32 or 64 bits, messages over 64 bytes.

use std::collections::HashMap;
use std::path::Path;

use can_dbc::{
    AttributeDefinition, AttributeValue, AttributeValueType, Comment, Dbc, MultiplexIndicator, NumericValue,
    SignalExtendedValueType, ValueDescription, ValueType,
};

use crate::error::Error;
use crate::layout::{Layout, LayoutError};
use crate::model::{Database, Message, MuxCondition, Signal, SwitchValues, ValueKind};

/// cantools' `VFrameFormat` labels for DBCs that define it as an `INT`.
const VFRAMEFORMAT_INT: [&str; 16] = [
    "StandardCAN", "ExtendedCAN", "reserved", "J1939PG", "reserved", "reserved", "reserved", "reserved",
    "reserved", "reserved", "reserved", "reserved", "reserved", "reserved", "StandardCAN_FD", "ExtendedCAN_FD",
];

fn num(v: &NumericValue) -> f64 {
    match *v {
        NumericValue::Uint(u) => u as f64,
        NumericValue::Int(i) => i as f64,
        NumericValue::Double(d) => d,
    }
}

fn attr_num(v: &AttributeValue) -> Option<f64> {
    match v {
        AttributeValue::Uint(u) => Some(*u as f64),
        AttributeValue::Int(i) => Some(*i as f64),
        AttributeValue::Double(d) => Some(*d),
        AttributeValue::String(s) => s.trim().parse().ok(),
    }
}

/// One `SG_MUL_VAL_`: (signal, switch, inclusive value ranges).
type ExtMux<'a> = (&'a str, &'a str, Vec<(u64, u64)>);

/// Lookups over the AST, built once (the big DBCs have thousands of `VAL_` and `BA_` entries).
struct Index<'a> {
    choices: HashMap<(u32, &'a str), &'a [can_dbc::ValDescription]>,
    sig_comments: HashMap<(u32, &'a str), &'a str>,
    msg_comments: HashMap<u32, &'a str>,
    valtypes: HashMap<(u32, &'a str), SignalExtendedValueType>,
    msg_attrs: HashMap<(u32, &'a str), &'a AttributeValue>,
    sig_attrs: HashMap<(u32, &'a str, &'a str), &'a AttributeValue>,
    defaults: HashMap<&'a str, &'a AttributeValue>,
    /// `SG_MUL_VAL_` per message: (signal, switch, ranges).
    ext_mux: HashMap<u32, Vec<ExtMux<'a>>>,
    frame_format_def: Option<&'a AttributeValueType>,
}

impl<'a> Index<'a> {
    fn new(dbc: &'a Dbc) -> Self {
        let mut ix = Index {
            choices: HashMap::new(),
            sig_comments: HashMap::new(),
            msg_comments: HashMap::new(),
            valtypes: HashMap::new(),
            msg_attrs: HashMap::new(),
            sig_attrs: HashMap::new(),
            defaults: HashMap::new(),
            ext_mux: HashMap::new(),
            frame_format_def: None,
        };
        for v in &dbc.value_descriptions {
            if let ValueDescription::Signal { message_id, name, value_descriptions } = v {
                ix.choices.insert((message_id.raw(), name.as_str()), value_descriptions.as_slice());
            }
        }
        for c in &dbc.comments {
            match c {
                Comment::Signal { message_id, name, comment } => {
                    ix.sig_comments.insert((message_id.raw(), name.as_str()), comment.as_str());
                }
                Comment::Message { id, comment } => {
                    ix.msg_comments.insert(id.raw(), comment.as_str());
                }
                _ => {}
            }
        }
        for v in &dbc.signal_extended_value_type_list {
            ix.valtypes.insert((v.message_id.raw(), v.signal_name.as_str()), v.signal_extended_value_type);
        }
        for a in &dbc.attribute_values_message {
            ix.msg_attrs.insert((a.message_id.raw(), a.name.as_str()), &a.value);
        }
        for a in &dbc.attribute_values_signal {
            ix.sig_attrs.insert((a.message_id.raw(), a.signal_name.as_str(), a.name.as_str()), &a.value);
        }
        for d in &dbc.attribute_defaults {
            ix.defaults.insert(d.name.as_str(), &d.value);
        }
        for e in &dbc.extended_multiplex {
            let ranges = e.mappings.iter().map(|m| (m.min_value, m.max_value)).collect();
            ix.ext_mux.entry(e.message_id.raw()).or_default().push((
                e.signal_name.as_str(),
                e.multiplexor_signal_name.as_str(),
                ranges,
            ));
        }
        for d in &dbc.attribute_definitions {
            if let AttributeDefinition::Message(name, t) = d
                && name == "VFrameFormat" {
                    ix.frame_format_def = Some(t);
                }
        }
        ix
    }

    fn frame_format(&self, raw_id: u32) -> Option<String> {
        let def = self.frame_format_def?;
        let label = |v: &AttributeValue| -> Option<String> {
            match (def, v) {
                (_, AttributeValue::String(s)) => Some(s.clone()),
                (AttributeValueType::Enum(list), v) => list.get(attr_num(v)? as usize).cloned(),
                (_, v) => VFRAMEFORMAT_INT.get(attr_num(v)? as usize).map(|s| (*s).to_string()),
            }
        };
        match self.msg_attrs.get(&(raw_id, "VFrameFormat")) {
            Some(v) => label(v),
            None => self.defaults.get("VFrameFormat").and_then(|v| label(v)),
        }
    }
}

/// Line numbers of `BO_` and `SG_` definitions in the (normalized) text, for error messages.
#[derive(Debug, Default)]
pub struct Lines {
    messages: HashMap<u32, usize>,
    signals: HashMap<(u32, String), usize>,
}

impl Lines {
    /// Scans the text once: `BO_ <id>` lines and the ` SG_ <name>` lines under them.
    pub fn scan(text: &str) -> Self {
        let mut l = Lines::default();
        let mut cur = None;
        for (n, line) in text.lines().enumerate() {
            let t = line.trim_start();
            let mut words = t.split_whitespace();
            match words.next() {
                Some("BO_") => {
                    cur = words.next().and_then(|w| w.parse::<u32>().ok());
                    if let Some(id) = cur {
                        l.messages.insert(id, n + 1);
                    }
                }
                Some("SG_") => {
                    if let (Some(id), Some(name)) = (cur, words.next()) {
                        l.signals.insert((id, name.trim_end_matches(':').to_string()), n + 1);
                    }
                }
                _ => {}
            }
        }
        l
    }
}

/// Builds the database from a parsed DBC (errors without line numbers; see [`build_with_lines`]).
pub fn build(dbc: &Dbc, file: &Path) -> Result<Database, Error> {
    build_with_lines(dbc, file, &Lines::default())
}

/// Builds the database from a parsed DBC; `lines` gives the positions errors report.
pub fn build_with_lines(dbc: &Dbc, file: &Path, lines: &Lines) -> Result<Database, Error> {
    let ix = Index::new(dbc);
    let j1939 = dbc
        .attribute_values_database
        .iter()
        .any(|a| a.name == "ProtocolType" && matches!(&a.value, AttributeValue::String(s) if s.eq_ignore_ascii_case("J1939")));
    let mut messages = Vec::with_capacity(dbc.messages.len());
    for m in &dbc.messages {
        if m.name == "VECTOR__INDEPENDENT_SIG_MSG" {
            continue;
        }
        messages.push(build_message(m, &ix, j1939, file, lines)?);
    }
    Ok(Database::from_messages(messages, j1939))
}

fn build_message(m: &can_dbc::Message, ix: &Index<'_>, db_j1939: bool, file: &Path, lines: &Lines) -> Result<Message, Error> {
    let raw_id = m.id.raw();
    let (id, extended) = match m.id {
        can_dbc::MessageId::Standard(i) => (u32::from(i), false),
        can_dbc::MessageId::Extended(i) => (i, true),
    };
    let def_err = |signal: Option<&str>, reason: String| Error::DbcDefinition {
        file: file.to_path_buf(),
        line: signal
            .and_then(|s| lines.signals.get(&(raw_id, s.to_string())))
            .or_else(|| lines.messages.get(&raw_id))
            .copied()
            .unwrap_or(0),
        message: m.name.clone(),
        id,
        signal: signal.map(str::to_string),
        reason,
    };
    if m.size > 64 {
        return Err(def_err(None, format!("size {} bytes is above 64", m.size)));
    }
    if !extended && id > 0x7FF {
        return Err(def_err(None, "standard id above 0x7FF (set bit 31 for a 29-bit id)".into()));
    }
    let frame_format = ix.frame_format(raw_id);
    let is_fd = frame_format.as_deref().is_some_and(|f| f.ends_with("CAN_FD"));
    let j1939 = extended && (db_j1939 || frame_format.as_deref() == Some("J1939PG"));
    let cycle_time_ms = if ix.defaults.contains_key("GenMsgCycleTime")
        || ix.msg_attrs.contains_key(&(raw_id, "GenMsgCycleTime"))
    {
        ix.msg_attrs
            .get(&(raw_id, "GenMsgCycleTime"))
            .or_else(|| ix.defaults.get("GenMsgCycleTime"))
            .and_then(|v| attr_num(v))
            .filter(|&t| t > 0.0)
            .map(|t| t as u64)
    } else {
        None
    };

    let mut signals = Vec::with_capacity(m.signals.len());
    for s in &m.signals {
        let layout = Layout::new(s.start_bit, s.size, s.byte_order).map_err(|e| {
            def_err(
                Some(&s.name),
                match e {
                    LayoutError::BadLength => format!("length {} is not in 1..=64", s.size),
                    LayoutError::OutOfFrame => format!("start bit {} length {} leaves the 64-byte frame", s.start_bit, s.size),
                },
            )
        })?;
        if layout.end_byte as u64 > m.size {
            return Err(def_err(
                Some(&s.name),
                format!("does not fit in the message's {} bytes (needs {})", m.size, layout.end_byte),
            ));
        }
        let kind = match ix.valtypes.get(&(raw_id, s.name.as_str())) {
            Some(SignalExtendedValueType::IEEEfloat32Bit) => ValueKind::Float32,
            Some(SignalExtendedValueType::IEEEdouble64bit) => ValueKind::Float64,
            _ => ValueKind::Integer,
        };
        match (kind, s.size) {
            (ValueKind::Float32, 32) | (ValueKind::Float64, 64) | (ValueKind::Integer, _) => {}
            _ => return Err(def_err(Some(&s.name), format!("float signal of length {} (must be 32 or 64)", s.size))),
        }
        let (min, max) = match (&s.min, &s.max) {
            (NumericValue::Uint(0), NumericValue::Uint(0)) => (None, None),
            (a, b) => (Some(num(a)), Some(num(b))),
        };
        let mut choices: Vec<(i64, String)> = ix
            .choices
            .get(&(raw_id, s.name.as_str()))
            .map(|v| v.iter().map(|d| (d.id, d.description.clone())).collect())
            .unwrap_or_default();
        choices.sort_by_key(|c| c.0);
        choices.dedup_by_key(|c| c.0);
        let start_value_raw = ix
            .sig_attrs
            .get(&(raw_id, s.name.as_str(), "GenSigStartValue"))
            .or_else(|| ix.defaults.get("GenSigStartValue"))
            .and_then(|v| attr_num(v));
        signals.push(Signal {
            name: s.name.clone(),
            start_bit: s.start_bit as u16,
            length: s.size as u8,
            byte_order: s.byte_order,
            signed: s.value_type == ValueType::Signed,
            kind,
            factor: s.factor,
            offset: s.offset,
            min,
            max,
            unit: s.unit.clone(),
            choices,
            start_value_raw,
            receivers: s.receivers.clone(),
            comment: ix.sig_comments.get(&(raw_id, s.name.as_str())).map(|c| (*c).to_string()),
            is_multiplexer: matches!(
                s.multiplexer_indicator,
                MultiplexIndicator::Multiplexor | MultiplexIndicator::MultiplexorAndMultiplexedSignal(_)
            ),
            mux: None,
            layout,
        });
    }
    let (decode_order, mux_valid) = resolve_mux(m, &mut signals, ix.ext_mux.get(&raw_id).map(Vec::as_slice).unwrap_or(&[]));
    Ok(Message {
        id,
        extended,
        name: m.name.clone(),
        size: m.size as usize,
        transmitter: m.transmitter.clone(),
        cycle_time_ms,
        frame_format,
        is_fd,
        j1939,
        comment: ix.msg_comments.get(&raw_id).map(|c| (*c).to_string()),
        signals,
        decode_order,
        mux_valid,
    })
}

type MuxValid = Vec<SwitchValues>;

/// Sets each signal's [`MuxCondition`] (cantools rules, see the module docs) and returns the decode
/// order (switches before the signals they select) and the valid values of each switch.
fn resolve_mux(
    m: &can_dbc::Message,
    signals: &mut [Signal],
    ext: &[ExtMux<'_>],
) -> (Vec<usize>, MuxValid) {
    let n = signals.len();
    let switches: Vec<&str> = m
        .signals
        .iter()
        .filter(|s| {
            matches!(
                s.multiplexer_indicator,
                MultiplexIndicator::Multiplexor | MultiplexIndicator::MultiplexorAndMultiplexedSignal(_)
            )
        })
        .map(|s| s.name.as_str())
        .collect();
    let single = if switches.len() == 1 { Some(switches[0]) } else { None };
    let index_of = |name: &str| m.signals.iter().position(|s| s.name == name);
    // (switch name, signal name) -> ranges, and signal -> its switch by SG_MUL_VAL_ (last wins).
    let mut ext_ranges: HashMap<(&str, &str), Vec<(u64, u64)>> = HashMap::new();
    let mut switch_of: HashMap<&str, &str> = HashMap::new();
    for (sig, sw, r) in ext {
        ext_ranges.entry((*sw, *sig)).or_default().extend(r.iter().copied());
        switch_of.insert(*sig, *sw);
    }
    for (i, s) in m.signals.iter().enumerate() {
        let ind = s.multiplexer_indicator;
        if ind == MultiplexIndicator::Plain {
            continue;
        }
        let name = s.name.as_str();
        let parent = match single {
            None => switch_of.get(name).copied(),
            Some(sw) if sw != name => Some(sw),
            Some(_) => None,
        };
        let Some(parent) = parent else { continue };
        let ids_switch = single.or_else(|| switch_of.get(name).copied());
        let mut ranges = Vec::new();
        if single.is_some()
            && let MultiplexIndicator::MultiplexedSignal(v) = ind {
                ranges.push((v, v));
            }
        if let Some(sw) = ids_switch
            && let Some(r) = ext_ranges.get(&(sw, name)) {
                ranges.extend(r.iter().copied());
            }
        // An unknown switch, or no ids: cantools never decodes the signal (empty ranges).
        let multiplexer = index_of(parent).unwrap_or(usize::MAX);
        if multiplexer == usize::MAX || multiplexer == i {
            ranges.clear();
        }
        signals[i].mux = Some(MuxCondition { multiplexer: multiplexer.min(n.saturating_sub(1)), ranges });
    }
    // Depth of each signal in the multiplexer tree; signals on a cycle are never decoded.
    let mut depth = vec![0usize; n];
    for i in 0..n {
        let mut d = 0;
        let mut cur = i;
        while let Some(c) = &signals[cur].mux {
            d += 1;
            cur = c.multiplexer;
            if d > n {
                break;
            }
        }
        if d > n {
            if let Some(c) = signals[i].mux.as_mut() {
                c.ranges.clear();
            }
            d = n + 1;
        }
        depth[i] = d;
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| depth[i]);
    // Valid switch values: the union of the children's ids and of the switch's value table keys.
    let mut valid: MuxValid = Vec::new();
    for (sw, s) in signals.iter().enumerate() {
        if !s.is_multiplexer {
            continue;
        }
        let mut ranges: Vec<(u64, u64)> = signals
            .iter()
            .enumerate()
            .filter(|(j, c)| *j != sw && c.mux.as_ref().is_some_and(|c| c.multiplexer == sw))
            .flat_map(|(_, c)| c.mux.as_ref().map(|c| c.ranges.clone()).unwrap_or_default())
            .collect();
        ranges.extend(s.choices.iter().filter(|c| c.0 >= 0).map(|c| (c.0 as u64, c.0 as u64)));
        // A signed switch's negative value-table keys are accepted too (they select no child).
        let negative: Vec<i64> = s.choices.iter().map(|c| c.0).filter(|&k| k < 0).collect();
        if !ranges.is_empty() || !negative.is_empty() {
            valid.push(SwitchValues { switch: sw, ranges, negative });
        }
    }
    (order, valid)
}
