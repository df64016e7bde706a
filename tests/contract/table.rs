//! The contract's table: a row for every reader, writer and numeric option, and the corpus
//! each kind is run against. A new command or option ships with a row here.

/// What a reader is fed: every case of the corpus, as a file of the reader's extension.
pub const CAPTURE_CASES: &[(&str, &str)] = &[
    ("empty", ""),
    ("garbage", "hello\nworld\n"),
    ("binary", "\u{0}\u{1}\u{2}\u{fffd}\u{7f}PK\u{3}\u{4}"),
    ("negative time", "(-0.500000) vcan0 181#00\n"),
    ("comma time", "(1,500000) vcan0 181#00\n"),
    (
        "time backwards",
        "(2.000000) vcan0 7F0#00\n(1.000000) vcan0 7F0#00\n",
    ),
    ("29-bit ID out of range", "(1.000000) vcan0 7FFFFFFF#00\n"),
    ("11-bit ID out of range", "(1.000000) vcan0 800#00\n"),
    ("truncated line", "(1.000000) vcan0 10"),
    ("a 5 kB line", ""),
    ("an ID of 4 digits", "(1.000000) vcan0 1000#11\n"),
    ("a bad FD line", "(1.000000) vcan0 181##G11\n"),
    // Valid, and not data: read as the contract says (`FRAME_KINDS`).
    (
        "remote, error and FD frames",
        "(1.000000) vcan0 181#R\n(1.100000) vcan0 20000004#0000000000000000\n(1.200000) vcan0 7F1##1112233445566778899AABBCC\n(1.300000) vcan0 18FEF100#11\n",
    ),
];

/// The case every capture reader reads as frames: each kind counted as the contract says.
pub const FRAME_KINDS: &str = "remote, error and FD frames";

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
        valid: &["empty", FRAME_KINDS],
    },
    Reader {
        name: "decode .asc",
        args: &["decode", "{}"],
        ext: "asc",
        valid: &[FRAME_KINDS],
    },
    Reader {
        name: "decode .blf",
        args: &["decode", "{}"],
        ext: "blf",
        valid: &[FRAME_KINDS],
    },
    Reader {
        name: "diff A",
        args: &["diff", "{}", "{}"],
        ext: "log",
        valid: &[FRAME_KINDS],
    },
    Reader {
        name: "monitor --once",
        args: &["monitor", "--once", "{}"],
        ext: "log",
        valid: &["empty", FRAME_KINDS],
    },
    Reader {
        name: "monitor --once .asc",
        args: &["monitor", "--once", "{}"],
        ext: "asc",
        valid: &[FRAME_KINDS],
    },
    Reader {
        name: "run --inject .blf",
        args: &["run", "--t-max", "1", "--inject", "{}"],
        ext: "blf",
        valid: &[FRAME_KINDS],
    },
    Reader {
        name: "run --inject",
        args: &["run", "--t-max", "1", "--inject", "{}"],
        ext: "log",
        valid: &[FRAME_KINDS],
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
        "(1.000000) vcan0 181#00\n",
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
        name: "run --key-file",
        args: &["run", "--t-max", "1", "--key-file", "{}"],
        ext: "toml",
        // A file with no key at all is refused: it would sign with nothing.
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
        name: "montecarlo rare-merge",
        args: &["montecarlo", "rare-merge", "{}"],
        ext: "json",
        valid: &[],
    },
    Reader {
        name: "sweep merge",
        args: &["sweep", "merge", "{}"],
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

pub use super::numbers::{BAD_NUMBERS, NUMBERS};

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
        name: "montecarlo rare --out",
        args: &[
            "montecarlo",
            "rare",
            "--per-level",
            "100",
            "--runs",
            "1",
            "--limit-m",
            "100",
            "--study",
            "STUDY",
            "--out",
            "{}",
        ],
        ext: "json",
    },
    Writer {
        name: "scenario --to-candump",
        args: &["scenario", "SCENARIO", "--to-candump", "{}"],
        ext: "asc",
    },
];

/// The options that take a value and are not numbers, by command, and where each is checked:
/// with `READERS`, `TEXT_READERS`, `WRITERS` and `NUMBERS`, every option of `--help` (the
/// completeness test fails on an option that is in none).
pub const OTHER_OPTIONS: &[(&str, &str, &str)] = &[
    (
        "*",
        "--preset",
        "an unknown preset names the known ones: inputs_cli",
    ),
    (
        "*",
        "--consist",
        "consist errors name the unit and character: model::consist tests",
    ),
    (
        "*",
        "--level",
        "an unknown level names the levels: inputs_cli",
    ),
    ("*", "--config", "TEXT_READERS"),
    ("decode", "--dbc", "must be the built-in DBC: wire tests"),
    (
        "diff",
        "--tolerance",
        "SIGNAL=VALUE, the signal in the DBC: diff_cli",
    ),
    (
        "run",
        "--bus",
        "an interface that does not exist is named: inputs_cli",
    ),
    ("run", "--roles", "role names: inputs_cli"),
    ("run", "--clock", "real or virtual: inputs_cli"),
    ("run", "--babble", "MESSAGE@RATE: config::grammar tests"),
    ("run", "--fault", "ROLE@T: node::plan tests"),
    ("run", "--log-iface", "an interface name, only written"),
    ("run", "--stall", "ROLE@T:S: shell stall tests"),
    ("run", "--tick-source", "per-role, shared or sync: sync_cli"),
    ("run", "--sync", "ccu or rig: sync_cli"),
    ("run", "--phases", "aligned or staggered: inputs_cli"),
    ("run", "--nmt", "master, self or rig: canopen_cli"),
    ("run", "--sockets", "shared or per-role: inputs_cli"),
    ("run", "--shuffle-senders", "a seed: node_virtual"),
    ("run", "--session", "1 to 16 hex digits: inputs_cli"),
    ("run", "--rail", "dry, wet or low: adhesion_node"),
    (
        "run",
        "--unit",
        "KIND@SLOT:FIRST_CAR, places apart, with --consist auto: inauguration",
    ),
    (
        "run",
        "--couple",
        "SLOT@TIME of a unit that runs here: inauguration",
    ),
    (
        "run",
        "--uncouple",
        "SLOT@TIME of a unit that runs here: inauguration",
    ),
    ("threats", "--clock", "virtual or real: threats_cli"),
    ("eds", "--node", "ROLE[:INDEX] of the train: eds_cli"),
    ("eds", "--out-dir", "a folder: eds creates it; eds_cli"),
    ("threats", "--rows", "all, threats or replays: threats_cli"),
    ("simulate", "--rail", "dry, wet or low: adhesion"),
    ("scenario", "--iface", "an interface name, only written"),
    ("plot", "--title", "free text, only drawn"),
    ("sweep", "--consists", "consist errors: sweep_cli"),
    ("sweep", "--levels", "level errors: sweep_cli"),
    ("sweep", "--load", "AWn or tonnes: sweep_cli"),
    (
        "monitor",
        "--preset",
        "an unknown preset names the known ones: inputs_cli",
    ),
    (
        "demo",
        "--out-dir",
        "a folder: demo creates it; node_virtual",
    ),
];
