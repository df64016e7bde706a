//! `plot`.

use super::InputError;
use super::output::trace_rows;
use super::params::{ParamArgs, resolve, source_name};
use anyhow::Result;
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct PlotArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// A CSV from `simulate --csv` or `run --csv`, or a capture (.log, .asc, .blf) to draw
    /// from its frames, instead of running.
    pub csv_in: Option<PathBuf>,
    /// The figure: FILE.png or FILE.svg.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, allow_negative_numbers = true, default_value_t = 1600)]
    pub width: u32,
    #[arg(long, allow_negative_numbers = true, default_value_t = 1200)]
    pub height: u32,
    /// The figure's title (default: the consist, level and v0, or the CSV's name).
    #[arg(long)]
    pub title: Option<String>,
}

pub fn plot(a: PlotArgs) -> Result<()> {
    use emu_brake::analysis::plot::{Trace, render};
    super::outputs::check(&[super::outputs::figure("--out", &a.out)])?;
    if !(200..=8000).contains(&a.width) || !(200..=8000).contains(&a.height) {
        return Err(InputError(format!(
            "--width {} --height {}: expected 200 to 8000 pixels each",
            a.width, a.height
        ))
        .into());
    }
    if let (Some(path), Some(opt)) = (&a.csv_in, a.params.given()) {
        return Err(InputError(format!(
            "{opt} with `{}`: a CSV or capture carries its own run; leave out the run's options",
            path.display()
        ))
        .into());
    }
    let (trace, title) = match &a.csv_in {
        Some(path) if emu_brake::shell::capture::LogFormat::from_path(path).is_ok() => {
            capture_trace(path)?
        }
        Some(path) => {
            let text = super::params::read_at_most(path, "CSV", 1 << 30, "a trace CSV")?;
            let t = Trace::from_csv(&path.display().to_string(), &text)
                .map_err(|e| InputError(e.to_string()))?;
            let title = format!("{} ({} cars)", path.display(), t.cars);
            (t, title)
        }
        None => {
            let p = resolve(&a.params)?;
            let model = p.model()?;
            let spec = p.run.spec();
            let (_, rows) = trace_rows(&model, spec);
            let kinds = model.consist.kinds().iter().map(|k| k.letter()).collect();
            let title = format!(
                "{}: {}, {} from {} km/h",
                source_name(&a.params, "paper-tm-mmt"),
                model.consist,
                spec.level,
                spec.v0_kmh
            );
            (
                Trace {
                    cars: model.consist.cars(),
                    rows,
                    kinds,
                    marks: Vec::new(),
                },
                title,
            )
        }
    };
    let title = a.title.unwrap_or(title);
    let ext = super::outputs::figure_ext(&a.out);
    let file = super::output::create_with_suffix(&a.out, "figure", &format!(".{ext}"))?;
    render(&trace, &title, file.working_path(), a.width, a.height)
        .map_err(|e| figure_error(&a.out, e))?;
    super::output::commit(file)?;
    eprintln!("wrote {} ({}×{})", a.out.display(), a.width, a.height);
    Ok(())
}

/// A figure not drawn: a failed write says the OS's reason (exit 1), anything else is the
/// input's (exit 2).
pub(super) fn figure_error(out: &Path, e: emu_brake::analysis::plot::PlotError) -> anyhow::Error {
    match e {
        emu_brake::analysis::plot::PlotError::Draw { why, .. } => {
            anyhow::anyhow!("cannot write `{}`: {}", out.display(), os_error(&why))
        }
        other => InputError(other.to_string()).into(),
    }
}

/// The OS error inside an image encoder's debug text ("… Os { code: 28, … }"), said as the OS
/// says it; the text itself when there is none.
fn os_error(why: &str) -> String {
    why.split("code: ")
        .nth(1)
        .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|c| c.parse().ok())
        .map(|c| std::io::Error::from_raw_os_error(c).to_string())
        .unwrap_or_else(|| why.to_string())
}

/// Fig. 4 from a capture's frames alone, with its events marked.
fn capture_trace(path: &Path) -> Result<(emu_brake::analysis::plot::Trace, String)> {
    use emu_brake::analysis::busview::BusView;
    let curves = emu_brake::config::presets::load("paper-tm-mmt")?
        .model()?
        .curves;
    let mut view = BusView::new(Some(curves));
    let reader = emu_brake::shell::capture::CaptureReader::open(path)
        .map_err(|e| InputError(e.to_string()))?;
    for f in reader {
        let f = f.map_err(|e| InputError(e.to_string()))?;
        view.on_frame(
            f.time_us.unwrap_or(0) as f64 / 1e6,
            f.id,
            f.extended,
            &f.data,
        );
    }
    // Missing nodes are found when the bus has moved on; look once more at the end.
    let _ = view.summary();
    let t0 = view.applied_at.ok_or_else(|| {
        InputError(format!(
            "`{}`: no BrakeCommand with a level: nothing was braked to plot",
            path.display()
        ))
    })?;
    let kinds = view
        .cars
        .iter()
        .map(|c| c.as_ref().map_or('?', |c| if c.motor { 'M' } else { 'T' }))
        .collect();
    let marks = view
        .marks
        .iter()
        .filter(|m| {
            m.t_s >= t0 && !m.what.starts_with("applied") && !m.what.starts_with("standstill")
        })
        .map(|m| (m.t_s - t0, m.what.clone()))
        .collect();
    let consist = view.consist().unwrap_or_default();
    // A car first heard after the application has no columns in the rows before: zeros.
    let width = emu_brake::model::trace::columns(view.cars.len()).len();
    let mut rows = std::mem::take(&mut view.rows);
    for r in &mut rows {
        r.resize(width, 0.0);
    }
    let trace = emu_brake::analysis::plot::Trace {
        cars: view.cars.len(),
        rows,
        kinds,
        marks,
    };
    let title = format!("{}: {consist}, from the frames", path.display());
    Ok((trace, title))
}
