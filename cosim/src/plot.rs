//! Plots of a benchmark run (plotters, PNG and SVG):
//! - `<drive>_<est>_trajectory`: the truth (north/east in the local level frame at the first truth fix),
//!   the estimate with GNSS throughout, and for every 60 s outage window (30 s if none) the truth during
//!   the window (thick orange) and the estimate of that window's replay during the outage (red);
//! - `<drive>_<est>_errors`: for one outage replay (the first 60 s window, else the first window), the
//!   horizontal velocity error (km/h), horizontal position error (m) and heading error (deg) over time,
//!   with the estimator's 3-sigma bounds when it reports them, the outage shaded.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::bench::metrics::{TruthCtx, est_heading_deg};
use crate::bench::{Outage, Track, Tracks};
use crate::drive::Drive;
use crate::error::{CosimError, Result};
use crate::geo;

type Pts = Vec<(f64, f64)>;

fn perr(path: &Path, e: impl std::fmt::Display) -> CosimError {
    CosimError::Plot { path: path.into(), msg: e.to_string() }
}

fn bounds(series: &[&Pts]) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for s in series {
        for &(x, y) in s.iter() {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        return (0.0, 1.0, 0.0, 1.0);
    }
    let (dx, dy) = ((x1 - x0).max(1e-6) * 0.05, (y1 - y0).max(1e-6) * 0.05);
    (x0 - dx, x1 + dx, y0 - dy, y1 + dy)
}

fn track_en(ctx: &TruthCtx, tr: &Track, range: Option<&Outage>) -> Pts {
    tr.iter()
        .enumerate()
        .filter(|(i, _)| range.is_none_or(|o| ctx.t_ns[*i] >= o.start_ns && ctx.t_ns[*i] <= o.end_ns))
        .filter_map(|(_, e)| e.map(|e| ctx.ll.ned(&e.pos)).map(|p| (p.y, p.x)))
        .collect()
}

