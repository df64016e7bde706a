//! `simulate`, `config` and `validate`: the offline simulator and its parameters.

use super::InputError;
use super::output::write_csv;
use super::params::{ParamArgs, base_params, resolve, source_name};
use super::print_json;
use anyhow::Result;
use clap::Args;
use emu_brake::analysis::validation;
use emu_brake::model::Model;
use emu_brake::model::simulator::{self, Outcome, RunSpec};
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;

#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// Write one row per step to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Brake on a rail of limited adhesion, with WSP: `dry`, `wet` or `low` (turns the
    /// file's `[adhesion]` on with that line curve; docs/adhesion.md).
    #[arg(long, value_enum, ignore_case = true)]
    pub rail: Option<super::choices::RailArg>,
    /// With adhesion on: draw each car's brake force against its adhesion limit (.png, .svg).
    #[arg(long)]
    pub adhesion_plot: Option<PathBuf>,
}

#[derive(Args)]
pub struct ConfigArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// Print JSON instead of TOML.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct ValidateArgs {
    /// A built-in parameter set. Default: validation-4m4t.
    #[arg(long, conflicts_with = "config")]
    pub preset: Option<String>,
    /// A TOML parameter file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

pub fn simulate(a: SimulateArgs) -> Result<()> {
    use super::outputs::{check, figure, file};
    let outs: Vec<_> = (a.csv.iter().map(|p| file("--csv", p)))
        .chain(a.adhesion_plot.iter().map(|p| figure("--adhesion-plot", p)))
        .collect();
    check(&outs)?;
    let mut p = resolve(&a.params)?;
    if let Some(r) = a.rail {
        p.adhesion.on_rail(r.into());
    }
    let model = p.model()?;
    if a.adhesion_plot.is_some() && model.adhesion.is_none() {
        return Err(InputError(
            "--adhesion-plot with adhesion off: nothing to draw; expected --rail or [adhesion] enabled = true".into(),
        )
        .into());
    }
    let spec = p.run.spec();
    let outcome = match &a.csv {
        None => simulator::run(&model, spec, |_| {}),
        Some(path) => write_csv(&model, spec, path)?,
    };
    let name = source_name(&a.params, "paper-tm-mmt");
    if let Some(path) = &a.adhesion_plot {
        let title = format!(
            "{name}: {}, {} from {} km/h, brake force against adhesion",
            model.consist, spec.level, spec.v0_kmh
        );
        let ext = super::outputs::figure_ext(path);
        let file = super::output::create_with_suffix(path, "figure", &format!(".{ext}"))?;
        emu_brake::analysis::slideplot::render(&model, spec, &title, file.working_path())
            .map_err(|e| super::analysis::figure_error(path, e))?;
        super::output::commit(file)?;
        eprintln!("wrote {}", path.display());
    }
    let mv = emu_brake::analysis::en14531::mean_value(&model, &spec);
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
        print_json(&j)?;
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

pub fn summary_json(name: &str, m: &Model, spec: RunSpec, o: &Outcome) -> serde_json::Value {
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
        "adhesion": o.adhesion.as_ref().map(|s| json!({
            "slide_time_s": s.slide_time_s,
            "distance_lost_m": simulator::distance_lost_m(m, spec, o),
            "peak_shortfall_kn": s.peak_shortfall_kn,
        })),
    })
}

pub fn print_summary(name: &str, m: &Model, spec: RunSpec, o: &Outcome) -> Result<()> {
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
    if let Some(s) = &o.adhesion {
        let slid: Vec<String> = s
            .slide_time_s
            .iter()
            .enumerate()
            .map(|(i, t)| format!("car {} {t:.2} s", i + 1))
            .collect();
        writeln!(out, "adhesion: time in slide {}", slid.join(", "))?;
        writeln!(
            out,
            "adhesion: {:+.1} m against the same stop without adhesion limits; largest force no car could take {:.1} kN",
            simulator::distance_lost_m(m, spec, o),
            s.peak_shortfall_kn
        )?;
    }
    Ok(())
}

pub fn config(a: ConfigArgs) -> Result<()> {
    let p = resolve(&a.params)?;
    if a.json {
        print_json(&p)?;
    } else {
        write!(std::io::stdout().lock(), "{}", p.to_resolved_toml())?;
    }
    Ok(())
}

pub fn validate(a: ValidateArgs) -> Result<()> {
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
        print_json(&v)?;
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
