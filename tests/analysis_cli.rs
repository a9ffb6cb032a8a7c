//! End-to-end: `hydrobond steady`, `linearize` and `bode` on the valve–cylinder example, their
//! output, JSON, plot and exit codes.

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

const MODEL: &str = "examples/valve_cylinder_load.hbm";

#[test]
fn steady_prints_states_and_variables_with_units() {
    let out = hydrobond(&["steady", MODEL]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(stdout.contains("at t = 0.06 s"), "{stdout}");
    assert!(stdout.contains("Xv     =    2.000000e-3 m"), "{stdout}");
    assert!(
        stdout.contains("Xm_dot =    6.869200e-2 m·s^-1"),
        "{stdout}"
    );
    assert!(
        stdout.contains("Qs     =    7.830888e-5 m^3·s^-1   flow"),
        "{stdout}"
    );
    let out = hydrobond(&["steady", MODEL, "--input", "Xv=1 mm", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(json["inputs"][0]["name"], "Xv");
    assert_eq!(json["inputs"][0]["value"], 1e-3);
    assert_eq!(json["states"][1]["unit"], "Pa");
}

#[test]
fn linearize_prints_named_matrices_and_the_mode() {
    let out = hydrobond(&[
        "linearize",
        MODEL,
        "--inputs",
        "Xv",
        "--outputs",
        "Xm_dot,Pa",
    ]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(stdout.contains("A = ∂f/∂x"), "{stdout}");
    assert!(
        stdout.contains("Xm_dot [m·s^-1]         Pa [Pa]"),
        "{stdout}"
    );
    assert!(stdout.contains("dPa/dt [Pa/s]"), "{stdout}");
    assert!(stdout.contains("225.94      35.960    0.0590"), "{stdout}");
    let out = hydrobond(&["linearize", MODEL, "--json", "--at-time", "20 ms"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(json["point"]["method"], "simulation");
    assert_eq!(json["linear"]["a"]["columns"][1], "Pa");
    assert!(json["modes"]["modes"][0]["natural_frequency"].is_number());
}

#[test]
fn bode_writes_the_plot_and_the_table() {
    let dir = std::env::temp_dir().join(format!("hydrobond-bode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temp dir");
    let plot = dir.join("bode.svg");
    let plot_arg = plot.to_string_lossy().into_owned();
    let out = hydrobond(&[
        "bode", MODEL, "--input", "Xv", "--output", "Xm_dot", "--from", "0.1Hz", "--to", "1kHz",
        "--points", "31", "--plot", &plot_arg,
    ]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        stdout.contains("frequency response Xv → Xm_dot"),
        "{stdout}"
    );
    let rows: Vec<Vec<f64>> = (stdout.lines())
        .map(|l| l.split_whitespace().map_while(|w| w.parse().ok()).collect())
        .filter(|r: &Vec<f64>| r.len() == 4)
        .collect();
    assert_eq!(rows.len(), 31, "{stdout}");
    assert_eq!((rows[0][0], rows[30][0]), (0.1, 1000.0));
    // Below the hydraulic mode the velocity follows the spool with the static gain
    // Kq/(A + Kc·Kf/A), Kq = K·√(SP − Pa), Kc = K·Xv/(2·√(SP − Pa)): 34.2296 (m/s)/m by hand at
    // the steady Pa = 94.602 kPa; well above the mode the phase lags by nearly 180°.
    assert!((rows[0][1] - 34.2296).abs() < 1e-3, "{:?}", rows[0]);
    assert!(rows[30][3] < -170.0, "{:?}", rows[30]);
    let svg = std::fs::read_to_string(&plot).expect("the plot is written");
    assert!(svg.contains("f [Hz]") && svg.contains("phase [°]"), "{svg}");
    assert!(svg.contains("|Xm_dot / Xv| [dB re 1 m·s^-1/m]"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_gives_exit_codes_and_prefixed_messages() {
    let cases: [(&[&str], i32, &str); 5] = [
        (
            &["bode", MODEL, "--input", "Xw", "--output", "Xm_dot"],
            2,
            "hydrobond: no input `Xw`; the inputs are: Xv",
        ),
        (
            &["linearize", MODEL, "--outputs", "Xm"],
            2,
            "hydrobond: no output `Xm`; the outputs are: SP, Qs, Pa",
        ),
        (
            &[
                "bode", MODEL, "--input", "Xv", "--output", "Xm_dot", "--from", "1 kHz", "--to",
                "10 Hz",
            ],
            2,
            "hydrobond: the frequency range: from 1000 Hz is not below to 10 Hz; give --from < --to",
        ),
        (
            &[
                "bode", MODEL, "--input", "Xv", "--output", "Xm_dot", "--from", "1 rad/s",
            ],
            2,
            "not as an angular speed",
        ),
        (
            &["steady", MODEL, "--input", "Xv=2 MPa"],
            2,
            "hydrobond: --input Xv=2 MPa: `Xv` is m, but the value is Pa",
        ),
    ];
    for (args, code, message) in cases {
        let out = hydrobond(args);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(
            stderr.lines().all(|l| l.starts_with("hydrobond: ")),
            "{stderr}"
        );
    }
}

#[test]
fn the_bode_plot_never_replaces_the_model() {
    let dir = std::env::temp_dir().join(format!("hydrobond-bode-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temp dir");
    let model = dir.join("m.hbm");
    std::fs::copy(MODEL, &model).expect("a copy of the model");
    let before = std::fs::read(&model).expect("the copy reads");
    let model_arg = model.to_string_lossy().into_owned();
    let out = hydrobond(&[
        "bode", &model_arg, "--input", "Xv", "--output", "Xm_dot", "--plot", &model_arg,
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).starts_with("hydrobond: "),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(std::fs::read(&model).expect("still there"), before);
    let _ = std::fs::remove_dir_all(&dir);
}
