//! `montecarlo rare`: P(stop > D) down to one in a million by subset simulation
//! (`analysis::subset`), in independent runs that shard (`--shard I/N` over the runs), and
//! `montecarlo rare-merge`, which joins the shards' `--out` files into the report of one run.

use super::super::InputError;
use super::super::params::{ParamArgs, resolve};
use super::super::progress::Progress;
use super::super::shard::shard_of;
use super::{parse_limits, study_name, study_section};
use anyhow::{Context, Result};
use clap::Args;
use emu_brake::analysis::montecarlo::{self, Study};
use emu_brake::analysis::subset::{self, Estimate, Run, Settings};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::PathBuf;

#[derive(Args)]
pub struct RareArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// A TOML file whose `[montecarlo]` gives the distributions.
    #[arg(long)]
    pub study: Option<PathBuf>,
    /// A limit D, m: P(stop > D) is estimated (repeatable; the run goes on until it passes the
    /// longest).
    #[arg(long = "limit-m", required = true, allow_negative_numbers = true)]
    pub limit_m: Vec<f64>,
    /// Stops per level (N).
    #[arg(long, default_value_t = 2000, allow_negative_numbers = true)]
    pub per_level: usize,
    /// Each level's conditional probability.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub p0: f64,
    /// Independent runs (their spread gives the interval).
    #[arg(long, default_value_t = 4, allow_negative_numbers = true)]
    pub runs: u64,
    #[arg(long, allow_negative_numbers = true, default_value_t = 1)]
    pub seed: u64,
    /// Run only the I-th of N slices of the runs (`--shard 2/4`).
    #[arg(long, allow_negative_numbers = true)]
    pub shard: Option<String>,
    /// Write the runs (JSON) for `montecarlo rare-merge`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct RareMergeArgs {
    /// The shards' `--out` files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

/// What a shard writes: the study it belongs to and its runs.
#[derive(Serialize, Deserialize)]
struct Part {
    study: String,
    name: String,
    seed: u64,
    runs: u64,
    shard: (u64, u64),
    settings: Settings,
    limits: Vec<f64>,
    done: Vec<Run>,
}

fn check(a: &RareArgs) -> Result<Settings> {
    parse_limits(&a.limit_m)?;
    if !(100..=1_000_000).contains(&a.per_level) {
        let n = a.per_level;
        return Err(InputError(format!("--per-level {n}: expected 100 to 1000000 stops")).into());
    }
    if !(a.p0 >= 0.01 && a.p0 <= 0.5) {
        return Err(InputError(format!("--p0 {}: expected 0.01 to 0.5", a.p0)).into());
    }
    if !(1..=10_000).contains(&a.runs) {
        return Err(InputError(format!("--runs {}: expected 1 to 10000", a.runs)).into());
    }
    Ok(Settings {
        per_level: a.per_level,
        p0: a.p0,
        ..Settings::default()
    })
}

pub fn rare(a: RareArgs) -> Result<()> {
    let set = check(&a)?;
    let (shard, shards) = shard_of(a.shard.as_deref())?;
    if let Some(out) = &a.out {
        super::super::outputs::check_with_inputs(
            &[super::super::outputs::file("--out", out)],
            &[],
        )?;
    }
    let mut base = resolve(&a.params)?;
    if let Some(path) = &a.study {
        base.montecarlo = study_section(path)?;
    }
    if base.montecarlo.is_empty() {
        return Err(InputError("no distributions: give `[montecarlo]` in the parameter file or --study FILE (docs/montecarlo.md)".into()).into());
    }
    let s = Study {
        base,
        seed: a.seed,
        n: a.runs,
    };
    s.stop(0)?;
    let runs = montecarlo::shard(shard, shards, a.runs);
    let name = study_name(&a.params, &s);
    eprintln!(
        "montecarlo rare: runs {}..{} of {} (seed {}), N = {} a level, p0 = {}",
        runs.start, runs.end, a.runs, a.seed, set.per_level, set.p0
    );
    // About N a level and 1 + log10(1/P) levels: the progress's estimate.
    let deepest = 2 + (1.0 / a.p0).log10().recip().ceil() as usize * 6;
    let progress = Progress::new(
        "montecarlo rare",
        runs.clone().count() * set.per_level * deepest,
    );
    let mut done = Vec::new();
    for r in runs {
        let tick = |k: u64| (0..k).for_each(|_| progress.inc());
        let job = subset::Job {
            set: &set,
            limits: &a.limit_m,
            seed: a.seed,
            run: r,
            done: &tick,
        };
        done.push(subset::run(&s, &job)?);
    }
    progress.bar.finish_and_clear();
    let part = Part {
        study: format!("{:016x}", s.fingerprint()),
        name,
        seed: a.seed,
        runs: a.runs,
        shard: (shard + 1, shards),
        settings: set,
        limits: a.limit_m.clone(),
        done,
    };
    if let Some(path) = &a.out {
        let mut file = super::super::output::create(path, "runs JSON")?;
        serde_json::to_writer_pretty(file.file(), &part)
            .with_context(|| format!("writing `{}`", path.display()))?;
        super::super::output::commit(file)?;
    }
    report(&part, shards > 1, a.json)
}

