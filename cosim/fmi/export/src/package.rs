//! Packs an `.fmu` (a zip): `modelDescription.xml` + `binaries/<platform>/<modelIdentifier>.so`.

use std::io::Write;
use std::path::{Path, PathBuf};

/// FMI 2.0 platform folder of this build.
pub const PLATFORM_FMI2: &str = "linux64";
/// FMI 3.0 platform tuple of this build.
pub const PLATFORM_FMI3: &str = if cfg!(target_arch = "aarch64") { "aarch64-linux" } else { "x86_64-linux" };

/// Packing errors, with the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: zip: {source}")]
    Zip { path: PathBuf, source: zip::result::ZipError },
}

/// Writes `fmu_path` from the XML text and the shared library at `so_path`, placed at
/// `binaries/<platform>/<model_identifier>.so`.
pub fn pack_fmu(fmu_path: &Path, platform: &str, model_identifier: &str, xml: &str, so_path: &Path) -> Result<(), PackError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackError::Io { path, source }
    };
    let zerr = |source| PackError::Zip { path: fmu_path.to_path_buf(), source };
    let so = std::fs::read(so_path).map_err(io(so_path))?;
    let file = std::fs::File::create(fmu_path).map_err(io(fmu_path))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    z.start_file("modelDescription.xml", opts).map_err(zerr)?;
    z.write_all(xml.as_bytes()).map_err(io(fmu_path))?;
    z.start_file(format!("binaries/{platform}/{model_identifier}.so"), opts).map_err(zerr)?;
    z.write_all(&so).map_err(io(fmu_path))?;
    z.finish().map_err(zerr)?;
    Ok(())
}

/// The cdylib `lib<crate>.so` built with the running executable: cargo writes it to
/// target/<profile>/deps/ (and links it to target/<profile>/ only when the library is built directly).
/// Also looks one level up (test binaries live in deps/).
pub fn sibling_cdylib(lib_name: &str) -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    let name = format!("lib{lib_name}.so");
    let mut c = vec![dir.join(&name), dir.join("deps").join(&name)];
    if let Some(up) = dir.parent() {
        c.push(up.join(&name));
    }
    c.into_iter().find(|p| p.exists())
}
