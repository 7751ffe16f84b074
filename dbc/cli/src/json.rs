//! The JSON line `dbc decode` prints per frame, written straight into a byte buffer.
//!
//! `{"t":<seconds, 9 decimals>,"iface":"can0","id":<decimal id>,"name":"MSG","signals":{"SIG":value,...}}`
//!
//! Keys are JSON-escaped once per message and signal; numbers are formatted without `fmt` machinery:
//! integral values below 2^53 as integers (itoa), others in the shortest form that reads back to the same
//! f64 (ryu, e.g. `4.5`, `1e-7`). JSON has no NaN or infinity: such values (IEEE float signals can hold
//! them) are written as the strings `"NaN"`, `"Infinity"` and `"-Infinity"` and counted by the caller.

use dbc::Database;

/// The JSON word for a value JSON numbers cannot hold (also used in the CSV output).
pub fn non_finite_word(v: f64) -> Option<&'static str> {
    if v.is_nan() {
        Some("NaN")
    } else if v == f64::INFINITY {
        Some("Infinity")
    } else if v == f64::NEG_INFINITY {
        Some("-Infinity")
    } else {
        None
    }
}

/// Appends a finite value as a JSON number (see the module docs); a non-finite one as its quoted word.
pub fn push_num(out: &mut Vec<u8>, v: f64) {
    const EXACT: f64 = 9_007_199_254_740_992.0; // 2^53
    if let Some(w) = non_finite_word(v) {
        out.push(b'"');
        out.extend_from_slice(w.as_bytes());
        out.push(b'"');
    } else if v.fract() == 0.0 && v.abs() < EXACT && !(v == 0.0 && v.is_sign_negative()) {
        out.extend_from_slice(itoa::Buffer::new().format(v as i64).as_bytes());
    } else {
        out.extend_from_slice(ryu::Buffer::new().format_finite(v).as_bytes());
    }
}

/// Appends `t_ns` as seconds with 9 exact fractional digits.
pub fn push_t(out: &mut Vec<u8>, t_ns: i64) {
    if t_ns < 0 {
        out.push(b'-');
    }
    let a = t_ns.unsigned_abs();
    out.extend_from_slice(itoa::Buffer::new().format(a / 1_000_000_000).as_bytes());
    out.push(b'.');
    let mut frac = a % 1_000_000_000;
    let mut digits = [b'0'; 9];
    for d in digits.iter_mut().rev() {
        *d = b'0' + (frac % 10) as u8;
        frac /= 10;
    }
    out.extend_from_slice(&digits);
}

/// Appends `s` as a JSON string.
pub fn push_str(out: &mut Vec<u8>, s: &str) {
    // Writing into a Vec cannot fail, and a &str always serializes.
    let _ = serde_json::to_writer(&mut *out, s);
}

/// The escaped keys of every message and signal, built once, with the text last written for each.
///
/// CAN signals repeat their values from frame to frame (two thirds of the RAV4 log's values equal the
/// previous value of the same signal), so each signal keeps its last `"SIG":value` text and reuses it when
/// the value's bits are unchanged; each message keeps its last `,"iface":..,"id":..,"name":..,"signals":{`.
/// The buffers grow once to their longest text: no allocation per frame after that.
#[derive(Debug)]
pub struct Keys {
    /// Per message: `,"name":"MSG","signals":{`.
    name: Vec<Vec<u8>>,
    /// Per message: the interface and id of the last head written, and the head from `,"iface":` on.
    head: Vec<(String, u32, Vec<u8>)>,
    /// Per message and signal: the bits of the last value, the length of `"SIG":`, and `"SIG":value`.
    signal: Vec<Vec<(u64, usize, Vec<u8>)>>,
}

impl Keys {
    /// The keys of every message of `db`.
    pub fn new(db: &Database) -> Self {
        let key = |s: &str, pre: &[u8], post: &[u8]| {
            let mut v = pre.to_vec();
            push_str(&mut v, s);
            v.extend_from_slice(post);
            v
        };
        let signal = db
            .messages
            .iter()
            .map(|m| {
                m.signals
                    .iter()
                    .map(|s| {
                        let k = key(&s.name, b"", b":");
                        let mut text = k.clone();
                        // Start with the text of 0.0 so the cached bits (0) always match the text.
                        push_num(&mut text, 0.0);
                        (0.0f64.to_bits(), k.len(), text)
                    })
                    .collect()
            })
            .collect();
        Self {
            name: db.messages.iter().map(|m| key(&m.name, b",\"name\":", b",\"signals\":{")).collect(),
            head: db.messages.iter().map(|_| (String::new(), 0, Vec::new())).collect(),
            signal,
        }
    }

