//! `plot` and `sweep`.

use super::InputError;
use super::output::trace_rows;
use super::params::{ParamArgs, base_params, resolve, source_name};
use super::progress::Progress;
use anyhow::{Context, Result};
use clap::Args;
use emu_brake::config::ConfigError;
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

#[derive(Args)]
pub struct SweepArgs {
    /// A built-in parameter set. Default: paper-tm-mmt.
    #[arg(long, conflicts_with = "config")]
    pub preset: Option<String>,
    /// A TOML parameter file (its consist, level and v0 are replaced by the grid's).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Consists, comma-separated: `TM+MMT,TMM+M+M+MMT`.
    #[arg(long)]
    pub consists: String,
    /// Levels: `1N..7N,EB`.
    #[arg(long, allow_negative_numbers = true, default_value = "1N..7N,EB")]
    pub levels: String,
    /// Initial speeds, km/h: `FROM:TO:STEP` or a list.
    #[arg(long, default_value = "80:350:10", allow_negative_numbers = true)]
    pub v0: String,
    /// Loads: AW0…AW3 (the file's `[load]`, t a car) or tonnes a car.
    #[arg(long, allow_negative_numbers = true, default_value = "AW0")]
    pub load: String,
    /// The step, s.
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// The CSV to write (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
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
    render(&trace, &title, file.working_path(), a.width, a.height).map_err(|e| match e {
        emu_brake::analysis::plot::PlotError::Draw { why, .. } => {
            anyhow::anyhow!("cannot write `{}`: {}", a.out.display(), os_error(&why))
        }
        other => anyhow::Error::from(InputError(other.to_string())),
    })?;
    super::output::commit(file)?;
    eprintln!("wrote {} ({}×{})", a.out.display(), a.width, a.height);
    Ok(())
}

/// The OS error inside an image encoder's debug text ("… Os { code: 28, … }"), said as the OS
/// says it; the text itself when there is none.
pub(super) fn os_error(why: &str) -> String {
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

fn sweep_header(cars: usize) -> Vec<String> {
    let mut header: Vec<String> = [
        "consist",
        "level",
        "v0_kmh",
        "load",
        "load_t_per_car",
        "stopped",
        "stop_distance_m",
        "stop_time_s",
        "mean_decel_mps2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend((1..=cars).map(|n| format!("peak_fab_car{n}_kn")));
    header.extend((1..=cars).map(|n| format!("peak_pbc_car{n}_kpa")));
    header
}

fn write_sweep(
    out: Option<&Path>,
    cars: usize,
    rows: &[emu_brake::analysis::sweep::Row],
) -> Result<()> {
    let mut file = out
        .map(|path| super::output::create(path, "sweep CSV"))
        .transpose()?;
    let sink: Box<dyn std::io::Write + '_> = match file.as_mut() {
        Some(f) => Box::new(std::io::BufWriter::new(f.file())),
        None => Box::new(std::io::stdout().lock()),
    };
    let mut w = csv::Writer::from_writer(sink);
    let written = (|| -> Result<()> {
        w.write_record(sweep_header(cars))?;
        let cell = |v: &Vec<f64>, i: usize| v.get(i).map(|x| x.to_string()).unwrap_or_default();
        for r in rows {
            let mut rec = vec![
                r.consist.clone(),
                r.level.to_string(),
                r.v0_kmh.to_string(),
                r.load.clone(),
                r.added_t.to_string(),
                r.stopped.to_string(),
                r.stop_distance_m.to_string(),
                r.stop_time_s.to_string(),
                r.mean_decel_mps2.to_string(),
            ];
            rec.extend((0..cars).map(|i| cell(&r.peak_pneumatic_kn, i)));
            rec.extend((0..cars).map(|i| cell(&r.peak_pressure_kpa, i)));
            w.write_record(&rec)?;
        }
        Ok(w.flush()?)
    })();
    let name = out.map_or("standard output".into(), |p| format!("`{}`", p.display()));
    written.with_context(|| format!("writing {name}"))?;
    drop(w);
    file.map_or(Ok(()), super::output::commit)
}

pub fn sweep(a: SweepArgs) -> Result<()> {
    use emu_brake::analysis::sweep::{self, Grid};
    let outs: Vec<_> = a
        .out
        .iter()
        .map(|p| super::outputs::file("--out", p))
        .collect();
    super::outputs::check(&outs)?;
    let mut p = base_params(a.preset.as_deref(), a.config.as_deref(), "paper-tm-mmt")?;
    if let Some(dt) = a.dt {
        p.run.dt_s = dt;
    }
    p.validate().map_err(ConfigError::from)?;
    let grid = Grid {
        consists: sweep::parse_consists(&a.consists)?,
        levels: sweep::parse_levels(&a.levels)?,
        v0_kmh: sweep::parse_speeds(&a.v0).map_err(ConfigError::from)?,
        loads: sweep::parse_loads(&a.load, &p).map_err(ConfigError::from)?,
    };
    let n = grid.runs();
    // Said once the whole grid is known good, and before the first stop runs.
    eprintln!(
        "sweep: {n} stops ({} consists × {} levels × {} speeds × {} loads) on {} threads",
        grid.consists.len(),
        grid.levels.len(),
        grid.v0_kmh.len(),
        grid.loads.len(),
        rayon::current_num_threads()
    );
    let progress = Progress::new("sweep", n);
    let t0 = std::time::Instant::now();
    let rows = sweep::run(&p, &grid, &|| progress.inc())?;
    progress.bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let cars = grid.consists.iter().map(|c| c.cars()).max().unwrap_or(0);
    write_sweep(a.out.as_deref(), cars, &rows)?;
    eprintln!(
        "{n} stops in {wall:.2} s ({:.0} stops/s on {} threads)",
        n as f64 / wall.max(1e-9),
        rayon::current_num_threads()
    );
    Ok(())
}
