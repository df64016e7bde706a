//! The monitor's screen: the train (a column a car, grouped by unit), the motion, the command,
//! the nodes and the wire. It lays itself out for the terminal's size, down to 80×24.

use emu_brake::analysis::busview::{BusView, Presence};
use emu_brake::model::Model;
use emu_brake::wire::frame::level_from_code;
use ratatui::Frame;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Sparkline};

/// What the header says about the source.
pub struct Status<'a> {
    pub source: &'a str,
    pub paused: bool,
    pub ended: bool,
    pub speed: f64,
    pub bitrate: u32,
    pub budget_pct: Option<f64>,
}

const BAR_MAX: [f64; 3] = [120.0, 120.0, 400.0];

fn bar(v: f64, max: f64, width: usize) -> String {
    let cells = ((v / max).clamp(0.0, 1.0) * width as f64).round() as usize;
    let mut s = "█".repeat(cells);
    s.push_str(&" ".repeat(width.saturating_sub(cells)));
    s
}

fn car_lines(view: &BusView, i: usize, w: usize) -> Vec<Line<'static>> {
    let Some(Some(c)) = view.cars.get(i) else {
        return vec![Line::from(format!("car {} ?", i + 1))];
    };
    let kind = if c.motor { "M" } else { "T" };
    let mut head = vec![Span::styled(
        format!("car {} {kind}", i + 1),
        Style::default().add_modifier(Modifier::BOLD),
    )];
    if let Some(st) = c.tcu_state.filter(|s| *s != "OK") {
        head.push(Span::styled(
            format!(" {st}"),
            Style::default().fg(Color::Red),
        ));
    }
    let bw = w.saturating_sub(10).max(1);
    let row = |name: &str, v: f64, max: f64, color: Color| {
        Line::from(vec![
            Span::raw(format!("{name} ")),
            Span::styled(bar(v, max, bw), Style::default().fg(color)),
            Span::raw(format!("{v:>5.0}")),
        ])
    };
    vec![
        Line::from(head),
        row("FEB", c.feb_kn, BAR_MAX[0], Color::Green),
        row("FAB", c.fab_kn, BAR_MAX[1], Color::Yellow),
        row("pBC", c.pbc_kpa, BAR_MAX[2], Color::Cyan),
    ]
}

/// The train: each unit a box, each car a column in it; rows of units when the width is short.
/// A car's column: 16 characters where they fit, down to 11 so that 80 columns hold a unit row.
fn car_width(width: u16, cars: u16, units: u16) -> u16 {
    (width.saturating_sub(2 + 2 * units) / cars.max(1)).clamp(11, 16)
}

fn train(f: &mut Frame, area: Rect, view: &BusView) {
    let mut units: Vec<(usize, Vec<usize>)> = Vec::new();
    for (i, c) in view.cars.iter().enumerate() {
        let Some(c) = c else { continue };
        match units.iter_mut().find(|(u, _)| *u == c.unit) {
            Some((_, cars)) => cars.push(i),
            None => units.push((c.unit, vec![i])),
        }
    }
    let inner = Block::default().borders(Borders::ALL).inner(area);
    let n: usize = units.iter().map(|(_, c)| c.len()).sum();
    let car_w = car_width(area.width, n as u16, units.len() as u16);
    // Where each unit goes, and how many of its cars fit: a train wider than the terminal
    // says how many cars it hides, never shows a part as if it were the whole.
    let mut placed: Vec<(Rect, usize, &[usize])> = Vec::new();
    let (mut x, mut y) = (inner.x, inner.y);
    for (u, cars) in &units {
        let w = (cars.len() as u16 * car_w + 2).min(inner.width);
        if x + w > inner.x + inner.width && x > inner.x {
            x = inner.x;
            y += 6;
        }
        if y + 6 > inner.y + inner.height {
            break;
        }
        let fit = usize::from(w.saturating_sub(2) / car_w.max(1)).min(cars.len());
        placed.push((Rect::new(x, y, w, 6), *u, cars.get(..fit).unwrap_or(&[])));
        x += w;
    }
    let shown: usize = placed.iter().map(|(_, _, c)| c.len()).sum();
    let hidden = if shown < n {
        format!(" {shown} of {n} cars shown, enlarge the terminal —")
    } else {
        String::new()
    };
    let block = Block::default().borders(Borders::ALL).title(format!(
        "{hidden} train {} (FEB, FAB kN; pBC kPa) ",
        view.consist()
            .unwrap_or_else(|| "— no CarBrakeStatus yet".into())
    ));
    f.render_widget(block, area);
    for (r, u, cars) in placed {
        let b = Block::default()
            .borders(Borders::ALL)
            .title(format!(" unit {u} "));
        let ui = b.inner(r);
        f.render_widget(b, r);
        for (k, car) in cars.iter().enumerate() {
            let cx = ui.x + k as u16 * car_w;
            let cw = car_w.min((ui.x + ui.width).saturating_sub(cx));
            let p = Paragraph::new(car_lines(view, *car, usize::from(cw.saturating_sub(1))));
            f.render_widget(p, Rect::new(cx, ui.y, cw, ui.height));
        }
    }
}

