//! Named parameter sets. Each is a TOML file compiled into the binary, read through the same
//! parser as a user's file, so a preset can never be something a file could not say.

use crate::config::ConfigError;
use crate::config::params::Params;
use crate::model::consist::Consist;

const PAPER_TM_MMT: &str = include_str!("presets/paper-tm-mmt.toml");
const VALIDATION_4M4T: &str = include_str!("presets/validation-4m4t.toml");
const CLASS_300: &str = include_str!("presets/class-300.toml");

/// The paper's Table 1. R3-R5 and R1/R7 share a formation: the table tells train models apart,
/// not formations. R6 is listed as 14M2T, which needs ten single-M units between TMM and MMT
/// (the table's text shows nine, which would be 13M2T); we follow the 14M2T.
pub const TABLE_1: [(&str, &str, &str); 8] = [
    ("r1", "4M4T", "TM+MT+TM+MT"),
    ("r2", "8M8T", "TM+MT+TM+MT+TM+MT+TM+MT"),
    ("r3", "6M2T", "TMM+M+M+MMT"),
    ("r4", "6M2T", "TMM+M+M+MMT"),
    ("r5", "6M2T", "TMM+M+M+MMT"),
    ("r6", "14M2T", "TMM+M+M+M+M+M+M+M+M+M+M+MMT"),
    ("r7", "4M4T", "TM+MT+TM+MT"),
    ("r8", "4M4T", "TM+TM+MT+MT"),
];

/// (name, one-line summary) of every preset, in the order `presets` lists them.
pub fn list() -> Vec<(String, String)> {
    let mut v = vec![
        (
            "paper-tm-mmt".to_string(),
            "the paper's Fig. 4 instance: TM+MMT, 48/50 t, EB from 300 km/h, EB blends electric"
                .to_string(),
        ),
        (
            "validation-4m4t".to_string(),
            "the paper's Table 3 200 km/h-class 4M4T train (TM+MT+TM+MT), identified from its field tests"
                .to_string(),
        ),
    ];
    for (name, mix, consist) in TABLE_1 {
        v.push((
            name.to_string(),
            format!(
                "Table 1 {}: {mix} {consist}, 300 km/h-class parameters",
                name.to_uppercase()
            ),
        ));
    }
    v
}

/// The parameters of a preset.
pub fn load(name: &str) -> Result<Params, ConfigError> {
    let key = name.trim().to_ascii_lowercase();
    match key.as_str() {
        "paper-tm-mmt" => Params::from_toml(PAPER_TM_MMT),
        "validation-4m4t" => Params::from_toml(VALIDATION_4M4T),
        _ => {
            let Some((_, mix, consist)) = TABLE_1.iter().find(|(n, _, _)| *n == key) else {
                return Err(ConfigError::UnknownPreset {
                    name: name.to_string(),
                    known: list()
                        .into_iter()
                        .map(|(n, _)| n)
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            };
            let mut p = Params::from_toml(CLASS_300)?;
            p.consist = Consist::parse(consist)?;
            if p.consist.cars() > 8 {
                // Davis grows with length: the mechanical terms with the number of cars, the
                // aerodynamic term by about half as much again for a double-length set.
                p.resistance.a_kn *= 2.0;
                p.resistance.b_kn_per_kmh *= 2.0;
                p.resistance.c_kn_per_kmh2 *= 1.5;
            }
            p.description = format!(
                "Table 1 {} ({mix}, {consist}) on the 300 km/h-class parameter set",
                key.to_uppercase()
            );
            Ok(p)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_loads_and_resolves() {
        for (name, _) in list() {
            let p = load(&name).unwrap();
            p.model().unwrap();
        }
    }

    #[test]
    fn paper_preset_is_the_default() {
        let mut p = load("paper-tm-mmt").unwrap();
        p.description.clear();
        assert_eq!(p, Params::default());
    }

    #[test]
    fn table_1_counts() {
        for (name, mix, _) in TABLE_1 {
            let c = load(name).unwrap().consist;
            let m = c
                .kinds()
                .iter()
                .filter(|k| **k == crate::model::consist::CarKind::Motor)
                .count();
            assert_eq!(format!("{}M{}T", m, c.cars() - m), mix, "{name}");
        }
    }

    #[test]
    fn unknown_preset_lists_the_known_ones() {
        let e = load("r9").unwrap_err().to_string();
        assert!(e.contains("r9") && e.contains("paper-tm-mmt"), "{e}");
    }
}
