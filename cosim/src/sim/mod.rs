//! The sensor simulator (work in progress).
