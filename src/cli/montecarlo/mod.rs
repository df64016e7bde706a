//! `montecarlo`: a seeded study of stopping distances on every core, its shards, and the merge
//! of shards into the report of one run.

use super::InputError;
use super::params::{ParamArgs, read_bounded, resolve, source_name};
use super::progress::Progress;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use emu_brake::analysis::exceedance::{self, Exceedance};
use emu_brake::analysis::montecarlo::{self, Report, Sample, Study};
use emu_brake::config::ConfigError;
use emu_brake::config::params::MonteCarloParams;
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct MonteCarloArgs {
    #[command(subcommand)]
    pub merge: Option<MergeCommand>,
    #[command(flatten)]
    pub run: StudyArgs,
}

#[derive(Subcommand)]
pub enum MergeCommand {
    /// Join the draws of a study's shards (their --out files) into the report of one run.
    Merge(MergeArgs),
    /// P(stop > D) down to one in a million by subset simulation, in runs that shard.
    Rare(rare::RareArgs),
    /// Join the runs of `montecarlo rare` shards (their --out files) into one report.
    #[command(name = "rare-merge")]
    RareMerge(rare::RareMergeArgs),
}

#[derive(Args)]
pub struct StudyArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// A TOML file whose `[montecarlo]` gives the distributions (instead of the parameter
    /// file's own section).
    #[arg(long)]
    pub study: Option<PathBuf>,
    /// The number of draws.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true)]
    pub n: u64,
    #[arg(long, allow_negative_numbers = true, default_value_t = 1)]
    pub seed: u64,
    /// Run only the I-th of N slices of the draws (`--shard 3/8`, I from 1).
    #[arg(long, allow_negative_numbers = true)]
    pub shard: Option<String>,
    #[command(flatten)]
    pub to: Outputs,
}

#[derive(Args)]
pub struct MergeArgs {
    /// The shards' draw files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub to: Outputs,
}

/// Where a study's draws, figure and report go (a run's and a merge's alike).
#[derive(Args)]
pub struct Outputs {
    /// Write every draw, its parameters and its stop, to this CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the histogram and the cumulative distribution (.png or .svg).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// A limit D, m: report P(stop > D), its count and its Clopper–Pearson 95 % interval
    /// (repeatable).
    #[arg(long = "limit-m", allow_negative_numbers = true)]
    pub limit_m: Vec<f64>,
    #[arg(long)]
    pub json: bool,
}

/// Limits in metres: each finite and above 0.
pub(crate) fn parse_limits(limits: &[f64]) -> Result<()> {
    match limits
        .iter()
        .find(|d| !(d.is_finite() && **d > 0.0 && **d <= 1e6))
    {
        Some(d) => Err(InputError(format!(
            "--limit-m {d}: expected a distance above 0 and at most 1000000 m"
        ))
        .into()),
        None => Ok(()),
    }
}

/// A study's title: its parameter set, consist, level and speed.
fn study_name(params: &ParamArgs, s: &Study) -> String {
    format!(
        "{} ({}), {} from {} km/h",
        source_name(params, "paper-tm-mmt"),
        s.base.consist,
        s.base.run.level,
        s.base.run.v0_kmh
    )
}

mod draws;
mod rare;
use draws::{Header, read_draws, write_draws};

pub(crate) fn study_section(path: &Path) -> Result<MonteCarloParams> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct File {
        montecarlo: MonteCarloParams,
    }
    let text = read_bounded(path, "study file")?;
    let f: File = toml::from_str(&text)
        .map_err(|e| ConfigError::toml(&text, &e))
        .with_context(|| format!("in study file `{}`", path.display()))?;
    f.montecarlo
        .validate()
        .map_err(ConfigError::from)
        .with_context(|| format!("in study file `{}`", path.display()))?;
    Ok(f.montecarlo)
}

pub fn montecarlo(a: MonteCarloArgs) -> Result<()> {
    match a.merge {
        Some(MergeCommand::Merge(m)) => merge(m),
        Some(MergeCommand::Rare(r)) => rare::rare(r),
        Some(MergeCommand::RareMerge(m)) => rare::merge(m),
        None => study(a.run),
    }
}

/// A study's outputs, checked before its first draw; none may be one of its inputs.
fn check_outputs(to: &Outputs, inputs: &[(&str, &Path)]) -> Result<()> {
    use super::outputs::{check_with_inputs, figure, file};
    parse_limits(&to.limit_m)?;
    let outs: Vec<_> = (to.out.iter().map(|p| file("--out", p)))
        .chain(to.plot.iter().map(|p| figure("--plot", p)))
        .collect();
    check_with_inputs(&outs, inputs)
}

