//! The latency histogram as a small standalone SVG figure (no plotting dependency): bars per log-spaced
//! bin, the p50/p99/max marked, and a caption naming where the figure came from (kernel, emulation).

use crate::histogram::{Histogram, Stats};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// An SVG document of `h` with `stats`, titled `title` with the caption `caption`.
pub fn histogram_svg(h: &Histogram, stats: &Stats, title: &str, caption: &str) -> String {
    let (w, ht, left, right, top, bottom) = (760.0, 400.0, 70.0, 20.0, 50.0, 90.0);
    let pw = w - left - right;
    let ph = ht - top - bottom;
    let n = h.counts.len().max(1) as f64;
    let peak = h.counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{ht}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{}\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">{}</text>\n",
        w / 2.0,
        esc(title)
    );
    let bw = pw / n;
    for (i, &c) in h.counts.iter().enumerate() {
        let bh = ph * c as f64 / peak;
        let x = left + i as f64 * bw;
        s.push_str(&format!(
            "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"#4477aa\"><title>{:.1}-{:.1} us: {c}</title></rect>\n",
            top + ph - bh,
            (bw - 1.0).max(0.5),
            h.edges_ns[i] as f64 / 1e3,
            h.edges_ns[i + 1] as f64 / 1e3
        ));
    }
    // Axes and labels: the edge of every other bin, in microseconds.
    s.push_str(&format!(
        "<line x1=\"{left}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{left}\" y1=\"{top}\" x2=\"{left}\" y2=\"{}\" stroke=\"black\"/>\n",
        top + ph,
        left + pw,
        top + ph,
        top + ph
    ));
    let step = (h.edges_ns.len() / 12).max(1);
    for (i, e) in h.edges_ns.iter().enumerate().step_by(step) {
        let x = left + i as f64 * bw;
        s.push_str(&format!(
            "<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"end\" transform=\"rotate(-45 {x:.1} {:.1})\">{:.0}</text>\n",
            top + ph + 14.0,
            top + ph + 14.0,
            *e as f64 / 1e3
        ));
    }
    s.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">latency, us (log bins)</text>\n\
         <text x=\"16\" y=\"{}\" transform=\"rotate(-90 16 {})\" text-anchor=\"middle\">epochs</text>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"end\">{} epochs: p50 {:.0} us, p99 {:.0} us, max {:.0} us (peak bin {peak})</text>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"11\">{}</text>\n</svg>\n",
        left + pw / 2.0,
        top + ph + 58.0,
        top + ph / 2.0,
        top + ph / 2.0,
        left + pw,
        top + 14.0,
        stats.count,
        stats.p50_ns as f64 / 1e3,
        stats.p99_ns as f64 / 1e3,
        stats.max_ns as f64 / 1e3,
        w / 2.0,
        ht - 8.0,
        esc(caption)
    ));
    s
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn one_bar_per_bin_and_the_caption() {
        let v = [1_000, 2_000, 2_100, 50_000];
        let h = Histogram::log(&v, 5);
        let svg = histogram_svg(&h, &Stats::of(&v).unwrap(), "t <1>", "QEMU TCG guest, kernel 6.1");
        assert_eq!(svg.matches("<rect x=").count(), h.counts.len());
        assert!(svg.contains("QEMU TCG guest, kernel 6.1") && svg.contains("t &lt;1&gt;"));
        assert!(svg.contains("p50 2 us, p99 50 us, max 50 us"));
    }
}
