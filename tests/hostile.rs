//! Issue 13: the `hydrobond` binary on careless and hostile input. Each test is one failure the
//! issue lists under "Why": it failed before the fix and passes after it.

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

/// A fresh scratch directory holding a copy of `examples/valve_cylinder_load.hbm` as `name`.
fn scratch(test: &str, name: &str) -> (PathBuf, PathBuf) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("hostile_{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let model = dir.join(name);
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/valve_cylinder_load.hbm"),
        &model,
    )
    .expect("copy the example");
    (dir, model)
}

fn path(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

fn simulate(model: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["simulate", path(model), "--t-end", "20 ms", "--points", "5"];
    args.extend_from_slice(extra);
    hydrobond(&args)
}

/// Exit 2, every stderr line prefixed, and the message contains `expected`.
fn assert_usage(out: &Output, expected: &str) {
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}{}", text(&out.stdout));
    assert!(
        stderr.contains(expected),
        "wanted `{expected}` in\n{stderr}"
    );
    assert!(
        stderr.lines().all(|l| l.starts_with("hydrobond: ")),
        "{stderr}"
    );
}

#[test]
fn simulate_never_writes_over_its_model() {
    let (dir, model) = scratch("over_model", "m.hbm");
    let original = std::fs::read(&model).expect("read");
    let other_spelling = dir.join(".").join("m.hbm");
    let refused = [
        ("--out", path(&model).to_string()),
        ("--plot", path(&model).to_string()),
        ("--out", path(&other_spelling).to_string()),
    ];
    for (option, target) in refused {
        let out = simulate(&model, &[option, &target]);
        assert_usage(&out, "it is the input");
        assert_eq!(
            std::fs::read(&model).ok().as_ref(),
            Some(&original),
            "{option}"
        );
    }
    #[cfg(unix)]
    {
        let link = dir.join("result.csv");
        std::os::unix::fs::symlink(&model, &link).expect("symlink");
        let out = simulate(&model, &["--out", path(&link)]);
        assert_usage(&out, "symbolic link");
        assert_eq!(std::fs::read(&model).ok(), Some(original));
    }
}

#[test]
fn simulate_refuses_one_file_for_two_outputs() {
    let (dir, model) = scratch("two_outputs", "m.hbm");
    let x = dir.join("x");
    let out = simulate(&model, &["--out", path(&x), "--plot", path(&x)]);
    assert_usage(&out, "same file as the output");
    assert!(!x.exists(), "nothing is written");
}

#[test]
fn simulate_writes_nothing_when_an_option_is_wrong() {
    let (dir, model) = scratch("validate_first", "m.hbm");
    let csv = dir.join("c.csv");
    std::fs::write(&csv, "old").expect("write");
    let no_dir = dir.join("nodir").join("p.svg");
    let out = simulate(&model, &["--out", path(&csv), "--plot", path(&no_dir)]);
    assert_usage(&out, "does not exist");
    let out = simulate(
        &model,
        &[
            "--out",
            path(&csv),
            "--plot",
            path(&dir.join("p.svg")),
            "--plot-vars",
            "nosuch",
        ],
    );
    assert_usage(&out, "no variable `nosuch`");
    assert_eq!(std::fs::read_to_string(&csv).ok().as_deref(), Some("old"));
    assert!(!dir.join("p.svg").exists());
    let left: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
}

#[test]
fn draw_never_writes_over_a_model_named_dot() {
    let (dir, model) = scratch("draw_dot", "x.dot");
    let original = std::fs::read(&model).expect("read");
    let out = hydrobond(&["draw", path(&model), "-o", path(&dir)]);
    assert_usage(&out, "it is the input");
    assert_eq!(std::fs::read(&model).ok(), Some(original));
    assert!(!dir.join("x.svg").exists(), "nothing is written");
}

