//! The navigation core: sans-IO estimators. Timestamped samples in, estimates out; no sockets, no clock,
//! no threads, no allocation per step, deterministic.

pub mod attitude;
pub mod denoise;
