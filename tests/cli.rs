//! End-to-end: the `hydrobond` binary on the shipped examples, its output and exit codes.

use std::path::PathBuf;
use std::process::{Command, Output};

fn hydrobond(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hydrobond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the hydrobond binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn check_prints_the_causality_table_and_exits_zero() {
    let out = hydrobond(&["check", "examples/valve_cylinder_load.hbm"]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(stdout.contains("b2    J1L → Rv           Rv"), "{stdout}");
    assert!(stdout.contains("Ca       C     b4    integral"), "{stdout}");
    assert!(
        stdout.contains("summary: valid; power variables 10, states 2"),
        "{stdout}"
    );
}

#[test]
fn check_json_is_the_documented_report() {
    let out = hydrobond(&["check", "--json", "examples/cylinder_load.hbm"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(report["power_variables"], 8);
    assert_eq!(report["bonds"].as_array().map(Vec::len), Some(6));
    assert_eq!(report["conflicts"].as_array().map(Vec::len), Some(0));
}

#[test]
fn source_conflict_exits_one_with_the_causal_path() {
    let out = hydrobond(&["check", "examples/diagnostics/source_conflict.hbm"]);
    let stdout = text(&out.stdout);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stdout}{stderr}");
    assert!(stdout.contains("source conflict"), "{stdout}");
    assert!(stdout.contains("path: "), "{stdout}");
    assert!(stderr.starts_with("hydrobond: "), "{stderr}");
}

#[test]
fn derivative_causality_is_reported_with_the_tied_element() {
    let out = hydrobond(&["check", "examples/diagnostics/derivative_causality.hbm"]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.contains("derivative"))
        .unwrap_or_else(|| panic!("no derivative storage in\n{stdout}"));
    assert!(line.contains("I2") && line.contains("I1"), "{line}");
}

#[test]
fn algebraic_loop_is_reported_with_its_resistors() {
    let out = hydrobond(&["check", "--json", "examples/diagnostics/algebraic_loop.hbm"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    let loops = report["algebraic_loops"].as_array().expect("loops array");
    assert_eq!(loops.len(), 1, "{report:#}");
    let resistors = loops[0]["resistors"].to_string();
    for r in ["Rb", "Rp", "Rr"] {
        assert!(resistors.contains(r), "{resistors}");
    }
}

#[test]
fn malformed_model_exits_one_with_line_and_column() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_malformed");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.hbm");
    std::fs::write(&file, "param A = 1 m^2\nQQ x\n").unwrap();
    let out = hydrobond(&["check", file.to_str().unwrap()]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("bad.hbm:2:1"), "{stderr}");
    assert!(
        stderr.lines().all(|l| l.starts_with("hydrobond: ")),
        "{stderr}"
    );
}

#[test]
fn missing_file_exits_two() {
    let out = hydrobond(&["check", "examples/no_such_model.hbm"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("cannot read"));
}

#[test]
fn draw_writes_dot_and_svg() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_draw");
    let out = hydrobond(&[
        "draw",
        "examples/valve_cylinder_load.hbm",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let dot = std::fs::read_to_string(dir.join("valve_cylinder_load.dot")).unwrap();
    let svg = std::fs::read_to_string(dir.join("valve_cylinder_load.svg")).unwrap();
    assert!(dot.starts_with("digraph"), "{dot}");
    assert_eq!(dot.matches("->").count(), 8, "{dot}");
    assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{svg}");
    assert!(svg.contains("</svg>"));
}

#[test]
fn equations_prints_the_book_set_the_state_model_and_latex() {
    let book = hydrobond(&["equations", "examples/valve_cylinder_load.hbm"]);
    assert_eq!(book.status.code(), Some(0), "{}", text(&book.stderr));
    let book = text(&book.stdout);
    assert!(book.contains("1-junction J1L: dPv = SP - Pa"), "{book}");
    assert!(book.contains("10 power variables, 10 equations"), "{book}");

    let state = hydrobond(&[
        "equations",
        "--form",
        "state",
        "examples/valve_cylinder_load.hbm",
    ]);
    let state = text(&state.stdout);
    assert!(
        state.contains("dPa/dt = (K*Xv*ssqrt(Ps - Pa) - A*Xm_dot)/Ca"),
        "{state}"
    );

    let latex = hydrobond(&[
        "equations",
        "--form",
        "latex",
        "examples/valve_cylinder_load.hbm",
    ]);
    let latex = text(&latex.stdout);
    assert_eq!(latex.matches("\\begin{align*}").count(), 3, "{latex}");
}

#[test]
fn equations_json_reads_back_through_the_expression_parser() {
    let out = hydrobond(&["equations", "--json", "examples/cylinder_load.hbm"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    let states = doc["states"].as_array().expect("states");
    assert_eq!(states.len(), 2);
    let mut pool = hydrobond::expr::ExprPool::new();
    for s in states {
        let derivative = s["derivative"].as_str().expect("derivative text");
        pool.parse(derivative).expect("parses back");
    }
}

#[test]
fn equations_of_a_conflicted_model_exit_one() {
    let out = hydrobond(&["equations", "examples/diagnostics/source_conflict.hbm"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("conflicts"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn simulate_writes_csv_and_plot() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_simulate");
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, svg) = (dir.join("v.csv"), dir.join("v.svg"));
    let out = hydrobond(&[
        "simulate",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "100 ms",
        "--param",
        "B=1035 MPa",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--plot-vars",
        "Pa,Xm_dot",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let table = std::fs::read_to_string(&csv).unwrap();
    assert!(table.starts_with("t [s],SP [Pa],"), "{}", &table[..80]);
    assert_eq!(table.lines().count(), 502);
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.contains("Pa [Pa]") && plot.contains("Xm_dot [m·s^-1]"));
}

#[test]
fn simulate_rejects_bad_options_with_exit_two() {
    let wrong_unit = hydrobond(&[
        "simulate",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "0.1",
        "--param",
        "B=3 mm",
    ]);
    assert_eq!(wrong_unit.status.code(), Some(2));
    assert!(
        text(&wrong_unit.stderr).contains("`B` is Pa"),
        "{}",
        text(&wrong_unit.stderr)
    );
    let not_a_time = hydrobond(&[
        "simulate",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "3 m",
    ]);
    assert_eq!(not_a_time.status.code(), Some(2));
    let unknown = hydrobond(&[
        "simulate",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "0.1",
        "--param",
        "Q=1",
    ]);
    assert_eq!(unknown.status.code(), Some(2));
    assert!(text(&unknown.stderr).contains("no parameter `Q`"));
}
