//! Hardware-in-the-loop tools for real CAN benches.
//!
//! Nothing is implemented here yet: `hil latency`, `hil busload`, `hil record` and `hil replay` are the
//! open work of the SocketCAN issue. The crate exists so the workspace has its final shape.