fn draw_trajectory<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    ctx: &TruthCtx,
    tracks: &Tracks,
) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let truth: Pts = ctx.pos_h.iter().map(|p| (p[1], p[0])).collect();
    let full = track_en(ctx, &tracks.no_outage, None);
    let len = if tracks.windows.iter().any(|(o, _)| o.length_s == 60) { 60 } else { 30 };
    let outs: Vec<(Pts, Pts)> = tracks
        .windows
        .iter()
        .filter(|(o, _)| o.length_s == len)
        .map(|(o, tr)| {
            let tw: Pts = ctx
                .t_ns
                .iter()
                .zip(&ctx.pos_h)
                .filter(|(t, _)| **t >= o.start_ns && **t <= o.end_ns)
                .map(|(_, p)| (p[1], p[0]))
                .collect();
            (tw, track_en(ctx, tr, Some(o)))
        })
        .collect();
    let mut all: Vec<&Pts> = vec![&truth, &full];
    for (a, b) in &outs {
        all.push(a);
        all.push(b);
    }
    let (mut x0, mut x1, mut y0, mut y1) = bounds(&all);
    // equal scales on both axes
    let (w, h) = root.dim_in_pixel();
    let (sx, sy) = ((x1 - x0) / f64::from(w.max(1)), (y1 - y0) / f64::from(h.max(1)));
    if sx > sy {
        let c = 0.5 * (y0 + y1);
        let half = 0.5 * sx * f64::from(h);
        (y0, y1) = (c - half, c + half);
    } else {
        let c = 0.5 * (x0 + x1);
        let half = 0.5 * sy * f64::from(w);
        (x0, x1) = (c - half, c + half);
    }
    let mut ch = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    ch.configure_mesh().x_desc("east (m)").y_desc("north (m)").draw().map_err(|e| e.to_string())?;
    ch.draw_series(LineSeries::new(truth, BLACK.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("truth")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    ch.draw_series(LineSeries::new(full, BLUE.stroke_width(1)))
        .map_err(|e| e.to_string())?
        .label("estimate, GNSS on")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    for (k, (tw, ew)) in outs.into_iter().enumerate() {
        let a = ch.draw_series(LineSeries::new(tw, RGBColor(255, 165, 0).stroke_width(5))).map_err(|e| e.to_string())?;
        if k == 0 {
            a.label(format!("truth in a {len} s outage"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(255, 165, 0).stroke_width(5)));
        }
        let b = ch.draw_series(LineSeries::new(ew, RED.stroke_width(2))).map_err(|e| e.to_string())?;
        if k == 0 {
            b.label("estimate in the outage").legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        }
    }
    ch.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

struct ErrSeries {
    vel: Pts,
    vel3: Pts,
    pos: Pts,
    pos3: Pts,
    head: Pts,
    head3: Pts,
}

fn error_series(ctx: &TruthCtx, tr: &Track, t0_ns: i64) -> ErrSeries {
    let mut s = ErrSeries { vel: vec![], vel3: vec![], pos: vec![], pos3: vec![], head: vec![], head3: vec![] };
    for (i, e) in tr.iter().enumerate() {
        let Some(e) = e else { continue };
        let t = (ctx.t_ns[i] - t0_ns) as f64 * 1e-9;
        let p = ctx.ll.ned(&e.pos);
        let v = ctx.ll.vel(&e.pos, &e.vel_ned_mps);
        let (pt, vt) = (ctx.pos_h[i], ctx.vel_h[i]);
        s.vel.push((t, (v.x - vt[0]).hypot(v.y - vt[1]) * 3.6));
        s.pos.push((t, (p.x - pt[0]).hypot(p.y - pt[1])));
        if let Some(sv) = e.vel_sigma_ned_mps {
            s.vel3.push((t, 3.0 * sv.x.hypot(sv.y) * 3.6));
        }
        if let Some(sp) = e.pos_sigma_ned_m {
            s.pos3.push((t, 3.0 * sp.x.hypot(sp.y)));
        }
        if vt[0].hypot(vt[1]) > 2.0
            && let (Some(ht), Some(he)) = (ctx.heading_deg[i], est_heading_deg(e))
        {
            s.head.push((t, geo::wrap_deg_180(he - ht)));
            if let Some(sh) = e.heading_sigma_deg {
                s.head3.push((t, 3.0 * sh));
            }
        }
    }
    s
}

fn draw_errors<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    s: &ErrSeries,
    outage: (f64, f64),
    xr: (f64, f64),
) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((3, 1));
    let neg = |v: &Pts| v.iter().map(|&(t, y)| (t, -y)).collect::<Pts>();
    let head3n = neg(&s.head3);
    let specs: [(&str, &Pts, &Pts, Option<&Pts>, bool); 3] = [
        ("|dV| horizontal (km/h)", &s.vel, &s.vel3, None, false),
        ("|dP| horizontal (m)", &s.pos, &s.pos3, None, false),
        ("heading error (deg)", &s.head, &s.head3, Some(&head3n), true),
    ];
    for (area, (name, data, b3, b3n, signed)) in panels.iter().zip(specs) {
        // common time axis; the value axis from the errors (the 3-sigma bounds are clipped to it, an
        // initial 180-deg heading sigma must not flatten the plot)
        let (x0, x1) = xr;
        let (_, _, mut y0, mut y1) = bounds(&[data]);
        if signed {
            let m = y0.abs().max(y1.abs()).max(1.0);
            (y0, y1) = (-m, m);
        } else {
            y0 = 0.0;
            y1 = y1.max(1.0);
        }
        let clip = |v: &Pts| v.iter().map(|&(t, y)| (t, y.clamp(y0, y1))).collect::<Pts>();
        let (b3, b3n) = (&clip(b3), b3n.map(clip));
        let mut ch = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        ch.configure_mesh().x_desc("time from start (s)").y_desc(name).draw().map_err(|e| e.to_string())?;
        ch.draw_series(std::iter::once(Rectangle::new(
            [(outage.0.max(x0), y0), (outage.1.min(x1), y1)],
            RGBColor(255, 200, 200).mix(0.5).filled(),
        )))
        .map_err(|e| e.to_string())?
        .label("GNSS outage")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], RGBColor(255, 200, 200).filled()));
        ch.draw_series(LineSeries::new(data.clone(), BLUE.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label("error")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
        if !b3.is_empty() {
            ch.draw_series(LineSeries::new(b3.clone(), BLACK.stroke_width(1)))
                .map_err(|e| e.to_string())?
                .label("3 sigma (estimator)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
            if let Some(n) = &b3n {
                ch.draw_series(LineSeries::new(n.clone(), BLACK.stroke_width(1))).map_err(|e| e.to_string())?;
            }
        }
        ch.configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

fn slug(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect()
}

/// Writes the trajectory and error plots of one estimator on one drive, PNG and SVG; returns the files.
pub fn plot_all(drive: &Drive, estimator: &str, tracks: &Tracks, dir: &Path) -> Result<Vec<PathBuf>> {
    let ctx = TruthCtx::new(&drive.truth);
    let base = format!("{}_{}", slug(&drive.meta.name), slug(estimator));
    let mut files = Vec::new();
    let title = format!("{} - {estimator}", drive.meta.name);
    for ext in ["png", "svg"] {
        let p = dir.join(format!("{base}_trajectory.{ext}"));
        if ext == "png" {
            let root = BitMapBackend::new(&p, (1000, 900)).into_drawing_area();
            draw_trajectory(&root, &title, &ctx, tracks).map_err(|e| perr(&p, e))?;
        } else {
            let root = SVGBackend::new(&p, (1000, 900)).into_drawing_area();
            draw_trajectory(&root, &title, &ctx, tracks).map_err(|e| perr(&p, e))?;
        }
        files.push(p);
    }
    let pick = tracks.windows.iter().find(|(o, _)| o.length_s == 60).or_else(|| tracks.windows.first());
    if let Some((o, tr)) = pick {
        let t0 = ctx.t_ns.first().copied().unwrap_or(0);
        let s = error_series(&ctx, tr, t0);
        let out = ((o.start_ns - t0) as f64 * 1e-9, (o.end_ns - t0) as f64 * 1e-9);
        let title = format!("{title}: errors, {} s outage from {:.0} s", o.length_s, out.0);
        let (x0, x1, _, _) = bounds(&[&s.pos]);
        for ext in ["png", "svg"] {
            let p = dir.join(format!("{base}_errors.{ext}"));
            if ext == "png" {
                let root = BitMapBackend::new(&p, (1100, 1000)).into_drawing_area();
                draw_errors(&root, &title, &s, out, (x0, x1)).map_err(|e| perr(&p, e))?;
            } else {
                let root = SVGBackend::new(&p, (1100, 1000)).into_drawing_area();
                draw_errors(&root, &title, &s, out, (x0, x1)).map_err(|e| perr(&p, e))?;
            }
            files.push(p);
        }
    }
    Ok(files)
}
