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
    /// Decode a candump log (-L or screen format) to physical values, checking E2E.
    Decode(DecodeArgs),
    /// Bus load of a consist from the DBC's cycle times (worst-case bit stuffing).
    Busload(BusloadArgs),
    /// Show or check the DBC.
    Dbc(DbcArgs),
    /// Run the brake-control node: CCU, EBCUs, TCUs and the vehicle as tasks on a CAN bus.
    Run(Box<RunArgs>),
    /// The main job: all roles on the virtual bus and clock, paper-tm-mmt, EB from 300 km/h,
    /// side by side with `simulate`.
    Demo(DemoArgs),
    /// Turn a scenario timeline (TOML) into a candump -L log of DriverCommand frames.
    Scenario(ScenarioArgs),
    /// Draw the paper's Fig. 4 (per-car forces and pressures, speed, deceleration, distance)
    /// for a run, or for a CSV that `simulate` or `run` wrote.
    Plot(PlotArgs),
    /// Run a grid of stops (consists × levels × speeds × loads) on every core.
    Sweep(SweepArgs),
}

#[derive(Args)]
struct SweepArgs {
    /// A built-in parameter set. Default: paper-tm-mmt.
    #[arg(long, conflicts_with = "config")]
    preset: Option<String>,
    /// A TOML parameter file (its consist, level and v0 are replaced by the grid's).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Consists, comma-separated: `TM+MMT,TMM+M+M+MMT`.
    #[arg(long)]
    consists: String,
    /// Levels: `1N..7N,EB`.
    #[arg(long, default_value = "1N..7N,EB")]
    levels: String,
    /// Initial speeds, km/h: `FROM:TO:STEP` or a list.
    #[arg(long, default_value = "80:350:10")]
    v0: String,
    /// Loads: AW0…AW3 (the file's `[load]`, t a car) or tonnes a car.
    #[arg(long, default_value = "AW0")]
    load: String,
    /// The step, s.
    #[arg(long)]
    dt: Option<f64>,
    /// The CSV to write (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args)]
struct PlotArgs {
    #[command(flatten)]
    params: ParamArgs,
    /// A CSV from `simulate --csv` or `run --csv` to draw instead of running.
    csv_in: Option<PathBuf>,
    /// The figure: FILE.png or FILE.svg.
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 1600)]
    width: u32,
    #[arg(long, default_value_t = 1200)]
    height: u32,
    /// The figure's title (default: the consist, level and v0, or the CSV's name).
    #[arg(long)]
    title: Option<String>,
}

