//! The sweep examples must not rot: `examples/sweep_bulk_modulus.rs` and
//! `examples/sweep_two_parameters.rs` are compiled into this test as modules and their `run`
//! functions checked against the physics they claim, and `examples/bulk_modulus_study.toml`
//! is checked to be the same study and run through `hydrobond sweep`.
//! `examples/optimize_valve_cylinder.rs` (with its study file) and `examples/servo_study.toml`
//! (through `hydrobond optimize`) are checked for the physics of their optima.

#[path = "../examples/sweep_bulk_modulus.rs"]
#[allow(dead_code, unreachable_pub)] // `main` and what only the example uses; `pub` for its rustdoc
mod sweep_bulk_modulus;

#[path = "../examples/sweep_two_parameters.rs"]
#[allow(dead_code, unreachable_pub)]
mod sweep_two_parameters;

#[path = "../examples/optimize_valve_cylinder.rs"]
#[allow(dead_code, unreachable_pub)]
mod optimize_valve_cylinder;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Fig. 8.4c: a softer oil (larger Cb = Vb/B) rises slower to the same discharge pressure, with
/// a time constant in proportion to Cb.
#[test]
fn bulk_modulus_example_rises_slower_with_softer_oil_to_the_same_pressure() {
    let outcome = sweep_bulk_modulus::run(Path::new(sweep_bulk_modulus::MODEL))
        .unwrap_or_else(|e| panic!("{e}"));
    let rows = &outcome.rows;
    let b: Vec<f64> = rows.iter().map(|r| r.b).collect();
    assert_eq!(b, [1380e6, 1035e6, 518e6]); // Pa, the axis's order
    let vb = 4.52e-3; // m³, the model's line + filter volume
    for row in rows {
        assert!((row.cb - vb / row.b).abs() < 1e-12 * row.cb, "{row:?}");
        assert_eq!(row.pv.len(), outcome.times.len());
    }
    assert_eq!(outcome.times.last().copied(), Some(5.0)); // s

    let rise: Vec<f64> = rows
        .iter()
        .map(|r| r.metrics.rise_time.expect("Pv rises"))
        .collect();
    let settling: Vec<f64> = rows
        .iter()
        .map(|r| r.metrics.settling_time.expect("Pv settles within 5 s"))
        .collect();
    assert!(rise[0] < rise[1] && rise[1] < rise[2], "{rise:?} s");
    assert!(
        settling[0] < settling[1] && settling[1] < settling[2],
        "{settling:?} s"
    );
    // The same final value: B does not enter the steady state (the 518 MPa run is within
    // 1 kPa of it at 5 s), near 14.7 MPa at θp = 0.15 rad (tests/pump_subsystem.rs checks it
    // against the hand calculation).
    let finals: Vec<f64> = rows.iter().map(|r| r.metrics.final_value).collect();
    for f in &finals {
        assert!((f - finals[0]).abs() < 1e-4 * finals[0], "{finals:?} Pa");
    }
    assert!((14.6e6..14.8e6).contains(&finals[0]), "{finals:?} Pa");
    // A first-order lag: no overshoot, and the tail's time constant in proportion to Cb.
    for row in rows {
        assert!(
            row.metrics.overshoot_percent.expect("Pv moves") < 1e-3,
            "{row:?}"
        );
    }
    let tau: Vec<f64> = rows
        .iter()
        .map(|r| r.tau.expect("the tail is past the ramp"))
        .collect();
    assert!(tau[0] < tau[1] && tau[1] < tau[2], "{tau:?} s");
    let (tau_ratio, cb_ratio) = (tau[2] / tau[0], rows[2].cb / rows[0].cb);
    assert!(
        (tau_ratio / cb_ratio - 1.0).abs() < 0.05,
        "τ grows {tau_ratio}×, Cb {cb_ratio}×"
    );

    // What the example prints and draws.
    let table = sweep_bulk_modulus::table(&outcome);
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 2 + 3, "{table}");
    for unit in [
        "B [MPa]",
        "Cb [m³/Pa]",
        "final Pv [MPa]",
        "[s]",
        "overshoot [%]",
    ] {
        assert!(lines[1].contains(unit), "{unit}: {}", lines[1]);
    }
    assert!(lines[2].trim_start().starts_with("1380 "), "{}", lines[2]);
    let svg = sweep_bulk_modulus::overlay(&outcome).expect("draws");
    for label in ["B = 1380 MPa", "B = 1035 MPa", "B = 518 MPa", "Pv [MPa]"] {
        assert!(svg.contains(label), "{label}");
    }
}

