//! `hydrobond optimize STUDY.toml` and `simulate --params FILE` end to end, on an RC lag
//! (dPc/dt = (P0 − Pc)/(R·Cv), τ = R·Cv) written into a scratch directory: a study runs, the
//! history has a row per evaluation with units in its header, the best point round-trips
//! through `simulate --params` and reproduces its criterion, every bad input is an exit code
//! of 2 with a message naming the item, outputs are not overwritten without `--force`, and a
//! trial whose simulation fails is in the history with the reason.

use hydrobond::design::{Criterion, DesiredResponse, OptimizationSpec, criterion_value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The lag; `Rl`'s law reads `sqrt(R/R0 - 0.75)` (times 1e-30: no effect where it is defined) so
/// that a trial with R < 0.75 Pa·s/m³ makes the right-hand side NaN and its simulation fail.
const MODEL: &str = "param R = 2 Pa*s/m^3\nparam Cv = 0.5 m^3/Pa\nparam P0 = 1 Pa\n\
    param R0 = 1 Pa*s/m^3\n\
    Se Ps effort = P0\nR Rl Pr = R*Q*(1 + 1e-30*sqrt(R/R0 - 0.75))\nC Cl C = Cv\n\
    bond Ps -> 1:J [b1: P / Q] -> Rl [b2: Pr / Q]\nbond J -> Cl [b3: Pc / Q]\n";

/// ItAE of Pc against X1 = 1 − e^(−t/0.5 s): the optimum is τ = R·Cv = 0.5 s.
const STUDY: &str = r#"model = "lag.hbm"
t_end = "4 s"
points = 401
constraints = ["final(Pc) >= 0.5 Pa"]

[[parameter]]
name = "R"
min = "0.5 Pa*s/m^3"
max = "4 Pa*s/m^3"
start = "2 Pa*s/m^3"

[[parameter]]
name = "Cv"
min = "0.1 m^3/Pa"
max = "1 m^3/Pa"
start = "0.5 m^3/Pa"

[objective]
output = "Pc"
criterion = "ItAE"
ts = "3 s"
desired = { expression = "1 - exp(-t/0.5)", unit = "Pa" }

[optimize]
method = "complex"
sigma = 4
beta = 1e-10
seed = 5
"#;

fn hydrobond(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hydrobond"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the hydrobond binary runs")
}

