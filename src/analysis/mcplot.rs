//! The Monte-Carlo study's figure: the stopping distances' histogram and their cumulative
//! distribution, with the report's percentiles marked. PNG or SVG, DejaVu Sans compiled in.

use super::montecarlo::Report;
use plotters::prelude::*;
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

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    sorted: &[f64],
    r: &Report,
    title: &str,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let body = super::plot::titled(&root, title)?;
    let (left, right) = body.split_horizontally(body.dim_in_pixel().0 / 2);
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
    root.present().map_err(e)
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

/// Writes the figure of `distances` (any order) and its report to `out` (.png or .svg).
pub fn render(distances: &[f64], r: &Report, title: &str, out: &Path) -> Result<(), String> {
    use super::plot::{Format, format_of};
    let mut sorted = distances.to_vec();
    sorted.sort_by(f64::total_cmp);
    let size = (1600, 700);
    match format_of(out)? {
        Format::Png => draw(
            BitMapBackend::new(out, size).into_drawing_area(),
            &sorted,
            r,
            title,
        ),
        Format::Svg => draw(
            SVGBackend::new(out, size).into_drawing_area(),
            &sorted,
            r,
            title,
        ),
    }
}
