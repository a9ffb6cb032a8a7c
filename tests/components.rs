//! End-to-end: components and instances (issue 11, item 1). `examples/two_relief_valves.hbm`
//! uses one relief-valve component twice; it must simulate exactly as the same circuit written
//! flat, and its dotted names must reach the CSV header, `--param`, `--init` and sweeps.
//! Then the errors, through the CLI, in model terms.

use hydrobond::{SimulationConfig, simulate};
use std::path::{Path, PathBuf};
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

/// A fresh temporary directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "hydrobond-components-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    dir
}

/// Write `text` as `name` in `dir` and return its path.
fn model_file(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("the model file is written");
    path.to_string_lossy().into_owned()
}

const EXAMPLE: &str = "examples/two_relief_valves.hbm";

/// The circuit of the example written element by element, without components.
const FLAT: &str = "\
param Qp = 1e-4 m^3/s
param Cp = 2.5e-12 m^3/Pa
param P2 = 22 MPa
param Pset1 = 20 MPa
param R1 = 1e11 Pa*s/m^3
param R2 = 5e10 Pa*s/m^3
Sf PUMP                          flow = Qp
C  Cp                            C = Cp
R  Rr1  prefers conductance      Qr1 = if(P > Pset1, (P - Pset1)/R1, 0)
R  Rr2  prefers conductance      Qr2 = if(P > P2, (P - P2)/R2, 0)
bond PUMP -> 0:J0 [b1: P / Qp_out]
bond J0 -> Cp [b2: P / Qc]
bond J0 -> Rr1 [Qr1_b: P / Qr1]
bond J0 -> Rr2 [Qr2_b: P / Qr2]
";

fn run(derived: &hydrobond::Derived) -> hydrobond::Simulation {
    simulate(
        derived,
        &SimulationConfig {
            t_end: 3.0,
            points: 301,
            ..SimulationConfig::default()
        },
    )
    .expect("simulates")
}

#[test]
fn two_instances_simulate_as_the_flat_model() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(EXAMPLE);
    let components = hydrobond::derive_file(&path).expect("the example derives");
    let flat = hydrobond::derive_source("flat.hbm", FLAT).expect("the flat model derives");
    assert_eq!(components.state.states.len(), 1);
    let (a, b) = (run(&components), run(&flat));
    let (pa, pb) = (a.column("P").unwrap(), b.column("P").unwrap());
    for (k, (x, y)) in pa.iter().zip(&pb).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * y.abs().max(1.0),
            "t[{k}]: {x} vs {y}"
        );
    }
    let (q1, q1_flat) = (a.column("RV1.Qr").unwrap(), b.column("Qr1").unwrap());
    let (q2, q2_flat) = (a.column("RV2.Qr").unwrap(), b.column("Qr2").unwrap());
    assert!((q1[300] - q1_flat[300]).abs() <= 1e-9 * q1_flat[300].abs());
    assert!((q2[300] - q2_flat[300]).abs() <= 1e-9 * q2_flat[300].abs());
    // Both runs cross both cracking pressures at the same located times.
    let times = |s: &hydrobond::Simulation| -> Vec<f64> {
        s.trajectory.events.iter().map(|e| e.time).collect()
    };
    let (ta, tb) = (times(&a), times(&b));
    assert_eq!(ta.len(), 2, "{ta:?}");
    for (x, y) in ta.iter().zip(&tb) {
        assert!((x - y).abs() < 1e-9, "{ta:?} vs {tb:?}");
    }
    // By hand: RV1 cracks at Cp·Pset/Qp = 0.5 s; then P = 20 MPa + Qp·R1·(1 − e^(−(t−0.5)/(Cp·R1)))
    // reaches RV2's 22 MPa at t = 0.5 − Cp·R1·ln(1 − 2 MPa/(Qp·R1)) = 0.5 + 0.25·ln(1.25) s.
    assert!((ta[0] - 0.5).abs() < 1e-9, "{ta:?}");
    // The first crossing is exact (P is linear in t before it); the second rides on the
    // integrated exponential, so it is as accurate as the solver's tolerances (measured 1e-9 s).
    let second = 0.5 + 0.25 * (1.25f64).ln();
    assert!((ta[1] - second).abs() < 1e-7, "{ta:?}");
    // Settled, the two valves pass the pump flow: (P − 20 MPa)/R1 + (P − 22 MPa)/R2 = Qp, so
    // 3P = 10 MPa + 20 MPa + 44 MPa.
    let settled = 74e6 / 3.0;
    assert!((pa[300] - settled).abs() < 1e-4 * settled, "{}", pa[300]);
    assert!(
        (q1[300] + q2[300] - 1e-4).abs() < 1e-8,
        "{} {}",
        q1[300],
        q2[300]
    );
}

