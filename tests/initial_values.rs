//! End-to-end: initial values of states, from an `init` line of the model text through the
//! state model and the compiled initial state to the start of a simulation, and the errors
//! only the equations can tell, reported at the `init` line.

use hydrobond::{SimulationConfig, simulate};

/// `examples/valve_cylinder_load.hbm` (abridged comments) with `init` lines added after its
/// last line (24); `inits` are the lines from 25 on.
fn valve_cylinder(inits: &str) -> String {
    format!(
        "\
title Valve-controlled cylinder with inertia load (Fig. 5.12d)

param Ps = 14 MPa                # supply pressure (the source SP)
param K  = 10.5e-6 m^2/s/Pa^0.5  # orifice coefficient
param V0 = 2.5e-4 m^3            # oil volume under compression
param B  = 1380 MPa              # bulk modulus
param Ca = V0/B                  # capacitance of the oil volume
param A  = 1.14e-3 m^2           # piston area
param Kf = 1.57 kN*s/m           # viscous friction
param Im = 141 kg                # load mass
input Xv = ramp(at: 10 ms, over: 50 ms, from: 0 mm, to: 2 mm)   # spool displacement

Se SP                             effort = Ps
C  Ca                             C = Ca
TF TF                             modulus = A
R  Rf                             Ff = Kf*Xm_dot
R  Rv  prefers conductance        Qs = K*Xv*ssqrt(dPv)
I  Im                             I = Im

bond SP  -> 1:J1L [b1: SP / Qs] -> 0:J0 [b3: Pa / Qs] -> TF [b5: Pa / Qa]
bond TF  -> 1:J1R [b6: Fa / Xm_dot] -> Im [b8: Fm / Xm_dot]
bond J1L -> Rv    [b2: dPv / Qs]
bond J0  -> Ca    [b4: Pa / Qc]
bond J1R -> Rf    [b7: Ff / Xm_dot]
{inits}"
    )
}

fn derive(text: &str) -> Result<hydrobond::Derived, String> {
    hydrobond::derive_source("m.hbm", text).map_err(|e| e.to_string())
}

#[test]
fn init_pa_half_the_supply_pressure_reaches_the_state_model_and_the_simulation() {
    let derived = derive(&valve_cylinder("init Pa = Ps/2   # half the supply\n"))
        .unwrap_or_else(|e| panic!("{e}"));
    let state = &derived.state;
    let pa = state.state_index("Pa").expect("Pa is a state");
    let xm_dot = state.state_index("Xm_dot").expect("Xm_dot is a state");
    let initial = |k: usize| state.pool.display(state.states[k].initial).to_string();
    assert_eq!(initial(pa), "Ps/2");
    assert_eq!(initial(xm_dot), "0");
    assert_eq!(
        state.states[pa].dimension,
        Some(hydrobond::expr::units::Dimension::PRESSURE)
    );
    assert_eq!(state.document().states[pa].initial, "Ps/2");

    // The simulation starts there, and the start follows a swept supply pressure.
    for (ps, expected) in [(None, 7e6), (Some(10e6), 5e6)] {
        let config = SimulationConfig {
            t_end: 0.005,
            points: 3,
            parameters: ps.map(|ps| ("Ps".to_string(), ps)).into_iter().collect(),
            ..SimulationConfig::default()
        };
        let sim = simulate(&derived, &config).unwrap_or_else(|e| panic!("{e}"));
        let column = sim
            .columns
            .iter()
            .position(|c| c.name == "Pa")
            .expect("a Pa column");
        assert_eq!(sim.times[0], 0.0);
        assert_eq!(
            sim.row(0).expect("a first row")[column],
            expected,
            "Ps = {ps:?}"
        );
        // The spool is shut until 10 ms: Pa has only begun to fall as the piston starts.
        assert!(
            sim.row(2).expect("a third row")[column] < expected,
            "{:?}",
            sim.row(2)
        );
    }
}

#[test]
fn an_init_of_a_variable_that_is_not_a_state_is_reported_at_its_line() {
    let err = derive(&valve_cylinder("init Xm_dot = 0.1 m/s\ninit Qs = 0\n")).unwrap_err();
    assert_eq!(
        err,
        "\
m.hbm:26:6: error: `Qs` is a flow set by Rv, not a state; the states are Xm_dot, Pa
   |
26 | init Qs = 0
   |      ^^
   = help: give initial values to states only; the other variables follow from them"
    );
}

#[test]
fn an_init_of_the_wrong_dimension_is_reported_at_its_value() {
    let err = derive(&valve_cylinder("init Pa = 7 mm\n")).unwrap_err();
    assert!(
        err.starts_with(
            "m.hbm:25:11: error: the initial value of `Pa` is in m, but `Pa` is in Pa\n"
        ),
        "{err}"
    );
    assert!(err.contains("   |           ^^^^\n"), "{err}");
    let err = derive(&valve_cylinder("init Xm_dot = A/Im\n")).unwrap_err();
    assert!(
        err.starts_with(
            "m.hbm:25:15: error: the initial value of `Xm_dot` is in kg^-1·m^2, but `Xm_dot` is in m·s^-1"
        ),
        "{err}"
    );
}

/// The model builder's own `init` errors come first, with the rest of the model's.
#[test]
fn init_errors_of_the_model_text_come_from_the_builder() {
    let err = derive(&valve_cylinder("init Pb = 1 MPa\ninit Pa = t*Ps\n")).unwrap_err();
    assert!(
        err.starts_with("m.hbm:25:6: error: unknown variable `Pb` in `init`"),
        "{err}"
    );
    assert!(
        err.contains("m.hbm:26:11: error: the initial value of `Pa` cannot read the time `t`"),
        "{err}"
    );
}