fn motion(f: &mut Frame, area: Rect, view: &BusView, model: &Model) {
    let m = &view.motion;
    let level = level_from_code(view.command.level_code);
    let a_ref = model.curves.target(level, m.speed_kmh);
    let text = vec![
        Line::from(format!("t    {:>7.2} s", view.now)),
        Line::from(format!("v    {:>7.2} km/h", m.speed_kmh)),
        Line::from(format!("x    {:>7.1} m", m.distance_m)),
        Line::from(format!("a    {:>7.3} m/s²", m.decel_mps2)),
        Line::from(format!("a cmd{a_ref:>7.3} m/s²")),
        Line::from(if m.standstill { "STANDSTILL" } else { "moving" }),
    ];
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([
            Constraint::Length(8),
            Constraint::Length(5),
            Constraint::Min(0),
        ])
        .split(area);
    let b = Block::default().borders(Borders::ALL).title(" motion ");
    f.render_widget(Paragraph::new(text).block(b), rows[0]);
    // The last minute, one point a column: the newest on the right.
    let cols = usize::from(rows[1].width.saturating_sub(2)).max(1);
    let h = &view.speed_history;
    let step = h.len().div_ceil(cols).max(1);
    let data: Vec<u64> = h
        .iter()
        .step_by(step)
        .map(|(_, v)| (*v * 10.0) as u64)
        .collect();
    let spark = Sparkline::default()
        .block(
            Block::default()
                .borders(Borders::ALL)
                .title(" speed, last minute "),
        )
        .data(&data)
        .style(Style::default().fg(Color::Blue));
    f.render_widget(spark, rows[1]);
}

fn command(f: &mut Frame, area: Rect, view: &mut BusView) {
    let c = view.command.clone();
    let eb = view.eb_reason();
    let eb_line = match &eb {
        Some(why) => Line::from(Span::styled(
            format!("EB LATCHED: {why}"),
            Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
        )),
        None => Line::from("EB not latched"),
    };
    let text = vec![
        Line::from(format!("handle  {}", c.handle.unwrap_or("-"))),
        Line::from(format!(
            "loop    {}",
            if c.loop_closed { "closed" } else { "OPEN" }
        )),
        Line::from(format!("level   {}", c.level.unwrap_or("-"))),
        Line::from(format!("mode    {}", c.mode.unwrap_or("-"))),
        eb_line,
    ];
    let b = Block::default().borders(Borders::ALL).title(" command ");
    let p = Paragraph::new(text)
        .block(b)
        .wrap(ratatui::widgets::Wrap { trim: true });
    f.render_widget(p, area);
}

