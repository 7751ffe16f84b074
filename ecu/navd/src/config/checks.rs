//! Checks across entries that each look fine alone but together mislead the filter: two buses on one UDP
//! port, a peer that is no sender's address, one CAN id in two merged DBC files (the later silently
//! replaces the earlier, and its input gets no samples), an input on the id of an output frame (navd would
//! read its own output as a sensor).

use std::path::PathBuf;

use dbc::model::Database;

use super::{BusConfig, Config, TransportConfig};
use crate::Error;

fn err(key: String, reason: String) -> Error {
    Error::Config { key, reason }
}

/// Cannelloni buses: a peer with a real address and port; no two buses bound to one UDP port (the second
/// bind fails, or with `SO_REUSEADDR` the frames are split between them).
pub(super) fn transports(buses: &[BusConfig]) -> Result<(), Error> {
    for (i, b) in buses.iter().enumerate() {
        let TransportConfig::Cannelloni { bind, peer, .. } = &b.transport else { continue };
        if peer.ip().is_unspecified() || peer.port() == 0 {
            return Err(err(
                format!("bus[{i}].transport.peer"),
                format!("is {peer}; expected the address and port the datagrams come from (only they are accepted; {} and port 0 are no sender's)", peer.ip()),
            ));
        }
        if bind.port() == 0 {
            continue;
        }
        for (j, o) in buses[..i].iter().enumerate() {
            let TransportConfig::Cannelloni { bind: other, .. } = &o.transport else { continue };
            let same_ip = bind.ip() == other.ip() || bind.ip().is_unspecified() || other.ip().is_unspecified();
            if other.port() == bind.port() && same_ip {
                return Err(err(
                    format!("bus[{i}].transport.bind"),
                    format!("is {bind}, the UDP port of bus[{j}] ({:?}, bind {other}) too; expected a port of its own", o.name),
                ));
            }
        }
    }
    Ok(())
}

/// The messages of `new` (file `j` of bus `i`) share no CAN id with those already merged (`origin[k]` is
/// the file of `acc.messages[k]`): merged, the later would replace the earlier in the lookup by id, and
/// the earlier's frames would decode as the later's. A shared *name* is not an error: two DBCs merged on
/// one bus often both have, say, a `WHEEL_SPEEDS` under different ids; the frames of both decode by id,
/// and an input that names it reads the later file's ([`warn_ambiguous_input_names`]).
pub(super) fn no_shared_ids(acc: &Database, origin: &[usize], new: &Database, files: &[PathBuf], i: usize, j: usize) -> Result<(), Error> {
    for m in &new.messages {
        let same_id = |o: &&dbc::model::Message| o.id == m.id && o.extended == m.extended;
        if let Some((k, o)) = acc.messages.iter().enumerate().find(|(_, o)| same_id(o)) {
            let what = "CAN id";
            let f = origin.get(k).copied().unwrap_or(0);
            return Err(err(
                format!("bus[{i}].dbc[{j}]"),
                format!(
                    "{}: message {} (CAN id 0x{:X}) has the {what} of message {} (CAN id 0x{:X}) of bus[{i}].dbc[{f}] ({}); \
                     expected each id in one file only (merged, the later replaces the earlier and its input gets no samples)",
                    files[j].display(),
                    m.name,
                    m.id,
                    o.name,
                    o.id,
                    files[f].display()
                ),
            ));
        }
    }
    Ok(())
}

/// Inputs that name a message two DBC files merged on its bus both define (by name, under different
/// ids): the name resolves to the later file's message, as cantools' `add_dbc_file` does, and navd says
/// so with a warning naming both (the frames of both still decode by id). `origins[i][k]` is the file of
/// `dbs[i].messages[k]`.
pub(super) fn warn_ambiguous_input_names(cfg: &Config, dbs: &[Database], origins: &[Vec<usize>]) {
    for u in cfg.inputs.messages() {
        let Some(bi) = cfg.bus.iter().position(|b| b.name == u.bus) else { continue };
        let same: Vec<usize> = dbs[bi].messages.iter().enumerate().filter(|(_, m)| m.name == u.message).map(|(k, _)| k).collect();
        if let [.., a, b] = same[..] {
            let (ma, mb) = (&dbs[bi].messages[a], &dbs[bi].messages[b]);
            let file = |k: usize| origins[bi].get(k).map_or_else(String::new, |&j| cfg.bus[bi].dbc[j].display().to_string());
            tracing::warn!(
                key = %u.key,
                message = u.message,
                bus = u.bus,
                "two DBC files of the bus define this message name: the input reads CAN id 0x{:X} of {} (the later file), not 0x{:X} of {}",
                mb.id,
                file(b),
                ma.id,
                file(a)
            );
        }
    }
}

/// No input on the output bus reads a message whose id is one of the output frames'.
pub(super) fn no_input_on_output(cfg: &Config, dbs: &[Database]) -> Result<(), Error> {
    let Some(out) = &cfg.output else { return Ok(()) };
    let Some(bi) = cfg.bus.iter().position(|b| b.name == out.bus) else { return Ok(()) };
    let encoder = crate::output::OutputEncoder::new()?;
    let frames = &encoder.database().messages;
    for u in cfg.inputs.messages().into_iter().filter(|u| u.bus == out.bus) {
        let Some(m) = dbs[bi].message_index(u.message).map(|k| &dbs[bi].messages[k]) else { continue };
        if let Some(f) = frames.iter().find(|f| f.id == m.id && f.extended == m.extended) {
            return Err(err(
                u.key,
                format!(
                    "is {} (CAN id 0x{:X}) on bus {:?}, the id navd sends its output frame {} on (output.bus = {:?}); \
                     expected an input message outside the output ids",
                    m.name, m.id, out.bus, f.name, out.bus
                ),
            ));
        }
    }
    Ok(())
}