/// The JSON twin carries the `init` through to the same state model; its errors have no line.
#[test]
fn a_json_model_has_the_same_initial_values() {
    let text = valve_cylinder("init Pa = Ps/2\n");
    let json = hydrobond::model::parse("m.hbm", &text)
        .unwrap_or_else(|e| panic!("{e}"))
        .to_json();
    assert!(json.contains("\"value\": \"Ps/2\""), "{json}");
    let derived = hydrobond::derive_source("m.json", &json).unwrap_or_else(|e| panic!("{e}"));
    let pa = derived.state.state_index("Pa").expect("Pa is a state");
    let initial = derived.state.states[pa].initial;
    assert_eq!(derived.state.pool.display(initial).to_string(), "Ps/2");
    let bad = json.replace(
        "\"name\": \"Pa\",\n      \"value\"",
        "\"name\": \"Qs\",\n      \"value\"",
    );
    assert_ne!(bad, json);
    let err = hydrobond::derive_source("m.json", &bad)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("m.json: error: `Qs` is a flow set by Rv, not a state"),
        "{err}"
    );
}

/// The CLI reports an `init` error of the equations stage as a modelling error (exit 1), at
/// its line.
#[test]
fn the_cli_reports_an_init_error_at_its_line_and_exits_one() {
    let dir = std::env::temp_dir().join(format!("hydrobond-init-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let path = dir.join("m.hbm");
    std::fs::write(&path, valve_cylinder("init Qs = 0\n")).expect("the model is written");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hydrobond"))
        .arg("equations")
        .arg(&path)
        .output()
        .expect("the hydrobond binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    std::fs::remove_dir_all(&dir).expect("the temporary directory is removed");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("m.hbm:25:6: error: `Qs` is a flow set by Rv, not a state"),
        "{stderr}"
    );
}

/// Runs `hydrobond simulate` on `text` (written to a temporary model file) with `args`; gives
/// the exit code, stdout and stderr.
fn simulate_cli(name: &str, text: &str, args: &[&str]) -> (Option<i32>, String, String) {
    let dir = std::env::temp_dir().join(format!("hydrobond-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let path = dir.join("m.hbm");
    std::fs::write(&path, text).expect("the model is written");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hydrobond"))
        .arg("simulate")
        .arg(&path)
        .args(args)
        .output()
        .expect("the hydrobond binary runs");
    std::fs::remove_dir_all(&dir).expect("the temporary directory is removed");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The value of column `name` in the first data row of a CSV.
fn first_row(csv: &str, name: &str) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let row: Vec<&str> = lines.next().expect("a first row").split(',').collect();
    let i = header
        .iter()
        .position(|h| h.split(' ').next() == Some(name))
        .expect("the column");
    row[i].parse().expect("a number")
}

/// `--init "Pa=7 MPa"` on the shipped example starts the chamber at 7 MPa, and gives exactly
/// the run an `init Pa = 7 MPa` line of the model gives; an `init` that is an expression of
/// parameters follows a `--param` override.
#[test]
fn simulate_init_on_the_command_line_and_in_the_model_agree() {
    let example = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/valve_cylinder_load.hbm"
    ))
    .expect("the example");
    let run = ["--t-end", "0.05", "--points", "11"];
    let (code, cli, err) = simulate_cli(
        "cli-init",
        &example,
        &[&run[..], &["--init", "Pa=7 MPa"]].concat(),
    );
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(first_row(&cli, "Pa"), 7e6);
    let in_model = format!("{example}\ninit Pa = 7 MPa\n");
    let (code, file, err) = simulate_cli("file-init", &in_model, &run);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(cli, file, "the CSVs are identical");
    // The command line overrides the model's init.
    let (_, over, _) = simulate_cli(
        "over-init",
        &in_model,
        &[&run[..], &["--init", "Pa=3 MPa"]].concat(),
    );
    assert_eq!(first_row(&over, "Pa"), 3e6);

    let half = valve_cylinder("init Pa = Ps/2\n");
    let (code, csv, err) = simulate_cli("expr-init", &half, &run);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(first_row(&csv, "Pa"), 7e6);
    let (code, csv, err) = simulate_cli(
        "expr-param",
        &half,
        &[&run[..], &["--param", "Ps=10 MPa"]].concat(),
    );
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(first_row(&csv, "Pa"), 5e6);
}

/// `--init` errors are usage errors (exit 2) that say what is wrong.
#[test]
fn simulate_init_errors_name_the_state() {
    let text = valve_cylinder("");
    let run = ["--t-end", "0.05", "--points", "3"];
    for (init, expected) in [
        ("Qs=1e-4", "`Qs` is not a state of the model: it is a flow"),
        ("pa=1", "did you mean `Pa`"),
        ("Pa=7 m/s", "--init Pa=7 m/s: `Pa` is"),
        ("Pa", "write NAME=VALUE, e.g. Pa=7 MPa"),
    ] {
        let (code, _, err) =
            simulate_cli("init-error", &text, &[&run[..], &["--init", init]].concat());
        assert_eq!(code, Some(2), "{init}: {err}");
        assert!(err.contains(expected), "{init}: {err}");
        assert!(err.starts_with("hydrobond: "), "{err}");
    }
}
