//! Hardware-in-the-loop tools for CAN benches (the `hil` binary): frame-in to frame-out latency of a
//! running `navd`, bus load, recording and real-time replay of drives, and a cannelloni UDP bridge.
//!
//! The arithmetic is sans-IO and tested here: bit counts with stuffing ([`bits`]), bus load
//! ([`busload`]), latency statistics and histograms ([`histogram`], [`svg`]), stimulus/response matching
//! ([`matching`]), the injected frames ([`stimulus`]) and the drive folder format ([`drive`]). The binary
//! (src/main.rs and src/cmd/) does the SocketCAN and UDP IO through the `transport` crate (the transports
//! navd reads its buses with, without the service itself); it is tested on real vcan interfaces by
//! hil/tests/vcan.rs (tests/vcan/suite.sh).

pub mod bits;
pub mod busload;
pub mod drive;
pub mod error;
pub mod histogram;
pub mod matching;
pub mod stimulus;
pub mod svg;

pub use error::Error;
