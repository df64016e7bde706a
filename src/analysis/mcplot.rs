//! The Monte-Carlo study's figure: the stopping distances' histogram, their cumulative
//! distribution, with the report's percentiles marked, and the survival curve P(stop > d) on a
//! log scale with its Clopper–Pearson band and the limits drawn, where a tail can be read off.
//! PNG or SVG, DejaVu Sans compiled in.

use super::exceedance::{Exceedance, survival};
use super::montecarlo::Report;
use super::plot::PlotError;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

const BINS: usize = 60;

/// `counts` of `BINS` equal bins over [lo, hi].
fn histogram(sorted: &[f64]) -> (f64, f64, Vec<u64>) {
    let (lo, hi) = match (sorted.first(), sorted.last()) {
        (Some(a), Some(b)) if b > a => (*a, *b),
        (Some(a), _) => (*a - 0.5, *a + 0.5),
        _ => (0.0, 1.0),
    };
    let mut counts = vec![0u64; BINS];
    let w = (hi - lo) / BINS as f64;
    for x in sorted {
        let i = (((x - lo) / w) as usize).min(BINS - 1);
        if let Some(c) = counts.get_mut(i) {
            *c += 1;
        }
    }
    (lo, hi, counts)
}

/// What the figure shows.
pub struct Figure<'a> {
    /// The stopping distances of the draws that stopped, any order.
    pub distances: &'a [f64],
    /// The draws, those that did not stop included.
    pub n: u64,
    pub report: &'a Report,
    pub limits: &'a [Exceedance],
    pub title: &'a str,
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    sorted: &[f64],
    fig: &Figure,
) -> Result<(), String> {
    let (r, title) = (fig.report, fig.title);
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let body = super::plot::titled(&root, title)?;
    let third = body.dim_in_pixel().0 / 3;
    let (left, rest) = body.split_horizontally(third);
    let (right, tail) = rest.split_horizontally(third);
    let (lo, hi, counts) = histogram(sorted);
    let w = (hi - lo) / BINS as f64;
    let top_count = counts.iter().copied().max().unwrap_or(1) as f64 * 1.08;
    let marks = [
        ("p50", r.p50_m),
        ("p90", r.p90_m),
        ("p99", r.p99_m),
        ("p99.9", r.p999_m),
    ];
    let mut h = ChartBuilder::on(&left)
        .caption(
            format!("stopping distance, {} stops", r.n),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(lo..hi, 0.0..top_count)
        .map_err(e)?;
    h.configure_mesh()
        .x_desc("stopping distance [m]")
        .y_desc("stops")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    h.draw_series(counts.iter().enumerate().map(|(i, c)| {
        let x0 = lo + w * i as f64;
        Rectangle::new([(x0, 0.0), (x0 + w, *c as f64)], BLUE.mix(0.6).filled())
    }))
    .map_err(e)?;
    for (name, x) in marks {
        h.draw_series(LineSeries::new(
            [(x, 0.0), (x, top_count)],
            RED.stroke_width(1),
        ))
        .map_err(e)?;
        h.draw_series(std::iter::once(Text::new(
            name.to_string(),
            (x, top_count * 0.97),
            ("sans-serif", 12),
        )))
        .map_err(e)?;
    }
    cumulative(&right, sorted, lo, hi, &marks)?;
    survival_panel(&tail, sorted, fig.n, lo, hi, fig.limits)?;
    root.present().map_err(e)
}

/// P(stop > d) on a log scale, its 95 % band, and each limit with its estimate.
fn survival_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    sorted: &[f64],
    n: u64,
    lo: f64,
    hi: f64,
    limits: &[Exceedance],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let curve = survival(sorted, n, 400);
    // Down to a tenth of one stop in n: the last point's band still shows.
    let floor = (0.1 / n.max(1) as f64).max(1e-12);
    let xhi = limits.iter().map(|l| l.limit_m).fold(hi, f64::max);
    let mut c = ChartBuilder::on(area)
        .caption("survival P(stop > d), 95 % band", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(lo..xhi, (floor..1.0).log_scale())
        .map_err(e)?;
    c.configure_mesh()
        .x_desc("stopping distance d [m]")
        .y_desc("P(stop > d)")
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    // A log scale has no 0: each line ends where its value does (past the longest stop the
    // estimate and the lower bound are 0; the upper bound goes on).
    let band = |f: fn(&(f64, f64, f64, f64)) -> f64| -> Vec<(f64, f64)> {
        curve
            .iter()
            .filter(|p| f(p) > 0.0)
            .map(|p| (p.0, f(p).max(floor)))
            .collect()
    };
    for side in [band(|p| p.2), band(|p| p.3)] {
        c.draw_series(LineSeries::new(side, BLUE.mix(0.5).stroke_width(1)))
            .map_err(e)?;
    }
    c.draw_series(LineSeries::new(band(|p| p.1), BLACK.stroke_width(2)))
        .map_err(e)?;
    for (j, l) in limits.iter().enumerate() {
        c.draw_series(LineSeries::new(
            [(l.limit_m, floor), (l.limit_m, 1.0)],
            RED.stroke_width(1),
        ))
        .map_err(e)?;
        // Each label a step lower than the last, so that near limits do not overwrite, and
        // left of its line in the right half, so that it stays in the panel.
        let y = (0.5 * 0.3f64.powi(j as i32)).max(floor);
        let right = l.limit_m > lo + 0.5 * (xhi - lo);
        let (label, h) = match right {
            true => (
                format!("{:.0} m: {:.1e} ({} stops) ", l.limit_m, l.p, l.exceedances),
                HPos::Right,
            ),
            false => (
                format!(" {:.0} m: {:.1e} ({} stops)", l.limit_m, l.p, l.exceedances),
                HPos::Left,
            ),
        };
        let style = TextStyle::from(("sans-serif", 12)).pos(Pos::new(h, VPos::Center));
        c.draw_series(std::iter::once(Text::new(label, (l.limit_m, y), style)))
            .map_err(e)?;
    }
    Ok(())
}

/// The cumulative distribution of sorted distances, the percentiles marked.
fn cumulative<DB: DrawingBackend>(
    right: &DrawingArea<DB, plotters::coord::Shift>,
    sorted: &[f64],
    lo: f64,
    hi: f64,
    marks: &[(&str, f64)],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut c = ChartBuilder::on(right)
        .caption("cumulative distribution", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(lo..hi, 0.0..1.0)
        .map_err(e)?;
    c.configure_mesh()
        .x_desc("stopping distance [m]")
        .y_desc("share of stops at most")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let n = sorted.len().max(1) as f64;
    let step = (sorted.len() / 2000).max(1);
    let pts = sorted
        .iter()
        .enumerate()
        .step_by(step)
        .chain(sorted.last().map(|x| (sorted.len() - 1, x)))
        .map(|(i, x)| (*x, (i + 1) as f64 / n));
    c.draw_series(LineSeries::new(pts, BLACK.stroke_width(2)))
        .map_err(e)?;
    for (_, x) in marks {
        c.draw_series(LineSeries::new([(*x, 0.0), (*x, 1.0)], RED.stroke_width(1)))
            .map_err(e)?;
    }
    Ok(())
}

/// Writes the figure to `out` (.png or .svg).
pub fn render(fig: &Figure, out: &Path) -> Result<(), PlotError> {
    use super::plot::{Format, format_of};
    let mut sorted = fig.distances.to_vec();
    sorted.sort_by(f64::total_cmp);
    let size = (2100, 700);
    let drawn = match format_of(out)? {
        Format::Png => draw(
            BitMapBackend::new(out, size).into_drawing_area(),
            &sorted,
            fig,
        ),
        Format::Svg => draw(SVGBackend::new(out, size).into_drawing_area(), &sorted, fig),
    };
    drawn.map_err(PlotError::drawing(out))
}