pub fn merge(a: RareMergeArgs) -> Result<()> {
    let mut parts: Vec<Part> = Vec::new();
    for path in &a.files {
        let text = super::super::params::read_at_most(
            path,
            "runs JSON",
            1 << 28,
            "a montecarlo rare --out file",
        )?;
        let p: Part = serde_json::from_str(&text).map_err(|e| {
            InputError(format!(
                "`{}`: {e}; expected a `montecarlo rare --out` file",
                path.display()
            ))
        })?;
        if let Some(f) = parts.first()
            && (&f.study, f.seed, f.runs, &f.limits, f.settings)
                != (&p.study, p.seed, p.runs, &p.limits, p.settings)
        {
            return Err(InputError(format!(
                "`{}` is another study or other settings than `{}`'s",
                path.display(),
                a.files[0].display()
            ))
            .into());
        }
        parts.push(p);
    }
    let Some(mut all) = parts.pop() else {
        return Err(InputError("no files".into()).into());
    };
    let shards = all.shard.1;
    for p in parts {
        all.done.extend(p.done);
    }
    all.done.sort_by_key(|r| r.run);
    if let Some(w) = all.done.windows(2).find(|w| w[0].run == w[1].run) {
        return Err(InputError(format!(
            "run {} is in two of the files: a shard given twice?",
            w[0].run
        ))
        .into());
    }
    let missing: Vec<String> = (0..shards)
        .filter(|k| {
            montecarlo::shard(*k, shards, all.runs).any(|r| !all.done.iter().any(|d| d.run == r))
        })
        .map(|k| format!("{}/{shards}", k + 1))
        .collect();
    if !missing.is_empty() {
        return Err(InputError(format!("shard {} missing: its runs are not in the files (run it again with --shard and the same options)", missing.join(", "))).into());
    }
    all.shard = (1, 1);
    report(&all, false, a.json)
}

fn report(p: &Part, partial: bool, json: bool) -> Result<()> {
    let combined: Vec<Estimate> = subset::combine(&p.done, &p.limits);
    let stops: u64 = p.done.iter().map(|r| r.stops).sum();
    if json {
        return super::super::print_json(&serde_json::json!({
            "study": p.name, "shard_only": partial, "method": "subset simulation (Au & Beck 2001)",
            "settings": p.settings, "seed": p.seed, "runs": p.done.len(), "stops": stops,
            "estimates": combined, "each_run": p.done,
        }));
    }
    let mut out = std::io::stdout().lock();
    let of = if partial {
        " (this shard only: merge the shards for the study)"
    } else {
        ""
    };
    writeln!(
        out,
        "{}: subset simulation, {} runs of N = {} a level, p0 = {}: {stops} stops{of}",
        p.name,
        p.done.len(),
        p.settings.per_level,
        p.settings.p0
    )?;
    let how = if p.done.len() > 1 {
        "of the runs: their spread or their own c.o.v., the larger"
    } else {
        "lognormal, the run's own c.o.v."
    };
    let deepest = p.done.iter().map(|r| r.levels.len()).max().unwrap_or(0);
    for e in &combined {
        if e.p <= 0.0 {
            // No run's levels reached it: say how deep they went, not a c.o.v. of nothing.
            writeln!(
                out,
                "P(stop > {:.1} m): not reached in {deepest} levels (P below about {:.0e}, or past the longest stop the study can make)",
                e.limit_m,
                p.settings.p0.powi(deepest as i32)
            )?;
            continue;
        }
        writeln!(
            out,
            "P(stop > {:.1} m) = {:.3e}, c.o.v. {:.2}; 95 % interval {:.3e} to {:.3e} ({how})",
            e.limit_m, e.p, e.cov, e.lo, e.hi
        )?;
    }
    for r in &p.done {
        let b: Vec<String> = r
            .levels
            .iter()
            .map(|l| format!("{:.1}", l.threshold_m))
            .collect();
        writeln!(
            out,
            "run {}: {} stops, thresholds {} m",
            r.run,
            r.stops,
            b.join(", ")
        )?;
    }
    Ok(())
}