/// A fresh scratch directory with the model and `study` as `opt.toml`.
fn scratch(name: &str, study: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hydrobond-optcli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    std::fs::write(dir.join("lag.hbm"), MODEL).expect("writes the model");
    std::fs::write(dir.join("opt.toml"), study).expect("writes the study");
    dir
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn a_study_runs_and_its_best_point_round_trips_through_simulate() {
    let dir = scratch("run", STUDY);
    let out = hydrobond(&dir, &["optimize", "opt.toml", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    for file in ["opt-history.csv", "opt-best.toml", "opt.svg"] {
        assert!(stdout.contains(&format!("wrote {file}")), "{stdout}");
    }
    // One row per evaluation, the count the summary gives.
    let evaluations: usize = stdout
        .split(" evaluations")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{stdout}"));
    let history = std::fs::read_to_string(dir.join("opt-history.csv")).expect("history");
    let mut lines = history.lines();
    let header = lines.next().expect("a header");
    assert_eq!(
        header,
        "evaluation,stage,slot,alpha,moves,relocated,R [Pa·s·m^-3],Cv [m^3·Pa^-1],\
         ItAE(Pc) [Pa·s^2],final(Pc) >= 0.5 Pa [Pa],feasible,accepted,why"
            .replace("Pa·s·m^-3", &unit("1 Pa*s/m^3"))
            .replace("m^3·Pa^-1", &unit("1 m^3/Pa"))
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), evaluations);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0], i.to_string());
    }
    // τ = R·Cv = 0.5 s at the optimum (ItAE is zero there, up to the grid's quadrature).
    let best = std::fs::read_to_string(dir.join("opt-best.toml")).expect("best point");
    let value = |name: &str| -> f64 {
        let line = best
            .lines()
            .find(|l| l.starts_with(&format!("{name} = ")))
            .unwrap_or_else(|| panic!("{best}"));
        let text = line.split('"').nth(1).expect("quoted");
        hydrobond::expr::units::parse_quantity(text)
            .expect("a quantity")
            .si()
            .0
    };
    let tau = value("R") * value("Cv");
    assert!((tau - 0.5).abs() < 0.01, "τ = {tau} s");
    // The best criterion value is the least feasible value of the history.
    let best_itae = rows
        .iter()
        .filter_map(|r| r[8].parse::<f64>().ok())
        .fold(f64::INFINITY, f64::min);
    // simulate --params reproduces the optimum's run, so its criterion.
    let out = hydrobond(
        &dir,
        &[
            "simulate",
            "lag.hbm",
            "--t-end",
            "4 s",
            "--points",
            "401",
            "--params",
            "opt-best.toml",
            "--out",
            "sim.csv",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(dir.join("sim.csv")).expect("the run");
    let DesiredResponse::Samples { times, values } =
        DesiredResponse::from_csv_text(&csv, "Pc").expect("a Pc column")
    else {
        panic!("samples")
    };
    let study = OptimizationSpec::read(&dir.join("opt.toml")).expect("reads");
    let derived = hydrobond::derive_file(&dir.join("lag.hbm")).expect("derives");
    let study = study.resolve(&derived.state).expect("resolves");
    let itae = criterion_value(
        Criterion::Itae,
        &study.objective.desired,
        &times,
        &values,
        3.0,
    )
    .expect("a value");
    assert_eq!(itae, best_itae, "ItAE of the simulated best point");
}

/// The SI unit as the history writes it.
fn unit(text: &str) -> String {
    hydrobond::expr::units::parse_quantity(text)
        .expect("a unit")
        .si()
        .1
        .to_string()
}

#[test]
fn a_failing_trial_gets_the_worst_value_and_the_history_says_why() {
    // A complex of 8 points drawn over R ∈ [0.5, 4]: some fall below R = 0.75, where the
    // model's right-hand side is NaN.
    let study = STUDY.replace("sigma = 4", "sigma = 8");
    let dir = scratch("fail", &study);
    let out = hydrobond(&dir, &["optimize", "opt.toml", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let history = std::fs::read_to_string(dir.join("opt-history.csv")).expect("history");
    let failed: Vec<&str> = history
        .lines()
        .filter(|l| l.contains("simulation failed: "))
        .collect();
    assert!(!failed.is_empty(), "{history}");
    for row in failed {
        let cells: Vec<&str> = row.split(',').collect();
        let r: f64 = cells[6].parse().expect("R");
        assert!(r < 0.75, "{row}");
        assert_eq!(cells[8], "", "no criterion value: {row}");
    }
}

#[test]
fn outputs_are_not_overwritten_without_force() {
    let dir = scratch("force", STUDY);
    assert!(
        hydrobond(&dir, &["optimize", "opt.toml", "--quiet"])
            .status
            .success()
    );
    let before = std::fs::read_to_string(dir.join("opt-history.csv")).expect("history");
    std::fs::write(dir.join("opt-history.csv"), "mine").expect("writes");
    let out = hydrobond(&dir, &["optimize", "opt.toml", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("hydrobond: `opt-history.csv` exists; give --force to overwrite it"),
        "{}",
        stderr(&out)
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("opt-history.csv")).unwrap_or_default(),
        "mine"
    );
    let out = hydrobond(&dir, &["optimize", "opt.toml", "--quiet", "--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    // Seeded: the same history, byte for byte.
    assert_eq!(
        std::fs::read_to_string(dir.join("opt-history.csv")).unwrap_or_default(),
        before
    );
}

/// Each bad input: the replaced text, its replacement, the exit code and what stderr names
/// (parts separated by `|`).
#[test]
fn bad_inputs_exit_with_a_message_naming_the_item() {
    let cases: [(&str, &str, i32, &str); 9] = [
        (
            r#"min = "0.5 Pa*s/m^3""#,
            r#"min = "4 Pa*s/m^3""#,
            2,
            "opt.toml:8:7: parameter 1 (R): min = 4 Pa*s/m^3 is not below max = 4 Pa*s/m^3",
        ),
        (
            r#"start = "2 Pa*s/m^3""#,
            r#"start = "5 Pa*s/m^3""#,
            2,
            "opt.toml:10:9: parameter 1 (R): start = 5 Pa*s/m^3 lies outside the bounds",
        ),
        (
            "sigma = 4",
            "sigma = 2",
            2,
            "opt.toml:26:9: optimize.sigma: a complex of 2 points is too small for 2 parameters",
        ),
        (
            r#"desired = { expression = "1 - exp(-t/0.5)", unit = "Pa" }"#,
            r#"desired = { table = [[0, 0], [1, 0.8], [0.5, 1]] }"#,
            2,
            "objective.desired, table row 3: the time 0.5 is not after row 2's 1 s",
        ),
        (
            r#"desired = { expression = "1 - exp(-t/0.5)", unit = "Pa" }"#,
            r#"desired = { csv = "m.csv", column = "Pd" }"#,
            2,
            "objective.desired.csv",
        ),
        (
            r#"ts = "3 s""#,
            r#"ts = "5 s""#,
            2,
            "opt.toml:21:6: objective.ts: ts = 5 s is beyond t_end = 4 s",
        ),
        (
            r#"criterion = "ItAE""#,
            r#"criterion = "ITEA""#,
            2,
            "opt.toml:20:13: objective.criterion: unknown criterion `ITEA`|(one of: ISE, ItSE, IStSE, IAE, ItAE, IXSE, IMXSE)",
        ),
        (
            r#"output = "Pc""#,
            r#"output = "Pd""#,
            2,
            "opt.toml:19:10: objective.output: no variable `Pd`",
        ),
        (
            r#"name = "Cv""#,
            r#"name = "Cw""#,
            2,
            "parameter 2 (Cw): no parameter `Cw` in the model",
        ),
    ];
    for (i, (from, to, code, expected)) in cases.iter().enumerate() {
        assert!(STUDY.contains(from), "{from}");
        let dir = scratch(&format!("bad{i}"), &STUDY.replace(from, to));
        std::fs::write(dir.join("m.csv"), "t [s],Pc [Pa]\n0,0\n1,1\n").expect("writes");
        let out = hydrobond(&dir, &["optimize", "opt.toml", "--quiet"]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(*code), "{to}: {err}");
        for part in expected.split('|') {
            assert!(err.contains(part), "{to}:\n{err}\nwanted: {part}");
        }
        if *code != 0 {
            assert!(
                !dir.join("opt-history.csv").exists(),
                "{to}: nothing written"
            );
        }
    }
}

#[test]
fn an_infeasible_start_names_its_constraint() {
    // R·Cv = 4 Pa·s/m³ · 1 m³/Pa = 4 s at the start: Pc(4 s) = 1 − e⁻¹ ≈ 0.63 Pa; with the
    // limit at 0.7 Pa the start violates it.
    let study = STUDY
        .replace(r#"start = "2 Pa*s/m^3""#, r#"start = "4 Pa*s/m^3""#)
        .replace(r#"start = "0.5 m^3/Pa""#, r#"start = "1 m^3/Pa""#)
        .replace("final(Pc) >= 0.5 Pa", "final(Pc) >= 0.7 Pa");
    let dir = scratch("infeasible", &study);
    let out = hydrobond(&dir, &["optimize", "opt.toml", "--quiet"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("the start point violates the constraint `final(Pc) >= 0.7 Pa`"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_parameter_file_with_a_wrong_name_or_unit_is_refused() {
    let dir = scratch("params", STUDY);
    let run = |text: &str| {
        std::fs::write(dir.join("p.toml"), text).expect("writes");
        hydrobond(
            &dir,
            &[
                "simulate", "lag.hbm", "--t-end", "1 s", "--params", "p.toml", "--out", "s.csv",
            ],
        )
    };
    let out = run("R = \"3 Pa*s/m^3\"\n# a comment\nCw = \"1 m^3/Pa\"\n");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains(
            "--params: p.toml:3: `Cw`: no parameter of that name in the model; did you mean `Cv`?"
        ),
        "{}",
        stderr(&out)
    );
    let out = run("R = \"3 s\"\n");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("p.toml:1: `R`: `3 s` is in s, but the parameter is in"),
        "{}",
        stderr(&out)
    );
    // A good file sets the parameter: τ = 3·0.5 = 1.5 s, Pc(1 s) = 1 − e^(−1/1.5).
    let out = run("R = \"3 Pa*s/m^3\"\n");
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(dir.join("s.csv")).expect("the run");
    let DesiredResponse::Samples { values, .. } =
        DesiredResponse::from_csv_text(&csv, "Pc").expect("a Pc column")
    else {
        panic!("samples")
    };
    let last = values.last().copied().expect("Pc at 1 s");
    assert!(
        (last - (1.0 - (-1.0f64 / 1.5).exp())).abs() < 1e-6,
        "{last}"
    );
}
