//! Golden test on a real drive: the fusion filter (per-vehicle configuration
//! `docs/fusion/configs/rtklibexplorer-drive0708.toml`) replayed on the first 160 s of the raw
//! rtklibexplorer drive0708 (`../shared/drives`, read directly, see `fusion_drive/rtk_raw.rs`) with the
//! benchmark's first 30 s outage (first GNSS epoch + 120 s). The rounded 1 Hz trace of the estimates
//! must equal `tests/fusion_golden/rtk_drive0708.txt` (decoded estimates only, no raw data) and two
//! replays must be bit-identical. The accuracy of this window against the RTK truth is measured by the
//! benchmark's own metrics in `cosim/tests/fusion_vehicle_rtk_window.rs` (same drive span, configuration
//! and window), which bounds it.
//! Regenerate after an intended change: `FUSION_BLESS=1 cargo test -p ecu --test fusion_golden_rtk`.
//! Without `../shared`: loud SKIPPED.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod fusion_drive;

use ecu::{EstimatorConfig, EstimatorKind, Sample, build};
use fusion_drive::{Window, golden_line, replay};
use std::path::Path;

fn shared_drive() -> Option<std::path::PathBuf> {
    shared_data::path("the rtk golden test's drive", "drives/rtklibexplorer-drive0708/imu_1934_gpst.csv").and_then(|p| p.parent().map(Path::to_path_buf))
}

fn config() -> EstimatorConfig {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/fusion/configs/rtklibexplorer-drive0708.toml");
    toml::from_str::<ecu::FilterFile>(&std::fs::read_to_string(p).unwrap()).unwrap().filter
}

#[test]
fn rtk_drive_replay_matches_snapshot() {
    let Some(dir) = shared_drive() else { return };
    let d = fusion_drive::rtk_raw::load(&dir, 243_258.5 + 160.0);
    let first_gnss = d.stream.iter().find_map(|s| if let Sample::Gnss(g) = s { Some(g.t_ns) } else { None }).unwrap();
    let w = Window { length_s: 30, start_ns: first_gnss + 120_000_000_000, end_ns: first_gnss + 150_000_000_000 };
    let cfg = config();
    let run = || {
        let mut e = build(EstimatorKind::FusionEkf, &cfg).unwrap();
        replay(e.as_mut(), &d, Some(w), None)
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b, "two replays differ");
    // 1 Hz trace: the estimate at every 4th truth epoch (truth is the 4 Hz RTK solution)
    let mut text = String::from(fusion_drive::GOLDEN_HEADER);
    for e in a.iter().step_by(4).flatten() {
        text += &golden_line(e);
    }
    fusion_drive::check_snapshot(&text, "rtk_drive0708.txt");
}

#[test]
fn raw_reader_mounting_matches_the_importer() {
    // to_vehicle of `cosim import` for this drive (drive.toml), first row and last row
    let m = fusion_drive::rtk_raw::to_vehicle();
    let want = [[-0.988_660_423_205_059_5, -0.093_239_485_885_500_09, 0.117_715_614_341_514_13], [-0.118_230_661_329_233_27, 0.0, -0.992_986_158_373_646_2]];
    for j in 0..3 {
        assert!((m[(0, j)] - want[0][j]).abs() < 1e-12);
        assert!((m[(2, j)] - want[1][j]).abs() < 1e-12);
    }
}
