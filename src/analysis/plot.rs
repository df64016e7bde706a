//! The paper's Fig. 4 as a figure: each car's electric force, pneumatic force and cylinder
//! pressure, and the speed, deceleration and distance, against time. PNG or SVG, with a font
//! compiled in (DejaVu Sans), so no system font is needed.

use crate::model::trace::{self as layout, CarColumn};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum PlotError {
    #[error("plot output `{0}`: expected a file name ending in .png or .svg")]
    Format(String),
    #[error("the trace has no rows to plot")]
    Empty,
    #[error("CSV `{path}`: {why}")]
    Csv { path: String, why: String },
    /// Plotters' account of a failed drawing or write (its error type is its backend's).
    #[error("drawing `{path}`: {why}")]
    Draw { path: String, why: String },
    #[error("adhesion is off: nothing to draw (--rail, or [adhesion] enabled)")]
    AdhesionOff,
}

impl PlotError {
    /// A drawing of the figure at `out` that failed.
    pub(crate) fn drawing(out: &Path) -> impl FnOnce(String) -> PlotError + '_ {
        move |why| PlotError::Draw {
            path: out.display().to_string(),
            why,
        }
    }
}

/// A run in the `simulate --csv` layout: t, v, x, a_ref, a, a_total, then FEB, FAB, pBC per car.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub cars: usize,
    pub rows: Vec<Vec<f64>>,
    /// Per car, `T` or `M` when known (for the legend).
    pub kinds: Vec<char>,
    /// Events to mark, at their trace times (s from the application): faults, EB, lost nodes.
    pub marks: Vec<(f64, String)>,
}

impl Trace {
    /// Reads a CSV that `simulate --csv` or `run --csv` wrote.
    pub fn from_csv(path_name: &str, text: &str) -> Result<Self, PlotError> {
        let err = |why: String| PlotError::Csv {
            path: path_name.to_string(),
            why,
        };
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let header: Vec<String> = r
            .headers()
            .map_err(|e| err(e.to_string()))?
            .iter()
            .map(String::from)
            .collect();
        let cars = layout::cars_of(header.len()).unwrap_or(0);
        if cars == 0 || header != layout::columns(cars) {
            return Err(err(format!(
                "the header is not simulate's (t_s,v_kmh,x_m,a_ref_mps2,a_mps2,a_total_mps2, then car{{n}}_feb_kn,car{{n}}_fab_kn,car{{n}}_pbc_kpa): {}",
                header.join(",")
            )));
        }
        let mut rows = Vec::new();
        for (i, rec) in r.records().enumerate() {
            let rec = rec.map_err(|e| err(e.to_string()))?;
            let row: Result<Vec<f64>, _> = rec.iter().map(str::parse::<f64>).collect();
            let row =
                row.map_err(|_| err(format!("row {} has a field that is not a number", i + 2)))?;
            // An infinite or NaN value has no place on an axis (and once hung the drawing).
            if let Some(c) = row.iter().position(|x| !x.is_finite()) {
                let name = header.get(c).map_or("?", String::as_str);
                return Err(err(format!(
                    "row {} column {name} is not a finite number",
                    i + 2
                )));
            }
            if row.len() != header.len() {
                return Err(err(format!(
                    "row {} has {} fields, the header {}",
                    i + 2,
                    row.len(),
                    header.len()
                )));
            }
            rows.push(row);
        }
        Ok(Self {
            cars,
            rows,
            kinds: Vec::new(),
            marks: Vec::new(),
        })
    }
}

/// Column `i` against time, thinned to at most about 2000 points (a pixel column holds no more),
/// always keeping the last row (the standstill).
fn col(rows: &[Vec<f64>], i: usize) -> Vec<(f64, f64)> {
    let step = rows.len().div_ceil(2000).max(1);
    let last = rows.len().saturating_sub(1);
    rows.iter()
        .enumerate()
        .filter(|(k, _)| k % step == 0 || *k == last)
        .filter_map(|(_, r)| Some((*r.first()?, *r.get(i)?)))
        .collect()
}

/// A labelled line: its legend text, its points (t, y), its colour.
type Series = (String, Vec<(f64, f64)>, RGBColor);

/// One time-series panel.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    y_label: &str,
    series: &[Series],
    t_max: f64,
    marks: &[(f64, String)],
    labelled: bool,
) -> Result<(), String> {
    let y_max = series
        .iter()
        .flat_map(|(_, s, _)| s.iter().map(|p| p.1))
        .fold(0.0_f64, f64::max);
    let y_min = series
        .iter()
        .flat_map(|(_, s, _)| s.iter().map(|p| p.1))
        .fold(0.0_f64, f64::min);
    let span = (y_max - y_min).max(1e-6);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_max, (y_min - 0.03 * span)..(y_max + 0.08 * span))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    // Cars often share a line (a unit's motor cars, trailers at 0): the earlier a car, the wider
    // its line, so that every one stays visible under the next.
    let n = series.len();
    for (i, (label, pts, color)) in series.iter().enumerate() {
        let c = *color;
        let w = if n > 1 {
            2 + (3 * (n - 1 - i)) as u32 / n as u32
        } else {
            2
        };
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(w)))
            .map_err(|e| e.to_string())?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(w)));
    }
    let (lo, hi) = (y_min - 0.03 * span, y_max + 0.08 * span);
    draw_marks(&mut chart, marks, (lo, hi), t_max, labelled)?;
    if series.len() > 1 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Events as dashed red lines, named in the first panel.
