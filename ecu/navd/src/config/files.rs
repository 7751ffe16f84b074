//! Reading the configuration and DBC files: regular files only, at most a bound. A FIFO would block
//! start-up, `/dev/zero` would be read until memory runs out; both are refused before any byte is read.

use std::io::Read;
use std::path::Path;

/// The largest configuration file read, bytes (a full car is a few KiB).
pub const MAX_CONFIG_BYTES: u64 = 1024 * 1024;

/// The largest DBC file read, bytes (the largest opendbc files are about 1 MiB).
pub const MAX_DBC_BYTES: u64 = 32 * 1024 * 1024;

/// Why a file was not read.
#[derive(Debug)]
pub enum ReadError {
    /// The operating system refused (missing, permission...).
    Io(std::io::Error),
    /// It is a directory, FIFO, device or socket.
    NotRegular(&'static str),
    /// It is larger than the bound: (its size, the bound).
    TooLarge(u64, u64),
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Io(e) => write!(f, "{e}"),
            Self::NotRegular(kind) => write!(f, "is {kind}; expected a regular file"),
            Self::TooLarge(len, max) => write!(f, "is {len} bytes or more; expected at most {max} bytes"),
        }
    }
}

/// What a file that is not a regular one is, in words (for the errors of the config and state files).
pub fn kind_of(ft: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if ft.is_dir() {
        "a directory"
    } else if ft.is_symlink() {
        "a symbolic link"
    } else if ft.is_fifo() {
        "a FIFO"
    } else if ft.is_char_device() || ft.is_block_device() {
        "a device"
    } else if ft.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Reads a regular file of at most `max` bytes. It is opened without blocking (a FIFO returns at once and
/// is refused), checked with `fstat` on the open file, and read at most `max + 1` bytes far.
pub fn read_bounded(path: &Path, max: u64) -> Result<Vec<u8>, ReadError> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(nix::fcntl::OFlag::O_NONBLOCK.bits())
        .open(path)
        .map_err(ReadError::Io)?;
    let meta = file.metadata().map_err(ReadError::Io)?;
    if !meta.file_type().is_file() {
        return Err(ReadError::NotRegular(kind_of(meta.file_type())));
    }
    if meta.len() > max {
        return Err(ReadError::TooLarge(meta.len(), max));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max + 1).read_to_end(&mut bytes).map_err(ReadError::Io)?;
    if bytes.len() as u64 > max {
        return Err(ReadError::TooLarge(bytes.len() as u64, max));
    }
    Ok(bytes)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn special_and_large_files_are_refused_unread() {
        assert!(matches!(read_bounded(Path::new("/dev/zero"), 1024), Err(ReadError::NotRegular("a device"))));
        assert!(matches!(read_bounded(Path::new("/"), 1024), Err(ReadError::NotRegular("a directory"))));
        let dir = std::env::temp_dir().join(format!("navd-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let big = dir.join("big.dbc");
        std::fs::write(&big, vec![b' '; 2048]).unwrap();
        assert!(matches!(read_bounded(&big, 1024), Err(ReadError::TooLarge(2048, 1024))));
        assert_eq!(read_bounded(&big, 2048).unwrap().len(), 2048);
        let fifo = dir.join("fifo");
        let _ = std::fs::remove_file(&fifo);
        nix::unistd::mkfifo(&fifo, nix::sys::stat::Mode::S_IRWXU).unwrap();
        assert!(matches!(read_bounded(&fifo, 1024), Err(ReadError::NotRegular("a FIFO"))));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
