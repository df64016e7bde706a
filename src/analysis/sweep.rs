//! A grid of stops — consists × levels × initial speeds × loads — run in parallel on every core
//! (rayon). The whole grid is parsed and every model built before the first run, so a bad entry
//! stops the sweep at once and is named.

use crate::config::ConfigError;
use crate::config::Params;
use crate::model::Model;
use crate::model::consist::Consist;
use crate::model::curves::BrakeLevel;
use crate::model::error::FieldError;
use crate::model::simulator::{self, RunSpec};
use rayon::prelude::*;

#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    pub name: String,
    pub added_t: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub consists: Vec<Consist>,
    pub levels: Vec<BrakeLevel>,
    pub v0_kmh: Vec<f64>,
    pub loads: Vec<Load>,
}

impl Grid {
    pub fn runs(&self) -> usize {
        self.consists.len() * self.levels.len() * self.v0_kmh.len() * self.loads.len()
    }
}

/// `TM+MMT,TMM+M+M+MMT` or `[0,1]+[1,1,0],TM`: consists separated by the commas that are not
/// inside a code array's brackets.
pub fn parse_consists(s: &str) -> Result<Vec<Consist>, ConfigError> {
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for (i, ch) in s.char_indices() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts
        .into_iter()
        .map(|c| Consist::parse(c).map_err(ConfigError::from))
        .collect()
}

/// `1N..7N,EB`, `3N`, `REL`: a level or an inclusive range of service levels.
pub fn parse_levels(s: &str) -> Result<Vec<BrakeLevel>, ConfigError> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim) {
        if let Some((a, b)) = part.split_once("..") {
            match (BrakeLevel::parse(a)?, BrakeLevel::parse(b)?) {
                (BrakeLevel::Service(x), BrakeLevel::Service(y)) if x <= y => {
                    out.extend((x..=y).map(BrakeLevel::Service));
                }
                _ => {
                    return Err(FieldError::new(
                        "--levels",
                        part,
                        "a range of service levels such as 1N..7N",
                    )
                    .into());
                }
            }
        } else {
            out.push(BrakeLevel::parse(part)?);
        }
    }
    Ok(out)
}

/// `80:350:10` (from, to inclusive, step) or a list `100,200,300`, km/h.
pub fn parse_speeds(s: &str) -> Result<Vec<f64>, FieldError> {
    let bad = |why: &str| FieldError::new("--v0", s, why);
    let num = |x: &str| {
        x.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0 && *v <= 500.0)
    };
    let parts: Vec<&str> = s.split(':').collect();
    match parts.as_slice() {
        [a, b, c] => {
            let (a, b, c) = (
                num(a).ok_or_else(|| bad("FROM:TO:STEP of speeds above 0 and at most 500 km/h"))?,
                num(b).ok_or_else(|| bad("FROM:TO:STEP of speeds above 0 and at most 500 km/h"))?,
                num(c).ok_or_else(|| bad("a STEP above 0"))?,
            );
            if b < a {
                return Err(bad("TO at or above FROM"));
            }
            let n = ((b - a) / c + 1e-9).floor() as usize;
            if n > 100_000 {
                return Err(bad("at most 100000 speeds"));
            }
            Ok((0..=n).map(|i| a + i as f64 * c).collect())
        }
        [_] => s
            .split(',')
            .map(|x| num(x).ok_or_else(|| bad("speeds above 0 and at most 500 km/h")))
            .collect(),
        _ => Err(bad("FROM:TO:STEP or a comma-separated list")),
    }
}

/// `AW0,AW2` (the parameter file's `[load]`) or tonnes a car, `0,5.5`.
pub fn parse_loads(s: &str, params: &Params) -> Result<Vec<Load>, FieldError> {
    s.split(',')
        .map(|x| {
            let x = x.trim();
            if let Some(t) = params.load.named(x) {
                return Ok(Load {
                    name: x.to_ascii_uppercase(),
                    added_t: t,
                });
            }
            match x.parse::<f64>() {
                Ok(t) if t.is_finite() && (0.0..=100.0).contains(&t) => Ok(Load {
                    name: format!("{t}t"),
                    added_t: t,
                }),
                _ => Err(FieldError::new(
                    "--load",
                    x,
                    "AW0, AW1, AW2, AW3 or tonnes a car from 0 to 100",
                )),
            }
        })
        .collect()
}

