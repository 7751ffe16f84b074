//! DBC parsing and an f64 signal codec, and candump `-L` log reading and writing.
//!
//! Data flows one way through this crate: bytes of a log line become a [`Frame`], a frame becomes decoded
//! signal values through a per-id plan built once from the DBC, and values encode back into frames.
//!
//! - [`load`]: DBC bytes (UTF-8 or cp1252, CRLF) to text to the `can-dbc` AST, errors with file:line.
//! - [`build`]: AST to the runtime [`Database`] (layouts, multiplexing, value tables, attributes).
//! - [`layout`]: per-signal bit layout (Intel / Motorola sawtooth) as byte segments.
//! - [`codec`]: decode into a caller-owned [`DecodeBuf`] and encode, matching cantools 45.
//! - [`candump`]: the `candump -L` log format.

pub mod build;
pub mod candump;
pub mod codec;
pub mod error;
pub mod frame;
pub mod layout;
pub mod load;
pub mod model;

pub use codec::{DecodeBuf, EncodeOptions, Missing, OutOfRange, Raw};
pub use error::Error;
pub use frame::{Frame, FrameKind};
pub use load::{load_bytes, load_file, load_str};
pub use model::{ByteOrder, Database, Message, MuxCondition, Signal, ValueKind};
