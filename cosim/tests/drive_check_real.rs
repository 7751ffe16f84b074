//! The two real drives of ../shared/drives pass the drive check with no error, both as imported (in
//! memory) and written as generic CSV folders and read back (columns and line numbers included), and
//! their `to_vehicle` is used as imported (exact rotations: the check changes nothing). Loudly skipped
//! when ../shared is absent.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use cosim::check::{self, Level};
use cosim::drive::csv_io::{read_drive_raw, write_drive};
use cosim::drive::{Drive, import_comma, import_rtk};

fn shared(sub: &str) -> Option<PathBuf> {
    shared_data::path("real drives for the drive check", &format!("drives/{sub}"))
}

fn passes(d: &Drive, tag: &str) {
    let mut mem = d.clone();
    let r = check::check_and_fix(&mut mem, None);
    for f in &r.findings {
        eprintln!("{tag} (import): {f}");
    }
    for m in &r.measured {
        eprintln!("{tag} (import) measured: {m}");
    }
    assert!(r.measured.len() >= 8, "{:#?}", r.measured);
    assert_eq!(r.count(Level::Error), 0, "{:#?}", r.findings);
    assert_eq!(&mem, d, "the check changed the imported drive");
    let dir = std::env::temp_dir().join(format!("cosim-check-real-{tag}-{}", std::process::id()));
    write_drive(d, &dir).unwrap();
    let mut raw = read_drive_raw(&dir).unwrap();
    let before = raw.drive.meta.clone();
    let r = check::check_and_fix(&mut raw.drive, Some(&raw.sources));
    for f in &r.findings {
        eprintln!("{tag} (folder): {f}");
    }
    assert_eq!(r.count(Level::Error), 0, "{:#?}", r.findings);
    assert_eq!(raw.drive.meta, before);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn comma2k19_passes_the_check() {
    let Some(src) = shared("comma2k19-rav4-seg40") else { return };
    passes(&import_comma::import(&src).unwrap(), "comma2k19");
}

#[test]
fn rtklibexplorer_passes_the_check() {
    let Some(src) = shared("rtklibexplorer-drive0708") else { return };
    passes(&import_rtk::import(&src).unwrap(), "rtklibexplorer");
}
