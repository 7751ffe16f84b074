//! The one error type of the `navd` library.

/// What can go wrong in the service's adapters, with the context needed to act on it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The configuration is wrong: `key` names what (after `file:line:column: ` when the configuration
    /// was read from a file), `reason` gives the value and what was expected.
    #[error("{}", frames::error::config_message(key, reason))]
    Config {
        /// The key (a dotted path, e.g. `inputs.imu.accel.unit`).
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An operating-system call failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done, naming the device or file.
        what: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A transport (SocketCAN, cannelloni UDP, in-memory bus, NMEA stream) failed; the error names the
    /// interface, address or device.
    #[error(transparent)]
    Transport(#[from] transport::Error),
}

/// The frames layer's errors are configuration errors: they become [`Error::Config`] with the same key
/// and reason, so a caller matching on it sees them as before the layer was a crate of its own.
impl From<frames::Error> for Error {
    fn from(e: frames::Error) -> Self {
        match e {
            frames::Error::Config { key, reason } => Error::Config { key, reason },
        }
    }
}
