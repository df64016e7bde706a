//! `eds`: each node's EDS (CiA 306), written from the table its SDO server answers from
//! (`node::canopen::od`), for a CANopen tool or python-canopen's `import_od`.

use super::InputError;
use super::params::{ParamArgs, resolve};
use anyhow::Result;
use clap::Args;
use emu_brake::config::grammar::role_of;
use emu_brake::node::canopen::eds::eds as eds_text;
use emu_brake::node::plan::{Plan, RoleSet};
use emu_brake::node::scenario::Scenario;
use emu_brake::node::{NodeConfig, RoleId};
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Args)]
pub struct EdsArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// One node, `ROLE[:INDEX]` as `--fault` names it (ccu, vehicle, driver, ebcu:2, tcu:3);
    /// every node of the train without it.
    #[arg(long)]
    pub node: Option<String>,
    /// The folder the files go to, one `NODE.eds` a node (made if it is missing).
    #[arg(long, default_value = "eds")]
    pub out_dir: PathBuf,
}

pub fn eds(a: EdsArgs) -> Result<()> {
    let p = resolve(&a.params)?;
    let model = Arc::new(p.model()?);
    let consist = model.consist.to_string();
    let cfg = NodeConfig::new(model, 0.01, p.run.v0_kmh);
    let plan = Plan {
        roles: RoleSet::ALL,
        units: None,
        scenario: Scenario::constant(p.run.level, 1.0),
        faults: Vec::new(),
        train: Default::default(),
    };
    let roles = plan.build(&cfg)?;
    let nodes: Vec<RoleId> = roles.iter().map(|r| r.id()).collect();
    let chosen = match &a.node {
        None => nodes,
        Some(n) => {
            let r = role_of(n).map_err(|why| {
                InputError(format!(
                    "--node `{n}`: {why}; expected ROLE[:INDEX], e.g. ccu or tcu:3"
                ))
            })?;
            if !nodes.contains(&r) {
                let names: Vec<String> = nodes.iter().map(ToString::to_string).collect();
                return Err(InputError(format!(
                    "--node `{n}`: {r} is not a node of consist {consist}; expected one of {}",
                    names.join(", ")
                ))
                .into());
            }
            vec![r]
        }
    };
    std::fs::create_dir_all(&a.out_dir)
        .map_err(|e| InputError(format!("--out-dir `{}`: {e}", a.out_dir.display())))?;
    for r in chosen {
        // The node's own dictionary: the EDS and the SDO server answer from one table.
        let co = roles
            .iter()
            .find(|role| role.id() == r)
            .and_then(|role| role.core().co.as_ref())
            .ok_or_else(|| InputError(format!("--node {r}: it is no CANopen node")))?;
        let path = a.out_dir.join(format!("{r}.eds"));
        std::fs::write(&path, eds_text(co.od(), co.live(), co.pdo()))
            .map_err(|e| InputError(format!("--out-dir: `{}`: {e}", path.display())))?;
        println!("wrote {} (node-ID {})", path.display(), co.od().node);
    }
    Ok(())
}
