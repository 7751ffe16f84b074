//! Generates Rust bindings for the FMI 2.0 and FMI 3.0 types and function-pointer types with bindgen
//! from `include/fmi2.h` and `include/fmi3.h` (needs libclang: `apt-get install libclang-dev`).

fn generate(header: &str, allow: &str, enum_: &str, out: &std::path::Path) {
    println!("cargo:rerun-if-changed={header}");
    let b = bindgen::Builder::default()
        .header(header)
        .allowlist_type(allow)
        .rustified_enum(enum_)
        .derive_debug(true)
        .generate();
    match b {
        Ok(b) => {
            if let Err(e) = b.write_to_file(out) {
                panic!("writing the bindings of {header}: {e}");
            }
        }
        Err(e) => panic!("bindgen on {header} failed (is libclang-dev installed?): {e}"),
    }
}

fn main() {
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap_or_else(|_| ".".into()));
    generate("include/fmi2.h", "fmi2.*", "fmi2Type", &out.join("fmi2_bindings.rs"));
    generate("include/fmi3.h", "fmi3.*", "fmi3NoSuchEnum", &out.join("fmi3_bindings.rs"));
    // The tests link two FMU crates as rlibs (fmi-filter, a dependency, and fmi-plant, the dev-dependency
    // that makes cargo build the plant's cdylib), and both carry the same `no_mangle` FMI symbols
    // (`fmi2DoStep`, ...). Whether the linker pulls both objects depends on how rustc splits codegen units
    // (it did with CARGO_INCREMENTAL=0 and in release), so the tests accept the duplicates. They never call
    // those symbols: every FMU is loaded from its own .so with libloading, and an executable does not export
    // its symbols to the libraries it opens. The library and binaries link one FMU crate only.
    println!("cargo:rustc-link-arg-tests=-Wl,--allow-multiple-definition");
}
