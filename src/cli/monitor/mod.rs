//! `monitor IFACE | LOG`: the train on the bus, live from a SocketCAN interface or replayed from
//! a capture at its own pace, in the terminal; `--once` prints a capture's summary instead.

mod source;
mod ui;
mod watchdog;

use super::InputError;
use anyhow::Result;
use clap::Args;
use emu_brake::analysis::busview::BusView;
use emu_brake::model::Model;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use source::Source;
use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct MonitorArgs {
    /// A SocketCAN interface (vcan0, can0), or a capture to replay (.log, .asc, .blf).
    pub input: String,
    /// Replay speed: 1 the capture's own pace, 10 ten times faster, 0 as fast as possible.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub speed: f64,
    /// Print a summary of the capture (the train, the stop, the nodes, the E2E counts) and exit.
    #[arg(long)]
    pub once: bool,
    /// Pause the replay when it reaches this time, s since the capture's first frame.
    #[arg(long, allow_negative_numbers = true)]
    pub pause_at: Option<f64>,
    /// Leave the monitor when the replay reaches the capture's end.
    #[arg(long)]
    pub quit_at_end: bool,
    /// The bus's bit rate, for the load, bit/s.
    #[arg(long, allow_negative_numbers = true, default_value_t = 500_000)]
    pub bitrate: u32,
    /// The parameters whose curves give the commanded deceleration. Default: paper-tm-mmt.
    #[arg(long)]
    pub preset: Option<String>,
}

fn model(preset: Option<&str>) -> Result<Model> {
    let p = emu_brake::config::presets::load(preset.unwrap_or("paper-tm-mmt"))?;
    Ok(p.model()?)
}

fn check(a: &MonitorArgs) -> Result<()> {
    if !(a.speed.is_finite() && (0.0..=10_000.0).contains(&a.speed)) {
        return Err(InputError(format!(
            "--speed {}: expected 0 (as fast as possible) to 10000",
            a.speed
        ))
        .into());
    }
    if a.pause_at.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
        return Err(InputError("--pause-at: expected a time ≥ 0 s".into()).into());
    }
    if !(10_000..=1_000_000).contains(&a.bitrate) {
        return Err(InputError(format!(
            "--bitrate {}: expected 10000 to 1000000 bit/s",
            a.bitrate
        ))
        .into());
    }
    Ok(())
}

pub fn monitor(a: MonitorArgs) -> Result<()> {
    check(&a)?;
    let model = model(a.preset.as_deref())?;
    let mut view = BusView::new(Some(model.curves.clone()));
    let mut src = Source::open(&a.input, a.speed)?;
    if a.once {
        let Source::Replay(r) = &mut src else {
            return Err(InputError(
                "--once summarises a capture (.log, .asc, .blf), not a live interface".into(),
            )
            .into());
        };
        r.feed_all(&mut view)?;
        write!(std::io::stdout().lock(), "{}", view.summary())?;
        return Ok(());
    }
    if !std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        return Err(
            InputError("monitor needs a terminal; use --once for a text summary".into()).into(),
        );
    }
    run_tui(&a, &model, &mut view, &mut src)
}

/// SIGTERM, SIGHUP and SIGINT end the monitor with the terminal restored.
fn signals() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for s in [
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGHUP,
        signal_hook::consts::SIGINT,
    ] {
        signal_hook::flag::register(s, flag.clone())?;
    }
    Ok(flag)
}

struct KeyPresses {
    quit: bool,
    paused: bool,
    step: bool,
}

fn keys(k: &mut KeyPresses, view: &mut BusView, wait: Duration) -> std::io::Result<()> {
    if !event::poll(wait)? {
        return Ok(());
    }
    if let Event::Key(key) = event::read()?
        && key.kind == KeyEventKind::Press
    {
        match key.code {
            KeyCode::Char('q') | KeyCode::Esc => k.quit = true,
            KeyCode::Char('c') if key.modifiers.contains(KeyModifiers::CONTROL) => k.quit = true,
            KeyCode::Char('p') => k.paused = !k.paused,
            KeyCode::Char(' ') => {
                k.paused = true;
                k.step = true;
            }
            KeyCode::Char('c') => view.clear_counters(),
            _ => {}
        }
    }
    Ok(())
}

fn run_tui(a: &MonitorArgs, model: &Model, view: &mut BusView, src: &mut Source) -> Result<()> {
    let stop = signals()?;
    let budget = |v: &BusView| {
        let c = emu_brake::model::consist::Consist::parse(&v.consist()?).ok()?;
        Some(
            emu_brake::wire::busload::bus_load(&c, 10.0, a.bitrate, a.bitrate.saturating_mul(4))
                .load_pct,
        )
    };
    let done = Arc::new(AtomicBool::new(false));
    watchdog::spawn(stop.clone(), done.clone());
    let mut term = ratatui::try_init()?;
    let mut k = KeyPresses {
        quit: false,
        paused: false,
        step: false,
    };
    let mut last = Instant::now();
    let mut pause_at = a.pause_at;
    let result = loop {
        let now = Instant::now();
        let dt = now - last;
        last = now;
        let fed = if k.step {
            k.step = false;
            src.step(view)
        } else if k.paused {
            Ok(())
        } else {
            src.advance(view, dt, pause_at)
        };
        if let Err(e) = fed {
            break Err(e);
        }
        if src.ended() && a.quit_at_end {
            break Ok(());
        }
        if pause_at.is_some_and(|t| src.position_s() >= t) {
            // Once: `p` goes on from here.
            k.paused = true;
            pause_at = None;
        }
        let st = ui::Status {
            source: &a.input,
            paused: k.paused,
            ended: src.ended(),
            speed: a.speed,
            bitrate: a.bitrate,
            budget_pct: budget(view),
        };
        if let Err(e) = term.draw(|f| ui::draw(f, view, model, &st)) {
            break Err(anyhow::anyhow!("the terminal went away: {e}"));
        }
        let wait = if a.speed == 0.0 && !src.ended() {
            Duration::ZERO
        } else {
            Duration::from_millis(40)
        };
        if let Err(e) = keys(&mut k, view, wait) {
            break Err(anyhow::anyhow!("the terminal went away: {e}"));
        }
        if k.quit || stop.load(Ordering::Relaxed) {
            break Ok(());
        }
    };
    done.store(true, Ordering::Relaxed);
    ratatui::restore();
    result
}