fn nodes(f: &mut Frame, area: Rect, view: &mut BusView) {
    let mut lines = Vec::new();
    let now = view.now;
    for id in view.expected_nodes() {
        let p = view.presence(id);
        let n = view.nodes.get(&id);
        let name = n.map_or_else(|| BusView::node_label(id), |n| n.name.clone());
        let line = match (p, n) {
            (Presence::Present, Some(n)) => {
                let state = match n.state {
                    Some("OPERATIONAL") => "OK",
                    Some(s) => s,
                    None => "sending",
                };
                let style = match state {
                    "OK" | "sending" => Style::default(),
                    _ => Style::default()
                        .fg(Color::Yellow)
                        .add_modifier(Modifier::BOLD),
                };
                let bits = if n.fault_bits == 0 {
                    String::new()
                } else {
                    format!(" 0x{:04X}", n.fault_bits)
                };
                // The NMT state, where a CANopen heartbeat gave one: op, pre-op, stopped.
                let nmt = match view.nmt.get(&id).copied() {
                    Some("OPERATIONAL") => " op",
                    Some("PRE_OPERATIONAL") => " pre-op",
                    Some("STOPPED") => " STOPPED",
                    Some("BOOT_UP") => " boot",
                    _ => "",
                };
                Line::from(vec![
                    Span::raw(format!("{name:<8}")),
                    Span::styled(format!("{state:<9}"), style),
                    Span::raw(format!("{:>4.1}s{bits}{nmt}", now - n.last_s)),
                ])
            }
            (Presence::Missing { since_s }, _) => Line::from(Span::styled(
                format!("{name:<8}MISSING {since_s:.2} s"),
                Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
            )),
            _ => Line::from(Span::styled(
                format!("{name:<8}MISSING (never heard)"),
                Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
            )),
        };
        let healthy = matches!((p, n), (Presence::Present, Some(n)) if n.fault_bits == 0
            && matches!(n.state, Some("OPERATIONAL") | None));
        lines.push((healthy, line));
    }
    // A node in trouble is never below the fold: those first, and the title says what is cut.
    lines.sort_by_key(|(healthy, _)| *healthy);
    let rows = usize::from(area.height.saturating_sub(2));
    let title = if lines.len() > rows {
        format!(" {rows} of {} nodes ", lines.len())
    } else {
        " nodes ".to_string()
    };
    let lines: Vec<Line> = lines.into_iter().map(|(_, l)| l).collect();
    let b = Block::default().borders(Borders::ALL).title(title);
    f.render_widget(Paragraph::new(lines).block(b), area);
}

fn wire(f: &mut Frame, area: Rect, view: &BusView, st: &Status) {
    let (fps, load) = view.rate(st.bitrate);
    let budget = st.budget_pct.map_or("-".into(), |b| format!("{b:.1} %"));
    let mut lines = vec![
        Line::from(format!("{fps:.0} frames/s")),
        Line::from(format!("load {load:.1} %")),
        Line::from(format!("budget {budget}")),
        Line::from(format!("error frames {}", view.error_frames)),
        Line::from(format!(
            "bus-off {}  not in DBC {}",
            view.bus_off, view.unknown
        )),
        Line::from("E2E      ok bad"),
    ];
    for (fam, c) in &view.e2e {
        let bad = c.repeated + c.out_of_sequence + c.crc_or_data_id > 0;
        let style = if bad {
            Style::default().fg(Color::Red)
        } else {
            Style::default()
        };
        let short: String = fam.chars().filter(|ch| ch.is_uppercase()).collect();
        lines.push(Line::from(Span::styled(
            format!(
                "{short:<4}{:>7}{:>4}",
                c.ok,
                c.repeated + c.out_of_sequence + c.crc_or_data_id
            ),
            style,
        )));
    }
    let b = Block::default().borders(Borders::ALL).title(" wire ");
    f.render_widget(Paragraph::new(lines).block(b), area);
}

pub fn draw(f: &mut Frame, view: &mut BusView, model: &Model, st: &Status) {
    let area = f.area();
    let state = if st.ended {
        "END OF CAPTURE"
    } else if st.paused {
        "PAUSED"
    } else {
        "running"
    };
    let speed = if st.speed == 0.0 {
        "max".into()
    } else {
        format!("×{}", st.speed)
    };
    let header = Line::from(vec![
        Span::styled(
            "emu-brake monitor ",
            Style::default().add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!(
            "{}  {state}  speed {speed}  q quit p pause space step c clear",
            st.source
        )),
    ]);
    let cars = view.cars.iter().flatten().count() as u16;
    let per_row = (area.width.saturating_sub(2) / car_width(area.width, cars, 1)).max(1);
    let train_h = 2 + 6 * cars.div_ceil(per_row).max(1);
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([
            Constraint::Length(1),
            Constraint::Length(train_h.min(area.height / 2)),
            Constraint::Min(6),
        ])
        .split(area);
    f.render_widget(Paragraph::new(header), rows[0]);
    train(f, rows[1], view);
    let cols = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([
            Constraint::Percentage(24),
            Constraint::Percentage(22),
            Constraint::Percentage(28),
            Constraint::Percentage(26),
        ])
        .split(rows[2]);
    motion(f, cols[0], view, model);
    command(f, cols[1], view);
    nodes(f, cols[2], view);
    wire(f, cols[3], view, st);
}
