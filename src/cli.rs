//! Argument parsing and the commands' output. The commands read files and write files and
//! terminals; the library below them does neither.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use emu_brake::consist::Consist;
use emu_brake::curves::BrakeLevel;
use emu_brake::error::ConfigError;
use emu_brake::params::{Model, Params};
use emu_brake::simulator::{self, Outcome, RunSpec};
use emu_brake::{presets, validation};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "emu-brake",
    version,
    about = "Braking-process simulation and brake-control node for flexible-marshalling EMUs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one stop to standstill (eqns 1-10) and print its summary.
    Simulate(SimulateArgs),
    /// Print the fully resolved parameters, every default filled in (loadable with --config).
    Config(ConfigArgs),
    /// List the presets.
    Presets,
    /// Compare the paper's Table 3 field tests with the simulation.
    Validate(ValidateArgs),
}

/// Where the parameters come from, and what a run may override.
#[derive(Args, Clone)]
struct ParamArgs {
    /// A built-in parameter set (see `emu-brake presets`). Default: paper-tm-mmt.
    #[arg(long, conflicts_with = "config")]
    preset: Option<String>,
    /// A TOML parameter file (see README, "Parameter file").
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override the consist, e.g. `TM+MMT` or `[0,1]+[1,1,0]`.
    #[arg(long)]
    consist: Option<String>,
    /// Override the brake level: REL, 1N…7N, EB.
    #[arg(long)]
    level: Option<String>,
    /// Override the initial speed, km/h.
    #[arg(long, allow_negative_numbers = true)]
    v0: Option<f64>,
    /// Override the step, s.
    #[arg(long, allow_negative_numbers = true)]
    dt: Option<f64>,
    /// Override the time limit, s.
    #[arg(long, allow_negative_numbers = true)]
    t_max: Option<f64>,
}

#[derive(Args)]
struct SimulateArgs {
    #[command(flatten)]
    params: ParamArgs,
    /// Write one row per step to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ConfigArgs {
    #[command(flatten)]
    params: ParamArgs,
    /// Print JSON instead of TOML.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ValidateArgs {
    /// A built-in parameter set. Default: validation-4m4t.
    #[arg(long, conflicts_with = "config")]
    preset: Option<String>,
    /// A TOML parameter file.
    #[arg(long)]
    config: Option<PathBuf>,
    #[arg(long)]
    json: bool,
}

/// A problem with what the user gave us (exit code 2), as opposed to a failure of ours.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(String);

pub fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain()
        .any(|c| c.is::<ConfigError>() || c.is::<InputError>())
}

pub fn init_tracing() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
}

pub fn main() -> Result<()> {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // clap prints help and version itself; its usage errors must exit 2 like ours.
            let code = e.exit_code();
            let _ = e.print();
            std::process::exit(code);
        }
    };
    match cli.command {
        Command::Simulate(a) => simulate(a),
        Command::Config(a) => config(a),
        Command::Presets => {
            let mut out = std::io::stdout().lock();
            for (name, what) in presets::list() {
                writeln!(out, "{name:<16} {what}")?;
            }
            Ok(())
        }
        Command::Validate(a) => validate(a),
    }
}

fn read_params_file(path: &Path) -> Result<Params> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read config file `{}`: {e}", path.display())))?;
    Params::from_toml(&text).with_context(|| format!("in config file `{}`", path.display()))
}

fn base_params(preset: Option<&str>, config: Option<&Path>, default: &str) -> Result<Params> {
    match (preset, config) {
        (_, Some(path)) => read_params_file(path),
        (Some(name), None) => Ok(presets::load(name)?),
        (None, None) => Ok(presets::load(default)?),
    }
}

/// The label a run is reported under.
fn source_name(a: &ParamArgs, default: &str) -> String {
    match (&a.preset, &a.config) {
        (_, Some(p)) => p.display().to_string(),
        (Some(n), None) => n.clone(),
        (None, None) => default.to_string(),
    }
}

fn resolve(a: &ParamArgs) -> Result<Params> {
    let mut p = base_params(a.preset.as_deref(), a.config.as_deref(), "paper-tm-mmt")?;
    if let Some(c) = &a.consist {
        p.consist = Consist::parse(c).map_err(ConfigError::from)?;
    }
    if let Some(l) = &a.level {
        p.run.level = BrakeLevel::parse(l)?;
    }
    if let Some(v) = a.v0 {
        p.run.v0_kmh = v;
    }
    if let Some(dt) = a.dt {
        p.run.dt_s = dt;
    }
    if let Some(t) = a.t_max {
        p.run.t_max_s = t;
    }
    // Overrides are validated like the file, with the file's field names.
    p.validate().map_err(ConfigError::from)?;
    Ok(p)
}

fn spec(p: &Params) -> RunSpec {
    RunSpec {
        level: p.run.level,
        v0_kmh: p.run.v0_kmh,
        dt_s: p.run.dt_s,
        t_max_s: p.run.t_max_s,
    }
}

fn csv_header(cars: usize) -> Vec<String> {
    let mut h: Vec<String> = [
        "t_s",
        "v_kmh",
        "x_m",
        "a_ref_mps2",
        "a_mps2",
        "a_total_mps2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for n in 1..=cars {
        h.push(format!("car{n}_feb_kn"));
        h.push(format!("car{n}_fab_kn"));
        h.push(format!("car{n}_pbc_kpa"));
    }
    h
}

fn simulate(a: SimulateArgs) -> Result<()> {
    let p = resolve(&a.params)?;
    let model = p.model()?;
    let spec = spec(&p);
    let outcome = match &a.csv {
        None => simulator::run(&model, spec, |_| {}),
        Some(path) => write_csv(&model, spec, path)?,
    };
    let name = source_name(&a.params, "paper-tm-mmt");
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary_json(&name, &model, spec, &outcome))?
        );
    } else {
        print_summary(&name, &model, spec, &outcome)?;
    }
    Ok(())
}

