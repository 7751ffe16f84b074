//! DBC parsing and an f64 signal codec, and candump `-L` log reading and writing.
//!
//! Data flows one way through this crate: bytes of a log line become a [`Frame`], a frame becomes decoded
//! signal values through a per-id plan built once from the DBC, and values encode back into frames.

pub mod candump;
pub mod error;
pub mod frame;

pub use error::Error;
pub use frame::{Frame, FrameKind};