    /// Appends everything up to the first signal: `{"t":..,"iface":..,"id":..,"name":..,"signals":{`.
    pub fn push_head(&mut self, out: &mut Vec<u8>, t_ns: i64, iface: &str, id: u32, message: usize) {
        out.extend_from_slice(b"{\"t\":");
        push_t(out, t_ns);
        let (last_iface, last_id, head) = &mut self.head[message];
        if head.is_empty() || *last_id != id || last_iface != iface {
            last_iface.clear();
            last_iface.push_str(iface);
            *last_id = id;
            head.clear();
            head.extend_from_slice(b",\"iface\":");
            push_str(head, iface);
            head.extend_from_slice(b",\"id\":");
            head.extend_from_slice(itoa::Buffer::new().format(id).as_bytes());
            head.extend_from_slice(&self.name[message]);
        }
        out.extend_from_slice(head);
    }

    /// Appends `"SIG":value` of signal `signal` of message `message` (the value as [`push_num`] writes it).
    pub fn push_signal(&mut self, out: &mut Vec<u8>, message: usize, signal: usize, v: f64) {
        let (bits, key_len, text) = &mut self.signal[message][signal];
        if *bits != v.to_bits() {
            *bits = v.to_bits();
            text.truncate(*key_len);
            push_num(text, v);
        }
        out.extend_from_slice(text);
    }

    /// `"SIG":` of signal `signal` of message `message`.
    pub fn signal_key(&self, message: usize, signal: usize) -> &[u8] {
        let (_, key_len, text) = &self.signal[message][signal];
        &text[..*key_len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn num(v: f64) -> String {
        let mut out = Vec::new();
        push_num(&mut out, v);
        String::from_utf8(out).unwrap_or_default()
    }

    #[test]
    fn numbers_read_back_exactly_and_non_finite_values_are_words() {
        for v in [0.0, 1475.0, -129.0, 4.5, 0.1, -0.37, 1e-7, 123.456, 9e15, 1e300, -2.5e-300, f64::MAX, f64::MIN_POSITIVE] {
            let s = num(v);
            let back: f64 = serde_json::from_str(&s).unwrap_or(f64::NAN);
            assert_eq!(back.to_bits(), v.to_bits(), "{v} printed as {s}");
        }
        assert_eq!(num(1475.0), "1475");
        assert_eq!(num(-0.0), "-0.0");
        assert_eq!(num(f64::NAN), "\"NaN\"");
        assert_eq!(num(f64::INFINITY), "\"Infinity\"");
        assert_eq!(num(f64::NEG_INFINITY), "\"-Infinity\"");
    }

    #[test]
    fn cached_signal_text_follows_the_value() {
        let db = dbc::load_str(
            "VERSION \"\"\nNS_ :\nBS_:\nBU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" A\n",
            "m.dbc",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let mut keys = Keys::new(&db);
        let mut texts = Vec::new();
        for v in [0.0, 0.0, 4.5, 4.5, -0.0, f64::NAN, 7.0, 0.0] {
            let mut out = Vec::new();
            keys.push_signal(&mut out, 0, 0, v);
            texts.push(String::from_utf8(out).unwrap_or_default());
        }
        assert_eq!(texts, ["\"S\":0", "\"S\":0", "\"S\":4.5", "\"S\":4.5", "\"S\":-0.0", "\"S\":\"NaN\"", "\"S\":7", "\"S\":0"]);
        assert_eq!(keys.signal_key(0, 0), b"\"S\":");
        let mut out = Vec::new();
        keys.push_head(&mut out, 1_500_000_000, "can0", 1, 0);
        keys.push_head(&mut out, 2_000_000_000, "vcan1", 1, 0);
        assert_eq!(
            String::from_utf8(out).unwrap_or_default(),
            "{\"t\":1.500000000,\"iface\":\"can0\",\"id\":1,\"name\":\"M\",\"signals\":{\
             {\"t\":2.000000000,\"iface\":\"vcan1\",\"id\":1,\"name\":\"M\",\"signals\":{"
        );
    }

    #[test]
    fn timestamps_keep_nine_decimals() {
        for (t, s) in [(0, "0.000000000"), (46_408_584_930_000, "46408.584930000"), (-1_500_000_001, "-1.500000001")] {
            let mut out = Vec::new();
            push_t(&mut out, t);
            assert_eq!(String::from_utf8(out).unwrap_or_default(), s);
        }
    }
}