/// The study file is the example's study: the same fingerprint (settings, axes and values).
#[test]
fn the_study_file_is_the_examples_study() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/bulk_modulus_study.toml");
    let from_file = hydrobond::design::StudySpec::read(&file).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        from_file.model,
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pump_subsystem.hbm")
    );
    let derived = hydrobond::derive_file(&from_file.model).unwrap_or_else(|e| panic!("{e}"));
    let from_file = from_file
        .resolve(&derived.state)
        .unwrap_or_else(|e| panic!("{e}"));
    let in_code = sweep_bulk_modulus::spec(Path::new(sweep_bulk_modulus::MODEL))
        .and_then(|spec| spec.resolve(&derived.state))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        from_file.canonical_form(),
        in_code.canonical_form(),
        "examples/bulk_modulus_study.toml and examples/sweep_bulk_modulus.rs differ"
    );
    assert_eq!(from_file.fingerprint(), in_code.fingerprint());
}

fn hydrobond(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hydrobond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the hydrobond binary runs")
}

/// A fresh temporary directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("hydrobond-examples-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    dir
}

/// `hydrobond sweep examples/bulk_modulus_study.toml --plot …`: three ok rows, B in the file's
/// order, and the overlay plot.
#[test]
fn the_study_file_runs_on_the_cli() {
    let dir = scratch("study");
    let (summary, svg) = (dir.join("summary.csv"), dir.join("b.svg"));
    let out = hydrobond(&[
        "sweep",
        "examples/bulk_modulus_study.toml",
        "--out",
        &summary.to_string_lossy(),
        "--plot",
        &svg.to_string_lossy(),
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("sweep: 3 of 3 points run (0..3 of 3), 0 failed"),
        "{stderr}"
    );
    let summary = std::fs::read_to_string(&summary).expect("the summary is written");
    let lines: Vec<&str> = summary.lines().collect();
    assert!(lines[1].starts_with("point,B [Pa],status,Pv.final_value [Pa],"));
    let rows = &lines[2..];
    assert_eq!(rows.len(), 3, "{summary}");
    for (row, (k, b)) in rows.iter().zip([(0, 1380e6), (1, 1035e6), (2, 518e6)]) {
        assert!(row.starts_with(&format!("{k},{b},ok,")), "{row}");
    }
    let svg = std::fs::read_to_string(&svg).expect("the plot is written");
    assert!(svg.contains("Pv [Pa]") && svg.contains("B = 5.180e8 Pa"));
}

/// The two-parameter grid: the steady velocities obey the valve and the load at rest, and the
/// point named fastest is the one whose velocity settles first.
#[test]
fn two_parameter_example_finds_the_fastest_point_of_the_grid() {
    let model = Path::new(sweep_two_parameters::MODEL);
    let grid = sweep_two_parameters::run(model).unwrap_or_else(|e| panic!("{e}"));
    let (ks, kfs) = &grid.axes;
    assert_eq!((ks.len(), kfs.len(), grid.rows.len()), (4, 5, 20));
    assert_eq!((ks[0], ks[3]), (5e-6, 2e-5)); // m²/(s·Pa^½)
    assert_eq!((kfs[0], kfs[4]), (1e3, 3e3)); // N·s/m
    let derived = hydrobond::derive_file(model).unwrap_or_else(|e| panic!("{e}"));
    let param = |name: &str| {
        derived
            .state
            .parameters
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.value)
            .unwrap_or_else(|| panic!("no parameter {name}"))
    };
    let (ps, area, xv) = (param("Ps"), param("A"), 2e-3); // Pa, m², m (the ramp's end)
    for (i, row) in grid.rows.iter().enumerate() {
        // Grid order: K slowest, Kf fastest.
        assert_eq!((row.index, row.k, row.kf), (i, ks[i / 5], kfs[i % 5]));
        let (v, pa) = (row.velocity.final_value, row.pressure.final_value);
        // At rest the valve passes the piston's flow, A·v = K·Xv·√(Ps − Pa), and the chamber
        // pressure carries the friction, Pa·A = Kf·v.
        let valve = row.k * xv * (ps - pa).sqrt() / area;
        assert!(
            (v - valve).abs() < 1e-3 * valve,
            "{row:?}: {v} vs {valve} m/s"
        );
        let friction = row.kf * v / area;
        assert!((pa - friction).abs() < 1e-2 * friction, "{row:?}");
        assert!(
            row.pressure.max > pa,
            "the peak pressure is past the steady one"
        );
        assert!(row.velocity.settling_time.is_some(), "{row:?}");
    }
    let best = sweep_two_parameters::fastest(&grid).expect("some point settles");
    let t_best = best.velocity.settling_time.expect("settles");
    assert!(
        grid.rows
            .iter()
            .all(|r| r.velocity.settling_time.expect("settles") >= t_best)
    );
    // A larger valve settles faster at every friction: the optimum has the largest K.
    assert_eq!(best.k, ks[3]);
    let table = sweep_two_parameters::table(&grid);
    assert_eq!(table.lines().count(), 2 + 20 + 2, "{table}");
    assert!(
        table.contains(&format!(
            "fastest 2 % settling of Xm_dot: point {}, ",
            best.index
        )),
        "{table}"
    );
    assert!(table.contains("on the edge of the grid"), "{table}");
}

