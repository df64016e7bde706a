//! `emu-brake plot` through the real binary.

mod common;
use common::*;

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut buf)
        .expect("the whole image decodes");
    // Not blank: a figure has more than a handful of colours.
    let distinct: std::collections::HashSet<&[u8]> =
        buf.chunks(info.line_size / info.width as usize).collect();
    assert!(distinct.len() > 20, "{} colours", distinct.len());
    (info.width, info.height)
}

#[test]
fn the_paper_figure_renders_as_a_valid_png_of_the_stated_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig4.png");
    let o = run(&[
        "plot",
        "--preset",
        "paper-tm-mmt",
        "--out",
        out.to_str().unwrap(),
        "--width",
        "1200",
        "--height",
        "900",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(png_size(&out), (1200, 900));
}

#[test]
fn a_csv_from_simulate_or_run_plots_and_svg_has_the_panels() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    ok_stdout(&[
        "run",
        "--preset",
        "r1",
        "--level",
        "7N",
        "--v0",
        "120",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let svg = dir.path().join("run.svg");
    ok_stdout(&[
        "plot",
        csv.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    for label in [
        "(a) electric brake force",
        "(b) pneumatic brake force",
        "(c) brake cylinder pressure",
        "FEB [kN]",
        "pBC [kPa]",
        "time [s]",
        "car 8",
    ] {
        assert!(text.contains(label), "{label} missing from the SVG");
    }
}

#[test]
fn bad_plot_inputs_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "plot",
        "--out",
        dir.path().join("fig.jpg").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".png or .svg"));
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "a,b,c\n1,2,3\n").unwrap();
    let o = run(&[
        "plot",
        bad.to_str().unwrap(),
        "--out",
        dir.path().join("f.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("header"));
    // An infinite value (and a range that overflows) once made plot spin forever: now refused,
    // naming the row and the column.
    for (name, value) in [("inf.csv", "inf"), ("huge.csv", "-1.7e309")] {
        let p = dir.path().join(name);
        std::fs::write(
            &p,
            format!("t_s,v_kmh,x_m,a_ref_mps2,a_mps2,a_total_mps2,car1_feb_kn,car1_fab_kn,car1_pbc_kpa\n0.01,100,0.3,1.2,0,0.02,0,0,29\n0.02,{value},0.5,1.2,0,0.02,0,0,29\n"),
        )
        .unwrap();
        let o = run(&[
            "plot",
            p.to_str().unwrap(),
            "--out",
            dir.path().join("i.svg").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains("row 3 column v_kmh is not a finite number"),
            "{err}"
        );
    }
}

#[test]
fn a_capture_plots_from_its_frames_with_its_events_marked() {
    let dir = tempfile::tempdir().unwrap();
    let cap = capture_7n(dir.path(), "ccu.blf", &["--fault", "ccu@10s"]);
    let png = dir.path().join("ccu.png");
    let o = run(&[
        "plot",
        cap.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(png_size(&png), (1600, 1200));
    let svg = dir.path().join("ccu.svg");
    ok_stdout(&[
        "plot",
        cap.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("CCU missing"), "the lost node is marked");
    assert!(text.contains("EBCU01: BrakeCommand lost, EB latched there"));
    // A capture with no brake application has nothing to plot.
    let idle = dir.path().join("idle.log");
    std::fs::write(&idle, "(0.010000) vcan0 7FF#00\n").unwrap();
    let o = run(&[
        "plot",
        idle.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing was braked"));
}
