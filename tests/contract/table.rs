//! The contract's table: a row for every reader, writer and numeric option, and the corpus
//! each kind is run against. A new command or option ships with a row here.

/// What a reader is fed: every case of the corpus, as a file of the reader's extension.
pub const CAPTURE_CASES: &[(&str, &str)] = &[
    ("empty", ""),
    ("garbage", "hello\nworld\n"),
    ("binary", "\u{0}\u{1}\u{2}\u{fffd}\u{7f}PK\u{3}\u{4}"),
    ("negative time", "(-0.500000) vcan0 100#00\n"),
    ("comma time", "(1,500000) vcan0 100#00\n"),
    (
        "time backwards",
        "(2.000000) vcan0 7F0#00\n(1.000000) vcan0 7F0#00\n",
    ),
    ("29-bit ID out of range", "(1.000000) vcan0 7FFFFFFF#00\n"),
    ("11-bit ID out of range", "(1.000000) vcan0 800#00\n"),
    ("truncated line", "(1.000000) vcan0 10"),
    ("a 5 kB line", ""),
];

/// A reader row: the command with `{}` where the input goes, and the cases it accepts (exit 0).
pub struct Reader {
    pub name: &'static str,
    pub args: &'static [&'static str],
    pub ext: &'static str,
    pub valid: &'static [&'static str],
}

pub const READERS: &[Reader] = &[
    Reader {
        name: "decode .log",
        args: &["decode", "{}"],
        ext: "log",
        valid: &["empty"],
    },
    Reader {
        name: "decode .asc",
        args: &["decode", "{}"],
        ext: "asc",
        valid: &[],
    },
    Reader {
        name: "decode .blf",
        args: &["decode", "{}"],
        ext: "blf",
        valid: &[],
    },
    Reader {
        name: "diff A",
        args: &["diff", "{}", "{}"],
        ext: "log",
        valid: &[],
    },
    Reader {
        name: "monitor --once",
        args: &["monitor", "--once", "{}"],
        ext: "log",
        valid: &["empty"],
    },
    Reader {
        name: "run --inject",
        args: &["run", "--t-max", "1", "--inject", "{}"],
        ext: "log",
        valid: &[],
    },
    Reader {
        name: "plot capture",
        args: &["plot", "{}", "--out", "OUT/p.png"],
        ext: "log",
        valid: &[],
    },
];

/// Text inputs: the case's text under the reader's extension, and whether it is valid.
pub const TEXT_CASES: &[(&str, &str)] = &[
    ("empty", ""),
    ("garbage", "hello = = world\n"),
    ("binary", "\u{0}\u{1}\u{2}"),
    ("nan", "v0_kmh = nan\n"),
    (
        "a valid file of another format",
        "(1.000000) vcan0 100#00\n",
    ),
];

pub const TEXT_READERS: &[Reader] = &[
    Reader {
        name: "simulate --config .toml",
        args: &["simulate", "--config", "{}"],
        ext: "toml",
        // Every section has its defaults: an empty file is the paper's train.
        valid: &["empty"],
    },
    Reader {
        name: "simulate --config .json",
        args: &["simulate", "--config", "{}"],
        ext: "json",
        valid: &[],
    },
    Reader {
        name: "run --scenario",
        args: &["run", "--scenario", "{}"],
        ext: "toml",
        valid: &[],
    },
    Reader {
        name: "scenario FILE",
        args: &["scenario", "{}", "--to-candump", "OUT/s.log"],
        ext: "toml",
        valid: &[],
    },
    Reader {
        name: "montecarlo --study",
        args: &["montecarlo", "--n", "2", "--study", "{}"],
        ext: "toml",
        valid: &[],
    },
    Reader {
        name: "montecarlo merge",
        args: &["montecarlo", "merge", "{}"],
        ext: "csv",
        valid: &[],
    },
    Reader {
        name: "plot CSV",
        args: &["plot", "{}", "--out", "OUT/p.png"],
        ext: "csv",
        valid: &[],
    },
];

/// A writer row: the command with `{}` where the output path goes.
pub struct Writer {
    pub name: &'static str,
    pub args: &'static [&'static str],
    pub ext: &'static str,
}

pub const WRITERS: &[Writer] = &[
    Writer {
        name: "run --candump",
        args: &["run", "--t-max", "2", "--candump", "{}"],
        ext: "log",
    },
    Writer {
        name: "run --csv",
        args: &["run", "--t-max", "2", "--csv", "{}"],
        ext: "csv",
    },
    Writer {
        name: "run --junit",
        args: &["run", "--scenario", "SCENARIO", "--junit", "{}"],
        ext: "xml",
    },
    Writer {
        name: "simulate --csv",
        args: &["simulate", "--csv", "{}"],
        ext: "csv",
    },
    Writer {
        name: "simulate --adhesion-plot",
        args: &["simulate", "--rail", "low", "--adhesion-plot", "{}"],
        ext: "png",
    },
    Writer {
        name: "plot --out",
        args: &["plot", "--out", "{}"],
        ext: "svg",
    },
    Writer {
        name: "sweep --out",
        args: &[
            "sweep",
            "--consists",
            "TM",
            "--levels",
            "EB",
            "--v0",
            "50",
            "--out",
            "{}",
        ],
        ext: "csv",
    },
    Writer {
        name: "montecarlo --out",
        args: &["montecarlo", "--n", "2", "--study", "STUDY", "--out", "{}"],
        ext: "csv",
    },
    Writer {
        name: "montecarlo --plot",
        args: &["montecarlo", "--n", "2", "--study", "STUDY", "--plot", "{}"],
        ext: "png",
    },
    Writer {
        name: "scenario --to-candump",
        args: &["scenario", "SCENARIO", "--to-candump", "{}"],
        ext: "asc",
    },
];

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
];
pub const BAD_NUMBERS: &[&str] = &["nan", "inf", "-1", "1e309", "-0.5", "abc"];
