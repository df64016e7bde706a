//! The contract's numeric options: a row for each, refused (exit 2, naming the option) on
//! every one of `BAD_NUMBERS`.

/// Numeric options: each value must be refused (exit 2) naming the option.
/// The option, or the parameter file's field that an override is checked as (`run.v0_kmh`).
pub const NUMBERS: &[(&str, &[&str])] = &[
    ("--v0|v0_kmh", &["simulate", "--v0", "{}"]),
    ("--dt|dt_s", &["simulate", "--dt", "{}"]),
    ("--t-max|t_max_s", &["simulate", "--t-max", "{}"]),
    ("--tick-ms", &["run", "--tick-ms", "{}"]),
    (
        "--tick-ms",
        &["busload", "--consist", "TM", "--tick-ms", "{}"],
    ),
    ("--at", &["threats", "--at", "{}"]),
    (
        "--time-tolerance",
        &["diff", "BASE", "BASE", "--time-tolerance", "{}"],
    ),
    ("--from", &["diff", "BASE", "BASE", "--from", "{}"]),
    ("--v0", &["sweep", "--consists", "TM", "--v0", "{}"]),
    ("--dt|dt_s", &["sweep", "--consists", "TM", "--dt", "{}"]),
    ("--n", &["montecarlo", "--study", "STUDY", "--n", "{}"]),
    ("--miss-ticks", &["run", "--miss-ticks", "{}"]),
    ("--to", &["diff", "BASE", "BASE", "--to", "{}"]),
    ("--speed", &["monitor", "BASE", "--once", "--speed", "{}"]),
    (
        "--pause-at",
        &["monitor", "BASE", "--once", "--pause-at", "{}"],
    ),
    ("--bitrate", &["monitor", "vcan0", "--bitrate", "{}"]),
    (
        "--data-bitrate",
        &["busload", "--consist", "TM", "--data-bitrate", "{}"],
    ),
    (
        "--bitrate",
        &["busload", "--consist", "TM", "--bitrate", "{}"],
    ),
    (
        "--timeout-ticks",
        &["run", "--t-max", "1", "--timeout-ticks", "{}"],
    ),
    ("--tcu-tau", &["run", "--t-max", "1", "--tcu-tau", "{}"]),
    ("--hold", &["run", "--t-max", "1", "--hold", "{}"]),
    (
        "--rt-priority",
        &["run", "--t-max", "1", "--rt-priority", "{}"],
    ),
    ("--workers", &["run", "--t-max", "1", "--workers", "{}"]),
    (
        "--babble-seed",
        &["run", "--t-max", "1", "--babble-seed", "{}"],
    ),
    ("--units", &["run", "--t-max", "1", "--units", "{}"]),
    ("--width", &["plot", "--out", "p.png", "--width", "{}"]),
    ("--height", &["plot", "--out", "p.png", "--height", "{}"]),
    (
        "--seed",
        &["montecarlo", "--study", "STUDY", "--seed", "{}"],
    ),
    (
        "--shard",
        &["montecarlo", "--study", "STUDY", "--shard", "{}"],
    ),
    ("--v0|v0_kmh", &["run", "--v0", "{}"]),
    (
        "--v0|v0_kmh",
        &["montecarlo", "--study", "STUDY", "--v0", "{}"],
    ),
    ("--t-max|t_max_s", &["threats", "--t-max", "{}"]),
    ("--v0|v0_kmh", &["threats", "--v0", "{}"]),
    ("--dt|dt_s", &["threats", "--dt", "{}"]),
    ("--v0|v0_kmh", &["eds", "--out-dir", "EDS", "--v0", "{}"]),
    ("--dt|dt_s", &["eds", "--out-dir", "EDS", "--dt", "{}"]),
    (
        "--t-max|t_max_s",
        &["eds", "--out-dir", "EDS", "--t-max", "{}"],
    ),
    ("--v0|v0_kmh", &["config", "--v0", "{}"]),
    ("--dt|dt_s", &["config", "--dt", "{}"]),
    ("--t-max|t_max_s", &["config", "--t-max", "{}"]),
    ("--dt|dt_s", &["run", "--dt", "{}"]),
    ("--v0|v0_kmh", &["plot", "--out", "p.png", "--v0", "{}"]),
    ("--dt|dt_s", &["plot", "--out", "p.png", "--dt", "{}"]),
    (
        "--t-max|t_max_s",
        &["plot", "--out", "p.png", "--t-max", "{}"],
    ),
    (
        "--dt|dt_s",
        &["montecarlo", "--study", "STUDY", "--dt", "{}"],
    ),
    (
        "--t-max|t_max_s",
        &["montecarlo", "--study", "STUDY", "--t-max", "{}"],
    ),
    (
        "--limit-m",
        &["montecarlo", "--study", "STUDY", "--limit-m", "{}"],
    ),
    ("--shard", &["sweep", "--consists", "TM", "--shard", "{}"]),
    (
        "--limit-m",
        &["montecarlo", "rare", "--study", "STUDY", "--limit-m", "{}"],
    ),
    (
        "--per-level",
        &[
            "montecarlo",
            "rare",
            "--study",
            "STUDY",
            "--limit-m",
            "900",
            "--per-level",
            "{}",
        ],
    ),
    (
        "--p0",
        &[
            "montecarlo",
            "rare",
            "--study",
            "STUDY",
            "--limit-m",
            "900",
            "--p0",
            "{}",
        ],
    ),
    (
        "--runs",
        &[
            "montecarlo",
            "rare",
            "--study",
            "STUDY",
            "--limit-m",
            "900",
            "--runs",
            "{}",
        ],
    ),
    (
        "--seed",
        &[
            "montecarlo",
            "rare",
            "--study",
            "STUDY",
            "--limit-m",
            "900",
            "--seed",
            "{}",
        ],
    ),
    (
        "--shard",
        &[
            "montecarlo",
            "rare",
            "--study",
            "STUDY",
            "--limit-m",
            "900",
            "--shard",
            "{}",
        ],
    ),
];

pub const BAD_NUMBERS: &[&str] = &["nan", "inf", "-1", "1e309", "-0.5", "abc"];
