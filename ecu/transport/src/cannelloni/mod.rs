//! The cannelloni UDP/SCTP data format, version 2, sans-IO: datagram bytes to frames and back.
//!
//! cannelloni tunnels SocketCAN over Ethernet; speaking its format lets `navd` be bridged to a remote rig or
//! to a host without kernel CAN. Everything is big-endian (network order):
//!
//! | bytes | field | meaning |
//! |---|---|---|
//! | 1 | version | 2 |
//! | 1 | op code | 0 = DATA (1 ACK and 2 NACK are not data and are rejected here) |
//! | 1 | seq no | wraps at 256; a gap tells the receiver datagrams were lost |
//! | 2 | count | number of frames that follow |
//!
//! and per frame: `can_id` (4 bytes, the SocketCAN id word with `CAN_EFF_FLAG` 0x8000_0000,
//! `CAN_RTR_FLAG` 0x4000_0000, `CAN_ERR_FLAG` 0x2000_0000), `len` (1 byte; bit 7 set marks a CAN FD
//! frame), then for CAN FD a `flags` byte (`CANFD_BRS` 0x01, `CANFD_ESI` 0x02), then `len & 0x7F` data
//! bytes, except for remote frames, which carry a length but no data. Other bits of the FD flags byte
//! (`CANFD_FDF` 0x04 of newer kernels, reserved bits) are ignored; a frame with both `CAN_RTR_FLAG` and
//! `CAN_ERR_FLAG` is refused (it is neither), and so is an error frame with `CAN_EFF_FLAG` (SocketCAN never
//! sends one): every frame decoded re-encodes to the same bytes.
//!
//! Decoding never panics and never reads past the datagram: a truncated or inconsistent datagram is an
//! [`Error::Cannelloni`] naming the frame and byte offset, and the frames before it are still delivered.

use dbc::frame::{FD_LENGTHS, Frame, FrameKind};

use crate::Error;

/// The protocol version this module speaks.
pub const VERSION: u8 = 2;
/// The DATA op code.
pub const OP_DATA: u8 = 0;
/// Header size in bytes.
pub const HEADER_LEN: usize = 5;
/// Marks a CAN FD frame in the `len` byte.
pub const CANFD_FRAME: u8 = 0x80;

const CAN_EFF_FLAG: u32 = 0x8000_0000;
const CAN_RTR_FLAG: u32 = 0x4000_0000;
const CAN_ERR_FLAG: u32 = 0x2000_0000;
const CANFD_BRS: u8 = 0x01;
const CANFD_ESI: u8 = 0x02;

/// The header of a decoded datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Sequence number.
    pub seq: u8,
    /// Number of frames the header announces.
    pub count: u16,
}

