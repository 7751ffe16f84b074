//! Where a key is in the configuration text: `file:line:column` for errors. Keys are the dotted paths the
//! validation names (`inputs.wheels.scale`, `bus[1].dbc[0]`, `bus[0].transport.peer`); a key that is not
//! written (a default) is reported at the nearest table that is.

use std::ops::Range;
use std::path::PathBuf;

use toml::de::{DeTable, DeValue};

/// The text a configuration was read from, kept to locate errors found after parsing.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// The file.
    pub file: PathBuf,
    /// Its text.
    pub text: String,
}

/// 1-based line and column (in characters) of byte `at` in `text`.
pub fn line_col(text: &str, at: usize) -> (usize, usize) {
    let at = at.min(text.len());
    let before = text.get(..at).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// One step of a key path: a name and the array indices after it (`dbc[0]` is `("dbc", [0])`).
fn segments(key: &str) -> Vec<(&str, Vec<usize>)> {
    key.split('.')
        .map(|seg| {
            let (name, rest) = seg.split_once('[').map_or((seg, ""), |(n, r)| (n, r));
            let idx = rest.split('[').filter_map(|i| i.trim_end_matches(']').parse().ok()).collect();
            (name, idx)
        })
        .collect()
}

/// The byte span of `key`'s value in `text`, or of the deepest table on its path that is written.
pub fn span_of(text: &str, key: &str) -> Option<Range<usize>> {
    let doc = DeTable::parse(text).ok()?;
    let mut table: &DeTable<'_> = doc.get_ref();
    let mut found: Option<Range<usize>> = None;
    for (name, idx) in segments(key) {
        let Some((_, v)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else { break };
        let mut v = v;
        for i in idx {
            match v.get_ref() {
                DeValue::Array(a) if i < a.len() => v = &a[i],
                _ => return Some(v.span()),
            }
        }
        found = Some(v.span());
        match v.get_ref() {
            DeValue::Table(t) => table = t,
            _ => break,
        }
    }
    found
}

impl Source {
    /// `file:line:column` of `key` (the file alone when the key cannot be placed).
    pub fn locate(&self, key: &str) -> String {
        match span_of(&self.text, key) {
            Some(s) => {
                let (l, c) = line_col(&self.text, s.start);
                format!("{}:{l}:{c}", self.file.display())
            }
            None => self.file.display().to_string(),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_placed_at_their_values() {
        let text = "[[bus]]\nname = \"a\"\ndbc = [\"x.dbc\", \"y.dbc\"]\n\n[[bus]]\nname = \"b\"\n\n[inputs.wheels]\nscale = nan\n";
        let at = |k: &str| span_of(text, k).map(|s| line_col(text, s.start));
        assert_eq!(at("bus[0].dbc[1]"), Some((3, 17)));
        assert_eq!(at("bus[1].name"), Some((6, 8)));
        assert_eq!(at("inputs.wheels.scale"), Some((9, 9)));
        // Not written: the nearest written table.
        assert_eq!(at("inputs.wheels.timeout_ms").map(|p| p.0), Some(8));
        assert_eq!(at("output.bus"), None);
        assert_eq!(line_col("é\nab", 4), (2, 2));
    }
}
