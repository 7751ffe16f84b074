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
    #[error("lib{name}.so not found next to this program; pass --lib")]
    NoLibrary { name: String },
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
/// target/<profile>/deps/ (and copies it to target/<profile>/ only when the library is built directly,
/// so that copy can be older than the library `cargo run --bin` has just rebuilt in deps/). Also looks
/// one level up (test binaries live in deps/). Of the copies found, the most recently modified.
pub fn sibling_cdylib(lib_name: &str) -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    let name = format!("lib{lib_name}.so");
    let mut c = vec![dir.join(&name), dir.join("deps").join(&name)];
    if let Some(up) = dir.parent() {
        c.push(up.join(&name));
    }
    c.into_iter().filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p))).max_by_key(|(t, _)| *t).map(|(_, p)| p)
}

/// Writes `<id>.fmu` (FMI 2.0) and `<id>_fmi3.fmu` (FMI 3.0) into `out_dir` (created) from one shared
/// library and one variable table, plus the FMI 2.0 `modelDescription.xml` beside them for reading.
/// Returns the two archive paths.
pub fn write_fmus(
    out_dir: &Path,
    so_path: &Path,
    info: &crate::ModelInfo,
    vars: &[crate::Var],
) -> Result<[PathBuf; 2], PackError> {
    std::fs::create_dir_all(out_dir).map_err(|source| PackError::Io { path: out_dir.to_path_buf(), source })?;
    let id = info.model_identifier;
    let xml2 = crate::xml::fmi2(info, vars);
    let md = out_dir.join(format!("{id}_modelDescription.xml"));
    std::fs::write(&md, &xml2).map_err(|source| PackError::Io { path: md, source })?;
    let fmu2 = out_dir.join(format!("{id}.fmu"));
    pack_fmu(&fmu2, PLATFORM_FMI2, id, &xml2, so_path)?;
    let fmu3 = out_dir.join(format!("{id}_fmi3.fmu"));
    pack_fmu(&fmu3, PLATFORM_FMI3, id, &crate::xml::fmi3(info, vars), so_path)?;
    Ok([fmu2, fmu3])
}

/// Command line of the FMUs' build commands (`build-fmu`, `build-filter-fmu`).
#[derive(Debug, clap::Parser)]
pub struct BuildArgs {
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    /// The shared library to pack (default: the crate's cdylib next to this program).
    #[arg(long)]
    pub lib: Option<PathBuf>,
}

/// The body of a build command: parses [`BuildArgs`] from the command line, finds `lib<lib_name>.so`
/// unless `--lib` is given, and writes both archives with [`write_fmus`].
pub fn build_command(lib_name: &str, info: &crate::ModelInfo, vars: &[crate::Var]) -> Result<[PathBuf; 2], PackError> {
    let a = <BuildArgs as clap::Parser>::parse();
    let so = match a.lib {
        Some(p) => p,
        None => sibling_cdylib(lib_name).ok_or_else(|| PackError::NoLibrary { name: lib_name.to_string() })?,
    };
    write_fmus(&a.out, &so, info, vars)
}