fn study(a: StudyArgs) -> Result<()> {
    let inputs: Vec<(&str, &Path)> = (a.study.iter().map(|p| ("--study", p.as_path())))
        .chain(a.params.config.iter().map(|p| ("--config", p.as_path())))
        .collect();
    check_outputs(&a.to, &inputs)?;
    let mut base = resolve(&a.params)?;
    if let Some(path) = &a.study {
        base.montecarlo = study_section(path)?;
    }
    if base.montecarlo.is_empty() {
        return Err(InputError("no distributions: give `[montecarlo]` in the parameter file or --study FILE (docs/montecarlo.md)".into()).into());
    }
    if !(1..=100_000_000).contains(&a.n) {
        return Err(InputError(format!("--n {}: expected 1 to 100000000 draws", a.n)).into());
    }
    let (shard, shards) = super::shard::shard_of(a.shard.as_deref())?;
    let s = Study {
        base,
        seed: a.seed,
        n: a.n,
    };
    let range = montecarlo::shard(shard, shards, a.n);
    // Draw 0 first: a distribution that draws an invalid parameter is named before the batch.
    s.stop(range.start.min(a.n.saturating_sub(1)))?;
    let count = range.end - range.start;
    eprintln!(
        "montecarlo: {count} stops (draws {}..{} of {}, seed {}) on {} threads",
        range.start,
        range.end,
        a.n,
        a.seed,
        rayon::current_num_threads()
    );
    let progress = Progress::new("montecarlo", count as usize);
    let t0 = std::time::Instant::now();
    let samples = s.run(range.clone(), &|| progress.inc())?;
    progress.bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    eprintln!(
        "{count} stops in {wall:.2} s ({:.0} stops/s)",
        count as f64 / wall.max(1e-9)
    );
    let head = Header {
        study: s.fingerprint(),
        seed: a.seed,
        n: a.n,
        shard: (shard + 1, shards),
    };
    if let Some(path) = &a.to.out {
        write_draws(path, &head, &samples)?;
    }
    let name = study_name(&a.params, &s);
    finish(&samples, &name, shards > 1, &a.to)
}

fn merge(a: MergeArgs) -> Result<()> {
    let inputs: Vec<(&str, &Path)> = a.files.iter().map(|p| ("FILES", p.as_path())).collect();
    check_outputs(&a.to, &inputs)?;
    let mut all = Vec::new();
    let mut first: Option<Header> = None;
    for path in &a.files {
        let (h, samples) = read_draws(path)?;
        if let Some(f) = &first
            && (f.study, f.seed, f.n) != (h.study, h.seed, h.n)
        {
            return Err(InputError(format!("`{}` is another study (study {:016x}, seed {}, n {}) than the first file's (study {:016x}, seed {}, n {})", path.display(), h.study, h.seed, h.n, f.study, f.seed, f.n)).into());
        }
        first.get_or_insert(h);
        all.extend(samples);
    }
    let Some(h) = first else {
        return Err(InputError("no files".into()).into());
    };
    all.sort_by_key(|s| s.i);
    if let Some(s) = all.last().filter(|s| s.i >= h.n) {
        return Err(InputError(format!(
            "draw {} is beyond the study's {} draws (0 to {})",
            s.i,
            h.n,
            h.n.saturating_sub(1)
        ))
        .into());
    }
    let dup = all.windows(2).find(|w| w[0].i == w[1].i).map(|w| w[0].i);
    if let Some(i) = dup {
        return Err(InputError(format!(
            "draw {i} is in two of the files: a shard given twice?"
        ))
        .into());
    }
    if all.len() as u64 != h.n {
        return Err(InputError(missing_shards(&all, &h)).into());
    }
    if let Some(path) = &a.to.out {
        write_draws(path, &Header { shard: (1, 1), ..h }, &all)?;
    }
    finish(
        &all,
        &format!("{} files merged", a.files.len()),
        false,
        &a.to,
    )
}

