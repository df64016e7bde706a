//! `sweep`: a grid of stops on every core, a shard of it (`--shard I/N`, a Slurm array task's
//! share), and `sweep merge`, which joins the shards' CSVs into the one-process CSV, byte for
//! byte.

use super::InputError;
use super::params::base_params;
use super::progress::Progress;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use emu_brake::analysis::sweep::{self, Grid, Row};
use emu_brake::config::{ConfigError, Params};
use std::path::{Path, PathBuf};

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepCommand {
    #[command(subcommand)]
    pub merge: Option<SweepMerge>,
    #[command(flatten)]
    pub run: SweepArgs,
}

#[derive(Subcommand)]
pub enum SweepMerge {
    /// Join the CSVs of a sweep's shards (`--shard I/N --out`) into the CSV of one run.
    Merge(SweepMergeArgs),
}

#[derive(Args)]
pub struct SweepMergeArgs {
    /// The shards' CSVs.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The CSV to write (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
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
    #[arg(long, required = true)]
    pub consists: Option<String>,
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
    /// Run only the I-th of N slices of the grid's stops (`--shard 3/8`, I from 1); its CSV
    /// starts with a line that `sweep merge` reads.
    #[arg(long, allow_negative_numbers = true)]
    pub shard: Option<String>,
    /// The CSV to write (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn sweep(c: SweepCommand) -> Result<()> {
    match c.merge {
        Some(SweepMerge::Merge(m)) => merge(m),
        None => run(c.run),
    }
}

fn header(cars: usize) -> Vec<String> {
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

/// The CSV of `rows`, after `first` (a shard's line) if any.
fn csv_text(first: Option<&str>, cars: usize, rows: &[Row]) -> Result<Vec<u8>> {
    let mut buf = Vec::new();
    if let Some(line) = first {
        buf.extend_from_slice(line.as_bytes());
        buf.push(b'\n');
    }
    let mut w = csv::Writer::from_writer(&mut buf);
    w.write_record(header(cars))?;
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
    w.flush()?;
    drop(w);
    Ok(buf)
}

/// Writes `bytes` to `out`, or to standard output.
fn write_out(out: Option<&Path>, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    match out {
        Some(path) => {
            let mut file = super::output::create(path, "sweep CSV")?;
            file.file()
                .write_all(bytes)
                .with_context(|| format!("writing `{}`", path.display()))?;
            super::output::commit(file)
        }
        None => Ok(std::io::stdout().lock().write_all(bytes)?),
    }
}

/// The grid's identity, for a merge to check that its shards belong together: FNV-1a over the
/// parameter set and the grid's options.
fn fingerprint(p: &Params, a: &SweepArgs) -> u64 {
    let text = serde_json::to_string(p).unwrap_or_default();
    let grid = format!("{:?}|{}|{}|{}", a.consists, a.levels, a.v0, a.load);
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for b in text.bytes().chain(grid.bytes()) {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3);
    }
    h
}

fn run(a: SweepArgs) -> Result<()> {
    let outs: Vec<_> = (a.out.iter())
        .map(|p| super::outputs::file("--out", p))
        .collect();
    super::outputs::check(&outs)?;
    let (shard, shards) = super::shard::shard_of(a.shard.as_deref())?;
    let mut p = base_params(a.preset.as_deref(), a.config.as_deref(), "paper-tm-mmt")?;
    if let Some(dt) = a.dt {
        p.run.dt_s = dt;
    }
    p.validate().map_err(ConfigError::from)?;
    let grid = Grid {
        consists: sweep::parse_consists(a.consists.as_deref().unwrap_or(""))?,
        levels: sweep::parse_levels(&a.levels)?,
        v0_kmh: sweep::parse_speeds(&a.v0).map_err(ConfigError::from)?,
        loads: sweep::parse_loads(&a.load, &p).map_err(ConfigError::from)?,
    };
    let n = grid.runs();
    let slice = emu_brake::analysis::montecarlo::shard(shard, shards, n as u64);
    let slice = slice.start as usize..slice.end as usize;
    // Said once the whole grid is known good, and before the first stop runs.
    let share = match a.shard {
        Some(_) => format!("{} of {n}", slice.len()),
        None => n.to_string(),
    };
    eprintln!(
        "sweep: {share} stops ({} consists × {} levels × {} speeds × {} loads) on {} threads",
        grid.consists.len(),
        grid.levels.len(),
        grid.v0_kmh.len(),
        grid.loads.len(),
        rayon::current_num_threads()
    );
    let progress = Progress::new("sweep", slice.len());
    let t0 = std::time::Instant::now();
    let rows = sweep::run(&p, &grid, slice.clone(), &|| progress.inc())?;
    progress.bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let cars = grid.consists.iter().map(|c| c.cars()).max().unwrap_or(0);
    let first = a.shard.is_some().then(|| {
        format!(
            "# emu-brake sweep grid {:016x} shard {}/{shards} stops {}..{} of {n}",
            fingerprint(&p, &a),
            shard + 1,
            slice.start,
            slice.end
        )
    });
    write_out(a.out.as_deref(), &csv_text(first.as_deref(), cars, &rows)?)?;
    eprintln!(
        "{} stops in {wall:.2} s ({:.0} stops/s on {} threads)",
        rows.len(),
        rows.len() as f64 / wall.max(1e-9),
        rayon::current_num_threads()
    );
    Ok(())
}

