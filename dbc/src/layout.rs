//! Where a signal's bits live in the payload, precomputed once per signal.
//!
//! DBC numbers payload bits "LSB0": bit `8 * k + j` is bit `j` (0 = least significant) of byte `k`.
//! - Intel (`@1`, little endian): the start bit is the signal's least significant bit and the value's
//!   bits run upwards through the numbering (bit `i` of the value sits at `start + i`).
//! - Motorola (`@0`, big endian): the start bit is the signal's most significant bit, and going towards
//!   less significant bits walks the "sawtooth": down within a byte (`b - 1`), and from bit 0 of a byte to
//!   bit 7 of the next byte (`b + 15`).
//!
//! Either way, consecutive value bits that fall in one byte occupy consecutive bits of that byte in the
//! same direction, so a signal is a short list of byte [`Segment`]s (at most 9 for 64 bits). Decoding is
//! then `raw |= ((data[byte] >> shift) & mask) << dest` per segment: no branches on byte order, no
//! allocation, independent of the payload length (up to 64 bytes for CAN FD).

use can_dbc::ByteOrder;

/// Largest number of bytes a signal of up to 64 bits can touch.
pub const MAX_SEGMENTS: usize = 9;

/// One byte's share of a signal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Segment {
    /// Payload byte index.
    pub byte: u8,
    /// Lowest bit (LSB0) of this byte that belongs to the signal.
    pub shift: u8,
    /// Mask of the bits taken, after shifting down (`(1 << width) - 1`).
    pub mask: u8,
    /// Bit position in the raw value of this segment's least significant bit.
    pub dest: u8,
}

/// The precomputed bit layout of one signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    segs: [Segment; MAX_SEGMENTS],
    n: u8,
    /// Signal length in bits (1..=64).
    pub length: u8,
    /// One past the highest payload byte the signal touches.
    pub end_byte: u8,
}

/// Why a layout cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayoutError {
    /// Length 0 or above 64.
    BadLength,
    /// Some bit falls beyond byte 63 (or below bit 0 for a Motorola signal).
    OutOfFrame,
}

impl Layout {
    /// Layout of a signal of `length` bits with DBC start bit `start` in the given byte order.
    pub fn new(start: u64, length: u64, order: ByteOrder) -> Result<Self, LayoutError> {
        if length == 0 || length > 64 {
            return Err(LayoutError::BadLength);
        }
        // Frame bit position (LSB0) of each value bit, value bit 0 = least significant.
        let mut pos = [0u16; 64];
        match order {
            ByteOrder::LittleEndian => {
                for (i, p) in pos.iter_mut().take(length as usize).enumerate() {
                    let b = start + i as u64;
                    if b >= 512 {
                        return Err(LayoutError::OutOfFrame);
                    }
                    *p = b as u16;
                }
            }
            ByteOrder::BigEndian => {
                if start >= 512 {
                    return Err(LayoutError::OutOfFrame);
                }
                let mut b = start;
                for k in 0..length as usize {
                    // k = 0 is the most significant bit.
                    pos[length as usize - 1 - k] = b as u16;
                    if k + 1 < length as usize {
                        b = if b.is_multiple_of(8) { b + 15 } else { b - 1 };
                        if b >= 512 {
                            return Err(LayoutError::OutOfFrame);
                        }
                    }
                }
            }
        }
        let mut segs = [Segment::default(); MAX_SEGMENTS];
        let mut n = 0usize;
        let mut i = 0usize;
        let mut end_byte = 0u8;
        while i < length as usize {
            let byte = pos[i] / 8;
            let shift = pos[i] % 8;
            let mut width = 1u16;
            while i + (width as usize) < length as usize && pos[i + width as usize] == pos[i] + width && (shift + width) < 8 {
                width += 1;
            }
            if n >= MAX_SEGMENTS {
                return Err(LayoutError::OutOfFrame);
            }
            segs[n] = Segment { byte: byte as u8, shift: shift as u8, mask: ((1u16 << width) - 1) as u8, dest: i as u8 };
            end_byte = end_byte.max(byte as u8 + 1);
            n += 1;
            i += width as usize;
        }
        Ok(Self { segs, n: n as u8, length: length as u8, end_byte })
    }

    /// The byte segments, least significant first.
    pub fn segments(&self) -> &[Segment] {
        &self.segs[..self.n as usize]
    }

