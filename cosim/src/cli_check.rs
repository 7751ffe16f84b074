//! Loading a drive for the CLI with the drive check (`cosim::check`) run first, and `cosim check DRIVE`.

use std::path::Path;

use anyhow::{Context, Result, bail};

use cosim::check::{self, Report};
use cosim::drive::{Drive, csv_io, recorded};
use cosim::sim::{Profile, SimConfig, simulate};

/// `cosim check`: the drive check alone.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// A generic CSV drive folder, a recorded drive folder (with sensors.log), or `sim:thesis[:SEED]` /
    /// `sim:default[:SEED]`.
    pub drive: String,
    /// Treat warnings as errors.
    #[arg(long)]
    pub strict: bool,
    /// Also print what was measured where nothing was wrong (`ok:` lines).
    #[arg(long, short)]
    pub verbose: bool,
}

/// Exit codes of `cosim check`.
pub const EXIT_PASSED: u8 = 0;
/// The drive has errors (or warnings with `--strict`).
pub const EXIT_FAILED: u8 = 1;
/// The drive could not be read at all (a missing file, a CSV or TOML syntax error). 2 is clap's usage error.
pub const EXIT_UNREADABLE: u8 = 3;

/// Reads a drive without checking it: the samples of a generic CSV folder in file order, with their
/// sources (the check needs both).
fn read(spec: &str) -> Result<(Drive, Option<csv_io::Sources>)> {
    if let Some(rest) = spec.strip_prefix("sim:") {
        let mut it = rest.split(':');
        let p = match it.next() {
            Some("thesis") => Profile::thesis(),
            Some("default") => Profile::default_drive(),
            other => bail!("unknown simulated profile {other:?} (thesis, default)"),
        };
        let seed = match it.next() {
            Some(s) => s.parse().with_context(|| format!("bad seed in {spec}"))?,
            None => 1,
        };
        return Ok((simulate(&p, &SimConfig::default(), seed), None));
    }
    let p = Path::new(spec);
    if p.join("sensors.log").exists() {
        return Ok((recorded::read_recorded(p).with_context(|| format!("reading recorded drive {spec}"))?, None));
    }
    let raw = csv_io::read_drive_raw(p).with_context(|| format!("reading drive {spec}"))?;
    Ok((raw.drive, Some(raw.sources)))
}

/// Prints the findings on stderr, one line each, prefixed with the drive.
pub fn print_findings(spec: &str, r: &Report) {
    for f in &r.findings {
        eprintln!("{spec}: {f}");
    }
}

/// Fails when the report does not pass.
pub fn verdict(spec: &str, r: &Report, strict: bool) -> Result<()> {
    if r.passes(strict) {
        return Ok(());
    }
    let why = if strict && r.count(check::Level::Error) == 0 { " (--strict: warnings are errors)" } else { "" };
    bail!("drive {spec} fails the drive check: {}{why}; see the lines above (`cosim check {spec}` lists them)", r.summary())
}

/// Checks a drive that is already in memory (an import): prints the findings, fails on errors, applies
/// what the check fixes.
pub fn check_in_memory(spec: &str, d: &mut Drive, strict: bool) -> Result<()> {
    let r = check::check_and_fix(d, None);
    print_findings(spec, &r);
    verdict(spec, &r, strict)
}

/// Reads and checks a drive: prints the findings on stderr, fails on errors (on warnings too with
/// `strict`), applies what the check fixes, and returns the drive sorted by time.
pub fn load_checked(spec: &str, strict: bool) -> Result<Drive> {
    let (mut d, sources) = read(spec)?;
    let r = check::check_and_fix(&mut d, sources.as_ref());
    print_findings(spec, &r);
    verdict(spec, &r, strict)?;
    d.sort_by_time();
    Ok(d)
}

/// `cosim check DRIVE`: the findings on stdout, then a verdict line; returns the exit code.
pub fn run(a: &CheckArgs) -> u8 {
    let (mut d, sources) = match read(&a.drive) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{}: cannot be read: {e:#}", a.drive);
            return EXIT_UNREADABLE;
        }
    };
    let r = check::check_and_fix(&mut d, sources.as_ref());
    if a.verbose {
        for m in &r.measured {
            println!("ok: {m}");
        }
    }
    for f in &r.findings {
        println!("{f}");
    }
    let pass = r.passes(a.strict);
    let strict = if a.strict { " (--strict: warnings are errors)" } else { "" };
    println!("{}: {} ({}){strict}", a.drive, if pass { "passed" } else { "FAILED" }, r.summary());
    if pass { EXIT_PASSED } else { EXIT_FAILED }
}
