//! `dbc dump`: messages, signals and an ASCII bit layout, like `cantools dump`.

use std::path::Path;

use anyhow::{Context, Result};
use dbc::{ByteOrder, Message, ValueKind};

const MARKS: &[u8] = b"abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";

fn mark(i: usize) -> char {
    MARKS.get(i).map_or('?', |&c| c as char)
}

/// The payload as rows of bytes, bit 7 on the left; each bit shows the letter of its signal.
fn layout(m: &Message) -> String {
    let mut grid = vec![b'.'; m.size * 8];
    for (i, s) in m.signals.iter().enumerate() {
        for (byte, mask) in s.layout().byte_masks() {
            for bit in 0..8 {
                if mask & (1 << bit) != 0
                    && let Some(c) = grid.get_mut(byte * 8 + bit) {
                        *c = if *c == b'.' { mark(i) as u8 } else { b'X' };
                    }
            }
        }
    }
    let mut out = String::from("        bit 7 6 5 4 3 2 1 0\n");
    for byte in 0..m.size {
        out.push_str(&format!("   byte {byte:2} "));
        for bit in (0..8).rev() {
            out.push(' ');
            out.push(grid[byte * 8 + bit] as char);
        }
        out.push('\n');
    }
    out
}

fn print_message(m: &Message) {
    println!(
        "{} 0x{:X}{} {} bytes{}{}{}",
        m.name,
        m.id,
        if m.extended { " (29-bit)" } else { "" },
        m.size,
        m.cycle_time_ms.map(|c| format!(", cycle {c} ms")).unwrap_or_default(),
        m.frame_format.as_ref().map(|f| format!(", {f}")).unwrap_or_default(),
        m.transmitter.as_ref().map(|t| format!(", from {t}")).unwrap_or_default(),
    );
    if let Some(c) = &m.comment {
        println!("  \"{c}\"");
    }
    for (i, s) in m.signals.iter().enumerate() {
        let kind = match s.kind {
            ValueKind::Integer if s.signed => "signed",
            ValueKind::Integer => "unsigned",
            ValueKind::Float32 => "float32",
            ValueKind::Float64 => "float64",
        };
        let order = match s.byte_order {
            ByteOrder::LittleEndian => "intel",
            ByteOrder::BigEndian => "motorola",
        };
        let range = match (s.min, s.max) {
            (Some(a), Some(b)) => format!(" [{a}, {b}]"),
            _ => String::new(),
        };
        let mux = match &s.mux {
            Some(c) => format!(" mux {}={:?}", m.signals.get(c.multiplexer).map_or("?", |x| x.name.as_str()), c.ranges),
            None => String::new(),
        };
        println!(
            "  {} {}: start {} len {} {order} {kind} x{}+{}{range} \"{}\"{}{mux}{}",
            mark(i),
            s.name,
            s.start_bit,
            s.length,
            s.factor,
            s.offset,
            s.unit,
            if s.is_multiplexer { " MUX" } else { "" },
            s.start_value_raw.map(|v| format!(" start raw {v}")).unwrap_or_default(),
        );
        if !s.choices.is_empty() {
            let c: Vec<String> = s.choices.iter().map(|(k, l)| format!("{k}={l}")).collect();
            println!("      values: {}", c.join(", "));
        }
    }
    print!("{}", layout(m));
    println!();
}

pub fn run(file: &Path, filter: &[String]) -> Result<()> {
    let db = dbc::load_file(file).with_context(|| format!("loading {}", file.display()))?;
    println!("{}: {} messages{}\n", file.display(), db.messages.len(), if db.j1939 { " (J1939)" } else { "" });
    for m in &db.messages {
        if filter.is_empty() || filter.iter().any(|f| f == &m.name) {
            print_message(m);
        }
    }
    Ok(())
}