    /// The raw (unsigned, unscaled) bits of the signal. `data` must be at least `end_byte` long.
    #[inline]
    pub fn extract(&self, data: &[u8]) -> u64 {
        let mut raw = 0u64;
        for s in &self.segs[..self.n as usize] {
            let b = data.get(s.byte as usize).copied().unwrap_or(0);
            raw |= u64::from((b >> s.shift) & s.mask) << s.dest;
        }
        raw
    }

    /// Writes the low `length` bits of `raw` into `data`, leaving other bits untouched.
    #[inline]
    pub fn insert(&self, data: &mut [u8], raw: u64) {
        for s in &self.segs[..self.n as usize] {
            if let Some(b) = data.get_mut(s.byte as usize) {
                let v = ((raw >> s.dest) as u8) & s.mask;
                *b = (*b & !(s.mask << s.shift)) | (v << s.shift);
            }
        }
    }

    /// Bit mask of this signal over the payload, as a per-byte occupancy (for overlap checks and dumps).
    pub fn byte_masks(&self) -> impl Iterator<Item = (usize, u8)> + '_ {
        self.segments().iter().map(|s| (s.byte as usize, s.mask << s.shift))
    }
}

/// Two's complement sign extension of the low `length` bits.
#[inline]
pub fn sign_extend(raw: u64, length: u8) -> i64 {
    if length >= 64 {
        raw as i64
    } else {
        let sh = 64 - u32::from(length);
        ((raw << sh) as i64) >> sh
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn intel_byte_aligned_is_little_endian() {
        let l = Layout::new(0, 16, ByteOrder::LittleEndian).unwrap();
        assert_eq!(l.extract(&[0x34, 0x12]), 0x1234);
        assert_eq!(l.segments().len(), 2);
    }

    #[test]
    fn motorola_start_7_len_16_is_big_endian() {
        let l = Layout::new(7, 16, ByteOrder::BigEndian).unwrap();
        assert_eq!(l.extract(&[0x12, 0x34]), 0x1234);
        assert_eq!(l.end_byte, 2);
    }

    #[test]
    fn motorola_crossing_bytes_nibbles() {
        // MSB at bit 3 of byte 0, 8 bits: low nibble of byte 0 then high nibble of byte 1.
        let l = Layout::new(3, 8, ByteOrder::BigEndian).unwrap();
        assert_eq!(l.extract(&[0xA5, 0xC3]), 0x5C);
        let mut d = [0u8; 2];
        l.insert(&mut d, 0x5C);
        assert_eq!(d, [0x05, 0xC0]);
    }

    #[test]
    fn full_64_bits_both_orders() {
        let data = [1, 2, 3, 4, 5, 6, 7, 8];
        let le = Layout::new(0, 64, ByteOrder::LittleEndian).unwrap();
        assert_eq!(le.extract(&data), u64::from_le_bytes(data));
        let be = Layout::new(7, 64, ByteOrder::BigEndian).unwrap();
        assert_eq!(be.extract(&data), u64::from_be_bytes(data));
        let mut out = [0u8; 8];
        be.insert(&mut out, 0x0102_0304_0506_0708);
        assert_eq!(out, data);
    }

    #[test]
    fn unaligned_64_bits_use_nine_segments() {
        let l = Layout::new(4, 64, ByteOrder::LittleEndian).unwrap();
        assert_eq!(l.segments().len(), 9);
        let mut d = [0u8; 9];
        l.insert(&mut d, u64::MAX);
        assert_eq!(l.extract(&d), u64::MAX);
        assert_eq!(d[0], 0xF0);
        assert_eq!(d[8], 0x0F);
    }

    #[test]
    fn rejects_bad_layouts() {
        assert_eq!(Layout::new(0, 0, ByteOrder::LittleEndian), Err(LayoutError::BadLength));
        assert_eq!(Layout::new(0, 65, ByteOrder::LittleEndian), Err(LayoutError::BadLength));
        assert_eq!(Layout::new(510, 8, ByteOrder::LittleEndian), Err(LayoutError::OutOfFrame));
        assert_eq!(Layout::new(511, 16, ByteOrder::BigEndian), Err(LayoutError::OutOfFrame));
    }

    #[test]
    fn sign_extension() {
        assert_eq!(sign_extend(0xF, 4), -1);
        assert_eq!(sign_extend(0x7, 4), 7);
        assert_eq!(sign_extend(u64::MAX, 64), -1);
    }
}
