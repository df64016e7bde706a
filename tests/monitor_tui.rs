//! The monitor's screen, in a real terminal: tmux runs it detached at a given size, and
//! `capture-pane` reads what it drew. tmux comes with `scripts/bootstrap.sh`.

mod common;
use common::*;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// tmux on a server of the session's own (`-L`), so that tests in parallel do not meet.
fn tmux(args: &[&str]) -> String {
    let (socket, rest) = args.split_first().expect("a socket name");
    let o = Command::new("tmux")
        .args(["-L", socket])
        .args(rest)
        .output()
        .expect("tmux (scripts/bootstrap.sh installs it)");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The monitor on `log` in a `w`×`h` terminal, once the screen shows `until`.
fn screen(session: &str, log: &Path, w: u16, h: u16, more: &str, until: &str) -> String {
    let bin = env!("CARGO_BIN_EXE_emu-brake");
    let cmd = format!("{bin} monitor {} --speed 0 {more}; sleep 60", log.display());
    let _ = tmux(&[session, "kill-server"]);
    tmux(&[
        session,
        "new-session",
        "-d",
        "-s",
        session,
        "-x",
        &w.to_string(),
        "-y",
        &h.to_string(),
        &cmd,
    ]);
    let start = Instant::now();
    let mut text = String::new();
    // A capture can catch a screen half drawn: the text counts once two in a row agree.
    let mut last = String::new();
    while start.elapsed() < Duration::from_secs(30) {
        text = tmux(&[session, "capture-pane", "-p", "-t", session]);
        if text.contains(until) && text == last {
            break;
        }
        last = text.clone();
        std::thread::sleep(Duration::from_millis(150));
    }
    let _ = tmux(&[session, "kill-server"]);
    assert!(
        text.contains(until),
        "the screen never showed `{until}`:\n{text}"
    );
    text
}

/// The number in a car's column on the line that starts with `row` (FEB, FAB, pBC).
fn car_value(text: &str, car: usize, row: &str) -> f64 {
    let lines: Vec<Vec<char>> = text.lines().map(|l| l.chars().collect()).collect();
    let head: Vec<char> = format!("car {car} ").chars().collect();
    let found = lines.iter().enumerate().find_map(|(i, l)| {
        (0..l.len())
            .find(|&j| l[j..].starts_with(&head))
            .map(|j| (i, j))
    });
    let (i, at) = found.expect("the car's column");
    // The column ends where the next car's starts, or at the unit's border.
    let header = &lines[i];
    let end = (at + 1..header.len())
        .find(|&j| header[j..].starts_with(&['c', 'a', 'r']) || header[j] == '│')
        .unwrap_or(header.len());
    let row: Vec<char> = row.chars().collect();
    let line = lines[i + 1..]
        .iter()
        .find(|l| l.get(at..at + row.len()) == Some(&row[..]))
        .expect("the row");
    let cells: String = line
        .get(at..end.min(line.len()))
        .unwrap_or(&[])
        .iter()
        .collect();
    cells
        .split_whitespace()
        .last()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no value in `{cells}`"))
}

#[test]
fn the_demo_replayed_shows_the_train_its_pressures_the_level_and_the_stop() {
    let d = tempfile::tempdir().unwrap();
    ok_stdout(&["demo", "--out-dir", d.path().to_str().unwrap()]);
    let log = d.path().join("demo.candump.log");
    for (w, h) in [(120, 40), (80, 24)] {
        let s = screen(&format!("demo{w}"), &log, w, h, "", "END OF CAPTURE");
        for car in ["car 1 T", "car 2 M", "car 3 M", "car 4 M", "car 5 T"] {
            assert!(s.contains(car), "{w}×{h}: no `{car}`:\n{s}");
        }
        assert_eq!(s.matches("car ").count(), 5, "{w}×{h}:\n{s}");
        assert!(
            s.contains("unit 1") && s.contains("unit 2") && !s.contains("unit 3"),
            "{s}"
        );
        assert!(s.contains("train TM+MMT"), "{s}");
        // Fig. 4's pressures at the stop: 210 kPa the trailers, 217 kPa the motor cars.
        for (car, p) in [(1, 210.0), (2, 217.0), (3, 217.0), (4, 217.0), (5, 210.0)] {
            assert_eq!(car_value(&s, car, "pBC"), p, "{w}×{h} car {car}:\n{s}");
        }
        assert!(s.contains("level   EB") && s.contains("EB LATCHED"), "{s}");
        assert!(s.contains("0.00 km/h") && s.contains("STANDSTILL"), "{s}");
    }
}

#[test]
fn a_tcu_fault_shows_fault_and_no_electric_force_and_a_silent_ccu_shows_missing_and_eb() {
    let d = tempfile::tempdir().unwrap();
    let tcu = capture_7n(d.path(), "tcu.log", &["--fault", "tcu:3@10s"]);
    let s = screen("tcu", &tcu, 120, 40, "--pause-at 15", "PAUSED");
    assert!(
        s.contains("car 3 M FAULT") && s.contains("TCU03   FAULT"),
        "{s}"
    );
    assert_eq!(car_value(&s, 3, "FEB"), 0.0, "{s}");
    assert!(
        car_value(&s, 4, "FEB") > 10.0,
        "car 4 still brakes electrically:\n{s}"
    );
    let ccu = capture_7n(d.path(), "ccu.log", &["--fault", "ccu@10s"]);
    let s = screen("ccu", &ccu, 80, 24, "", "END OF CAPTURE");
    assert!(s.contains("CCU     MISSING"), "{s}");
    assert!(s.contains("EB LATCHED"), "{s}");
}

#[test]
fn garbage_a_signal_and_the_end_leave_a_sane_terminal() {
    let d = tempfile::tempdir().unwrap();
    // Unknown IDs, short frames, error frames, 29-bit frames and bytes of noise, all as log lines.
    let mut text = String::new();
    for k in 0..3000u64 {
        let id = [0x201, 0x181, 0x7FF, 0x123, 0x700, 0x690][(k % 6) as usize];
        let data: String = (0..(k % 9))
            .map(|b| format!("{:02X}", (k * 37 + b * 11) % 256))
            .collect();
        text += &format!(
            "({}.{:06}) vcan0 {id:03X}#{data}\n",
            k / 100,
            (k % 100) * 10_000
        );
        if k % 500 == 0 {
            text += &format!("({}.{:06}) vcan0 20000040#0000000000000000\n", k / 100, 1);
            text += &format!("({}.{:06}) vcan0 1ABCDEF0#01\n", k / 100, 2);
        }
    }
    let log = d.path().join("junk.log");
    std::fs::write(&log, text).unwrap();
    let s = screen("junk", &log, 80, 24, "", "END OF CAPTURE");
    assert!(s.contains("error frames 6"), "{s}");
    // SIGTERM: the monitor leaves, and the terminal is out of the alternate screen.
    let bin = env!("CARGO_BIN_EXE_emu-brake");
    let _ = tmux(&["sig", "kill-server"]);
    let cmd = format!(
        "{bin} monitor {} --speed 0.001; echo EXIT=$?; sleep 60",
        log.display()
    );
    tmux(&[
        "sig",
        "new-session",
        "-d",
        "-s",
        "sig",
        "-x",
        "80",
        "-y",
        "24",
        &cmd,
    ]);
    std::thread::sleep(Duration::from_millis(800));
    assert_eq!(
        tmux(&[
            "sig",
            "display-message",
            "-p",
            "-t",
            "sig",
            "#{alternate_on}"
        ])
        .trim(),
        "1"
    );
    // The pane's shell, and the monitor its child.
    let shell = tmux(&["sig", "display-message", "-p", "-t", "sig", "#{pane_pid}"]);
    let _ = Command::new("pkill")
        .args(["-TERM", "-P", shell.trim()])
        .status();
    let start = Instant::now();
    let mut text = String::new();
    while start.elapsed() < Duration::from_secs(10) && !text.contains("EXIT=") {
        std::thread::sleep(Duration::from_millis(100));
        text = tmux(&["sig", "capture-pane", "-p", "-t", "sig"]);
    }
    let alt = tmux(&[
        "sig",
        "display-message",
        "-p",
        "-t",
        "sig",
        "#{alternate_on}",
    ]);
    let _ = tmux(&["sig", "kill-server"]);
    assert!(text.contains("EXIT=0"), "{text}");
    assert_eq!(
        alt.trim(),
        "0",
        "the terminal was left in the alternate screen"
    );
    // The terminal goes away (its tmux is killed): the monitor ends too, it does not spin on.
    tmux(&[
        "gone",
        "new-session",
        "-d",
        "-s",
        "gone",
        "-x",
        "80",
        "-y",
        "24",
        &cmd,
    ]);
    std::thread::sleep(Duration::from_millis(800));
    let shell = tmux(&["gone", "display-message", "-p", "-t", "gone", "#{pane_pid}"]);
    let child = Command::new("pgrep")
        .args(["-P", shell.trim()])
        .output()
        .unwrap();
    let pid = String::from_utf8_lossy(&child.stdout).trim().to_string();
    assert!(!pid.is_empty(), "the monitor runs in the pane");
    let _ = tmux(&["gone", "kill-server"]);
    let start = Instant::now();
    while Path::new(&format!("/proc/{pid}")).exists() && start.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(
        !Path::new(&format!("/proc/{pid}")).exists(),
        "the monitor outlived its terminal"
    );
    // Off a terminal the monitor says what to do instead.
    let o = run(&["monitor", log.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--once"));
}

#[test]
fn once_summarises_a_capture_for_ci_logs() {
    let d = tempfile::tempdir().unwrap();
    let ccu = capture_7n(d.path(), "ccu.log", &["--fault", "ccu@10s"]);
    let s = ok_stdout(&["monitor", ccu.to_str().unwrap(), "--once"]);
    assert!(s.contains("train: TM+MMT (5 cars in 2 units)"), "{s}");
    assert!(s.contains("stop: standstill at"), "{s}");
    assert!(s.contains("node CCU: MISSING since 9.9"), "{s}");
    assert!(s.contains("EB latched (EBCUs' own latch"), "{s}");
    // The CCU's heartbeat starts 30 ms late (its GenMsgStartDelayTime), so its last before the
    // fault at 10 s was at 9.84 s (9.81 s without), and it is missed as many ms after it.
    assert!(s.contains("event at 9.930 s: CCU missing"), "{s}");
    let o = run(&["monitor", "/nonexistent.blf", "--once"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["monitor", ccu.to_str().unwrap(), "--once", "--speed", "-1"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_train_wider_than_the_terminal_says_how_many_cars_it_hides() {
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("24.log");
    ok_stdout(&[
        "run",
        "--consist",
        "TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT",
        "--level",
        "EB",
        "--v0",
        "60",
        "--candump",
        log.to_str().unwrap(),
    ]);
    let s = screen("cars24", &log, 80, 24, "", "END OF CAPTURE");
    let shown = s.matches("car ").count();
    assert!(shown < 24, "{s}");
    assert!(s.contains(&format!("{shown} of 24 cars shown")), "{s}");
    assert!(
        s.contains(" of 27 nodes "),
        "the nodes panel says it is cut: {s}"
    );
}
