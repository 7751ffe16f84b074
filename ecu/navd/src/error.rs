//! The one error type of the `navd` library.

/// What can go wrong in the service's adapters, with the context needed to act on it.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum Error {
    /// A cannelloni datagram that does not decode.
    #[error("cannelloni datagram (seq {seq:?}, frame {frame_index}, byte {offset}): {reason}")]
    Cannelloni {
        /// Sequence number from the header, when the header was complete.
        seq: Option<u8>,
        /// Index of the frame being decoded when the error was found.
        frame_index: u16,
        /// Byte offset into the datagram.
        offset: usize,
        /// What is wrong.
        reason: &'static str,
    },
}
