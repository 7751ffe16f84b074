//! Bits on the wire of one CAN or CAN FD frame (ISO 11898-1:2015), with bit stuffing.
//!
//! A frame's time on the bus is its bit count over the bit rate. The transmitter inserts a complementary
//! *stuff bit* after every five equal bits, from the start-of-frame bit to the end of the CRC (classic CAN)
//! or to the end of the data field (CAN FD, whose stuff-count and CRC fields carry *fixed* stuff bits
//! instead: one before the stuff count and one after every four bits). Stuffing depends on the content:
//!
//! - [`Stuffing::Exact`] builds the frame's bit stream (with its CRC-15 for classic frames) and counts the
//!   stuff bits the transmitter inserts; this is what `canbusload -e` (can-utils) computes for classic
//!   frames, and it is checked against it on vcan (hil/tests/vcan.rs).
//! - [`Stuffing::WorstCase`] is the bound `floor((L - 1) / 4)` for `L` stuffed bits (one stuff bit per four
//!   bits after the first five; Davis et al., "Controller Area Network (CAN) schedulability analysis",
//!   2007), which for classic frames is can-utils' `55 + 10 n` (11-bit) and `80 + 10 n` (29-bit) bits.
//! - [`Stuffing::None`] ignores stuffing (the lower bound).
//!
//! Frame layout, bits (SOF .. CRC are stuffed in classic frames):
//! - classic 11-bit: SOF 1, ID 11, RTR 1, IDE 1, r0 1, DLC 4, data 8n, CRC 15 | CRC delimiter 1, ACK 1,
//!   ACK delimiter 1, EOF 7, intermission 3: `47 + 8n` unstuffed;
//! - classic 29-bit: SOF 1, base ID 11, SRR 1, IDE 1, ID extension 18, RTR 1, r1 1, r0 1, DLC 4, data 8n,
//!   CRC 15 | 13 as above: `67 + 8n`;
//! - CAN FD: SOF 1, ID 11 (or base ID 11, SRR 1, IDE 1, extension 18), RRS 1, IDE 1 (11-bit only), FDF 1,
//!   res 1, BRS 1 | ESI 1, DLC 4, data 8n | stuff count 4, CRC 17 (n <= 16) or 21, with 6 or 7 fixed stuff
//!   bits | CRC delimiter 1, ACK 1, ACK delimiter 1, EOF 7, intermission 3. With BRS set, the bits from ESI
//!   to the CRC delimiter go at the data bit rate (the BRS bit itself is counted at the nominal rate, the CRC
//!   delimiter at the data rate: each is split between the rates on the wire).
//!
//! Error frames reported by SocketCAN are not frames on the wire: [`wire_bits`] returns `None` for them.

use dbc::frame::{Frame, FrameKind};

/// How bit stuffing is counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stuffing {
    /// No stuff bits (lower bound).
    None,
    /// The stuff bits this frame's content needs.
    Exact,
    /// The most stuff bits a frame of this format and length can need.
    WorstCase,
}

/// A frame's bits at each bit rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WireBits {
    /// Bits at the nominal (arbitration) bit rate, stuff bits included.
    pub nominal: u32,
    /// Bits at the data bit rate (CAN FD with BRS only), stuff bits included.
    pub data: u32,
    /// Of these, stuff bits (dynamic and, for CAN FD, fixed).
    pub stuff: u32,
}

impl WireBits {
    /// All bits.
    pub fn total(&self) -> u32 {
        self.nominal + self.data
    }

    /// Time on the bus in seconds at `bitrate_bps` (nominal) and `dbitrate_bps` (data phase).
    pub fn duration_s(&self, bitrate_bps: f64, dbitrate_bps: f64) -> f64 {
        f64::from(self.nominal) / bitrate_bps + f64::from(self.data) / dbitrate_bps
    }
}

/// Longest stuffed region: 29-bit FD header (36 bits) + ESI and DLC (5) + 64 bytes (512).
const MAX_BITS: usize = 560;

/// A fixed-capacity bit stream (no allocation per frame).
struct Bits {
    b: [bool; MAX_BITS],
    len: usize,
}

impl Bits {
    fn new() -> Self {
        Self { b: [false; MAX_BITS], len: 0 }
    }

    /// Appends the `n` low bits of `v`, most significant first.
    fn push(&mut self, v: u32, n: u32) {
        for i in (0..n).rev() {
            if self.len < MAX_BITS {
                self.b[self.len] = (v >> i) & 1 == 1;
                self.len += 1;
            }
        }
    }

    fn as_slice(&self) -> &[bool] {
        &self.b[..self.len]
    }
}

/// CRC-15 of classic CAN (generator 0x4599, initial value 0) over `bits`.
pub fn crc15(bits: &[bool]) -> u16 {
    let mut crc: u16 = 0;
    for &bit in bits {
        let nxt = bit ^ (crc & 0x4000 != 0);
        crc = (crc << 1) & 0x7FFF;
        if nxt {
            crc ^= 0x4599;
        }
    }
    crc
}

