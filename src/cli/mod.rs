//! Argument parsing and the commands' output. The commands read files and write files and
//! terminals; the library below them does neither.

mod analysis;
mod choices;
mod demo;
mod diff;
mod eds;
mod monitor;
mod montecarlo;
mod node;
mod node_values;
mod output;
mod outputs;
mod params;
mod progress;
mod replays;
mod run_config;
mod scenario;
mod shard;
mod simulate;
mod sweep;
mod threats;
mod train;
mod wire;

use analysis::PlotArgs;
use anyhow::Result;
use clap::{Parser, Subcommand};
use demo::DemoArgs;
use emu_brake::config::ConfigError;
use node::RunArgs;
use scenario::ScenarioArgs;
use simulate::{ConfigArgs, SimulateArgs, ValidateArgs};
use std::io::Write;
use wire::{BusloadArgs, DbcArgs, DecodeArgs};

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
    /// Decode a capture (candump -L or screen format, ASC, BLF) to physical values, checking E2E.
    Decode(DecodeArgs),
    /// Compare two captures (candump -L, ASC or BLF) signal by signal with the DBC.
    Diff(diff::DiffArgs),
    /// Watch the train on the bus: live from a SocketCAN interface, or a capture replayed.
    Monitor(monitor::MonitorArgs),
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
    Sweep(sweep::SweepCommand),
    /// A seeded Monte-Carlo study of stopping distances on every core (`montecarlo merge`
    /// joins a study's shards).
    Montecarlo(Box<montecarlo::MonteCarloArgs>),
    /// The EN 50159 campaign: seven threats against each protected message, on the virtual bus.
    Threats(threats::ThreatsArgs),
    /// Write each node's CANopen EDS (CiA 306), from the table its SDO server answers from.
    Eds(eds::EdsArgs),
}

/// A problem with what the user gave us (exit code 2), as opposed to a failure of ours.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// A campaign of runs, or a scenario's judged run, stopped by SIGINT or SIGTERM (exit code 130):
/// no results are given (a campaign prints none, a scenario's expectations are not judged), since
/// the interrupted stop ended on the signal's safe state and is no outcome of what was tried.
#[derive(Debug, thiserror::Error)]
#[error(
    "interrupted by SIGINT or SIGTERM during {0}: the run put the safe state on the bus and stopped there, and a part of a run is no result"
)]
pub struct Interrupted(pub String);

pub fn is_interrupted(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.is::<Interrupted>())
}

/// `r`, unless a signal ended it: a campaign does not go on past a Ctrl-C.
pub fn completed(
    r: emu_brake::shell::run::RunReport,
    what: impl FnOnce() -> String,
) -> Result<emu_brake::shell::run::RunReport> {
    if r.shutdown || emu_brake::shell::shutdown::interrupted() {
        return Err(Interrupted(what()).into());
    }
    Ok(r)
}

pub fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain()
        .any(|c| c.is::<ConfigError>() || c.is::<InputError>())
}

/// The error and its causes, each said once: a message that already quotes its cause (as
/// "bus `x`: No such device") is not followed by the cause again.
pub fn chain_once(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for c in e.chain() {
        let s = c.to_string();
        if msg.contains(&s) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&s);
    }
    msg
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
    // Colour codes only on a terminal: a log written to a file stays plain text.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(ansi)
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
        Command::Simulate(a) => simulate::simulate(a),
        Command::Config(a) => simulate::config(a),
        Command::Presets => {
            let mut out = std::io::stdout().lock();
            for (name, what) in emu_brake::config::presets::list() {
                writeln!(out, "{name:<16} {what}")?;
            }
            Ok(())
        }
        Command::Validate(a) => simulate::validate(a),
        Command::Decode(a) => wire::decode(a),
        Command::Diff(a) => diff::diff(a),
        Command::Monitor(a) => monitor::monitor(a),
        Command::Busload(a) => wire::busload(a),
        Command::Dbc(a) => wire::dbc(a),
        Command::Run(a) => node::node_run(*a),
        Command::Demo(a) => demo::demo(a),
        Command::Scenario(a) => scenario::scenario(a),
        Command::Plot(a) => analysis::plot(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Montecarlo(a) => montecarlo::montecarlo(*a),
        Command::Threats(a) => threats::threats(a),
        Command::Eds(a) => eds::eds(a),
    }
}

/// Checks `--tick-ms` against the node's range.
pub fn check_tick_ms(tick_ms: f64) -> Result<()> {
    if (1.0..=100.0).contains(&tick_ms) {
        Ok(())
    } else {
        Err(InputError(format!("--tick-ms {tick_ms}: expected 1 to 100 ms")).into())
    }
}

/// Prints a JSON value, pretty, on standard output.
pub fn print_json(v: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(v)?;
    writeln!(std::io::stdout().lock(), "{text}")?;
    Ok(())
}
