//! Co-simulation harness: recorded drives, the sensor simulator, replay, the outage benchmark, and the
//! sensor characterisation tools.

pub mod bench;
pub mod check;
pub mod charact;
pub mod drive;
pub mod error;
pub mod events_eval;
pub mod geo;
pub mod plot;
pub mod replay;
pub mod sim;
