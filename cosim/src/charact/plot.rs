//! IO adapter: the log-log Allan deviation plot with the fitted term lines (like thesis Fig. 3.5),
//! as PNG and SVG (plotters). Text needs a system sans-serif font (fontconfig; e.g. the Debian
//! package fonts-dejavu-core).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::charact::CharactError;
use crate::charact::allan::AllanPoint;
use crate::charact::identify::{NoiseFit, Term};

/// One curve to plot.
#[derive(Debug, Clone)]
pub struct AllanCurve {
    /// Legend label (e.g. "gyro x").
    pub label: String,
    /// Points.
    pub points: Vec<AllanPoint>,
    /// Optional fit whose term lines are drawn dashed.
    pub fit: Option<NoiseFit>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn err<E: std::fmt::Display>(e: E) -> CharactError {
    CharactError::Invalid(format!("plot: {e}"))
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, title: &str, unit: &str, curves: &[AllanCurve]) -> Result<(), CharactError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let all: Vec<&AllanPoint> = curves.iter().flat_map(|c| c.points.iter()).collect();
    if all.is_empty() {
        return Err(CharactError::Invalid("plot: no points".into()));
    }
    let x0 = all.iter().map(|p| p.tau_s).fold(f64::MAX, f64::min) / 1.5;
    let x1 = all.iter().map(|p| p.tau_s).fold(f64::MIN, f64::max) * 1.5;
    let y0 = all.iter().map(|p| p.adev * (1.0 - p.rel_err).max(0.2)).fold(f64::MAX, f64::min) / 1.5;
    let y1 = all.iter().map(|p| p.adev * (1.0 + p.rel_err)).fold(f64::MIN, f64::max) * 1.5;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("averaging time tau [s]")
        .y_desc(format!("Allan deviation [{unit}]"))
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(err)?;
    for (ci, c) in curves.iter().enumerate() {
        let color = COLORS[ci % COLORS.len()];
        chart
            .draw_series(LineSeries::new(c.points.iter().map(|p| (p.tau_s, p.adev)), color.stroke_width(2)))
            .map_err(err)?
            .label(c.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        chart
            .draw_series(c.points.iter().map(|p| {
                let lo = p.adev * (1.0 - p.rel_err).max(0.2);
                let hi = p.adev * (1.0 + p.rel_err);
                PathElement::new(vec![(p.tau_s, lo), (p.tau_s, hi)], color.stroke_width(1))
            }))
            .map_err(err)?;
        chart
            .draw_series(c.points.iter().map(|p| Circle::new((p.tau_s, p.adev), 3, color.filled())))
            .map_err(err)?;
        if let Some(fit) = &c.fit {
            let taus: Vec<f64> = (0..=60).map(|k| fit.tau_min_s * (fit.tau_max_s / fit.tau_min_s).powf(k as f64 / 60.0)).collect();
            for term in [Term::Quantization, Term::White, Term::BiasInstability, Term::RandomWalk, Term::GaussMarkovSigma] {
                if fit.get(term).is_none() {
                    continue;
                }
                let pts: Vec<(f64, f64)> = taus
                    .iter()
                    .filter_map(|t| fit.term_avar(term, *t).map(|v| (*t, v.sqrt())))
                    .filter(|(_, v)| *v >= y0 && *v <= y1)
                    .collect();
                chart.draw_series(DashedLineSeries::new(pts, 6, 4, color.mix(0.7).stroke_width(1))).map_err(err)?;
            }
            let model: Vec<(f64, f64)> = taus.iter().map(|t| (*t, fit.model_avar(*t).sqrt())).collect();
            chart
                .draw_series(LineSeries::new(model, BLACK.mix(0.6).stroke_width(1)))
                .map_err(err)?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `<prefix>.png` and `<prefix>.svg`. Dashed lines: the fitted terms (slopes -1, -1/2, 0,
/// +1/2, Gauss-Markov); thin black: the total model; error bars: the 1-sigma confidence.
pub fn plot_allan(prefix: &Path, title: &str, unit: &str, curves: &[AllanCurve]) -> Result<(), CharactError> {
    let png = prefix.with_extension("png");
    let svg = prefix.with_extension("svg");
    draw(BitMapBackend::new(&png, (1000, 700)).into_drawing_area(), title, unit, curves)?;
    draw(SVGBackend::new(&svg, (1000, 700)).into_drawing_area(), title, unit, curves)?;
    Ok(())
}