/// A shard's first line: grid, I, N, first stop, end, of.
fn shard_line(line: &str, path: &Path) -> Result<(String, u64, u64, u64, u64, u64)> {
    let bad = || {
        InputError(format!(
            "`{}`: its first line is not a `sweep --shard` line: {line:?}",
            path.display()
        ))
    };
    let w: Vec<&str> = line.split_whitespace().collect();
    let (Some(grid), Some(shard), Some(range), Some(of)) =
        (w.get(4), w.get(6), w.get(8), w.get(10))
    else {
        return Err(bad().into());
    };
    let num = |s: &str| s.parse::<u64>().map_err(|_| bad());
    let (i, k) = shard.split_once('/').ok_or_else(bad)?;
    let (from, to) = range.split_once("..").ok_or_else(bad)?;
    Ok((
        grid.to_string(),
        num(i)?,
        num(k)?,
        num(from)?,
        num(to)?,
        num(of)?,
    ))
}

fn merge(a: SweepMergeArgs) -> Result<()> {
    let inputs: Vec<(&str, &Path)> = a.files.iter().map(|p| ("FILES", p.as_path())).collect();
    let outs: Vec<_> = (a.out.iter())
        .map(|p| super::outputs::file("--out", p))
        .collect();
    super::outputs::check_with_inputs(&outs, &inputs)?;
    let mut parts = Vec::new();
    for path in &a.files {
        let text =
            super::params::read_at_most(path, "sweep CSV", 1 << 32, "a `sweep --shard` CSV")?;
        let (first, rest) = text.split_once('\n').unwrap_or((&text, ""));
        let line = shard_line(first, path)?;
        let (head, body) = rest.split_once('\n').unwrap_or((rest, ""));
        parts.push((line, head.to_string(), body.to_string(), path.clone()));
    }
    parts.sort_by_key(|p| p.0.1);
    let Some(((grid, _, k, _, _, n), head, _, _)) = parts.first().cloned() else {
        return Err(InputError("no files".into()).into());
    };
    for ((g, i, kk, from, to, nn), h, body, path) in &parts {
        let rows = body.lines().count() as u64;
        if (g, *kk, *nn, h) != (&grid, k, n, &head) {
            return Err(InputError(format!("`{}` is shard {i}/{kk} of another grid (grid {g}, {nn} stops) than the first file's (grid {grid}, {n} stops, {k} shards)", path.display())).into());
        }
        if rows != to - from || !body.is_empty() && !body.ends_with('\n') {
            return Err(InputError(format!(
                "`{}`: shard {i}/{kk} holds {rows} rows of its {} (cut short?)",
                path.display(),
                to - from
            ))
            .into());
        }
    }
    let have: Vec<u64> = parts.iter().map(|p| p.0.1).collect();
    if let Some(w) = have.windows(2).find(|w| w[0] == w[1]) {
        return Err(InputError(format!("shard {}/{k} is in two of the files", w[0])).into());
    }
    let missing: Vec<String> = (1..=k)
        .filter(|i| !have.contains(i))
        .map(|i| format!("{i}/{k}"))
        .collect();
    if !missing.is_empty() {
        return Err(InputError(format!(
            "shard {} missing: run it again with --shard and the same options",
            missing.join(", ")
        ))
        .into());
    }
    let mut out = format!("{head}\n").into_bytes();
    for (_, _, body, _) in &parts {
        out.extend_from_slice(body.as_bytes());
    }
    write_out(a.out.as_deref(), &out)
}
