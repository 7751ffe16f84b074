//! A CAN or CAN FD frame as it is on the wire: identifier, flags and up to 64 payload bytes.
//!
//! This is the one frame type the codec, the candump reader/writer and every transport share. It is
//! `Copy`, fixed size and never allocates, so a decoder can run per frame without touching the heap.

/// Largest CAN FD payload.
pub const MAX_DATA: usize = 64;

/// The classic-CAN DLC codes 9..=15 all mean 8 bytes; CAN FD maps DLC 9..=15 to these lengths.
pub const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

/// Frame kind, mirroring what `candump -L` can print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FrameKind {
    /// Classic CAN data frame (up to 8 bytes).
    Classic,
    /// Classic CAN remote transmission request (no payload, a requested length).
    Remote,
    /// CAN FD frame (up to 64 bytes) with its flags.
    Fd {
        /// Bit rate switch.
        brs: bool,
        /// Error state indicator.
        esi: bool,
    },
    /// A SocketCAN error frame (`CAN_ERR_FLAG`); the id carries the error class bits.
    Error,
}

/// One CAN frame. `id` is the 11-bit or 29-bit identifier without any flag bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// 11-bit (standard) or 29-bit (extended) identifier.
    pub id: u32,
    /// Whether `id` is a 29-bit identifier.
    pub extended: bool,
    /// Data, remote, FD or error frame.
    pub kind: FrameKind,
    /// Payload length in bytes (for remote frames: the requested length).
    pub len: u8,
    /// For classic frames of 8 bytes: a DLC of 9..=15 when one was given (`_X` suffix in candump).
    pub len8_dlc: Option<u8>,
    data: [u8; MAX_DATA],
}

impl Frame {
    /// A data frame (classic if `data.len() <= 8` and `fd` is false, otherwise CAN FD without flags).
    ///
    /// Returns `None` when the payload is too long for the kind or, for CAN FD, not a valid FD length.
    pub fn new(id: u32, extended: bool, data: &[u8], fd: bool) -> Option<Self> {
        let max_id = if extended { 0x1FFF_FFFF } else { 0x7FF };
        if id > max_id || data.len() > MAX_DATA {
            return None;
        }
        if fd {
            if !FD_LENGTHS.contains(&data.len()) {
                return None;
            }
        } else if data.len() > 8 {
            return None;
        }
        let mut buf = [0u8; MAX_DATA];
        buf[..data.len()].copy_from_slice(data);
        Some(Self {
            id,
            extended,
            kind: if fd { FrameKind::Fd { brs: false, esi: false } } else { FrameKind::Classic },
            len: data.len() as u8,
            len8_dlc: None,
            data: buf,
        })
    }

    /// A frame with every field given; used by readers that have validated the parts already.
    pub fn from_parts(id: u32, extended: bool, kind: FrameKind, data: &[u8], len8_dlc: Option<u8>) -> Option<Self> {
        let mut f = Self::new(id, extended, &[], false)?;
        if data.len() > MAX_DATA {
            return None;
        }
        f.kind = kind;
        f.data[..data.len()].copy_from_slice(data);
        f.len = data.len() as u8;
        f.len8_dlc = len8_dlc;
        Some(f)
    }

    /// A remote frame requesting `len` bytes.
    pub fn remote(id: u32, extended: bool, len: u8) -> Option<Self> {
        if len > 8 {
            return None;
        }
        let mut f = Self::new(id, extended, &[], false)?;
        f.kind = FrameKind::Remote;
        f.len = len;
        Some(f)
    }

    /// The payload (`len` bytes; empty for a remote frame).
    pub fn data(&self) -> &[u8] {
        match self.kind {
            FrameKind::Remote => &[],
            _ => &self.data[..self.len as usize],
        }
    }

    /// Whether this is a CAN FD frame.
    pub fn is_fd(&self) -> bool {
        matches!(self.kind, FrameKind::Fd { .. })
    }

    /// The DLC code for this frame's length (CAN FD mapping for FD frames).
    pub fn dlc(&self) -> u8 {
        if let Some(d) = self.len8_dlc {
            return d;
        }
        len_to_dlc(self.len as usize).unwrap_or(15)
    }
}

/// The smallest DLC whose length holds `len` bytes (CAN FD mapping); `None` above 64.
pub fn len_to_dlc(len: usize) -> Option<u8> {
    FD_LENGTHS.iter().position(|&l| l >= len).map(|p| p as u8)
}

/// The length a DLC code stands for in CAN FD (classic CAN: 9..=15 mean 8).
pub fn dlc_to_len(dlc: u8, fd: bool) -> usize {
    let dlc = (dlc & 0x0F) as usize;
    if fd { FD_LENGTHS[dlc] } else { dlc.min(8) }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn dlc_mapping_round_trips_every_fd_length() {
        for (dlc, &len) in FD_LENGTHS.iter().enumerate() {
            assert_eq!(len_to_dlc(len), Some(dlc as u8));
            assert_eq!(dlc_to_len(dlc as u8, true), len);
        }
        assert_eq!(len_to_dlc(9), Some(9));
        assert_eq!(len_to_dlc(33), Some(14));
        assert_eq!(len_to_dlc(65), None);
        assert_eq!(dlc_to_len(15, false), 8);
    }

    #[test]
    fn frame_rejects_bad_lengths_and_ids() {
        assert!(Frame::new(0x800, false, &[0; 8], false).is_none());
        assert!(Frame::new(0x2000_0000, true, &[0; 8], false).is_none());
        assert!(Frame::new(0x123, false, &[0; 9], false).is_none());
        assert!(Frame::new(0x123, false, &[0; 13], true).is_none());
        let f = Frame::new(0x123, false, &[0; 12], true).expect("valid fd frame");
        assert_eq!(f.dlc(), 9);
        assert_eq!(f.data().len(), 12);
    }
}