fn write_csv(model: &Model, spec: RunSpec, path: &Path) -> Result<Outcome> {
    let file = std::fs::File::create(path)
        .map_err(|e| InputError(format!("cannot create CSV file `{}`: {e}", path.display())))?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
    w.write_record(csv_header(model.consist.cars()))?;
    let mut err: Option<csv::Error> = None;
    let mut row: Vec<String> = Vec::new();
    let outcome = simulator::run(model, spec, |s| {
        if err.is_some() {
            return;
        }
        row.clear();
        for x in [s.t_s, s.v_kmh, s.x_m, s.a_ref, s.a, s.a_total] {
            row.push(x.to_string());
        }
        for ((e, f), p) in s.electric_n.iter().zip(s.pneumatic_n).zip(s.pressure_kpa) {
            row.push((e / 1000.0).to_string());
            row.push((f / 1000.0).to_string());
            row.push(p.to_string());
        }
        if let Err(e) = w.write_record(&row) {
            err = Some(e);
        }
    });
    if let Some(e) = err {
        return Err(e).with_context(|| format!("writing `{}`", path.display()));
    }
    w.flush()
        .with_context(|| format!("writing `{}`", path.display()))?;
    Ok(outcome)
}

fn summary_json(name: &str, m: &Model, spec: RunSpec, o: &Outcome) -> serde_json::Value {
    let cars: Vec<_> = (0..m.consist.cars())
        .map(|i| {
            json!({
                "car": i + 1,
                "unit": m.consist.unit_of(i).map_or(0, |u| u + 1),
                "kind": m.consist.kinds().get(i).map(|k| k.letter().to_string()),
                "peak_electric_kn": o.peak_electric_kn.get(i),
                "peak_pneumatic_kn": o.peak_pneumatic_kn.get(i),
                "peak_pressure_kpa": o.peak_pressure_kpa.get(i),
            })
        })
        .collect();
    json!({
        "source": name,
        "consist": m.consist.to_string(),
        "code": m.consist.code(),
        "level": spec.level.to_string(),
        "v0_kmh": spec.v0_kmh,
        "dt_s": spec.dt_s,
        "stopped": o.stopped,
        "stop_distance_m": o.stop_distance_m,
        "stop_time_s": o.stop_time_s,
        "mean_decel_mps2": o.mean_decel_mps2,
        "final_v_kmh": o.final_v_kmh,
        "steps": o.steps,
        "cars": cars,
    })
}

fn print_summary(name: &str, m: &Model, spec: RunSpec, o: &Outcome) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let code: Vec<String> = m.consist.code().iter().map(|c| c.to_string()).collect();
    writeln!(
        out,
        "{name}: consist {} (C = [{}], {} cars in {} units), level {}, v0 {} km/h, dt {} s",
        m.consist,
        code.join(","),
        m.consist.cars(),
        m.consist.units().len(),
        spec.level,
        spec.v0_kmh,
        spec.dt_s
    )?;
    if o.stopped {
        writeln!(
            out,
            "stopped: {:.1} m in {:.2} s, mean deceleration {:.3} m/s²",
            o.stop_distance_m, o.stop_time_s, o.mean_decel_mps2
        )?;
    } else {
        writeln!(
            out,
            "NOT STOPPED: time limit {} s reached at {:.1} m, still at {:.1} km/h",
            spec.t_max_s, o.stop_distance_m, o.final_v_kmh
        )?;
    }
    writeln!(out, "car unit kind  peak FEB kN  peak FAB kN  peak pBC kPa")?;
    for i in 0..m.consist.cars() {
        let kind = m.consist.kinds().get(i).map_or('?', |k| k.letter());
        let unit = m.consist.unit_of(i).map_or(0, |u| u + 1);
        let g = |v: &Vec<f64>| v.get(i).copied().unwrap_or(0.0);
        writeln!(
            out,
            "{:>3} {:>4} {:>4}  {:>11.1}  {:>11.1}  {:>12.1}",
            i + 1,
            unit,
            kind,
            g(&o.peak_electric_kn),
            g(&o.peak_pneumatic_kn),
            g(&o.peak_pressure_kpa)
        )?;
    }
    Ok(())
}

fn config(a: ConfigArgs) -> Result<()> {
    let p = resolve(&a.params)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&p)?);
    } else {
        print!("{}", p.to_resolved_toml());
    }
    Ok(())
}

fn validate(a: ValidateArgs) -> Result<()> {
    let p = base_params(a.preset.as_deref(), a.config.as_deref(), "validation-4m4t")?;
    let rows = validation::table_3(&p)?;
    if a.json {
        let v: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({
                    "level": r.level.to_string(),
                    "v0_kmh": r.v0_kmh,
                    "test_m": r.test_m,
                    "sim_m": r.sim_m,
                    "error_pct": r.error_pct,
                    "paper_sim_m": r.paper_sim_m,
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    writeln!(out, "Table 3 (Zhu et al. 2017) against {}", p.consist)?;
    writeln!(
        out,
        "level  v0 km/h   test m   paper sim m  (err %)   emu-brake m  (err %)"
    )?;
    for r in &rows {
        writeln!(
            out,
            "{:<5} {:>8.1} {:>8.1}  {:>11.1}  ({:>+5.2})  {:>12.1}  ({:>+5.2})",
            r.level,
            r.v0_kmh,
            r.test_m,
            r.paper_sim_m,
            (r.paper_sim_m - r.test_m) / r.test_m * 100.0,
            r.sim_m,
            r.error_pct
        )?;
    }
    Ok(())
}
