//! A stop on a rail of limited adhesion, car by car: the brake force (electric and pneumatic
//! together) against the adhesion limit μ·m·g·s, the slides shaded. PNG or SVG.

use super::plot::PlotError;
use crate::model::Model;
use crate::model::simulator::{self, RunSpec};
use plotters::prelude::*;
use std::path::Path;

/// One car's series: t, force kN, limit kN, sliding.
struct Car {
    label: String,
    rows: Vec<(f64, f64, f64, bool)>,
}

fn cars(model: &Model, spec: RunSpec) -> Vec<Car> {
    let kinds = model.consist.kinds();
    let mut out: Vec<Car> = (0..model.consist.cars())
        .map(|j| Car {
            label: format!(
                "car {} ({})",
                j + 1,
                kinds.get(j).map_or('?', |k| k.letter())
            ),
            rows: Vec::new(),
        })
        .collect();
    simulator::run(model, spec, |s| {
        let Some(g) = s.grip else { return };
        for (j, car) in out.iter_mut().enumerate() {
            let f = s.electric_n.get(j).copied().unwrap_or(0.0)
                + s.pneumatic_n.get(j).copied().unwrap_or(0.0);
            let l = g.limit_n.get(j).copied().unwrap_or(0.0);
            let slid = g.slide.get(j).copied().unwrap_or(false);
            car.rows.push((s.t_s, f / 1000.0, l / 1000.0, slid));
        }
    });
    out
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    cars: &[Car],
    title: &str,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let body = super::plot::titled(&root, title)?;
    let t_max = cars
        .iter()
        .flat_map(|c| c.rows.last().map(|r| r.0))
        .fold(1e-3, f64::max);
    let y_max = cars
        .iter()
        .flat_map(|c| c.rows.iter().map(|r| r.1.max(r.2)))
        .fold(1.0, f64::max)
        * 1.1;
    let areas = body.split_evenly((cars.len().div_ceil(2), 2));
    for (area, car) in areas.iter().zip(cars) {
        let mut ch = ChartBuilder::on(area)
            .caption(&car.label, ("sans-serif", 16))
            .margin(6)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_max, 0.0..y_max)
            .map_err(e)?;
        ch.configure_mesh()
            .x_desc("time [s]")
            .y_desc("kN")
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(e)?;
        let dt = car.rows.get(1).map_or(0.01, |r| r.0) - car.rows.first().map_or(0.0, |r| r.0);
        ch.draw_series(car.rows.iter().filter(|r| r.3).map(|r| {
            Rectangle::new(
                [(r.0 - dt, 0.0), (r.0, y_max)],
                RGBColor(255, 200, 200).filled(),
            )
        }))
        .map_err(e)?;
        ch.draw_series(LineSeries::new(
            car.rows.iter().map(|r| (r.0, r.2)),
            RED.stroke_width(2),
        ))
        .map_err(e)?
        .label("adhesion limit μ·m·g")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
        ch.draw_series(LineSeries::new(
            car.rows.iter().map(|r| (r.0, r.1)),
            BLUE.stroke_width(2),
        ))
        .map_err(e)?
        .label("brake force (electric + air)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
        ch.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)
}

/// Writes the figure of a stop of `model` (with adhesion on) to `out` (.png or .svg).
pub fn render(model: &Model, spec: RunSpec, title: &str, out: &Path) -> Result<(), PlotError> {
    if model.adhesion.is_none() {
        return Err(PlotError::AdhesionOff);
    }
    use super::plot::{Format, format_of};
    let format = format_of(out)?;
    let cars = cars(model, spec);
    let size = (1600, 300 * cars.len().div_ceil(2) as u32 + 44);
    let drawn = match format {
        Format::Png => draw(
            BitMapBackend::new(out, size).into_drawing_area(),
            &cars,
            title,
        ),
        Format::Svg => draw(SVGBackend::new(out, size).into_drawing_area(), &cars, title),
    };
    drawn.map_err(PlotError::drawing(out))
}
