//! Splitting a log into lines with bounded memory.
//!
//! `BufRead::read_until` keeps a whole line in memory however long it is (a 200 MB line took 211 MB).
//! Here a line is handed out straight from the reader's buffer when it lies inside it, and copied into a
//! carry buffer only when it crosses a buffer boundary; a line longer than the limit is reported as
//! [`Line::TooLong`] once and the rest of it is read past without being kept. Memory is the reader's
//! buffer plus at most `max` bytes, whatever the input.

use std::io::BufRead;

/// One line of input, without its `\n` (a trailing `\r` is kept; the candump parser treats it as
/// whitespace).
#[derive(Debug)]
pub enum Line<'a> {
    /// A line already checked to be UTF-8 (with the whole block of lines it came in).
    Str(&'a str),
    /// The line's bytes, not checked (a line that crossed a buffer boundary, or next to invalid UTF-8).
    Text(&'a [u8]),
    /// The line was longer than the limit; its bytes were dropped.
    TooLong,
}

/// Calls `f` for every line of `r` in order (a last line without `\n` included); stops at the first
/// error of `f` or of the reader.
pub fn for_each_line<R: BufRead, E: From<std::io::Error>>(
    mut r: R,
    max: usize,
    mut f: impl FnMut(Line<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let mut carry: Vec<u8> = Vec::new();
    // Inside a too-long line that was already reported: drop bytes up to its end.
    let mut skipping = false;
    loop {
        let buf = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e.into()),
        };
        if buf.is_empty() {
            if !carry.is_empty() {
                f(Line::Text(&carry))?;
            }
            return Ok(());
        }
        // The whole lines in the buffer as one block: one UTF-8 check for all of them (per line it cost
        // a tenth of the decode), then cut at each '\n'. Up to the first invalid byte, if any.
        if !skipping && carry.is_empty()
            && let Some(last) = memchr::memrchr(b'\n', buf)
        {
            let block = match std::str::from_utf8(&buf[..=last]) {
                Ok(text) => text,
                Err(e) => std::str::from_utf8(&buf[..e.valid_up_to()]).unwrap_or_default(),
            };
            // The last '\n' of the valid part: `last` itself when all of it is valid.
            let end = if block.len() == last + 1 { Some(last) } else { memchr::memrchr(b'\n', block.as_bytes()) };
            if let Some(end) = end {
                let block = block.get(..=end).unwrap_or_default();
                let mut start = 0;
                // '\n' is ASCII: every cut lies on a char boundary of `block`.
                for p in memchr::memchr_iter(b'\n', block.as_bytes()) {
                    let line = block.get(start..p).unwrap_or_default();
                    f(if line.len() > max { Line::TooLong } else { Line::Str(line) })?;
                    start = p + 1;
                }
                r.consume(end + 1);
                continue;
            }
        }
        let Some(p) = memchr::memchr(b'\n', buf) else {
            let n = buf.len();
            if !skipping {
                if carry.len() + n > max {
                    carry.clear();
                    skipping = true;
                    f(Line::TooLong)?;
                } else {
                    carry.extend_from_slice(buf);
                }
            }
            r.consume(n);
            continue;
        };
        if skipping {
            skipping = false;
        } else if carry.is_empty() {
            if p > max {
                f(Line::TooLong)?;
            } else {
                f(Line::Text(&buf[..p]))?;
            }
        } else if carry.len() + p > max {
            carry.clear();
            f(Line::TooLong)?;
        } else {
            carry.extend_from_slice(&buf[..p]);
            f(Line::Text(&carry))?;
            carry.clear();
        }
        r.consume(p + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::BufReader;

    /// The lines as strings ("<long>" for a too-long one), read through a buffer of `cap` bytes.
    fn lines(input: &[u8], cap: usize, max: usize) -> Vec<String> {
        let mut v = Vec::new();
        for_each_line::<_, std::io::Error>(BufReader::with_capacity(cap, input), max, |l| {
            v.push(match l {
                Line::Str(t) => t.to_string(),
                Line::Text(t) => String::from_utf8_lossy(t).into_owned(),
                Line::TooLong => "<long>".into(),
            });
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
        v
    }

    #[test]
    fn invalid_utf8_stays_on_its_own_line() {
        let input = b"a\n\xff\nb\nc\xc3\xa9\n\xc3\nd";
        for cap in 1..=input.len() + 1 {
            assert_eq!(lines(input, cap, 100), ["a", "\u{fffd}", "b", "c\u{e9}", "\u{fffd}", "d"], "buffer {cap}");
        }
    }

    #[test]
    fn splits_like_lines_at_any_buffer_size() {
        let input = b"a\nbb\n\nccc\r\ndddd";
        for cap in 1..=input.len() + 1 {
            assert_eq!(lines(input, cap, 100), ["a", "bb", "", "ccc\r", "dddd"], "buffer {cap}");
        }
        assert!(lines(b"", 4, 100).is_empty());
        assert_eq!(lines(b"x\n", 4, 100), ["x"]);
    }

    #[test]
    fn a_line_over_the_limit_is_reported_once_and_the_next_line_is_whole() {
        for cap in [1, 3, 8, 64] {
            assert_eq!(lines(b"12345\n123456\n1\n1234567890123", cap, 5), ["12345", "<long>", "1", "<long>"], "buffer {cap}");
        }
    }

    #[test]
    fn memory_stays_bounded_on_a_huge_line() {
        // 50 MB without a newline, then a short line: no line handed out is longer than the limit, and the
        // carry never holds more than it (the peak RSS of the binary is checked in the CLI test).
        use std::io::Read;
        let input = std::io::repeat(b'x').take(50_000_000).chain(&b"\nok"[..]);
        let mut seen = Vec::new();
        for_each_line::<_, std::io::Error>(BufReader::with_capacity(1 << 16, input), 4096, |l| {
            seen.push(match l {
                Line::Str(t) => t.to_string(),
                Line::Text(t) => {
                    assert!(t.len() <= 4096);
                    String::from_utf8_lossy(t).into_owned()
                }
                Line::TooLong => "<long>".into(),
            });
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(seen, ["<long>", "ok"]);
    }
}
