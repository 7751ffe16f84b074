//! Co-simulation harness: recorded drives, the sensor simulator, replay, the outage benchmark, and the
//! sensor characterisation tools.

pub mod charact;
pub mod sim;