fn draw_marks<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    marks: &[(f64, String)],
    (lo, hi): (f64, f64),
    t_max: f64,
    labelled: bool,
) -> Result<(), String> {
    for (k, (t, what)) in marks.iter().enumerate() {
        let red = RGBColor(200, 0, 0);
        // Dashes of our own: plotters' DashedLineSeries spills out of the panel on bitmaps.
        let d = (hi - lo) / 40.0;
        chart
            .draw_series((0..40).map(|k| {
                let y0 = lo + f64::from(k) * d;
                PathElement::new(vec![(*t, y0), (*t, y0 + 0.6 * d)], red.stroke_width(1))
            }))
            .map_err(|e| e.to_string())?;
        if labelled {
            let y = hi - (0.07 + 0.07 * (k % 6) as f64) * (hi - lo);
            // Near the right edge the name goes to the left of its line.
            let x = if *t > 0.7 * t_max {
                *t - 0.3 * t_max
            } else {
                *t
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    format!(" {what}"),
                    (x, y),
                    ("sans-serif", 12).into_font().color(&red),
                )))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

fn car_color(i: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    C[i % C.len()]
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    trace: &Trace,
    title: &str,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (top, body) = root.split_vertically(44);
    top.titled(title, ("sans-serif", 26))
        .map_err(|e| e.to_string())?;
    let panels = body.split_evenly((3, 2));
    let t_max = trace
        .rows
        .iter()
        .filter_map(|r| r.first())
        .fold(0.0_f64, |a, b| a.max(*b))
        .max(1e-3);
    let car_label = |n: usize| match trace.kinds.get(n) {
        Some(k) => format!("car {} ({k})", n + 1),
        None => format!("car {}", n + 1),
    };
    let per_car = |offset: CarColumn| -> Vec<Series> {
        (0..trace.cars)
            .map(|n| {
                (
                    car_label(n),
                    col(&trace.rows, layout::car_column(n, offset)),
                    car_color(n),
                )
            })
            .collect()
    };
    let spec: [(&str, &str, Vec<Series>); 6] = [
        (
            "(a) electric brake force",
            "FEB [kN]",
            per_car(CarColumn::Feb),
        ),
        (
            "(b) pneumatic brake force",
            "FAB [kN]",
            per_car(CarColumn::Fab),
        ),
        (
            "(c) brake cylinder pressure",
            "pBC [kPa]",
            per_car(CarColumn::Pbc),
        ),
        (
            "speed",
            "v [km/h]",
            vec![("v".into(), col(&trace.rows, layout::col::V), BLUE)],
        ),
        (
            "deceleration",
            "a [m/s²]",
            vec![
                (
                    "target a_ref".into(),
                    col(&trace.rows, layout::col::A_REF),
                    RGBColor(127, 127, 127),
                ),
                ("response a".into(), col(&trace.rows, layout::col::A), BLUE),
                (
                    "with resistance a'".into(),
                    col(&trace.rows, layout::col::A_TOTAL),
                    RED,
                ),
            ],
        ),
        (
            "distance",
            "x [m]",
            vec![("x".into(), col(&trace.rows, layout::col::X), BLACK)],
        ),
    ];
    for (i, (area, (t, y, s))) in panels.iter().zip(spec.iter()).enumerate() {
        panel(area, t, y, s, t_max, &trace.marks, i == 0)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes the figure to `out` (.png or .svg) at `width`×`height` pixels.
pub fn render(
    trace: &Trace,
    title: &str,
    out: &Path,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    if trace.rows.is_empty() {
        return Err(PlotError::Empty);
    }
    // Registering the same font twice is harmless; a failure means the compiled-in font is bad.
    let _ =
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    let name = out.display().to_string();
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let r = match ext.as_deref() {
        Some("png") => draw(
            BitMapBackend::new(out, (width, height)).into_drawing_area(),
            trace,
            title,
        ),
        Some("svg") => draw(
            SVGBackend::new(out, (width, height)).into_drawing_area(),
            trace,
            title,
        ),
        _ => return Err(PlotError::Format(name)),
    };
    r.map_err(|why| PlotError::Draw { path: name, why })
}

/// A figure's file type, by its name's extension; the compiled-in font is registered for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Format {
    Png,
    Svg,
}

pub(crate) fn format_of(out: &Path) -> Result<Format, PlotError> {
    // Registering the same font twice is harmless; a failure means the compiled-in font is bad.
    let _ =
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => Err(PlotError::Format(out.display().to_string())),
    }
}

/// A white figure with its title on top; the area below it.
pub(crate) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
) -> Result<DrawingArea<DB, plotters::coord::Shift>, String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (top, body) = root.split_vertically(44);
    top.titled(title, ("sans-serif", 24))
        .map_err(|e| e.to_string())?;
    Ok(body)
}
