//! `decode`, `busload` and `dbc`: the wire's tools.

use super::{InputError, check_tick_ms, print_json};
use anyhow::Result;
use clap::Args;
use emu_brake::config::ConfigError;
use emu_brake::model::consist::Consist;
use std::io::Write;
use std::path::PathBuf;

#[derive(Args)]
pub struct DecodeArgs {
    /// The DBC to decode with; it must be the one this binary was built from.
    #[arg(long)]
    pub dbc: Option<PathBuf>,
    /// The log: candump -L (.log), Vector ASC (.asc) or BLF (.blf); `-` for a candump log on
    /// standard input.
    #[arg(default_value = "-")]
    pub log: String,
}

#[derive(Args)]
pub struct BusloadArgs {
    #[arg(long)]
    pub consist: String,
    /// The node's tick, ms (tick-driven messages run at it).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub tick_ms: f64,
    /// Bit rate, bit/s (the nominal one: arbitration, and every classic frame).
    #[arg(long, allow_negative_numbers = true, default_value_t = 500_000)]
    pub bitrate: u32,
    /// The CAN FD frames' data-phase bit rate, bit/s. Default: 4 × --bitrate (2 Mbit/s on a
    /// 500 kbit/s bus).
    #[arg(long, allow_negative_numbers = true)]
    pub data_bitrate: Option<u32>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct DbcArgs {
    /// Check IDs, layouts, cycle times, transmitters and E2E signals; exit 1 on a problem.
    #[arg(long)]
    pub check: bool,
}

pub fn decode(a: DecodeArgs) -> Result<()> {
    use emu_brake::shell::capture::CaptureReader;
    use emu_brake::wire::decode::DecodePrinter;
    if let Some(path) = &a.dbc {
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError(format!("cannot read DBC `{}`: {e}", path.display())))?;
        if text != emu_brake::wire::DBC_TEXT {
            return Err(InputError(format!(
                "`{}` is not the DBC this binary was built from (dbc/emu_brake.dbc); rebuild to decode with it",
                path.display()
            ))
            .into());
        }
    }
    let reader =
        CaptureReader::open(std::path::Path::new(&a.log)).map_err(|e| InputError(e.to_string()))?;
    let mut d = DecodePrinter::new();
    let mut out = std::io::stdout().lock();
    let mut line = String::with_capacity(128);
    let mut frames = reader;
    for f in frames.by_ref() {
        let f = f.map_err(|e| InputError(e.to_string()))?;
        d.line(&f, &mut line);
        writeln!(out, "{line}")?;
    }
    match frames.skipped() {
        0 => {}
        1 => writeln!(out, "(1 entry skipped: a remote frame, or another object)")?,
        n => writeln!(
            out,
            "({n} entries skipped: remote frames, or other objects)"
        )?,
    }
    writeln!(out)?;
    write!(out, "{}", d.summary())?;
    Ok(())
}

pub fn busload(a: BusloadArgs) -> Result<()> {
    let consist = Consist::parse(&a.consist).map_err(ConfigError::from)?;
    check_tick_ms(a.tick_ms)?;
    if !(10_000..=1_000_000).contains(&a.bitrate) {
        return Err(InputError(format!(
            "--bitrate {}: expected 10000 to 1000000 bit/s",
            a.bitrate
        ))
        .into());
    }
    let data = a.data_bitrate.unwrap_or(a.bitrate.saturating_mul(4));
    if !(a.bitrate..=8_000_000).contains(&data) {
        return Err(InputError(format!(
            "--data-bitrate {data}: expected {} (the nominal rate) to 8000000 bit/s",
            a.bitrate
        ))
        .into());
    }
    let l = emu_brake::wire::busload::bus_load(&consist, a.tick_ms, a.bitrate, data);
    if a.json {
        print_json(&l)?;
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "bus load of {} at a {} ms tick on {} bit/s, FD data at {} bit/s (worst-case stuffing)",
        l.consist, l.tick_ms, l.bitrate, l.data_bitrate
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
    if l.load_pct > 100.0 {
        writeln!(
            out,
            "OVERLOAD: {:.0} % of {} bit/s; this bus cannot carry the consist at a {} ms tick (raise --bitrate or --tick-ms)",
            l.load_pct, l.bitrate, l.tick_ms
        )?;
    } else if l.load_pct > 50.0 {
        writeln!(
            out,
            "note: above 50 %, more than a CAN bus is usually loaded to"
        )?;
    }
    Ok(())
}

pub fn dbc(a: DbcArgs) -> Result<()> {
    use emu_brake::wire::{MESSAGES, check};
    if !a.check {
        write!(std::io::stdout().lock(), "{}", emu_brake::wire::DBC_TEXT)?;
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
