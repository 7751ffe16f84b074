//! `dbc encode`: one message from `signal=value` pairs to a candump -L line.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use dbc::{EncodeOptions, Missing, OutOfRange};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// DBC file(s).
    #[arg(long = "dbc", required = true)]
    dbc: Vec<PathBuf>,
    /// Message name.
    message: String,
    /// `SIGNAL=VALUE` pairs (physical value, or a value-table label); others take GenSigStartValue.
    values: Vec<String>,
    /// Clamp out-of-range values instead of failing.
    #[arg(long)]
    clamp: bool,
    /// Send raw 0 for signals given no value and without GenSigStartValue (default: error).
    #[arg(long)]
    zero_missing: bool,
    /// Interface name printed in the line.
    #[arg(long, default_value = "can0")]
    iface: String,
    /// Timestamp printed in the line, integer nanoseconds.
    #[arg(long, default_value_t = 0)]
    t_ns: i64,
}

pub fn run(a: &Args) -> Result<()> {
    let db = super::load_dbcs(&a.dbc)?;
    let m = db.message_by_name(&a.message).with_context(|| format!("no message {} in the DBC(s)", a.message))?;
    let mut values = vec![None; m.signals.len()];
    for kv in &a.values {
        let Some((k, v)) = kv.split_once('=') else { bail!("{kv}: expected SIGNAL=VALUE") };
        let i = m.signal_index(k).with_context(|| format!("message {} has no signal {k}", m.name))?;
        let s = &m.signals[i];
        let phys = match v.trim().parse::<f64>() {
            Ok(x) => x,
            Err(_) => match s.choice_raw(v.trim()) {
                Some(raw) => s.physical(dbc::Raw::Signed(raw)),
                None => bail!("{k}={v}: not a number and not a label of the signal's value table"),
            },
        };
        values[i] = Some(phys);
    }
    let opts = EncodeOptions {
        out_of_range: if a.clamp { OutOfRange::Clamp } else { OutOfRange::Error },
        missing: if a.zero_missing { Missing::RawZero } else { Missing::Error },
    };
    let frame = m.encode(&values, opts)?;
    let mut out = std::io::stdout().lock();
    dbc::candump::write_record(&mut out, a.t_ns, &a.iface, &frame)?;
    Ok(())
}