/// The valve–cylinder optimisation: it converges, the optimum respects the peak-pressure
/// constraint (which is active there: the unconstrained search would push the pressure up),
/// the plateau velocity obeys the valve equation, and ItAE is far below the start's.
#[test]
fn valve_cylinder_optimum_follows_the_trapezoid_within_the_pressure_limit() {
    let o = optimize_valve_cylinder::run(Path::new(optimize_valve_cylinder::STUDY))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        o.termination,
        hydrobond::design::Termination::Converged,
        "{o:?}"
    );
    assert_eq!(o.limit, 0.5e6); // Pa
    assert!(o.start.peak_pa <= o.limit, "the start is feasible: {o:?}");
    assert!(o.best.peak_pa <= o.limit, "{o:?}");
    // Active: the optimum sits on the limit, within 1 % of it.
    assert!(o.best.peak_pa > 0.99 * o.limit, "{o:?}");
    assert!(o.infeasible > 0, "the search met the constraint: {o:?}");
    assert!(o.best.itae < o.start.itae / 5.0, "{o:?}");
    // The plateau 0.1 m/s: A·v = K·Xv·√(Ps − Pa), Pa = Kf·v/A (≈ 0.1 MPa) small against Ps,
    // so K ≈ A·v/(Xv·√Ps) = 1.14e-3·0.1/(2e-3·√14e6) = 1.52e-5 m²/(s·Pa^½), within 3 %.
    let k_plateau = 1.14e-3 * 0.1 / (2e-3 * (14e6f64 - 1.1e3 * 0.1 / 1.14e-3).sqrt());
    assert!(
        (o.best.k - k_plateau).abs() < 0.03 * k_plateau,
        "{o:?}, {k_plateau}"
    );
    assert!(o.plot.contains("desired") && o.plot.contains("corner"));
}

/// `hydrobond optimize examples/servo_study.toml`: the Ch. 9 surrogate converges to the ItAE
/// optimum tests/optimize_servo.rs finds (K1 ≈ 0.024 on the K2 lower bound, ItAE ≈ 3.5E-3
/// mm·s² = 3.5E-6 m·s²), from the midpoints, in tens of reflections.
#[test]
fn the_servo_study_runs_on_the_cli() {
    let dir = scratch("servo");
    let (history, best, plot) = (dir.join("h.csv"), dir.join("best.toml"), dir.join("p.svg"));
    let out = hydrobond(&[
        "optimize",
        "examples/servo_study.toml",
        "--history",
        &history.to_string_lossy(),
        "--best",
        &best.to_string_lossy(),
        "--plot",
        &plot.to_string_lossy(),
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("optimize: converged after"), "{stderr}");
    let best = std::fs::read_to_string(&best).expect("the best point is written");
    let value = |name: &str| -> f64 {
        let line = best
            .lines()
            .find(|l| l.starts_with(&format!("{name} = ")))
            .unwrap_or_else(|| panic!("{name} in {best}"));
        let text = line.split('"').nth(1).expect("a quoted quantity");
        hydrobond::expr::units::parse_quantity(text)
            .expect("a quantity")
            .si()
            .0
    };
    let (k1, k2) = (value("K1"), value("K2"));
    assert!((0.022..0.027).contains(&k1), "K1 = {k1}");
    assert!(
        (k2 - 0.3e-3).abs() < 1e-3 * 0.3e-3,
        "K2 = {k2} m³ on its lower bound"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let itae: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("best ItAE = "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!((3.3e-6..3.8e-6).contains(&itae), "{itae} m·s²");
    let reflections: usize = stdout
        .split(" reflections")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!((10..100).contains(&reflections), "{reflections}");
    let svg = std::fs::read_to_string(&plot).expect("the plot is written");
    assert!(
        svg.contains("xo [m]") && svg.contains("corner: K1 = 5.0000e-2"),
        "plot"
    );
}