/// One stop of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub consist: String,
    pub level: BrakeLevel,
    pub v0_kmh: f64,
    pub load: String,
    pub added_t: f64,
    pub stopped: bool,
    pub stop_distance_m: f64,
    pub stop_time_s: f64,
    pub mean_decel_mps2: f64,
    pub peak_pneumatic_kn: Vec<f64>,
    pub peak_pressure_kpa: Vec<f64>,
}

/// Runs the stops `range` of the grid (its order: consist, load, level, speed) on every core,
/// in that order. `done` is called after each run (for progress).
pub fn run(
    params: &Params,
    grid: &Grid,
    range: std::ops::Range<usize>,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Row>, ConfigError> {
    // Every model first: a bad consist or load stops the sweep before any run.
    let mut models: Vec<(Model, &Load)> = Vec::new();
    for c in &grid.consists {
        for l in &grid.loads {
            let mut p = params.clone();
            p.consist = c.clone();
            models.push((p.model_loaded(l.added_t)?, l));
        }
    }
    let mut jobs = Vec::with_capacity(grid.runs());
    for (mi, _) in models.iter().enumerate() {
        for &level in &grid.levels {
            for &v0 in &grid.v0_kmh {
                jobs.push((mi, level, v0));
            }
        }
    }
    let rows = jobs
        .get(range)
        .unwrap_or(&[])
        .par_iter()
        .filter_map(|&(mi, level, v0_kmh)| {
            let (model, load) = models.get(mi)?;
            let spec = RunSpec {
                level,
                v0_kmh,
                ..params.run.spec()
            };
            let o = simulator::run(model, spec, |_| {});
            done();
            Some(Row {
                consist: model.consist.to_string(),
                level,
                v0_kmh,
                load: load.name.clone(),
                added_t: load.added_t,
                stopped: o.stopped,
                stop_distance_m: o.stop_distance_m,
                stop_time_s: o.stop_time_s,
                mean_decel_mps2: o.mean_decel_mps2,
                peak_pneumatic_kn: o.peak_pneumatic_kn,
                peak_pressure_kpa: o.peak_pressure_kpa,
            })
        })
        .collect();
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn code_arrays_keep_their_commas() {
        let c = parse_consists("[0,1]+[1,1,0],TM").unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(
            (c[0].to_string(), c[1].to_string()),
            ("TM+MMT".into(), "TM".into())
        );
        assert!(parse_consists("[0,1").is_err());
    }

    #[test]
    fn grid_syntax() {
        assert_eq!(parse_levels("1N..3N,EB").unwrap().len(), 4);
        assert!(parse_levels("3N..1N").is_err());
        assert!(
            parse_levels("1N,9N")
                .unwrap_err()
                .to_string()
                .contains("9N")
        );
        assert_eq!(parse_speeds("80:350:10").unwrap().len(), 28);
        assert_eq!(parse_speeds("100,200").unwrap(), vec![100.0, 200.0]);
        assert!(parse_speeds("80:x:10").is_err());
        let p = Params::default();
        let l = parse_loads("AW0,aw3,5.5", &p).unwrap();
        assert_eq!(l[1].added_t, 12.0);
        assert_eq!(l[2].added_t, 5.5);
        assert!(
            parse_loads("AW9", &p)
                .unwrap_err()
                .to_string()
                .contains("AW9")
        );
        assert!(
            parse_consists("TM,TQ")
                .unwrap_err()
                .to_string()
                .contains("TQ")
        );
    }

    #[test]
    fn a_load_lengthens_nothing_but_adds_air() {
        let p = Params::default();
        let grid = Grid {
            consists: parse_consists("TM+MMT").unwrap(),
            levels: vec![BrakeLevel::Emergency],
            v0_kmh: vec![200.0],
            loads: parse_loads("AW0,AW3", &p).unwrap(),
        };
        let rows = run(&p, &grid, 0..grid.runs(), &|| {}).unwrap();
        assert_eq!(rows.len(), 2);
        // The curves are load-compensated: nearly the same stop, but more air on car 1.
        let (empty, full) = (&rows[0], &rows[1]);
        assert!(
            ((full.stop_distance_m - empty.stop_distance_m) / empty.stop_distance_m).abs() < 0.02
        );
        assert!(full.peak_pneumatic_kn[0] > empty.peak_pneumatic_kn[0]);
    }
}
