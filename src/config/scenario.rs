//! The scenario file (TOML): a driver's timeline, checked like the parameter file.

use super::error::ConfigError;
use crate::node::scenario::Scenario;

/// Parses and validates a scenario. Unknown keys and wrong types are errors that name the key.
pub fn parse(text: &str) -> Result<Scenario, ConfigError> {
    let s: Scenario = toml::from_str(text)?;
    s.validate()?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::curves::BrakeLevel;

    #[test]
    fn timeline_and_errors() {
        let s = parse(
            "end_s = 30.0\n[[step]]\nt_s = 1.0\nlevel = \"4N\"\n[[step]]\nt_s = 5.0\nlevel = \"EB\"\n",
        )
        .unwrap();
        assert_eq!(s.at(0.5).0, BrakeLevel::Release);
        assert_eq!(s.at(1.0).0, BrakeLevel::Service(4));
        assert_eq!(s.at(29.0).0, BrakeLevel::Emergency);
        let e = parse("end_s = 30.0\n[[step]]\nt_s = 5.0\nlevel = \"EB\"\n[[step]]\nt_s = 2.0\nlevel = \"1N\"\n")
            .unwrap_err();
        assert!(e.to_string().contains("step[1].t_s"), "{e}");
        assert!(parse("end_s = 1.0\n[[step]]\nt_s = 0.0\nlevel = \"9N\"\n").is_err());
    }
}
