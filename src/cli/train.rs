//! `run --consist auto`: a train that forms itself on the bus (issue 31, docs/inauguration.md).
//! The grammar of `--unit`, `--couple` and `--uncouple`, checked once, into the plan.

use super::InputError;
use super::node::RunArgs;
use super::params::ParamArgs;
use anyhow::Result;
use clap::Args;
use emu_brake::config::grammar::node_time;
use emu_brake::config::scenario::ScenarioFile;
use emu_brake::model::consist::Consist;
use emu_brake::node::coupling::{Formation, TrainPlan};
use emu_brake::node::formation::{self, Place};

#[derive(Args, Default)]
pub struct TrainArgs {
    /// With `--consist auto`: a unit this process runs, KIND@SLOT:FIRST_CAR, e.g. `MMT@2:3`
    /// (its EBCU is node 15 + SLOT, its cars the car slots from FIRST_CAR). Repeatable.
    /// Default: the parameter file's units, each in the slot of its position.
    #[arg(long = "unit", value_name = "KIND@SLOT:FIRST_CAR")]
    pub unit: Vec<String>,
    /// With `--consist auto`: the unit in SLOT comes on the bus (boots) at TIME, e.g. `2@0.3s`.
    /// Repeatable.
    #[arg(long, value_name = "SLOT@TIME")]
    pub couple: Vec<String>,
    /// With `--consist auto`: the unit in SLOT falls silent at TIME (at standstill it leaves
    /// the train; in motion it is a fault). Repeatable.
    #[arg(long, value_name = "SLOT@TIME")]
    pub uncouple: Vec<String>,
}

/// `KIND@SLOT:FIRST_CAR`.
fn unit(s: &str) -> Result<(String, Place)> {
    let bad = |why: &str| {
        InputError(format!(
            "--unit `{s}`: {why}; expected KIND@SLOT:FIRST_CAR, e.g. MMT@2:3"
        ))
    };
    let (kind, at) = s.split_once('@').ok_or_else(|| bad("no `@SLOT`"))?;
    let (slot, first) = at.split_once(':').ok_or_else(|| bad("no `:FIRST_CAR`"))?;
    let c = Consist::parse(kind).map_err(|e| bad(&e.to_string()))?;
    let [one] = c.units() else {
        return Err(bad("the kind is one unit (no `+`)").into());
    };
    let slot: usize = slot.parse().map_err(|_| bad("the slot is not a number"))?;
    let first: usize = first
        .parse()
        .map_err(|_| bad("the first car slot is not a number"))?;
    let place = Place::new(slot, first, one.len()).map_err(|e| bad(&e.to_string()))?;
    Ok((c.to_string(), place))
}

/// `SLOT@TIME` of a unit that runs here.
fn timed(flag: &str, s: &str, places: &[Place]) -> Result<(usize, f64)> {
    let bad = |why: &str| {
        InputError(format!(
            "{flag} `{s}`: {why}; expected SLOT@TIME, e.g. 2@0.3s"
        ))
    };
    let (slot, t) = s.split_once('@').ok_or_else(|| bad("no `@TIME`"))?;
    let slot: usize = slot.parse().map_err(|_| bad("the slot is not a number"))?;
    let t = node_time(t).map_err(bad)?;
    if !places.iter().any(|p| p.slot == slot) {
        let here: Vec<String> = places.iter().map(|p| p.slot.to_string()).collect();
        return Err(bad(&format!(
            "no unit of this process is in slot {slot} (here: {})",
            here.join(", ")
        ))
        .into());
    }
    Ok((slot, t))
}

/// Whether the train forms on the bus (`--consist auto`); if so, the parameters' consist
/// becomes the units this process runs (or stays the file's, when no `--unit` is given).
pub fn formation_of(params: &mut ParamArgs, a: &RunArgs) -> Result<Formation> {
    if params.consist.as_deref() != Some("auto") {
        return Ok(Formation::Given);
    }
    params.consist = hosted_consist(&a.train)?;
    if a.node.nmt == super::choices::NmtArg::SelfStart {
        return Err(InputError(
            "--consist auto with --nmt self: the nodes would start before the train forms; the CCU (--nmt master) or a rig's master (--nmt rig) starts them".into(),
        )
        .into());
    }
    if a.rail.is_some() || a.node.units.is_some() {
        return Err(InputError(
            "--consist auto: with --rail or --units; a train formed on the bus has no adhesion yet, and its units are given by --unit".into(),
        )
        .into());
    }
    Ok(Formation::OnTheBus)
}

/// The consist this process's model is built for (its units, in the order given), when the
/// train forms on the bus; `None`: the parameter file's.
fn hosted_consist(a: &TrainArgs) -> Result<Option<String>> {
    if a.unit.is_empty() {
        return Ok(None);
    }
    let kinds: Vec<String> = a
        .unit
        .iter()
        .map(|u| unit(u).map(|x| x.0))
        .collect::<Result<_>>()?;
    Ok(Some(kinds.join("+")))
}

/// The train side of the plan; `model` the consist built.
pub fn train_plan(
    a: &TrainArgs,
    formation: Formation,
    model: &Consist,
    file: Option<&ScenarioFile>,
) -> Result<TrainPlan> {
    let none: &[(usize, f64)] = &[];
    let from_scenario = match file {
        Some(f) => (&f.couples[..], &f.uncouples[..]),
        None => (none, none),
    };
    let scenario_given = !from_scenario.0.is_empty() || !from_scenario.1.is_empty();
    if formation == Formation::Given && scenario_given {
        return Err(InputError(
            "the scenario's couple or uncouple: for a train formed on the bus; give --consist auto"
                .into(),
        )
        .into());
    }
    if formation == Formation::Given {
        let given = [
            ("--unit", &a.unit),
            ("--couple", &a.couple),
            ("--uncouple", &a.uncouple),
        ];
        if let Some((flag, _)) = given.iter().find(|(_, v)| !v.is_empty()) {
            return Err(InputError(format!(
                "{flag}: for a train formed on the bus; give --consist auto"
            ))
            .into());
        }
        return Ok(TrainPlan::default());
    }
    let places: Vec<Place> = if a.unit.is_empty() {
        formation::fixed(model)
    } else {
        a.unit
            .iter()
            .map(|u| unit(u).map(|x| x.1))
            .collect::<Result<_>>()?
    };
    let sized: Vec<_> = places
        .iter()
        .zip(model.units())
        .map(|(p, u)| (*p, u.len()))
        .collect();
    formation::check_apart(&sized).map_err(|e| InputError(format!("--unit: {e}")))?;
    let mut couples: Vec<(usize, f64)> = (a.couple.iter())
        .map(|s| timed("--couple", s, &places))
        .collect::<Result<_>>()?;
    let mut uncouples: Vec<(usize, f64)> = (a.uncouple.iter())
        .map(|s| timed("--uncouple", s, &places))
        .collect::<Result<_>>()?;
    // The scenario names slots that may run in other processes: those here take effect here.
    let here = |c: &&(usize, f64)| places.iter().any(|p| p.slot == c.0);
    couples.extend(from_scenario.0.iter().filter(here));
    uncouples.extend(from_scenario.1.iter().filter(here));
    Ok(TrainPlan {
        formation,
        places: Some(places),
        couples,
        uncouples,
    })
}
