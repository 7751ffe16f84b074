//! `dbc decode`: candump -L in, JSON lines (or CSV per message) out.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use dbc::candump::parse_line;
use dbc::{Database, DecodeBuf, Message};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// DBC file(s); repeat for several buses' files.
    #[arg(long = "dbc", required = true)]
    dbc: Vec<PathBuf>,
    /// The candump -L log; `-` or nothing reads stdin.
    log: Option<PathBuf>,
    /// Print value-table labels instead of numbers where the DBC has one.
    #[arg(long)]
    choices: bool,
    /// Only these messages (name; repeatable).
    #[arg(long = "filter")]
    filter: Vec<String>,
    /// Write one CSV per message into this directory instead of JSON to stdout.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Skip and count malformed log lines instead of stopping at the first.
    #[arg(long)]
    skip_bad_lines: bool,
}

/// Writes `t_ns` as seconds with 9 exact fractional digits.
fn write_t(w: &mut impl Write, t_ns: i64) -> std::io::Result<()> {
    let sign = if t_ns < 0 { "-" } else { "" };
    let a = t_ns.unsigned_abs();
    write!(w, "{sign}{}.{:09}", a / 1_000_000_000, a % 1_000_000_000)
}

fn write_num(w: &mut impl Write, v: f64) -> std::io::Result<()> {
    if v.is_finite() { write!(w, "{v}") } else { w.write_all(b"null") }
}

fn label<'a>(m: &'a Message, i: usize, buf: &DecodeBuf) -> Option<&'a str> {
    buf.raw(i).and_then(|r| r.as_i64()).and_then(|r| m.signals[i].choice(r))
}

struct CsvSink {
    dir: PathBuf,
    files: HashMap<usize, csv::Writer<BufWriter<File>>>,
}

impl CsvSink {
    fn write(&mut self, db: &Database, mi: usize, t_ns: i64, iface: &str, buf: &DecodeBuf, choices: bool) -> Result<()> {
        let m = &db.messages[mi];
        if !self.files.contains_key(&mi) {
            let path = self.dir.join(format!("{}.csv", m.name));
            let f = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
            let mut w = csv::Writer::from_writer(BufWriter::new(f));
            let mut head = vec!["t_s".to_string(), "iface".to_string()];
            head.extend(m.signals.iter().map(|s| if s.unit.is_empty() { s.name.clone() } else { format!("{}_{}", s.name, s.unit) }));
            w.write_record(&head)?;
            self.files.insert(mi, w);
        }
        let Some(w) = self.files.get_mut(&mi) else { bail!("csv writer missing") };
        let mut t = Vec::new();
        write_t(&mut t, t_ns)?;
        let mut rec = vec![String::from_utf8_lossy(&t).into_owned(), iface.to_string()];
        for i in 0..m.signals.len() {
            rec.push(match (choices.then(|| label(m, i, buf)).flatten(), buf.value(i)) {
                (Some(l), _) => l.to_string(),
                (None, Some(v)) => v.to_string(),
                (None, None) => String::new(),
            });
        }
        w.write_record(&rec)?;
        Ok(())
    }
}

pub fn run(a: &Args) -> Result<()> {
    let db = super::load_dbcs(&a.dbc)?;
    let wanted: Vec<usize> = a
        .filter
        .iter()
        .map(|n| db.message_index(n).with_context(|| format!("--filter {n}: no such message in the DBC(s)")))
        .collect::<Result<_>>()?;
    let input: Box<dyn BufRead> = match &a.log {
        None => Box::new(BufReader::new(std::io::stdin().lock())),
        Some(p) if p.as_os_str() == "-" => Box::new(BufReader::new(std::io::stdin().lock())),
        Some(p) => Box::new(BufReader::with_capacity(1 << 16, File::open(p).with_context(|| format!("opening {}", p.display()))?)),
    };
    let name = a.log.clone().unwrap_or_else(|| PathBuf::from("-"));
    let mut input = input;
    let mut csv = match &a.csv {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            Some(CsvSink { dir: dir.clone(), files: HashMap::new() })
        }
        None => None,
    };
    let stdout = std::io::stdout();
    let mut out = BufWriter::with_capacity(1 << 16, stdout.lock());
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    // JSON-escaped `"name":` keys, built once per message and signal (no formatting per frame).
    let msg_keys: Vec<String> = db.messages.iter().map(|m| serde_json::to_string(&m.name)).collect::<Result<_, _>>()?;
    let sig_keys: Vec<Vec<String>> = db
        .messages
        .iter()
        .map(|m| m.signals.iter().map(|s| serde_json::to_string(&s.name).map(|k| k + ":")).collect::<Result<_, _>>())
        .collect::<Result<_, _>>()?;
    let (mut frames, mut decoded, mut unknown, mut errors) = (0u64, 0u64, 0u64, 0u64);
    // One `candump::parse_line` per line over a reused buffer (`candump::Reader` parses each line twice).
    let (mut line, mut line_no, mut bad) = (Vec::with_capacity(256), 0u64, 0u64);
    loop {
        line.clear();
        if input.read_until(b'\n', &mut line).map_err(|source| dbc::Error::Io { file: name.clone(), source })? == 0 {
            break;
        }
        line_no += 1;
        let rec = match std::str::from_utf8(&line).map_err(|_| "line is not valid UTF-8").and_then(parse_line) {
            Ok(Some(rec)) => rec,
            Ok(None) => continue,
            Err(_) if a.skip_bad_lines => {
                bad += 1;
                continue;
            }
            Err(reason) => return Err(dbc::Error::CandumpLine { file: name.clone(), line: line_no, reason }.into()),
        };
        frames += 1;
        let mi = match db.decode(&rec.frame, &mut buf) {
            None => {
                unknown += 1;
                continue;
            }
            Some(Err(e)) => {
                errors += 1;
                eprintln!("{e}");
                continue;
            }
            Some(Ok(mi)) => mi,
        };
        if !wanted.is_empty() && !wanted.contains(&mi) {
            continue;
        }
        decoded += 1;
        if let Some(c) = csv.as_mut() {
            c.write(&db, mi, rec.t_ns, rec.iface, &buf, a.choices)?;
            continue;
        }
        let m = &db.messages[mi];
        out.write_all(b"{\"t\":")?;
        write_t(&mut out, rec.t_ns)?;
        out.write_all(b",\"iface\":")?;
        serde_json::to_writer(&mut out, rec.iface)?;
        write!(out, ",\"id\":{},\"name\":{},\"signals\":{{", rec.frame.id, msg_keys[mi])?;
        let mut first = true;
        for (i, v) in buf.iter() {
            if !first {
                out.write_all(b",")?;
            }
            first = false;
            out.write_all(sig_keys[mi][i].as_bytes())?;
            match a.choices.then(|| label(m, i, &buf)).flatten() {
                Some(l) => out.write_all(serde_json::to_string(l)?.as_bytes())?,
                None => write_num(&mut out, v)?,
            }
        }
        out.write_all(b"}}\n")?;
    }
    out.flush()?;
    if let Some(c) = csv.as_mut() {
        for w in c.files.values_mut() {
            w.flush()?;
        }
    }
    eprintln!(
        "dbc decode: {frames} frames, {decoded} decoded, {unknown} with ids not in the DBC, {errors} decode errors, {bad} bad lines skipped"
    );
    Ok(())
}