/// Stuff bits a transmitter inserts into `bits`, and how many of them come after a bit with index
/// `>= split` (for CAN FD: in the data phase). A stuff bit goes after five equal bits and starts the next
/// run itself; one after the final bit counts too.
pub fn stuff_count(bits: &[bool], split: usize) -> (u32, u32) {
    let (mut total, mut after) = (0u32, 0u32);
    let (mut last, mut run) = (None::<bool>, 0u32);
    for (i, &bit) in bits.iter().enumerate() {
        if last == Some(bit) {
            run += 1;
        } else {
            last = Some(bit);
            run = 1;
        }
        if run == 5 {
            total += 1;
            if i >= split {
                after += 1;
            }
            last = Some(!bit);
            run = 1;
        }
    }
    (total, after)
}

/// The DLC code of a frame: the length for classic frames (or its `len8_dlc`), the FD length code.
fn dlc_code(f: &Frame) -> u32 {
    match f.kind {
        FrameKind::Fd { .. } => dbc::frame::FD_LENGTHS.iter().position(|&l| l == usize::from(f.len)).unwrap_or(15) as u32,
        _ => u32::from(f.len8_dlc.unwrap_or(f.len)),
    }
}

/// The identifier field(s) of the arbitration: 11-bit `ID` + `rtr_or_rrs`, or base ID, SRR, IDE, extension
/// and `rtr_or_rrs`.
fn push_id(b: &mut Bits, f: &Frame, rtr_or_rrs: bool) {
    if f.extended {
        b.push(f.id >> 18, 11);
        b.push(1, 1); // SRR
        b.push(1, 1); // IDE
        b.push(f.id & 0x3_FFFF, 18);
        b.push(u32::from(rtr_or_rrs), 1);
    } else {
        b.push(f.id, 11);
        b.push(u32::from(rtr_or_rrs), 1);
        b.push(0, 1); // IDE
    }
}

fn push_data(b: &mut Bits, f: &Frame) {
    for &byte in f.data() {
        b.push(u32::from(byte), 8);
    }
}

/// The bits of `frame` on the wire, or `None` for an error frame (not a frame on the wire).
pub fn wire_bits(frame: &Frame, stuffing: Stuffing) -> Option<WireBits> {
    /// CRC delimiter, ACK, ACK delimiter, EOF, intermission.
    const TRAILER: u32 = 1 + 1 + 1 + 7 + 3;
    match frame.kind {
        FrameKind::Error => None,
        FrameKind::Classic | FrameKind::Remote => {
            let remote = frame.kind == FrameKind::Remote;
            let mut b = Bits::new();
            b.push(0, 1); // SOF
            push_id(&mut b, frame, remote);
            if frame.extended {
                b.push(0, 2); // r1, r0
            } else {
                b.push(0, 1); // r0
            }
            b.push(dlc_code(frame), 4);
            if !remote {
                push_data(&mut b, frame);
            }
            let crc = crc15(b.as_slice());
            b.push(u32::from(crc), 15);
            let stuffed = b.len as u32;
            let stuff = match stuffing {
                Stuffing::None => 0,
                Stuffing::Exact => stuff_count(b.as_slice(), usize::MAX).0,
                Stuffing::WorstCase => (stuffed - 1) / 4,
            };
            Some(WireBits { nominal: stuffed + stuff + TRAILER, data: 0, stuff })
        }
        FrameKind::Fd { brs, esi } => {
            let mut b = Bits::new();
            b.push(0, 1); // SOF
            push_id(&mut b, frame, false); // RRS = 0
            b.push(1, 1); // FDF
            b.push(0, 1); // res
            b.push(u32::from(brs), 1);
            let arb = b.len; // bits up to and including BRS
            b.push(u32::from(esi), 1);
            b.push(dlc_code(frame), 4);
            push_data(&mut b, frame);
            let dynamic = b.len as u32;
            let crc_len: u32 = if frame.len <= 16 { 17 } else { 21 };
            let fixed_stuff: u32 = if crc_len == 17 { 6 } else { 7 };
            let (dyn_total, dyn_data) = match stuffing {
                Stuffing::None => (0, 0),
                Stuffing::Exact => stuff_count(b.as_slice(), arb),
                Stuffing::WorstCase => {
                    let total = (dynamic - 1) / 4;
                    let in_arb = (arb as u32 - 1) / 4;
                    (total, total - in_arb)
                }
            };
            let fixed = if stuffing == Stuffing::None { 0 } else { fixed_stuff };
            // Data phase: ESI, DLC, data, stuff count (4), CRC, fixed stuff bits, CRC delimiter.
            let data_phase = (dynamic - arb as u32) + dyn_data + 4 + crc_len + fixed + 1;
            let nominal = arb as u32 + (dyn_total - dyn_data) + (TRAILER - 1);
            let stuff = dyn_total + fixed;
            if brs {
                Some(WireBits { nominal, data: data_phase, stuff })
            } else {
                Some(WireBits { nominal: nominal + data_phase, data: 0, stuff })
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests;
