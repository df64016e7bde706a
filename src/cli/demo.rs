//! `demo`, the main job: every role on the virtual bus and clock beside `simulate`.

use super::output::{node_report_json, trace_rows, write_rows};
use super::{InputError, print_json};
use anyhow::Result;
use clap::Args;
use emu_brake::config::presets;
use emu_brake::config::run::RunOptions;
use emu_brake::model::simulator::Outcome;
use emu_brake::model::trace::{CarColumn, car_column, col};
use emu_brake::node::scenario::Scenario;
use emu_brake::shell::run::RunReport;
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;

#[derive(Args)]
pub struct DemoArgs {
    /// Where to write the demo's candump log and CSVs.
    #[arg(long, default_value = "emu-brake-demo")]
    pub out_dir: PathBuf,
    #[arg(long)]
    pub json: bool,
}

/// ∫ FAB dt per car, kN·s, from rows of the `simulate --csv` layout.
pub fn pneumatic_integrals(rows: &[Vec<f64>], cars: usize) -> Vec<f64> {
    let mut out = vec![0.0; cars];
    let mut t_prev = 0.0;
    for r in rows {
        let t = r.get(col::T).copied().unwrap_or(0.0);
        let dt = t - t_prev;
        t_prev = t;
        for (car, acc) in out.iter_mut().enumerate() {
            *acc += r
                .get(car_column(car, CarColumn::Fab))
                .copied()
                .unwrap_or(0.0)
                * dt;
        }
    }
    out
}

pub fn demo(a: DemoArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out_dir)
        .map_err(|e| InputError(format!("cannot create `{}`: {e}", a.out_dir.display())))?;
    let p = presets::load("paper-tm-mmt")?;
    let model = std::sync::Arc::new(p.model()?);
    emu_brake::config::wirefit::check(&model, p.run.spec())
        .map_err(emu_brake::config::ConfigError::from)?;
    let spec = p.run.spec();
    // The offline reference, every step kept.
    let (sim, sim_rows) = trace_rows(&model, spec);
    let candump = a.out_dir.join("demo.candump.log");
    let node_csv = a.out_dir.join("demo.node.csv");
    let sim_csv = a.out_dir.join("demo.simulate.csv");
    let mut opts = RunOptions::virtual_run(
        Scenario::emergency(p.run.t_max_s),
        p.run.dt_s,
        p.run.v0_kmh,
        p.run.t_max_s,
    );
    opts.record.captures = vec![candump.clone()];
    let opts = super::run_config::checked(opts)?;
    let node = emu_brake::shell::run::run_blocking(model.clone(), opts)?;
    let node = super::completed(node, || "the demo's node run".into())?;
    write_rows(&node_csv, &node.columns, &node.rows)?;
    write_rows(&sim_csv, &node.columns, &sim_rows)?;
    let cars = model.consist.cars();
    let sim_int = pneumatic_integrals(&sim_rows, cars);
    let node_int = pneumatic_integrals(&node.rows, cars);
    let speed = node.stop_time_s / node.wall_s.max(1e-9);
    if a.json {
        print_json(&json!({
            "simulate": { "stop_distance_m": sim.stop_distance_m, "stop_time_s": sim.stop_time_s,
                          "pneumatic_integral_kns": sim_int },
            "node": node_report_json(&node),
            "node_pneumatic_integral_kns": node_int,
            "distance_diff_pct": (node.stop_distance_m - sim.stop_distance_m) / sim.stop_distance_m * 100.0,
            "virtual_speedup": speed,
            "files": { "candump": candump, "node_csv": node_csv, "simulate_csv": sim_csv },
        }))?;
        return Ok(());
    }
    let files = [candump, node_csv, sim_csv];
    print_demo(&sim, &node, &sim_int, &node_int, &files)
}

/// The demo's table: simulate and the node side by side.
fn print_demo(
    sim: &Outcome,
    node: &RunReport,
    sim_int: &[f64],
    node_int: &[f64],
    files: &[PathBuf; 3],
) -> Result<()> {
    let speed = node.stop_time_s / node.wall_s.max(1e-9);
    let [candump, node_csv, sim_csv] = files;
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
    for car in 0..sim_int.len() {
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
