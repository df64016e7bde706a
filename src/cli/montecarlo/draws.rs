//! A study's draws file: a header line naming the study and its slice, then a row a draw;
//! what `montecarlo --out` writes and `montecarlo merge` reads back, every cell checked.

use super::super::InputError;
use anyhow::{Context, Result};
use emu_brake::analysis::montecarlo::{Draw, Sample};
use std::io::Write;
use std::path::Path;

/// The first line of a draws file: which study, which slice.
pub(super) struct Header {
    pub study: u64,
    pub seed: u64,
    pub n: u64,
    pub shard: (u64, u64),
}

const COLUMNS: [&str; 11] = [
    "draw",
    "tau_s",
    "t1_s",
    "t2_s",
    "curve_scale",
    "mass_scale",
    "mu",
    "gradient_permille",
    "stopped",
    "stop_distance_m",
    "stop_time_s",
];

pub(super) fn write_draws(path: &Path, h: &Header, samples: &[Sample]) -> Result<()> {
    let mut file = super::super::output::create(path, "draws CSV")?;
    let written = (|| -> Result<()> {
        let mut out = std::io::BufWriter::new(file.file());
        writeln!(
            out,
            "# emu-brake montecarlo study {:016x} seed {} n {} shard {}/{}",
            h.study, h.seed, h.n, h.shard.0, h.shard.1
        )?;
        let mut w = csv::Writer::from_writer(out);
        w.write_record(COLUMNS)?;
        for s in samples {
            let d = &s.draw;
            w.write_record([
                s.i.to_string(),
                d.tau_s.to_string(),
                d.t1_s.to_string(),
                d.t2_s.to_string(),
                d.curve_scale.to_string(),
                d.mass_scale.to_string(),
                d.mu.map(|m| m.to_string()).unwrap_or_default(),
                d.gradient_permille.to_string(),
                s.stopped.to_string(),
                s.stop_distance_m.to_string(),
                s.stop_time_s.to_string(),
            ])?;
        }
        Ok(w.flush()?)
    })();
    written.with_context(|| format!("writing `{}`", path.display()))?;
    super::super::output::commit(file)
}

fn read_header(line: &str, path: &Path) -> Result<Header> {
    let bad = || {
        InputError(format!(
            "`{}`: its first line is not a `montecarlo --out` header: {line:?}",
            path.display()
        ))
    };
    let w: Vec<&str> = line.split_whitespace().collect();
    let (Some(study), Some(seed), Some(n), Some(shard)) = (w.get(4), w.get(6), w.get(8), w.get(10))
    else {
        return Err(bad().into());
    };
    let (i, k) = shard.split_once('/').ok_or_else(bad)?;
    Ok(Header {
        study: u64::from_str_radix(study, 16).map_err(|_| bad())?,
        seed: seed.parse().map_err(|_| bad())?,
        n: n.parse().map_err(|_| bad())?,
        shard: (i.parse().map_err(|_| bad())?, k.parse().map_err(|_| bad())?),
    })
}

pub(super) fn read_draws(path: &Path) -> Result<(Header, Vec<Sample>)> {
    let text =
        super::super::params::read_at_most(path, "draws CSV", 1 << 32, "a montecarlo --out file")?;
    if !text.is_empty() && !text.ends_with('\n') {
        // `--out` ends every row with a newline: a file without one at its end was cut short.
        return Err(InputError(format!(
            "`{}` line {}: the file ends mid-line; expected a whole `montecarlo --out` file (cut short?)",
            path.display(),
            text.lines().count()
        ))
        .into());
    }
    let (first, rest) = text.split_once('\n').unwrap_or((&text, ""));
    let head = read_header(first, path)?;
    let mut r = csv::Reader::from_reader(rest.as_bytes());
    let mut out = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let at = || format!("`{}` line {}", path.display(), line + 3);
        let rec = rec.map_err(|e| {
            InputError(format!("{}: {e}; expected {} columns", at(), COLUMNS.len()))
        })?;
        // Every cell a finite number, none negative (a draw's index, times, scales and
        // distances; a gradient alone may be negative).
        let f = |k: usize| -> Result<f64> {
            let cell = rec.get(k).unwrap_or("");
            let v: f64 = cell.parse().unwrap_or(f64::NAN);
            if !v.is_finite() || (v < 0.0 && COLUMNS[k] != "gradient_permille") {
                let want = if COLUMNS[k] == "gradient_permille" {
                    "a finite number"
                } else {
                    "a finite number ≥ 0"
                };
                return Err(InputError(format!(
                    "{}: {} = {cell:?}; expected {want}",
                    at(),
                    COLUMNS.get(k).unwrap_or(&"?")
                ))
                .into());
            }
            Ok(v)
        };
        let stopped = match rec.get(8) {
            Some("true") => true,
            Some("false") => false,
            other => {
                return Err(InputError(format!(
                    "{}: stopped = {:?}; expected true or false",
                    at(),
                    other.unwrap_or("")
                ))
                .into());
            }
        };
        let mu = rec
            .get(6)
            .filter(|c| !c.is_empty())
            .map(|_| f(6))
            .transpose()?;
        out.push(Sample {
            i: f(0)? as u64,
            draw: Draw {
                tau_s: f(1)?,
                t1_s: f(2)?,
                t2_s: f(3)?,
                curve_scale: f(4)?,
                mass_scale: f(5)?,
                mu,
                gradient_permille: f(7)?,
            },
            stopped,
            stop_distance_m: f(9)?,
            stop_time_s: f(10)?,
        });
    }
    Ok((head, out))
}
