//! `frames`, the sans-IO frames layer of the navigation ECU: the only code that turns received CAN frames
//! (and NMEA 0183 bytes) into the core's samples, and the core's estimates into the project's output
//! frames.
//!
//! ```text
//! frames --(dbc codec)--> decoded signals --(inputs::Mapper)--> samples --(ecu estimator)--> estimates
//!        --(output::OutputEncoder, calib::CalibEncoder, events::EventEncoder)--> frames
//! ```
//!
//! Sans-IO: no sockets, no files, no clock, no threads. Time is the frames' own receive stamps (integer
//! ns) given by the caller; DBCs come in as parsed databases (or as the embedded texts of [`dbc_text`]).
//! The service (`navd`) owns the transports, the live loop and persistence; the co-simulation, the
//! hardware-in-the-loop rig and the tests drive this same code, so what they measure is what the car gets.

pub mod calib;
pub mod config;
pub mod dbc_text;
pub mod drive_toml;
pub mod error;
pub mod events;
pub mod gnss_fix;
pub mod gnss_time;
pub mod health;
pub mod inputs;
pub mod nmea;
pub mod output;
pub mod pipeline;
pub mod rolling;
pub mod rotation;
pub mod stage;
pub mod units;

pub use error::Error;