/// Decodes one datagram, handing each frame to `on_frame` in order. Returns the header when every announced
/// frame decoded; on error, the frames already handed over stay valid.
pub fn decode(buf: &[u8], mut on_frame: impl FnMut(Frame)) -> Result<Header, Error> {
    let err = |seq, frame_index, offset, reason| Error::Cannelloni { seq, frame_index, offset, reason };
    let [version, op, seq, c_hi, c_lo, ..] = *buf else {
        return Err(err(None, 0, buf.len(), "datagram shorter than the 5-byte header"));
    };
    if version != VERSION {
        return Err(err(Some(seq), 0, 0, "unsupported protocol version (only 2 is spoken)"));
    }
    if op != OP_DATA {
        return Err(err(Some(seq), 0, 1, "op code is not DATA"));
    }
    let count = u16::from_be_bytes([c_hi, c_lo]);
    let mut at = HEADER_LEN;
    for i in 0..count {
        let Some(head) = buf.get(at..at + 5) else {
            return Err(err(Some(seq), i, at, "datagram ends inside a frame header"));
        };
        let word = u32::from_be_bytes([head[0], head[1], head[2], head[3]]);
        let len_byte = head[4];
        at += 5;
        let fd = len_byte & CANFD_FRAME != 0;
        let len = usize::from(len_byte & !CANFD_FRAME);
        let mut flags = 0;
        if fd {
            let Some(&f) = buf.get(at) else {
                return Err(err(Some(seq), i, at, "datagram ends before the CAN FD flags byte"));
            };
            flags = f;
            at += 1;
        }
        let extended = word & CAN_EFF_FLAG != 0;
        let is_error = word & CAN_ERR_FLAG != 0;
        // Error frames carry error-class bits in the low 29 bits whatever CAN_EFF_FLAG says.
        let id = if extended || is_error { word & 0x1FFF_FFFF & !CAN_ERR_FLAG } else { word & 0x7FF };
        if !extended && !is_error && word & 0x1FFF_F800 != 0 {
            return Err(err(Some(seq), i, at, "standard id with bits above 0x7FF"));
        }
        if is_error && word & CAN_RTR_FLAG != 0 {
            // SocketCAN never sets both; accepting it would deliver a frame that re-encodes differently.
            return Err(err(Some(seq), i, at, "both the remote and the error flag are set"));
        }
        if is_error && extended {
            // SocketCAN error frames carry CAN_ERR_FLAG and the error class, never CAN_EFF_FLAG.
            return Err(err(Some(seq), i, at, "error frame with the extended flag"));
        }
        let frame = if word & CAN_RTR_FLAG != 0 {
            if fd || len > 8 {
                return Err(err(Some(seq), i, at, "remote frame with CAN FD flag or length above 8"));
            }
            Frame::remote(id, extended, len as u8)
        } else {
            let Some(data) = buf.get(at..at + len) else {
                return Err(err(Some(seq), i, at, "datagram ends inside frame data"));
            };
            at += len;
            if is_error {
                if fd || len > 8 {
                    return Err(err(Some(seq), i, at, "error frame with CAN FD flag or length above 8"));
                }
                Frame::from_parts(id, true, FrameKind::Error, data, None)
            } else if fd {
                if !FD_LENGTHS.contains(&len) {
                    return Err(err(Some(seq), i, at, "CAN FD length is not a valid DLC length"));
                }
                let kind = FrameKind::Fd { brs: flags & CANFD_BRS != 0, esi: flags & CANFD_ESI != 0 };
                Frame::from_parts(id, extended, kind, data, None)
            } else {
                if len > 8 {
                    return Err(err(Some(seq), i, at, "classic frame longer than 8 bytes"));
                }
                Frame::from_parts(id, extended, FrameKind::Classic, data, None)
            }
        };
        match frame {
            Some(f) => on_frame(f),
            None => return Err(err(Some(seq), i, at, "frame fields are inconsistent")),
        }
    }
    if at != buf.len() {
        return Err(err(Some(seq), count, at, "bytes left after the announced frames"));
    }
    Ok(Header { seq, count })
}

/// Bytes `frame` takes in a datagram.
pub fn encoded_len(frame: &Frame) -> usize {
    match frame.kind {
        FrameKind::Remote => 5,
        FrameKind::Fd { .. } => 6 + frame.data().len(),
        FrameKind::Classic | FrameKind::Error => 5 + frame.data().len(),
    }
}

/// Encodes as many of `frames` as fit into `out` (a datagram buffer, e.g. 1472 bytes for a 1500-byte MTU)
/// with sequence number `seq`. Returns `(bytes written, frames encoded)`; the caller sends the rest in the
/// next datagram. At most 65535 frames go into one datagram. Never allocates.
pub fn encode(seq: u8, frames: &[Frame], out: &mut [u8]) -> (usize, usize) {
    if out.len() < HEADER_LEN {
        return (0, 0);
    }
    let mut at = HEADER_LEN;
    let mut n: u16 = 0;
    for f in frames {
        let need = encoded_len(f);
        if at + need > out.len() || n == u16::MAX {
            break;
        }
        let word = match f.kind {
            // As SocketCAN delivers them: CAN_ERR_FLAG and the error class, no CAN_EFF_FLAG.
            FrameKind::Error => f.id | CAN_ERR_FLAG,
            FrameKind::Remote if f.extended => f.id | CAN_EFF_FLAG | CAN_RTR_FLAG,
            FrameKind::Remote => f.id | CAN_RTR_FLAG,
            _ if f.extended => f.id | CAN_EFF_FLAG,
            _ => f.id,
        };
        out[at..at + 4].copy_from_slice(&word.to_be_bytes());
        at += 4;
        match f.kind {
            FrameKind::Fd { brs, esi } => {
                out[at] = f.len | CANFD_FRAME;
                out[at + 1] = (u8::from(brs) * CANFD_BRS) | (u8::from(esi) * CANFD_ESI);
                at += 2;
            }
            _ => {
                out[at] = f.len;
                at += 1;
            }
        }
        let data = f.data();
        out[at..at + data.len()].copy_from_slice(data);
        at += data.len();
        n += 1;
    }
    out[0] = VERSION;
    out[1] = OP_DATA;
    out[2] = seq;
    out[3..5].copy_from_slice(&n.to_be_bytes());
    (at, usize::from(n))
}

#[cfg(test)]
mod tests;
