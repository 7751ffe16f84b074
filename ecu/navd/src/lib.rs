//! `navd`, the navigation ECU service, as a library its binary and tests share.
//!
//! The navigation core (`ecu`) is sans-IO; this crate holds what touches the outside: transports behind one
//! small trait per side, and the wire formats they speak. Each wire format is itself sans-IO (bytes in,
//! frames out) so it can be tested and fuzzed without a socket.

pub mod cannelloni;
pub mod config;
pub mod error;
pub mod events;
pub mod health;
pub mod inputs;
pub mod nmea;
pub mod nmea_out;
pub mod notify;
pub mod output;
pub mod persist;
pub mod pipeline;
pub mod rolling;
pub mod service;
pub mod transport;
pub mod units;
pub mod vss;

pub use error::Error;
