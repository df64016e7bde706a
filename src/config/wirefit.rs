//! Whether the wire can carry what a parameter set makes the node send. A value beyond a DBC
//! signal's range is saturated on the wire, so the node would brake with other forces than the
//! method computes, silently: such a set is refused before a run (issue 15: 200 t cars gave a
//! stop 17 % longer than `simulate`'s, exit 0).

use crate::model::Model;
use crate::model::curves::BrakeLevel;
use crate::model::simulator::{RunSpec, Simulator};
use crate::wire::sig;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{parameters}: the node would send {signal} = {value:.3} {unit} ({when}), beyond the DBC's range [{min}, {max}] {unit}; the wire would saturate it and the node brake otherwise than the method; change the parameters, or widen the signal in dbc/emu_brake.dbc"
)]
pub struct WireFitError {
    pub parameters: &'static str,
    pub signal: &'static str,
    pub value: f64,
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
    pub when: String,
}

struct Peaks {
    pressure_kpa: f64,
    a_min: f64,
    a_max: f64,
    x_m: f64,
}

fn peaks(model: &Model, spec: RunSpec) -> Peaks {
    let mut p = Peaks {
        pressure_kpa: 0.0,
        a_min: 0.0,
        a_max: 0.0,
        x_m: 0.0,
    };
    // The steps alone: `simulator::run`'s outcome (every car's peaks and integrals, the mean
    // deceleration) is not needed here, and this check runs three stops before every run.
    let mut sim = Simulator::new(model, spec);
    while let Some(s) = sim.step() {
        p.pressure_kpa = s.pressure_kpa.iter().fold(p.pressure_kpa, |m, x| m.max(*x));
        p.a_min = p.a_min.min(s.a_total);
        p.a_max = p.a_max.max(s.a_total);
        p.x_m = p.x_m.max(s.x_m);
    }
    p
}

/// `value` of `signal` within `(min, max)`, or the error that names the parameters behind it.
fn fit(
    parameters: &'static str,
    signal: &'static str,
    value: f64,
    (min, max): (f64, f64),
    unit: &'static str,
    when: &str,
) -> Result<(), WireFitError> {
    if value <= max + 1e-9 && value >= min - 1e-9 {
        return Ok(());
    }
    Err(WireFitError {
        parameters,
        signal,
        value,
        min,
        max,
        unit,
        when: when.to_string(),
    })
}

/// The signals a stop's peaks travel in, each within its DBC range.
fn fit_peaks(p: &Peaks, when: &str) -> Result<(), WireFitError> {
    use sig::unit_brake_command as ub;
    use sig::vehicle_motion as vm;
    let pressure = (ub::min::PRESSURE_CAR1, ub::max::PRESSURE_CAR1);
    fit(
        "[mass] and [cylinder] (with [curves])",
        "UnitBrakeCommand.PressureCar",
        p.pressure_kpa,
        pressure,
        "kPa",
        when,
    )?;
    let decel = (vm::min::DECELERATION, vm::max::DECELERATION);
    fit(
        "[curves], [mass] and [resistance]",
        "VehicleMotion.Deceleration",
        p.a_max,
        decel,
        "m/s²",
        when,
    )?;
    fit(
        "[curves], [mass] and [resistance]",
        "VehicleMotion.Deceleration",
        p.a_min,
        decel,
        "m/s²",
        when,
    )?;
    let distance = (vm::min::DISTANCE, vm::max::DISTANCE);
    fit(
        "[run] v0_kmh and [curves]",
        "VehicleMotion.Distance",
        p.x_m,
        distance,
        "m",
        when,
    )?;
    Ok(())
}

/// Checks the run's level, 7N and EB from `spec`'s speed — and EB on air alone, which the EBCU
/// applies when it loses its command — against the ranges of the signals that carry them.
pub fn check(model: &Model, spec: RunSpec) -> Result<(), WireFitError> {
    use sig::unit_brake_command as ub;
    use sig::vehicle_motion as vm;
    let kn = model.electric.max_force_kn;
    let range = (ub::min::ELECTRIC_REQUEST, ub::max::ELECTRIC_REQUEST);
    fit(
        "[electric] max_force_kn",
        "UnitBrakeCommand.ElectricRequest",
        kn,
        range,
        "kN",
        "a motor car's full electric brake",
    )?;
    let speed = (vm::min::SPEED, vm::max::SPEED);
    fit(
        "[run] v0_kmh",
        "VehicleMotion.Speed",
        spec.v0_kmh,
        speed,
        "km/h",
        "at the start",
    )?;
    let mut air_only = model.clone();
    air_only.electric.eb_uses_electric = false;
    let cases = [
        (model, spec.level, "the run's level"),
        (model, BrakeLevel::Service(7), "7N"),
        (model, BrakeLevel::Emergency, "EB"),
        (
            &air_only,
            BrakeLevel::Emergency,
            "EB on air alone, as an EBCU that lost its command",
        ),
    ];
    for (i, (m, level, when)) in cases.iter().enumerate() {
        // A run at 7N or EB is the next case already: one stop less before every run.
        if i == 0 && matches!(level, BrakeLevel::Service(7) | BrakeLevel::Emergency) {
            continue;
        }
        let spec = RunSpec {
            level: *level,
            ..spec
        };
        fit_peaks(&peaks(m, spec), when)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::presets;

    #[test]
    fn the_presets_fit_the_wire_and_heavy_cars_do_not() {
        for name in ["paper-tm-mmt", "validation-4m4t", "r1", "r6"] {
            let p = presets::load(name).unwrap();
            check(&p.model().unwrap(), p.run.spec()).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        // Issue 15: 200 t cars are inside docs/parameters.md's ranges, but their cylinders would need
        // more than the 1 023 kPa that PressureCar carries.
        let mut p = presets::load("paper-tm-mmt").unwrap();
        p.mass.motor_t = 200.0;
        p.mass.trailer_t = 200.0;
        p.mass.gamma = 1.0;
        let e = check(&p.model().unwrap(), p.run.spec()).unwrap_err();
        assert_eq!(e.signal, "UnitBrakeCommand.PressureCar");
        assert!(e.value > 1023.0, "{e}");
        let text = e.to_string();
        assert!(
            text.contains("[mass]") && text.contains("[0, 1023] kPa"),
            "{text}"
        );
    }
}