#[test]
fn sweep_never_writes_over_its_model_or_twice_to_one_file() {
    let (dir, model) = scratch("sweep", "m.hbm");
    let original = std::fs::read(&model).expect("read");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            path(&model),
            "--t-end",
            "10 ms",
            "--points",
            "5",
            "--vary",
            "Kf=1..2 kN*s/m:2",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        hydrobond(&args)
    };
    assert_usage(&run(&["--out", path(&model), "--force"]), "it is the input");
    assert_usage(
        &run(&["--plot", path(&model), "--force"]),
        "it is the input",
    );
    let x = dir.join("x.csv");
    assert_usage(
        &run(&["--out", path(&x), "--trajectories", path(&x)]),
        "same file",
    );
    assert_eq!(std::fs::read(&model).ok(), Some(original));
    assert!(!x.exists());
    let out = run(&["--out", path(&x)]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(std::fs::read_to_string(&x).is_ok_and(|s| s.lines().count() == 4));
}

#[test]
fn clap_errors_have_the_prefix_and_exit_two() {
    for args in [
        &["frobnicate"][..],
        &["simulate"][..],
        &["simulate", "examples/valve_cylinder_load.hbm"][..],
        &[
            "check",
            "--no-such-flag",
            "examples/valve_cylinder_load.hbm",
        ][..],
        &[
            "simulate",
            "examples/valve_cylinder_load.hbm",
            "--t-end",
            "1",
            "--points",
            "x",
        ][..],
    ] {
        let out = hydrobond(args);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(!stderr.is_empty(), "{args:?}");
        assert!(
            stderr.lines().all(|l| l.starts_with("hydrobond: ")),
            "{args:?}: {stderr}"
        );
    }
    for args in [
        &["--help"][..],
        &["--version"][..],
        &["simulate", "--help"][..],
    ] {
        let out = hydrobond(args);
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        assert!(!out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn bad_option_values_are_usage_errors() {
    let model = Path::new("examples/valve_cylinder_load.hbm");
    let cases: [(&[&str], &str); 6] = [
        (&["--rtol", "0"], "rtol = 0e0 is outside"),
        (&["--rtol", "nan"], "rtol = NaN is outside"),
        (&["--rtol", "1e300"], "rtol = 1e300 is outside"),
        (&["--atol", "-1"], "atol = -1"),
        (
            &["--solver", "rk4", "--dt", "0"],
            "dt = 0 s must be positive",
        ),
        (&["--dt", "1 ms"], "--dt is the fixed step of --solver rk4"),
    ];
    for (extra, expected) in cases {
        assert_usage(&simulate(model, extra), expected);
    }
    // issue 13: 10⁸ points asked for about 35 GB; the limits are checked before allocating.
    let points = |extra: &[&str]| {
        let mut args = vec!["simulate", path(model), "--t-end", "1"];
        args.extend_from_slice(extra);
        hydrobond(&args)
    };
    assert_usage(
        &points(&["--points", "100000000"]),
        "raise the limit with --max-points 100000000",
    );
    assert_usage(
        &points(&["--points", "1000000", "--max-memory", "10"]),
        "more than the limit of 10 MiB",
    );
    let negative = hydrobond(&["simulate", path(model), "--t-end", "-1"]);
    assert_usage(&negative, "--t-end -1: the end time must be positive");
}

#[test]
fn draw_of_a_conflicted_model_draws_and_exits_one() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hostile_draw_conflict");
    let _ = std::fs::remove_dir_all(&dir);
    let out = hydrobond(&[
        "draw",
        "examples/diagnostics/source_conflict.hbm",
        "-o",
        path(&dir),
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("the causality has conflicts"), "{stderr}");
    assert!(dir.join("source_conflict.svg").exists());
    assert!(dir.join("source_conflict.dot").exists());
}

#[test]
fn a_diagnostic_on_a_huge_line_is_clipped() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hostile_huge_line");
    std::fs::create_dir_all(&dir).expect("dir");
    let model = dir.join("huge.hbm");
    // One 900 KB line: the error near its start, a generated tail after it.
    let mut line = String::from("param A = 1 m\nparam X = A + nosuch   # ");
    line.push_str(&"x".repeat(900_000));
    line.push('\n');
    std::fs::write(&model, line).expect("write");
    let out = hydrobond(&["check", path(&model)]);
    let stderr = text(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        &stderr[..stderr.len().min(500)]
    );
    assert!(stderr.len() < 4_000, "{} bytes of stderr", stderr.len());
    assert!(stderr.contains("nosuch"), "{stderr}");
}

#[test]
fn a_plain_number_for_a_pressure_suggests_the_model_unit() {
    let out = simulate(
        Path::new("examples/valve_cylinder_load.hbm"),
        &["--param", "B=1035"],
    );
    assert_usage(&out, "B is a pressure; did you mean `B=1035 MPa`?");
    // Zero is zero in every unit, and a dimensionless value needs none (checked further on).
    let zero = simulate(
        Path::new("examples/valve_cylinder_load.hbm"),
        &["--param", "Ps=0"],
    );
    assert_eq!(zero.status.code(), Some(0), "{}", text(&zero.stderr));
}

#[test]
fn csv_headers_name_torque_and_angular_speed() {
    let out = hydrobond(&[
        "simulate",
        "examples/pump_subsystem.hbm",
        "--t-end",
        "1 ms",
        "--points",
        "3",
        "--solver",
        "stiff",
    ]);
    let csv = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let header = csv.lines().next().unwrap_or_default();
    assert!(header.contains("To [N·m]"), "{header}");
    assert!(header.contains("wx [rad/s]"), "{header}");
    assert!(
        !header.contains("[J]") && !header.contains("[s^-1]"),
        "{header}"
    );
}

#[test]
fn output_times_are_exact_decimals() {
    let out = hydrobond(&[
        "simulate",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "0.3",
        "--points",
        "4",
    ]);
    let csv = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let times: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap_or_default())
        .collect();
    assert_eq!(times, ["0", "0.1", "0.2", "0.3"]);
}

#[test]
fn non_positive_storage_is_refused_naming_the_element() {
    let model = Path::new("examples/valve_cylinder_load.hbm");
    for value in ["0", "-1380 MPa"] {
        let out = simulate(model, &["--param", &format!("B={value}")]);
        assert_usage(&out, "C element `Ca`: its capacitance `Ca`");
    }
    let (_, copy) = scratch("negative_inertia", "m.hbm");
    let source = std::fs::read_to_string(&copy).expect("read");
    std::fs::write(
        &copy,
        source.replace("param Im = 141 kg", "param Im = -141 kg"),
    )
    .expect("write");
    let out = hydrobond(&["check", path(&copy)]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("I element `Im`: its inertance `Im` is -1.41e2"),
        "{stderr}"
    );
}

#[test]
fn rk4_blow_up_is_an_error_with_a_good_last_state() {
    // The shaft's 1.5 kHz torsional mode at dt = 1 ms: RK4 used to exit 0 with −9140 rad/s.
    let out = hydrobond(&[
        "simulate",
        "examples/pump_subsystem.hbm",
        "--t-end",
        "1",
        "--solver",
        "rk4",
        "--points",
        "11",
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("RK4 is unstable"), "{stderr}");
    let last = stderr
        .split("last good state at t = ")
        .nth(1)
        .unwrap_or_else(|| panic!("no last good state in {stderr}"));
    for value in last.split(", ").filter_map(|kv| kv.split(" = ").nth(1)) {
        let v: f64 = value.trim().parse().unwrap_or(f64::NAN);
        assert!(v.is_finite() && v.abs() < 1e9, "{value} in {stderr}");
    }
}

#[test]
fn a_fixed_step_run_reports_no_rejections() {
    let (dir, model) = scratch("rk4_summary", "m.hbm");
    let csv = dir.join("r.csv");
    let out = simulate(&model, &["--solver", "rk4", "--out", path(&csv)]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(stdout.contains("steps of dt"), "{stdout}");
    assert!(!stdout.contains("rejected"), "{stdout}");
}

#[test]
fn a_sweep_point_with_a_non_positive_capacitance_fails_naming_the_element() {
    let out = hydrobond(&[
        "sweep",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "10 ms",
        "--points",
        "5",
        "--vary",
        "B=-1380 MPa,1380 MPa",
        "--quiet",
    ]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(1), "{stdout}{stderr}");
    assert!(stderr.contains("2 of 2 points run"), "{stderr}");
    assert!(stderr.contains("1 failed"), "{stderr}");
    let rows: Vec<&str> = stdout.lines().skip(2).collect();
    assert_eq!(rows.len(), 2, "{stdout}");
    assert!(rows[0].contains("C element `Ca`"), "{}", rows[0]);
    assert!(!rows[1].contains("C element"), "{}", rows[1]);
}
