//! Packs an `.fmu` (a zip): `modelDescription.xml` + `binaries/linux64/<modelIdentifier>.so`.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Packing errors, with the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: zip: {source}")]
    Zip { path: PathBuf, source: zip::result::ZipError },
}

/// Writes `fmu_path` from the XML text and the shared library at `so_path`.
pub fn pack_fmu(fmu_path: &Path, model_identifier: &str, xml: &str, so_path: &Path) -> Result<(), PackError> {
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
    z.start_file(format!("binaries/linux64/{model_identifier}.so"), opts).map_err(zerr)?;
    z.write_all(&so).map_err(io(fmu_path))?;
    z.finish().map_err(zerr)?;
    Ok(())
}

/// The cdylib `lib<crate>.so` built with the running executable: cargo writes it to
/// target/<profile>/deps/ (and links it to target/<profile>/ only when the library is built directly).
pub fn sibling_cdylib(lib_name: &str) -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    let name = format!("lib{lib_name}.so");
    [dir.join(&name), dir.join("deps").join(&name)].into_iter().find(|p| p.exists())
}
