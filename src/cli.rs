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
        Command::Decode(a) => decode(a),
        Command::Busload(a) => busload(a),
        Command::Dbc(a) => dbc(a),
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
        println!("{}", serde_json::to_string_pretty(&l)?);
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
        print!("{}", emu_brake::protocol::DBC_TEXT);
        return Ok(());
    }
    let problems = check::check_builtin();
    if problems.is_empty() {
        println!(
            "dbc/emu_brake.dbc: {} messages, IDs unique, signals fit, cycle times, transmitters and E2E signals present",
            MESSAGES.len()
        );
        return Ok(());
    }
    for p in &problems {
        println!("{p}");
    }
    anyhow::bail!("{} problems in the DBC", problems.len())
}