fn finish(samples: &[Sample], name: &str, partial: bool, to: &Outputs) -> Result<()> {
    let (plot, json) = (to.plot.as_deref(), to.json);
    let exceed: Vec<Exceedance> = (to.limit_m.iter())
        .map(|d| exceedance::of(samples, *d))
        .collect();
    let Some(r) = montecarlo::report(samples) else {
        if samples.is_empty() && partial {
            // A shard's slice may be empty (`--n 3 --shard 1/4`): its file is still a part.
            if json {
                return super::print_json(
                    &json!({ "study": name, "shard_only": true, "report": null }),
                );
            }
            writeln!(
                std::io::stdout().lock(),
                "{name}: 0 stops in this shard (its slice of the draws is empty)"
            )?;
            return Ok(());
        }
        anyhow::bail!(
            "{name}: none of the {} draws stopped within t_max: no stopping-distance statistics (raise --t-max, or check the distributions)",
            samples.len()
        );
    };
    if let Some(path) = plot {
        let d: Vec<f64> = samples
            .iter()
            .filter(|s| s.stopped)
            .map(|s| s.stop_distance_m)
            .collect();
        let ext = super::outputs::figure_ext(path);
        let file = super::output::create_with_suffix(path, "figure", &format!(".{ext}"))?;
        let n = samples.len() as u64;
        let fig = emu_brake::analysis::mcplot::Figure {
            distances: &d,
            n,
            report: &r,
            limits: &exceed,
            title: name,
        };
        emu_brake::analysis::mcplot::render(&fig, file.working_path())
            .map_err(|e| super::analysis::figure_error(path, e))?;
        super::output::commit(file)?;
        eprintln!("wrote {}", path.display());
    }
    if json {
        return super::print_json(
            &json!({ "study": name, "shard_only": partial, "report": r, "exceedance": exceed }),
        );
    }
    print_report(&r, name, partial)?;
    let mut out = std::io::stdout().lock();
    for e in &exceed {
        writeln!(
            out,
            "P(stop > {:.1} m) = {:.3e}: {} of {} stops; 95 % interval {:.3e} to {:.3e} (Clopper-Pearson)",
            e.limit_m, e.p, e.exceedances, e.n, e.lo, e.hi
        )?;
    }
    Ok(())
}

fn print_report(r: &Report, name: &str, partial: bool) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let of = if partial {
        " (this shard only: merge the shards for the study)"
    } else {
        ""
    };
    let stops = if r.n == 1 {
        "1 stop".to_string()
    } else {
        format!("{} stops", r.n)
    };
    writeln!(out, "{name}: {stops}{of}, {} stopped", r.stopped)?;
    if let Some(f) = &r.first_not_stopped {
        writeln!(
            out,
            "NOT STOPPED: {} draws ran to t_max without stopping (the first: draw {}, {:.2} m in {:.2} s); the statistics below are conditional on stopping, over the {} that stopped, and understate the tail",
            r.n - r.stopped,
            f.i,
            f.stop_distance_m,
            f.stop_time_s,
            r.stopped
        )?;
    }
    writeln!(
        out,
        "stopping distance: mean {:.2} m, sd {:.2} m; p50 {:.2}, p90 {:.2}, p99 {:.2}, p99.9 {:.2} m",
        r.mean_m, r.sd_m, r.p50_m, r.p90_m, r.p99_m, r.p999_m
    )?;
    let (w, d) = (&r.worst, &r.worst.draw);
    let mu = d.mu.map(|m| format!(", mu {m:.3}")).unwrap_or_default();
    writeln!(
        out,
        "worst: draw {}, {:.2} m in {:.2} s: tau {:.3} s, T1 {:.3} s, T2 {:.3} s, curves ×{:.3}, masses ×{:.3}{mu}, gradient {:+.2} ‰",
        w.i,
        w.stop_distance_m,
        w.stop_time_s,
        d.tau_s,
        d.t1_s,
        d.t2_s,
        d.curve_scale,
        d.mass_scale,
        d.gradient_permille
    )?;
    Ok(())
}

/// The shards (as the first file's `--shard` cut the draws) not all in the files.
fn missing_shards(all: &[Sample], h: &Header) -> String {
    let k = h.shard.1;
    let have = |i: u64| all.binary_search_by_key(&i, |s| s.i).is_ok();
    let gone: Vec<String> = (0..k)
        .filter(|j| montecarlo::shard(*j, k, h.n).any(|i| !have(i)))
        .map(|j| format!("{}/{k}", j + 1))
        .take(20)
        .collect();
    format!(
        "the files hold {} of the study's {} draws: shard {} missing (run it again with --shard and the same options)",
        all.len(),
        h.n,
        gone.join(", ")
    )
}