#[test]
fn dotted_names_reach_the_csv_header_param_and_init() {
    let dir = scratch("csv");
    let out = dir.join("run.csv").to_string_lossy().into_owned();
    let run = |extra: &[&str]| -> Vec<Vec<String>> {
        let mut args = vec![
            "simulate", EXAMPLE, "--t-end", "3", "--points", "4", "--out", &out,
        ];
        args.extend_from_slice(extra);
        let o = hydrobond(&args);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let csv = std::fs::read_to_string(&out).expect("the CSV is written");
        csv.lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let rows = run(&[]);
    let header = rows[0].join(",");
    for column in ["t [s]", "P [Pa]", "RV1.Qr [m^3·s^-1]", "RV2.Qr [m^3·s^-1]"] {
        assert!(header.contains(column), "{header}");
    }
    let p = rows[0].iter().position(|c| c == "P [Pa]").unwrap();
    let last = |rows: &[Vec<String>]| rows[4][p].parse::<f64>().unwrap();
    assert!((last(&rows) - 74e6 / 3.0).abs() < 1e-3 * 74e6 / 3.0);
    // RV1 set to 25 MPa: (P − 25 MPa) + 2·(P − 22 MPa) = 10 MPa, so P = 79/3 MPa.
    let rows = run(&["--param", "RV1.Pset=25 MPa"]);
    assert!(
        (last(&rows) - 79e6 / 3.0).abs() < 1e-3 * 79e6 / 3.0,
        "{}",
        last(&rows)
    );
    let rows = run(&["--init", "P=7 MPa"]);
    assert!((rows[1][p].parse::<f64>().unwrap() - 7e6).abs() < 1.0);
    // An unknown dotted parameter is named.
    let o = hydrobond(&[
        "simulate",
        EXAMPLE,
        "--t-end",
        "1",
        "--param",
        "RV3.Pset=1 MPa",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("RV3.Pset"), "{}", text(&o.stderr));
}

/// A state inside an instance takes `--init` by its dotted name.
#[test]
fn a_state_inside_an_instance_takes_init_by_its_dotted_name() {
    let dir = scratch("init");
    let model = model_file(
        &dir,
        "line.hbm",
        "\
component Line                   # a line volume
  port a: hydraulic at J
  param C0 = 2.5e-12 m^3/Pa
  C Cl  C = C0
  bond 0:J -> Cl [Pl / Ql]
end
param Qp = 1e-4 m^3/s
Sf S  flow = Qp
use Line AS L
bond S -> L.a
",
    );
    let out = dir.join("run.csv").to_string_lossy().into_owned();
    let o = hydrobond(&[
        "simulate",
        &model,
        "--t-end",
        "0.1",
        "--points",
        "2",
        "--init",
        "L.Pl=5 MPa",
        "--out",
        &out,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let csv = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let column = rows[0].iter().position(|c| *c == "L.Pl [Pa]").unwrap();
    // dP/dt = Qp/C0 = 4e7 Pa/s from 5 MPa: 9 MPa at 0.1 s.
    let end: f64 = rows[2][column].parse().unwrap();
    assert!((end - 9e6).abs() < 1.0, "{end}");
}

#[test]
fn a_sweep_varies_an_instance_parameter() {
    let dir = scratch("sweep");
    let out = dir.join("summary.csv").to_string_lossy().into_owned();
    let o = hydrobond(&[
        "sweep",
        EXAMPLE,
        "--t-end",
        "3",
        "--vary",
        "RV1.Pset=20 MPa,25 MPa",
        "--output",
        "P",
        "--out",
        &out,
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines().skip(1);
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(header.contains(&"RV1.Pset [Pa]"), "{header:?}");
    let final_p = header
        .iter()
        .position(|c| c.starts_with("P.final"))
        .unwrap();
    let finals: Vec<f64> = lines
        .map(|l| l.split(',').nth(final_p).unwrap().parse().unwrap())
        .collect();
    assert_eq!(finals.len(), 2);
    assert!(
        (finals[0] - 74e6 / 3.0).abs() < 1e-3 * 74e6 / 3.0,
        "{finals:?}"
    );
    assert!(
        (finals[1] - 79e6 / 3.0).abs() < 1e-3 * 79e6 / 3.0,
        "{finals:?}"
    );
}

#[test]
fn equations_and_check_use_dotted_names() {
    let o = hydrobond(&["equations", EXAMPLE]);
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        stdout.contains("RV2.Qr = if(P > RV2.Pset, (P - RV2.Pset)/RV2.R, 0)"),
        "{stdout}"
    );
    assert!(stdout.contains("RV2.Pset = P2"), "{stdout}");
    let o = hydrobond(&["check", EXAMPLE]);
    let stdout = text(&o.stdout);
    assert!(stdout.contains("RV1.b1  J0 → RV1.Rr"), "{stdout}");
}

/// A motor whose shaft port needs its speed returned (seed-components.md §4.3).
const MOTOR: &str = "\
component Motor                  # torque falls linearly with speed; needs the speed returned
  port shaft: rotational at Rm [Tm / wm] requires flow
  param ws = 157 rad/s
  param Ks = 2 N*m*s/rad
  R Rm   Tm = Ks*(ws - wm)
end
use Motor AS M
";

#[test]
fn a_port_causality_requirement_is_checked_after_scap() {
    let dir = scratch("motor");
    let loaded = format!("{MOTOR}I Load  I = 0.1\nbond M.shaft -> 1:JL -> Load\n");
    let ok = model_file(&dir, "loaded.hbm", &loaded);
    let o = hydrobond(&["check", &ok]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // A torsion spring returns a torque, not a speed: the motor would have to set the speed.
    let sprung = format!("{MOTOR}C Ck  C = 1e-3\nbond M.shaft -> 0:JL -> Ck\n");
    let bad = model_file(&dir, "sprung.hbm", &sprung);
    let o = hydrobond(&["check", &bad]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("port `M.shaft` of component `Motor` requires its flow from `JL`, but causality has `M.Rm` set the flow of bond `b1`"),
        "{stderr}"
    );
    // Both places: the bond (line 9) and the port's declaration (line 2).
    assert!(stderr.contains("sprung.hbm:9:6: error"), "{stderr}");
    assert!(
        stderr.contains("sprung.hbm:2:8: note: `shaft` is declared `requires flow` here"),
        "{stderr}"
    );
}

#[test]
fn two_volumes_on_one_junction_are_reported_with_a_lumping_suggestion() {
    let dir = scratch("lump");
    let model = model_file(
        &dir,
        "volumes.hbm",
        "\
component Volume
  port p: hydraulic at J
  param V = 1 L
  param B = 1380 MPa
  C Cv  C = V/B
  bond 0:J -> Cv
end
Sf S  flow = 1e-4
use Volume AS A
use Volume AS B (V = 2 L)
bond S -> 0:J0
bond J0 -> A.p
bond J0 -> B.p
",
    );
    let o = hydrobond(&["check", &model]);
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("lump `A.Cv` and `B.Cv` on 0-junction `J0` into one C whose capacitance is the sum of theirs: they share its effort, so `B.Cv` is in derivative causality"),
        "{stdout}"
    );
}

#[test]
fn errors_name_the_use_site_and_the_line_inside() {
    let dir = scratch("errors");
    let source = std::fs::read_to_string(EXAMPLE).unwrap();
    let cases = [
        (
            "unknown component",
            source.replace("use ReliefValve AS RV1 ", "use ReliefValv AS RV1 "),
            "unknown component `ReliefValv`; did you mean `ReliefValve`?",
        ),
        (
            "unconnected port",
            source.replace("bond J0 -> RV2.inlet\n", ""),
            "port `inlet` (hydraulic) of `RV2` is not connected",
        ),
        (
            "connected twice",
            source.replace(
                "bond J0 -> RV2.inlet\n",
                "bond J0 -> RV2.inlet\nbond Cp -> RV2.inlet\n",
            ),
            "port `RV2.inlet` is connected twice",
        ),
        (
            "unknown parameter",
            source.replace("(Pset = P2,", "(Pst = P2,"),
            "component `ReliefValve` has no parameter `Pst`; did you mean `Pset`?",
        ),
        (
            "wrong dimension",
            source.replace("R = 5e10 Pa*s/m^3)", "R = 5e10 Pa)"),
            "parameter `R` of component `ReliefValve` is in kg·m^-4·s^-1, but `5e10 Pa` is in Pa",
        ),
        (
            "inside the component, at both instances",
            source.replace("(Pr - Pset)/R,", "(Pr - Pset)/Rx,"),
            "note: in `RV2`, an instance of component `ReliefValve`, used here",
        ),
    ];
    for (what, text_of_model, message) in cases {
        let path = model_file(&dir, "bad.hbm", &text_of_model);
        let o = hydrobond(&["check", &path]);
        let stderr = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{what}: {stderr}");
        assert!(stderr.contains(message), "{what}: {stderr}");
        assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    }
}
