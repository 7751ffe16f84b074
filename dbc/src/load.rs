//! Reading DBC files the way cantools does: bytes to text, the minimal clean-up `can-dbc` needs, parse.
//!
//! What is accepted beyond what the `can-dbc` 10 grammar takes as is (each step keeps line numbers):
//! - encoding: UTF-8, and when the bytes are not valid UTF-8, Windows-1252 (what Vector tools write;
//!   cantools' default is cp1252 too). A UTF-8 byte order mark is dropped.
//! - line ends: CRLF and lone CR become LF.
//! - a file that does not end with a newline gets one (the grammar needs a line end after `BS_:` etc.).
//! - lines `can-dbc` has no rule for, which cantools ignores or tolerates, are blanked (kept as empty
//!   lines so positions stay right): `SIG_TYPE_REF_`, `BA_DEF_SGTYPE_`, `BA_SGTYPE_`, `SGTYPE_`,
//!   `SGTYPE_VAL_`, `CAT_DEF_`, `CAT_`, `FILTER` (see [`IGNORED_KEYWORDS`]).
//!
//! Rejected, with file, line and column: anything else the grammar does not parse. Semantics
//! (signals outside the frame, bad lengths, float signals of the wrong length) are checked when the
//! codec is built ([`crate::build`]); references to unknown messages or signals (`VAL_`, `BA_`,
//! `SG_MUL_VAL_`, `CM_`) are ignored, as cantools ignores them.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::model::Database;

/// Statements at the start of a line that `can-dbc` has no rule for; cantools ignores them for decoding.
pub const IGNORED_KEYWORDS: &[&str] =
    &["SIG_TYPE_REF_", "BA_DEF_SGTYPE_", "BA_SGTYPE_", "SGTYPE_VAL_", "SGTYPE_", "CAT_DEF_", "CAT_", "FILTER"];

/// Bytes to text: UTF-8 (BOM dropped), else Windows-1252.
pub fn decode_text(bytes: &[u8]) -> Cow<'_, str> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => {
            let (s, _, _) = encoding_rs::WINDOWS_1252.decode(bytes);
            s
        }
    }
}

/// The clean-up described in the module docs; line numbers are unchanged.
pub fn normalize(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 1);
    let text = text.replace("\r\n", "\n").replace('\r', "\n");
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if IGNORED_KEYWORDS.iter().any(|k| trimmed.starts_with(k) && is_keyword_end(trimmed, k.len())) {
            if line.ends_with('\n') {
                out.push('\n');
            }
            continue;
        }
        out.push_str(line);
    }
    if !out.ends_with('\n') {
        out.push('\n');
    }
    out
}

fn is_keyword_end(s: &str, n: usize) -> bool {
    s[n..].chars().next().is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '_'))
}

/// Parses DBC text into the `can-dbc` AST; errors carry `file`, line and column.
pub fn parse_ast(text: &str, file: &Path) -> Result<can_dbc::Dbc, Error> {
    let norm = normalize(text);
    can_dbc::Dbc::try_from(norm.as_str()).map_err(|e| syntax_error(e, file))
}

/// Loads a DBC from text (`file` names it in errors).
pub fn load_str(text: &str, file: impl Into<PathBuf>) -> Result<Database, Error> {
    let file = file.into();
    let norm = normalize(text);
    let ast = can_dbc::Dbc::try_from(norm.as_str()).map_err(|e| syntax_error(e, &file))?;
    crate::build::build_with_lines(&ast, &file, &crate::build::Lines::scan(&norm))
}

fn syntax_error(e: can_dbc::DbcError, file: &Path) -> Error {
    match e {
        can_dbc::DbcError::Pest(pe) => {
            let (line, column) = match pe.line_col {
                pest::error::LineColLocation::Pos(p) => p,
                pest::error::LineColLocation::Span(p, _) => p,
            };
            let reason = match &pe.variant {
                pest::error::ErrorVariant::ParsingError { positives, .. } if !positives.is_empty() => {
                    format!("expected one of {positives:?}; line is: {}", pe.line().trim_end())
                }
                _ => format!("{}; line is: {}", pe.variant.message(), pe.line().trim_end()),
            };
            Error::DbcSyntax { file: file.to_path_buf(), line, column, reason }
        }
        other => Error::DbcSyntax { file: file.to_path_buf(), line: 0, column: 0, reason: other.to_string() },
    }
}


/// Loads a DBC from raw bytes (any encoding the module docs list).
pub fn load_bytes(bytes: &[u8], file: impl Into<PathBuf>) -> Result<Database, Error> {
    load_str(&decode_text(bytes), file)
}

/// Reads and loads a DBC file.
pub fn load_file(path: impl AsRef<Path>) -> Result<Database, Error> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| Error::Io { file: path.to_path_buf(), source })?;
    load_bytes(&bytes, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cp1252_falls_back_and_utf8_bom_is_dropped() {
        assert_eq!(decode_text(b"CM_ \"\xB0C\";"), "CM_ \"\u{b0}C\";");
        assert_eq!(decode_text("\u{feff}VERSION \"\"".as_bytes()), "VERSION \"\"");
        assert_eq!(decode_text("\u{b0}C".as_bytes()), "\u{b0}C");
    }

    #[test]
    fn normalize_keeps_line_count() {
        let t = "VERSION \"\"\r\nSIG_TYPE_REF_ 1 x : y;\r\nSGTYPE_ a : 1@1+ (1,0) [0|0] \"\" 0, Vector__XXX;\rBS_:";
        let n = normalize(t);
        assert_eq!(n, "VERSION \"\"\n\n\nBS_:\n");
        // SIG_GROUP_ is not blanked by the SG prefix test.
        assert!(normalize("SIG_GROUP_ 1 g 1 : a;").starts_with("SIG_GROUP_"));
    }
}
