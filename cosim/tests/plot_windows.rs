//! The benchmark plots (cosim/src/plot.rs): every outage window can be plotted, and the SVG says what the
//! legend promises: truth and estimates in different colours, every legend swatch drawn in the style of
//! its line, the 3-sigma bounds inside the plot area (cut at the frame, never drawn along it).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench::{self, estimators};
use cosim::plot::{WindowChoice, plot_windows};
use cosim::sim::{SimConfig, profile::Profile, simulate};
use std::collections::BTreeSet;

/// The value of attribute `name` in an SVG start tag.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let i = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    tag[i..].split('"').next()
}

/// (stroke colour, stroke width, points) of every polyline.
fn polylines(svg: &str) -> Vec<(String, String, Vec<(f64, f64)>)> {
    svg.split("<polyline")
        .skip(1)
        .map(|t| {
            let t = &t[..t.find("/>").unwrap()];
            let pts = attr(t, "points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            (attr(t, "stroke").unwrap().to_uppercase(), attr(t, "stroke-width").unwrap_or("1").to_string(), pts)
        })
        .collect()
}

/// (top, bottom) pixel rows of the outage bands (one per panel).
fn bands(svg: &str) -> Vec<(f64, f64)> {
    svg.split("<rect")
        .skip(1)
        .map(|t| &t[..t.find("/>").unwrap()])
        .filter(|t| attr(t, "fill").is_some_and(|f| f.eq_ignore_ascii_case("#FFC8C8")))
        .map(|t| {
            let y: f64 = attr(t, "y").unwrap().parse().unwrap();
            (y, y + attr(t, "height").unwrap().parse::<f64>().unwrap())
        })
        .filter(|(a, b)| b - a > 50.0) // the bands, not the legend swatches
        .collect()
}

/// Every line style (colour, width) of a drawn series has a legend swatch (a 2-point horizontal line) of
/// the same style, and every swatch has a line.
fn assert_swatches_match(svg: &str, what: &str, series_colours: &[&str]) {
    let lines = polylines(svg);
    let is_swatch = |p: &[(f64, f64)]| p.len() == 2 && (p[0].1 - p[1].1).abs() < 1e-6 && (p[1].0 - p[0].0 - 20.0).abs() < 1e-6;
    let styles = |swatch: bool| -> BTreeSet<(String, String)> {
        lines.iter().filter(|(_, _, p)| is_swatch(p) == swatch && p.len() >= 2).map(|(c, w, _)| (c.clone(), w.clone())).collect()
    };
    let (series, swatches) = (styles(false), styles(true));
    for s in &swatches {
        assert!(series.contains(s), "{what}: legend swatch {s:?} matches no line ({series:?})");
    }
    for s in series_colours {
        assert!(swatches.iter().any(|(c, _)| c == s), "{what}: series colour {s} has no legend swatch ({swatches:?})");
    }
}

/// A fresh folder of this test under the system temp dir.
fn fresh_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("plot_windows_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn every_window_is_plotted_with_distinct_colours_matching_swatches_and_sigma_inside_the_frame() {
    let drive = simulate(&Profile::default_drive(), &SimConfig::default(), 1);
    let stream = bench::input_stream(&drive);
    let factory = estimators::by_names("fusion-ekf").unwrap().remove(0);
    let (_, tracks) = bench::run_with_stream(&drive, &stream, factory.as_ref()).unwrap();
    let n = tracks.windows.len();
    assert!(n >= 3, "{n} windows");
    let dir = fresh_dir("all");

    // all windows into one folder: the trajectory + one error plot per window, PNG and SVG each
    let files = plot_windows(&drive, "fusion-ekf", &tracks, &dir, &WindowChoice::All).unwrap();
    assert_eq!(files.len(), 2 + 2 * n, "{files:?}");
    assert!(files.iter().all(|f| f.is_file()));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2 + 2 * n);
    // one chosen window, by the name of its file
    let first = files.iter().map(|f| f.file_name().unwrap().to_string_lossy().into_owned()).find(|f| f.contains("_errors_")).unwrap();
    let spec = first.split("_errors_").nth(1).unwrap().trim_end_matches(".png").trim_end_matches(".svg").replace("s_at_", ":");
    let spec = spec.trim_end_matches('s');
    let one = fresh_dir("one");
    let chosen: WindowChoice = spec.parse().unwrap();
    assert_eq!(plot_windows(&drive, "fusion-ekf", &tracks, &one, &chosen).unwrap().len(), 4);
    let err = plot_windows(&drive, "fusion-ekf", &tracks, &one, &"45:1".parse().unwrap()).unwrap_err().to_string();
    assert!(err.contains("45:1") && err.contains("windows: "), "{err}");
    assert!("60-122".parse::<WindowChoice>().is_err());

    // trajectory: four series in four colours (truth, truth in outages, estimate, estimate in outages)
    let traj = std::fs::read_to_string(files.iter().find(|f| f.to_string_lossy().ends_with("_trajectory.svg")).unwrap()).unwrap();
    let colours: BTreeSet<String> = polylines(&traj).into_iter().filter(|(_, _, p)| p.len() > 2).map(|(c, _, _)| c).collect();
    for c in ["#000000", "#00AA00", "#0000FF", "#DC0000"] {
        assert!(colours.contains(c), "trajectory lacks colour {c}: {colours:?}");
    }
    assert!(traj.contains(&format!("each of the {} 60 s outages", tracks.windows.iter().filter(|(o, _)| o.length_s == 60).count())));
    assert_swatches_match(&traj, "trajectory", &["#000000", "#00AA00", "#0000FF", "#DC0000"]);

    // every error plot: sigma paths inside their panel's plot area, not along its frame
    let mut cut = 0;
    for f in files.iter().filter(|f| f.to_string_lossy().contains("_errors_") && f.extension().unwrap() == "svg") {
        let svg = std::fs::read_to_string(f).unwrap();
        assert_swatches_match(&svg, &f.display().to_string(), &["#0000FF", "#9600AA"]);
        let panels = bands(&svg);
        assert_eq!(panels.len(), 3, "{}: {panels:?}", f.display());
        let sigma: Vec<_> = polylines(&svg).into_iter().filter(|(c, _, p)| c == "#9600AA" && p.len() > 2).collect();
        assert!(!sigma.is_empty(), "{}: no 3-sigma line", f.display());
        for (_, _, pts) in &sigma {
            let (top, bottom) = *panels.iter().find(|(a, b)| pts[0].1 >= a - 1.0 && pts[0].1 <= b + 1.0).unwrap();
            for w in pts.windows(2) {
                assert!(w[1].1 >= top - 1.0 && w[1].1 <= bottom + 1.0, "{}: sigma point {:?} outside {top}..{bottom}", f.display(), w[1]);
                let on_edge = |y: f64| (y - top).abs() < 1.0;
                assert!(!(on_edge(w[0].1) && on_edge(w[1].1) && w[1].0 - w[0].0 > 2.0), "{}: sigma drawn along the frame at {:?}", f.display(), w);
            }
            cut += usize::from(pts.iter().any(|p| (p.1 - top).abs() < 1.0));
        }
    }
    eprintln!("{n} windows plotted; {cut} sigma paths cut at the top of the frame");
    let _ = (std::fs::remove_dir_all(&dir), std::fs::remove_dir_all(&one));
}
