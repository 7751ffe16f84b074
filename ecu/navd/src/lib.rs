//! `navd`, the navigation ECU service, as a library its binary and tests share.
//!
//! The navigation core (`ecu`) and the frames layer (`frames`: frames to samples, estimates to frames)
//! are sans-IO; the transports (SocketCAN, cannelloni UDP, the in-memory bus, NMEA streams, the monotonic
//! clock) are the `transport` crate, which `hil` uses without this one. This crate holds the rest of what
//! touches the outside: the service loop over those transports, the live loop, persistence, the
//! configuration file, the NMEA and VSS outputs and sd_notify.
//!
//! The frames layer's modules are re-exported under their old paths (`navd::inputs`, `navd::pipeline`,
//! ...), so code written against them keeps compiling. The transports are not re-exported: their users
//! (this crate, hil, the co-simulation's replay) depend on the `transport` crate itself.

pub mod config;
pub mod error;
pub mod events;
pub mod nmea_out;
pub mod notify;
pub mod persist;
pub mod service;
pub mod vss;

pub use frames::{calib, health, inputs, nmea, output, pipeline, rolling, units};

pub use error::Error;
