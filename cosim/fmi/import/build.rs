//! Generates Rust bindings for the FMI 2.0 types and function-pointer types with bindgen from
//! `include/fmi2.h` (needs libclang: `apt-get install libclang-dev`).

fn main() {
    println!("cargo:rerun-if-changed=include/fmi2.h");
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap_or_else(|_| ".".into()));
    let b = bindgen::Builder::default()
        .header("include/fmi2.h")
        .allowlist_type("fmi2.*")
        .rustified_enum("fmi2Type")
        .derive_debug(true)
        .generate();
    match b {
        Ok(b) => {
            if let Err(e) = b.write_to_file(out.join("fmi2_bindings.rs")) {
                panic!("writing the FMI 2.0 bindings: {e}");
            }
        }
        Err(e) => panic!("bindgen on include/fmi2.h failed (is libclang-dev installed?): {e}"),
    }
}