#[derive(Args)]
struct NodeArgs {
    /// `virtual` (in-process) or a SocketCAN interface (vcan0, can0).
    #[arg(long, default_value = "virtual")]
    bus: String,
    /// The roles to run here, e.g. `ccu,vehicle`; the others are expected on the bus.
    /// Default: all (driver, ccu, ebcu, tcu, vehicle).
    #[arg(long)]
    roles: Option<String>,
    /// The units whose EBCU and TCUs run here, e.g. `1,2`. Default: all.
    #[arg(long, value_delimiter = ',')]
    units: Option<Vec<usize>>,
    /// The tick, ms (1 to 100).
    #[arg(long, default_value_t = 10.0)]
    tick_ms: f64,
    /// `real` or `virtual`. Default: virtual on the virtual bus, real on an interface.
    #[arg(long)]
    clock: Option<String>,
    /// The driver's timeline (TOML). Default: the run's level from t = 0.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Frames to put on the bus at their log times (a candump -L log), as canplayer would.
    #[arg(long)]
    inject: Option<PathBuf>,
    /// Fail a role: ROLE[:INDEX]@TIME[s][:silent|:fault], e.g. tcu:3@20s, ccu@20s. Repeatable.
    #[arg(long)]
    fault: Vec<String>,
    /// Write every frame on the bus to this candump -L log.
    #[arg(long)]
    candump: Option<PathBuf>,
    /// The interface name in the candump log. Default: the bus's, `vcan0` for the virtual bus.
    #[arg(long)]
    log_iface: Option<String>,
    /// The per-step trace from the frames (the columns of `simulate --csv`).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Ticks without a valid frame before a source counts as lost.
    #[arg(long, default_value_t = 3)]
    timeout_ticks: u32,
    /// The TCUs' first-order response time constant, s.
    #[arg(long, default_value_t = 0.0)]
    tcu_tau: f64,
    /// Keep running this long after standstill, s.
    #[arg(long, default_value_t = 0.5)]
    hold: f64,
    /// Real clock: run the tick threads SCHED_FIFO at this priority with memory locked
    /// (needs root or CAP_SYS_NICE and CAP_IPC_LOCK), as `cyclictest -m -p`.
    #[arg(long)]
    rt_priority: Option<i32>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct RunArgs {
    #[command(flatten)]
    params: ParamArgs,
    #[command(flatten)]
    node: NodeArgs,
}

#[derive(Args)]
struct DemoArgs {
    /// Where to write the demo's candump log and CSVs.
    #[arg(long, default_value = "emu-brake-demo")]
    out_dir: PathBuf,
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ScenarioArgs {
    /// The timeline (TOML): `end_s` and `[[step]]`s of `t_s` and `level`.
    file: PathBuf,
    /// The candump -L log to write.
    #[arg(long)]
    to_candump: PathBuf,
    /// The interface name in the log.
    #[arg(long, default_value = "vcan0")]
    iface: String,
}

#[derive(Args)]
struct DecodeArgs {
    /// The DBC to decode with; it must be the one this binary was built from.
    #[arg(long)]
    dbc: Option<PathBuf>,
    /// The log, or `-` for standard input.
    #[arg(default_value = "-")]
    log: String,
}

#[derive(Args)]
struct BusloadArgs {
    #[arg(long)]
    consist: String,
    /// The node's tick, ms (tick-driven messages run at it).
    #[arg(long, default_value_t = 10.0)]
    tick_ms: f64,
    /// Bit rate, bit/s.
    #[arg(long, default_value_t = 500_000)]
    bitrate: u32,
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct DbcArgs {
    /// Check IDs, layouts, cycle times, transmitters and E2E signals; exit 1 on a problem.
    #[arg(long)]
    check: bool,
}

/// Where the parameters come from, and what a run may override.
#[derive(Args, Clone)]
struct ParamArgs {
    /// A built-in parameter set (see `emu-brake presets`). Default: paper-tm-mmt.
    #[arg(long, conflicts_with = "config")]
    preset: Option<String>,
    /// A TOML parameter file (see README, "Parameter file"), or the JSON of `config --json`.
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

/// The reader of our output went away (`| head`): stop quietly, as a filter should.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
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
        Command::Decode(a) => decode(a),
        Command::Busload(a) => busload(a),
        Command::Dbc(a) => dbc(a),
        Command::Run(a) => node_run(*a),
        Command::Demo(a) => demo(a),
        Command::Scenario(a) => scenario(a),
        Command::Plot(a) => plot(a),
        Command::Sweep(a) => sweep(a),
    }
}

fn read_params_file(path: &Path) -> Result<Params> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read config file `{}`: {e}", path.display())))?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let p = if json {
        Params::from_json(&text)
    } else {
        Params::from_toml(&text)
    };
    p.with_context(|| format!("in config file `{}`", path.display()))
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

fn simulate(a: SimulateArgs) -> Result<()> {
    let p = resolve(&a.params)?;
    let model = p.model()?;
    let spec = spec(&p);
    let outcome = match &a.csv {
        None => simulator::run(&model, spec, |_| {}),
        Some(path) => write_csv(&model, spec, path)?,
    };
    let name = source_name(&a.params, "paper-tm-mmt");
    let mv = emu_brake::en14531::mean_value(&model, &spec);
    if a.json {
        let mut j = summary_json(&name, &model, spec, &outcome);
        j["en14531"] = match mv {
            Some(m) => json!({
                "te_s": m.te_s,
                "ae_mps2": m.ae_mps2,
                "a_brake_mps2": m.a_brake_mps2,
                "a_resistance_mps2": m.a_resistance_mps2,
                "stop_distance_m": m.stop_distance_m,
                "step_vs_mean_pct": (outcome.stop_distance_m - m.stop_distance_m) / m.stop_distance_m * 100.0,
            }),
            None => serde_json::Value::Null,
        };
        writeln!(
            std::io::stdout().lock(),
            "{}",
            serde_json::to_string_pretty(&j)?
        )?;
    } else {
        print_summary(&name, &model, spec, &outcome)?;
        if let Some(m) = mv {
            writeln!(
                std::io::stdout().lock(),
                "EN 14531-1 mean value: te {:.2} s, ae {:.3} m/s² (brake {:.3} + resistance {:.3}), s {:.1} m; step-by-step {:+.2} %",
                m.te_s,
                m.ae_mps2,
                m.a_brake_mps2,
                m.a_resistance_mps2,
                m.stop_distance_m,
                (outcome.stop_distance_m - m.stop_distance_m) / m.stop_distance_m * 100.0
            )?;
        }
    }
    Ok(())
}

fn write_csv(model: &Model, spec: RunSpec, path: &Path) -> Result<Outcome> {
    let file = std::fs::File::create(path)
        .map_err(|e| InputError(format!("cannot create CSV file `{}`: {e}", path.display())))?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
    w.write_record(simulator::csv_columns(model.consist.cars()))?;
    let mut err: Option<csv::Error> = None;
    let mut row: Vec<f64> = Vec::new();
    let outcome = simulator::run(model, spec, |s| {
        if err.is_some() {
            return;
        }
        s.csv_row(&mut row);
        if let Err(e) = w.write_record(row.iter().map(|x| x.to_string())) {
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
        writeln!(
            std::io::stdout().lock(),
            "{}",
            serde_json::to_string_pretty(&p)?
        )?;
    } else {
        write!(std::io::stdout().lock(), "{}", p.to_resolved_toml())?;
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
        writeln!(
            std::io::stdout().lock(),
            "{}",
            serde_json::to_string_pretty(&v)?
        )?;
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

fn decode(a: DecodeArgs) -> Result<()> {
    use emu_brake::protocol::{MessageDef, candump, codec, e2e};
    use std::collections::BTreeMap;
    if let Some(path) = &a.dbc {
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError(format!("cannot read DBC `{}`: {e}", path.display())))?;
        if text != emu_brake::protocol::DBC_TEXT {
            return Err(InputError(format!(
                "`{}` is not the DBC this binary was built from (dbc/emu_brake.dbc); rebuild to decode with it",
                path.display()
            ))
            .into());
        }
    }
    let text = if a.log == "-" {
        std::io::read_to_string(std::io::stdin()).context("reading standard input")?
    } else {
        std::fs::read_to_string(&a.log)
            .map_err(|e| InputError(format!("cannot read log `{}`: {e}", a.log)))?
    };
    let frames = candump::parse(&text).map_err(|e| InputError(e.to_string()))?;
    let mut receivers: BTreeMap<u32, e2e::Receiver> = BTreeMap::new();
    let mut unprotected: BTreeMap<u32, u64> = BTreeMap::new();
    let mut unknown: BTreeMap<u32, u64> = BTreeMap::new();
    let mut out = std::io::stdout().lock();
    let mut values = [0.0f64; 64];
    for f in &frames {
        let ts = f
            .time_us
            .map(|t| format!("({}.{:06}) ", t / 1_000_000, t % 1_000_000))
            .unwrap_or_default();
        let data_hex: String = f.data.iter().map(|b| format!("{b:02X}")).collect();
        let msg = if f.extended {
            None
        } else {
            MessageDef::by_id(f.id)
        };
        let Some(msg) = msg else {
            *unknown.entry(f.id).or_default() += 1;
            writeln!(out, "{ts}{} {:03X}#{data_hex} UNKNOWN", f.iface, f.id)?;
            continue;
        };
        let vals = values.get_mut(..msg.signals.len()).unwrap_or(&mut []);
        if let Err(e) = codec::decode(msg, &f.data, vals) {
            *unknown.entry(f.id).or_default() += 1;
            writeln!(
                out,
                "{ts}{} {:03X}#{data_hex} {} MALFORMED ({e})",
                f.iface, f.id, msg.name
            )?;
            continue;
        }
        let mut line = format!("{ts}{} {:03X}#{data_hex} {}", f.iface, f.id, msg.name);
        for (s, v) in msg.signals.iter().zip(vals.iter()) {
            let raw = codec::to_raw(s, *v);
            match s.choices.iter().find(|(r, _)| *r == raw) {
                Some((_, name)) => line.push_str(&format!(" {}={name}", s.name)),
                None if s.unit.is_empty() => line.push_str(&format!(" {}={v}", s.name)),
                None => line.push_str(&format!(" {}={v} {}", s.name, s.unit)),
            }
        }
        match msg.e2e_data_id {
            Some(id) => {
                let r = receivers
                    .entry(msg.id)
                    .or_insert_with(|| e2e::Receiver::new(id, 1, 3));
                let v = r.on_frame(&f.data);
                if v.class != e2e::Class::Ok {
                    let extra = match v.class {
                        e2e::Class::OutOfSequence { lost } => format!("({lost} lost)"),
                        _ => String::new(),
                    };
                    line.push_str(&format!(" E2E-FAIL:{}{extra}", v.class.label()));
                }
            }
            None => *unprotected.entry(msg.id).or_default() += 1,
        }
        writeln!(out, "{line}")?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "{:<28} {:>7} {:>7} {:>8} {:>8} {:>8}",
        "message", "frames", "ok", "repeated", "out_seq", "crc_id"
    )?;
    let mut rows: Vec<(u32, String)> = Vec::new();
    for (id, r) in &receivers {
        let c = r.counts();
        let name = MessageDef::by_id(*id).map_or("?", |m| m.name);
        rows.push((
            *id,
            format!(
                "{name:<28} {:>7} {:>7} {:>8} {:>8} {:>8}",
                c.ok + c.rejected(),
                c.ok,
                c.repeated,
                c.out_of_sequence,
                c.crc_or_data_id
            ),
        ));
    }
    for (id, n) in &unprotected {
        let name = MessageDef::by_id(*id).map_or("?", |m| m.name);
        rows.push((
            *id,
            format!(
                "{name:<28} {n:>7} {:>7} {:>8} {:>8} {:>8}",
                "-", "-", "-", "-"
            ),
        ));
    }
    for (id, n) in &unknown {
        rows.push((
            *id,
            format!("{:<28} {n:>7}", format!("unknown/malformed 0x{id:03X}")),
        ));
    }
    rows.sort();
    for (_, r) in rows {
        writeln!(out, "{r}")?;
    }
    Ok(())
}

fn busload(a: BusloadArgs) -> Result<()> {
    let consist = Consist::parse(&a.consist).map_err(ConfigError::from)?;
    if !(1.0..=100.0).contains(&a.tick_ms) {
        return Err(InputError(format!("--tick-ms {}: expected 1 to 100 ms", a.tick_ms)).into());
    }
    if !(10_000..=1_000_000).contains(&a.bitrate) {
        return Err(InputError(format!(
            "--bitrate {}: expected 10000 to 1000000 bit/s",
            a.bitrate
        ))
        .into());
    }
    let l = emu_brake::protocol::busload::bus_load(&consist, a.tick_ms, a.bitrate);
    if a.json {
        writeln!(
            std::io::stdout().lock(),
            "{}",
            serde_json::to_string_pretty(&l)?
        )?;
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "bus load of {} at a {} ms tick on {} bit/s (worst-case stuffing)",
        l.consist, l.tick_ms, l.bitrate
    )?;
    writeln!(
        out,
        "{:<22} {:>5} {:>4} {:>8} {:>9} {:>10} {:>7}",
        "message", "inst", "dlc", "cycle ms", "frames/s", "bit/s", "load %"
    )?;
    for r in &l.rows {
        writeln!(
            out,
            "{:<22} {:>5} {:>4} {:>8} {:>9.1} {:>10.0} {:>7.2}",
            r.family, r.instances, r.dlc, r.cycle_ms, r.frames_per_s, r.bits_per_s, r.load_pct
        )?;
    }
    writeln!(
        out,
        "{:<22} {:>5} {:>4} {:>8} {:>9.1} {:>10.0} {:>7.2}",
        "total", "", "", "", l.frames_per_s, l.bits_per_s, l.load_pct
    )?;
    Ok(())
}

fn dbc(a: DbcArgs) -> Result<()> {
    use emu_brake::protocol::{MESSAGES, check};
    if !a.check {
        write!(
            std::io::stdout().lock(),
            "{}",
            emu_brake::protocol::DBC_TEXT
        )?;
        return Ok(());
    }
    let problems = check::check_builtin();
    if problems.is_empty() {
        writeln!(
            std::io::stdout().lock(),
            "dbc/emu_brake.dbc: {} messages, IDs unique, signals fit, cycle times, transmitters and E2E signals present",
            MESSAGES.len()
        )?;
        return Ok(());
    }
    for p in &problems {
        writeln!(std::io::stdout().lock(), "{p}")?;
    }
    anyhow::bail!("{} problems in the DBC", problems.len())
}

fn read_scenario(path: &Path) -> Result<emu_brake::node::scenario::Scenario> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read scenario `{}`: {e}", path.display())))?;
    emu_brake::node::scenario::Scenario::from_toml(&text)
        .with_context(|| format!("in scenario `{}`", path.display()))
}

fn node_options(p: &Params, a: &NodeArgs) -> Result<emu_brake::node::task::RunOptions> {
    use emu_brake::clock::ClockKind;
    use emu_brake::node::scenario::Scenario;
    use emu_brake::node::task::{BusChoice, FaultSpec, RoleSet, RunOptions};
    let usage = |e: emu_brake::node::task::RunError| InputError(e.to_string());
    if !(1.0..=100.0).contains(&a.tick_ms) {
        return Err(InputError(format!("--tick-ms {}: expected 1 to 100 ms", a.tick_ms)).into());
    }
    let bus = if a.bus == "virtual" {
        BusChoice::Virtual
    } else {
        BusChoice::Iface(a.bus.clone())
    };
    let clock = match a.clock.as_deref() {
        None if matches!(bus, BusChoice::Virtual) => ClockKind::Virtual,
        None => ClockKind::Real,
        Some("real") => ClockKind::Real,
        Some("virtual") => ClockKind::Virtual,
        Some(o) => {
            return Err(InputError(format!("--clock `{o}`: expected real or virtual")).into());
        }
    };
    let roles = match &a.roles {
        Some(r) => RoleSet::parse(r).map_err(usage)?,
        None => RoleSet::ALL,
    };
    let scenario = match &a.scenario {
        Some(path) => read_scenario(path)?,
        None => Scenario::constant(p.run.level, p.run.t_max_s),
    };
    let inject = match &a.inject {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| InputError(format!("cannot read `{}`: {e}", path.display())))?;
            let mut frames = emu_brake::protocol::candump::parse(&text)
                .map_err(|e| InputError(format!("`{}`: {e}", path.display())))?;
            // Times count from the log's first frame, as canplayer replays.
            let t0 = frames.first().and_then(|f| f.time_us).unwrap_or(0);
            for f in &mut frames {
                f.time_us = f.time_us.map(|t| t.saturating_sub(t0));
            }
            frames
        }
        None => Vec::new(),
    };
    let faults = a
        .fault
        .iter()
        .map(|f| FaultSpec::parse(f).map_err(usage))
        .collect::<Result<Vec<_>, _>>()?;
    if !(0.0..=10.0).contains(&a.tcu_tau) {
        return Err(InputError(format!("--tcu-tau {}: expected 0 to 10 s", a.tcu_tau)).into());
    }
    if a.timeout_ticks == 0 {
        return Err(InputError("--timeout-ticks 0: expected at least 1".into()).into());
    }
    Ok(RunOptions {
        log_iface: a.log_iface.clone().unwrap_or_else(|| match &bus {
            BusChoice::Virtual => "vcan0".into(),
            BusChoice::Iface(i) => i.clone(),
        }),
        bus,
        roles,
        units: a.units.clone(),
        tick_s: a.tick_ms / 1000.0,
        clock,
        scenario,
        v0_kmh: p.run.v0_kmh,
        t_max_s: p.run.t_max_s,
        hold_s: a.hold.clamp(0.0, 60.0),
        faults,
        inject,
        candump: a.candump.clone(),
        timeout_ticks: a.timeout_ticks,
        max_lost: 1,
        tcu_time_constant_s: a.tcu_tau,
        rt_priority: a.rt_priority,
    })
}

fn write_rows(path: &Path, columns: &[String], rows: &[Vec<f64>]) -> Result<()> {
    let file = std::fs::File::create(path)
        .map_err(|e| InputError(format!("cannot create CSV file `{}`: {e}", path.display())))?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
    w.write_record(columns)?;
    for r in rows {
        w.write_record(r.iter().map(|x| x.to_string()))?;
    }
    w.flush()
        .with_context(|| format!("writing `{}`", path.display()))?;
    Ok(())
}

fn node_report_json(r: &emu_brake::node::task::RunReport) -> serde_json::Value {
    let roles: Vec<_> = r
        .tasks
        .iter()
        .map(|t| {
            json!({
                "name": t.role.name,
                "ticks": t.ticks,
                "e2e": t.role.e2e,
                "events": t.role.events,
                "port": t.port,
                "error": t.error,
            })
        })
        .collect();
    json!({
        "consist": r.consist,
        "stopped": r.stopped,
        "shutdown": r.shutdown,
        "stop_distance_m": r.stop_distance_m,
        "stop_time_s": r.stop_time_s,
        "applied_at_s": r.applied_at_s,
        "node_time_s": r.node_time_s,
        "wall_s": r.wall_s,
        "latency_us": {
            "p50": r.latency.quantile(0.5),
            "p99": r.latency.quantile(0.99),
            "max": r.latency.max_us,
            "ticks": r.latency.count,
        },
        "missed_ticks": r.missed_ticks,
        "frames": { "sent": r.ports.sent, "received": r.ports.received, "tx_retries": r.ports.tx_retries,
                    "tx_dropped": r.ports.tx_dropped, "rx_lost": r.ports.rx_lost,
                    "error_frames": r.ports.error_frames, "bus_off": r.ports.bus_off,
                    "on_bus": r.monitor.received },
        "e2e_rejections": {
            "repeated": r.e2e.repeated,
            "out_of_sequence": r.e2e.out_of_sequence,
            "lost_frames": r.e2e.lost_frames,
            "crc_or_data_id": r.e2e.crc_or_data_id,
            "timed_out": r.e2e.timed_out,
        },
        "e2e_ok": r.e2e.ok,
        "roles": roles,
    })
}

fn print_node_report(r: &emu_brake::node::task::RunReport) -> Result<()> {
    let mut out = std::io::stdout().lock();
    if r.stopped {
        writeln!(
            out,
            "node: stopped in {:.1} m, {:.2} s after the brake application",
            r.stop_distance_m, r.stop_time_s
        )?;
    } else if r.shutdown {
        writeln!(
            out,
            "node: shut down on a signal at {:.1} m; safe state sent",
            r.stop_distance_m
        )?;
    } else {
        writeln!(
            out,
            "node: NOT STOPPED by the time limit, at {:.1} m",
            r.stop_distance_m
        )?;
    }
    writeln!(
        out,
        "tick wake latency: p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs over {} ticks; missed ticks {}",
        r.latency.quantile(0.5),
        r.latency.quantile(0.99),
        r.latency.max_us,
        r.latency.count,
        r.missed_ticks
    )?;
    writeln!(
        out,
        "frames: sent {}, received {}, on the bus {}, tx retries {}, tx dropped {}, rx lost {}, error frames {}",
        r.ports.sent,
        r.ports.received,
        r.monitor.received,
        r.ports.tx_retries,
        r.ports.tx_dropped,
        r.ports.rx_lost,
        r.ports.error_frames
    )?;
    writeln!(
        out,
        "E2E: ok {}, rejected: repeated {}, out of sequence {} ({} frames lost), CRC/Data ID {}, timeouts {}",
        r.e2e.ok,
        r.e2e.repeated,
        r.e2e.out_of_sequence,
        r.e2e.lost_frames,
        r.e2e.crc_or_data_id,
        r.e2e.timed_out
    )?;
    for t in &r.tasks {
        for e in &t.role.events {
            writeln!(out, "  {}: {e}", t.role.name)?;
        }
        if let Some(e) = &t.error {
            writeln!(out, "  {}: ERROR {e}", t.role.name)?;
        }
    }
    Ok(())
}

fn node_run(a: RunArgs) -> Result<()> {
    let p = resolve(&a.params)?;
    let model = std::sync::Arc::new(p.model()?);
    let opts = node_options(&p, &a.node)?;
    let report = emu_brake::node::task::run_blocking(model, opts).map_err(|e| match e {
        emu_brake::node::task::RunError::Usage(m) => anyhow::Error::from(InputError(m)),
        other => anyhow::Error::from(other),
    })?;
    if let Some(path) = &a.node.csv {
        write_rows(path, &report.columns, &report.rows)?;
    }
    if a.node.json {
        writeln!(
            std::io::stdout().lock(),
            "{}",
            serde_json::to_string_pretty(&node_report_json(&report))?
        )?;
    } else {
        print_node_report(&report)?;
    }
    if report.tasks.iter().any(|t| t.error.is_some()) {
        anyhow::bail!("a role failed (see its ERROR line)");
    }
    Ok(())
}

/// ∫ FAB dt per car, kN·s, from rows of the `simulate --csv` layout.
fn pneumatic_integrals(rows: &[Vec<f64>], cars: usize) -> Vec<f64> {
    let mut out = vec![0.0; cars];
    let mut t_prev = 0.0;
    for r in rows {
        let t = r.first().copied().unwrap_or(0.0);
        let dt = t - t_prev;
        t_prev = t;
        for (car, acc) in out.iter_mut().enumerate() {
            *acc += r.get(6 + 3 * car + 1).copied().unwrap_or(0.0) * dt;
        }
    }
    out
}

fn demo(a: DemoArgs) -> Result<()> {
    use emu_brake::node::scenario::Scenario;
    std::fs::create_dir_all(&a.out_dir)
        .map_err(|e| InputError(format!("cannot create `{}`: {e}", a.out_dir.display())))?;
    let p = presets::load("paper-tm-mmt")?;
    let model = std::sync::Arc::new(p.model()?);
    let spec = spec(&p);
    // The offline reference, every step kept.
    let (sim, sim_rows) = trace_rows(&model, spec);
    let candump = a.out_dir.join("demo.candump.log");
    let node_csv = a.out_dir.join("demo.node.csv");
    let sim_csv = a.out_dir.join("demo.simulate.csv");
    let opts = emu_brake::node::task::RunOptions {
        bus: emu_brake::node::task::BusChoice::Virtual,
        roles: emu_brake::node::task::RoleSet::ALL,
        units: None,
        tick_s: p.run.dt_s,
        clock: emu_brake::clock::ClockKind::Virtual,
        scenario: Scenario::emergency(p.run.t_max_s),
        v0_kmh: p.run.v0_kmh,
        t_max_s: p.run.t_max_s,
        hold_s: 0.5,
        faults: Vec::new(),
        inject: Vec::new(),
        candump: Some(candump.clone()),
        log_iface: "vcan0".into(),
        timeout_ticks: 3,
        max_lost: 1,
        tcu_time_constant_s: 0.0,
        rt_priority: None,
    };
    let node = emu_brake::node::task::run_blocking(model.clone(), opts)?;
    write_rows(&node_csv, &node.columns, &node.rows)?;
    write_rows(&sim_csv, &node.columns, &sim_rows)?;
    let cars = model.consist.cars();
    let sim_int = pneumatic_integrals(&sim_rows, cars);
    let node_int = pneumatic_integrals(&node.rows, cars);
    let speed = node.stop_time_s / node.wall_s.max(1e-9);
    if a.json {
        writeln!(
            std::io::stdout().lock(),
            "{}",
            serde_json::to_string_pretty(&json!({
                "simulate": { "stop_distance_m": sim.stop_distance_m, "stop_time_s": sim.stop_time_s,
                              "pneumatic_integral_kns": sim_int },
                "node": node_report_json(&node),
                "node_pneumatic_integral_kns": node_int,
                "distance_diff_pct": (node.stop_distance_m - sim.stop_distance_m) / sim.stop_distance_m * 100.0,
                "virtual_speedup": speed,
                "files": { "candump": candump, "node_csv": node_csv, "simulate_csv": sim_csv },
            }))?
        )?;
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "emu-brake demo: paper-tm-mmt (TM+MMT), EB from 300 km/h, 10 ms tick, virtual bus and clock"
    )?;
    writeln!(
        out,
        "{:<34} {:>12} {:>12} {:>8}",
        "", "simulate", "node", "diff"
    )?;
    writeln!(
        out,
        "{:<34} {:>12.1} {:>12.1} {:>+7.2}%",
        "stopping distance, m",
        sim.stop_distance_m,
        node.stop_distance_m,
        (node.stop_distance_m - sim.stop_distance_m) / sim.stop_distance_m * 100.0
    )?;
    writeln!(
        out,
        "{:<34} {:>12.2} {:>12.2} {:>+7.2}%",
        "stopping time, s",
        sim.stop_time_s,
        node.stop_time_s,
        (node.stop_time_s - sim.stop_time_s) / sim.stop_time_s * 100.0
    )?;
    for car in 0..cars {
        let (s, n) = (
            sim_int.get(car).copied().unwrap_or(0.0),
            node_int.get(car).copied().unwrap_or(0.0),
        );
        writeln!(
            out,
            "{:<34} {:>12.1} {:>12.1} {:>+7.2}%",
            format!("car {} ∫ pneumatic force, kN·s", car + 1),
            s,
            n,
            if s > 0.0 { (n - s) / s * 100.0 } else { 0.0 }
        )?;
    }
    writeln!(
        out,
        "node: {} frames on the bus, E2E rejections {}, missed ticks {}; {:.1} s of train time in {:.2} s of wall time ({:.0}×)",
        node.monitor.received,
        node.e2e.rejected(),
        node.missed_ticks,
        node.stop_time_s,
        node.wall_s,
        speed
    )?;
    writeln!(
        out,
        "wrote {}, {} and {}",
        candump.display(),
        node_csv.display(),
        sim_csv.display()
    )?;
    Ok(())
}

fn scenario(a: ScenarioArgs) -> Result<()> {
    use emu_brake::protocol::candump::{LogFrame, write_line};
    let s = read_scenario(&a.file)?;
    let mut driver = emu_brake::node::driver::Driver::new(s.clone())?;
    let cycle = driver.cycle_s();
    let mut text = String::new();
    let n = (s.end_s / cycle).floor() as u64;
    for k in 0..=n {
        let t = k as f64 * cycle;
        let f = driver.frame_at(t);
        write_line(
            &mut text,
            &LogFrame {
                time_us: Some((t * 1e6).round() as u64),
                iface: a.iface.clone(),
                id: f.id,
                extended: false,
                data: f.payload().to_vec(),
            },
        );
    }
    std::fs::write(&a.to_candump, text)
        .map_err(|e| InputError(format!("cannot write `{}`: {e}", a.to_candump.display())))?;
    eprintln!(
        "wrote {} DriverCommand frames ({} ms apart) to {}",
        n + 1,
        cycle * 1000.0,
        a.to_candump.display()
    );
    Ok(())
}

/// Every step of a run as `simulate --csv` rows.
fn trace_rows(model: &Model, spec: RunSpec) -> (Outcome, Vec<Vec<f64>>) {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let o = simulator::run(model, spec, |s| {
        let mut r = Vec::with_capacity(6 + 3 * s.electric_n.len());
        s.csv_row(&mut r);
        rows.push(r);
    });
    (o, rows)
}

fn plot(a: PlotArgs) -> Result<()> {
    use emu_brake::plot::{Trace, render};
    if !(200..=8000).contains(&a.width) || !(200..=8000).contains(&a.height) {
        return Err(InputError(format!(
            "--width {} --height {}: expected 200 to 8000 pixels each",
            a.width, a.height
        ))
        .into());
    }
    let (trace, title) = match &a.csv_in {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| InputError(format!("cannot read CSV `{}`: {e}", path.display())))?;
            let t = Trace::from_csv(&path.display().to_string(), &text)
                .map_err(|e| InputError(e.to_string()))?;
            let title = format!("{} ({} cars)", path.display(), t.cars);
            (t, title)
        }
        None => {
            let p = resolve(&a.params)?;
            let model = p.model()?;
            let spec = spec(&p);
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
                },
                title,
            )
        }
    };
    let title = a.title.unwrap_or(title);
    render(&trace, &title, &a.out, a.width, a.height).map_err(|e| match e {
        emu_brake::plot::PlotError::Draw { .. } => anyhow::Error::from(e),
        other => anyhow::Error::from(InputError(other.to_string())),
    })?;
    eprintln!("wrote {} ({}×{})", a.out.display(), a.width, a.height);
    Ok(())
}

fn sweep(a: SweepArgs) -> Result<()> {
    use emu_brake::sweep::{self, Grid};
    use std::io::IsTerminal;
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
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(n as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} stops, {per_sec}, {eta} left",
        ) {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let t0 = std::time::Instant::now();
    let rows = sweep::run(&p, &grid, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let cars = grid.consists.iter().map(|c| c.cars()).max().unwrap_or(0);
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
    let sink: Box<dyn std::io::Write> = match &a.out {
        Some(path) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(path)
                .map_err(|e| InputError(format!("cannot create `{}`: {e}", path.display())))?,
        )),
        None => Box::new(std::io::stdout().lock()),
    };
    let mut w = csv::Writer::from_writer(sink);
    w.write_record(&header)?;
    let cell = |v: &Vec<f64>, i: usize| v.get(i).map(|x| x.to_string()).unwrap_or_default();
    for r in &rows {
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
    w.flush()?;
    eprintln!(
        "{n} stops in {wall:.2} s ({:.0} stops/s on {} threads)",
        n as f64 / wall.max(1e-9),
        rayon::current_num_threads()
    );
    Ok(())
}
