//! End-to-end: `hydrobond sweep` and `hydrobond sweep merge` on the shipped models.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn hydrobond(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hydrobond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the hydrobond binary runs")
}

/// A fresh temporary directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hydrobond-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    dir
}

fn text(path: &Path) -> String {
    std::fs::read_to_string(path).expect("the output exists")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A 12-point grid over (Kf, K) on the valve–cylinder model.
const GRID: [&str; 9] = [
    "examples/valve_cylinder_load.hbm",
    "--t-end",
    "0.2",
    "--vary",
    "Kf=1..3 kN*s/m:4",
    "--vary",
    "K=log:5e-6..2e-5 m^2/s/Pa^0.5:3",
    "--output",
    "Xm_dot",
];

fn sweep_to(dir: &Path, name: &str, extra: &[&str]) -> (Output, PathBuf) {
    let out = dir.join(name);
    let path = out.to_string_lossy().into_owned();
    let mut args = vec!["sweep"];
    args.extend_from_slice(&GRID);
    args.extend_from_slice(&["--out", &path, "--quiet"]);
    args.extend_from_slice(extra);
    (hydrobond(&args), out)
}

#[test]
fn one_and_two_threads_write_the_same_bytes() {
    let dir = scratch("threads");
    let traj1 = dir.join("t1.csv").to_string_lossy().into_owned();
    let traj2 = dir.join("t2.csv").to_string_lossy().into_owned();
    let (a, one) = sweep_to(
        &dir,
        "one.csv",
        &["--threads", "1", "--trajectories", &traj1],
    );
    let (b, two) = sweep_to(
        &dir,
        "two.csv",
        &["--threads", "2", "--trajectories", &traj2],
    );
    assert!(
        a.status.success() && b.status.success(),
        "{}{}",
        stderr(&a),
        stderr(&b)
    );
    assert_eq!(text(&one), text(&two));
    assert_eq!(text(Path::new(&traj1)), text(Path::new(&traj2)));
    let summary = text(&one);
    let lines: Vec<&str> = summary.lines().collect();
    assert!(
        lines[0].starts_with("# hydrobond sweep: study "),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].starts_with("point,Kf [kg·s^-1],K ["),
        "{}",
        lines[1]
    );
    assert_eq!(lines.len(), 2 + 12);
    // Grid order: the first axis slowest.
    assert!(lines[2].starts_with("0,1000,0.000005,ok,"), "{}", lines[2]);
    assert!(lines[3].starts_with("1,1000,"), "{}", lines[3]);
    assert!(
        lines[5].starts_with("3,1666.6666666666665,0.000005,ok"),
        "{}",
        lines[5]
    );
    // Every point's trajectory: 12 × 501 rows after the header.
    assert_eq!(text(Path::new(&traj1)).lines().count(), 1 + 12 * 501);
    // Or a file per point, each the CSV `hydrobond simulate` writes.
    let own = dir.join("points");
    let own_arg = own.to_string_lossy().into_owned();
    let (c, _) = sweep_to(&dir, "three.csv", &["--trajectory-dir", &own_arg]);
    assert!(c.status.success(), "{}", stderr(&c));
    let files = std::fs::read_dir(&own).expect("the directory").count();
    assert_eq!(files, 12);
    let first = text(&own.join("point-00000.csv"));
    assert!(first.starts_with("t [s],SP [Pa],"), "{}", &first[..40]);
    assert_eq!(first.lines().count(), 502);
    let (again, _) = sweep_to(&dir, "four.csv", &["--trajectory-dir", &own_arg]);
    assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
    assert!(stderr(&a).contains("sweep: 12 of 12 points run (0..12 of 12), 0 failed"));
}

#[test]
fn three_shards_merged_equal_the_unsharded_run() {
    let dir = scratch("shards");
    let (whole, whole_path) = sweep_to(&dir, "whole.csv", &[]);
    assert!(whole.status.success(), "{}", stderr(&whole));
    let mut parts = Vec::new();
    for k in [2, 0, 1] {
        let shard = format!("{k}/3");
        let (out, path) = sweep_to(&dir, &format!("part-{k}.csv"), &["--shard", &shard]);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(text(&path).starts_with("# hydrobond sweep: study "));
        assert!(
            text(&path)
                .lines()
                .next()
                .unwrap_or_default()
                .contains(&format!("shard {k}/3, points "))
        );
        parts.push(path.to_string_lossy().into_owned());
    }
    let merged = dir.join("merged.csv").to_string_lossy().into_owned();
    let mut args = vec!["sweep", "merge", merged.as_str()];
    args.extend(parts.iter().map(String::as_str));
    let out = hydrobond(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(text(Path::new(&merged)), text(&whole_path), "byte for byte");

    // A part missing, one given twice, one of another study.
    let out = hydrobond(&["sweep", "merge", "--force", &merged, &parts[0], &parts[1]]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("is missing"), "{}", stderr(&out));
    let out = hydrobond(&[
        "sweep", "merge", "--force", &merged, &parts[0], &parts[0], &parts[1], &parts[2],
    ]);
    assert!(stderr(&out).contains("given twice"), "{}", stderr(&out));
    let (other, other_path) = sweep_to(&dir, "other.csv", &["--shard", "0/3", "--points", "11"]);
    assert!(other.status.success(), "{}", stderr(&other));
    let other = other_path.to_string_lossy().into_owned();
    let out = hydrobond(&[
        "sweep", "merge", "--force", &merged, &other, &parts[0], &parts[2],
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("comes from another study"),
        "{}",
        stderr(&out)
    );
    // The unsharded summary is not a part.
    let whole = whole_path.to_string_lossy().into_owned();
    let out = hydrobond(&["sweep", "merge", "--force", &merged, &whole]);
    assert!(
        stderr(&out).contains("does not start with a shard line"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn bad_sweeps_are_usage_errors_that_name_the_item() {
    let dir = scratch("errors");
    let (out, path) = sweep_to(&dir, "a.csv", &["--shard", "3/3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("--shard 3/3: write K/N with 0 ≤ K < N"),
        "{}",
        stderr(&out)
    );
    assert!(!path.exists());
    // An existing output is not overwritten without --force.
    std::fs::write(&path, "keep me").expect("written");
    let (out, _) = sweep_to(&dir, "a.csv", &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("exists; give --force"),
        "{}",
        stderr(&out)
    );
    assert_eq!(text(&path), "keep me");
    let (out, _) = sweep_to(&dir, "a.csv", &["--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    // An unknown parameter, with the known ones.
    let out = hydrobond(&[
        "sweep",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "0.1",
        "--vary",
        "kf=1,2",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("Kf"), "{}", stderr(&out));
    assert!(stderr(&out).starts_with("hydrobond: "), "{}", stderr(&out));
    // A value of the wrong dimension.
    let out = hydrobond(&[
        "sweep",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "0.1",
        "--vary",
        "Kf=1 MPa,2 MPa",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_failing_point_is_a_row_and_the_exit_code_says_so() {
    let dir = scratch("failing");
    let out_path = dir.join("s.csv").to_string_lossy().into_owned();
    // A load of no mass has no equation of motion: its point fails (a non-finite derivative),
    // the other runs.
    let out = hydrobond(&[
        "sweep",
        "examples/valve_cylinder_load.hbm",
        "--t-end",
        "0.05",
        "--vary",
        "Im=141 kg,0 kg",
        "--out",
        &out_path,
        "--quiet",
    ]);
    let summary = text(Path::new(&out_path));
    let rows: Vec<&str> = summary.lines().skip(2).collect();
    assert_eq!(rows.len(), 2, "{summary}");
    assert!(rows[0].contains(",ok,"), "{}", rows[0]);
    assert!(rows[1].contains(",failed,"), "{}", rows[1]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("sweep: 2 of 2 points run (0..2 of 2), 1 failed"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn the_overlay_plot_labels_each_curve_with_its_values() {
    let dir = scratch("plot");
    let svg = dir.join("b.svg").to_string_lossy().into_owned();
    let out = hydrobond(&[
        "sweep",
        "examples/pump_subsystem.hbm",
        "--t-end",
        "1",
        "--solver",
        "stiff",
        "--points",
        "101",
        "--vary",
        "B=518 MPa,1035 MPa,1380 MPa",
        "--output",
        "Pv",
        "--plot",
        &svg,
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = text(Path::new(&svg));
    for label in [
        "B = 5.180e8 Pa",
        "B = 1.035e9 Pa",
        "B = 1.380e9 Pa",
        "Pv [Pa]",
    ] {
        assert!(svg.contains(label), "{label}");
    }
}

/// The job-array scripts of docs/cluster.md run shards 0 … N−1 of N, each once: checked on the
/// scripts' own numbers, and the shards of a study cover its points once.
#[test]
fn the_cluster_scripts_cover_every_shard_once() {
    let doc = include_str!("../docs/cluster.md");
    let number_after = |key: &str| -> usize {
        let at = doc
            .find(key)
            .unwrap_or_else(|| panic!("docs/cluster.md has `{key}`"))
            + key.len();
        doc[at..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect::<String>()
            .parse()
            .expect("a number")
    };
    // Slurm: --array=0-(N−1) with N=… in the script.
    let (first, last) = (
        number_after("#SBATCH --array="),
        number_after("#SBATCH --array=0-"),
    );
    let n_slurm = number_after("\nN=");
    assert_eq!((first, last + 1), (0, n_slurm));
    assert!(doc.contains(r#"--shard "${SLURM_ARRAY_TASK_ID}/${N}""#));
    // Kubernetes: JOB_COMPLETION_INDEX runs over 0 … completions − 1, and the script divides by
    // completions.
    let n_k8s = number_after("completions: ");
    assert!(doc.contains(&format!(r#"--shard "${{JOB_COMPLETION_INDEX}}/{n_k8s}""#)));
    // The shards 0/N … (N−1)/N of a study cover its points once, in order.
    let spec = hydrobond::design::CliStudy {
        model: "examples/valve_cylinder_load.hbm".into(),
        t_end: "0.1".into(),
        vary: vec!["Kf=1..3 kN*s/m:37".into()],
        ..Default::default()
    }
    .to_spec()
    .expect("a study");
    let derived = hydrobond::derive_file(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/valve_cylinder_load.hbm"
    )))
    .expect("the model derives");
    let study = spec.resolve(&derived.state).expect("resolves");
    for n in [n_slurm, n_k8s] {
        let covered: Vec<usize> = (0..n)
            .flat_map(|k| study.shard(k, n).expect("a shard"))
            .collect();
        assert_eq!(covered, (0..study.len()).collect::<Vec<_>>());
        assert!(study.shard(n, n).is_none());
    }
}

/// Ctrl-C (SIGINT) stops a sweep after the chunk it is running: the finished points are
/// written, in order, and the exit code and the last line say it was interrupted.
#[cfg(unix)]
#[test]
fn an_interrupted_sweep_keeps_the_finished_points() {
    let dir = scratch("interrupt");
    let out_path = dir.join("s.csv");
    let child = Command::new(env!("CARGO_BIN_EXE_hydrobond"))
        .args([
            "sweep",
            "examples/valve_cylinder_load.hbm",
            "--t-end",
            "2",
            "--vary",
            "Kf=1..3 kN*s/m:20000",
            "--yes",
            "--threads",
            "1",
            "--quiet",
            "--out",
        ])
        .arg(&out_path)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the sweep starts");
    // Wait until the first chunk is written, then interrupt. The summary is written to a
    // hidden temporary beside `s.csv` and renamed over it when the sweep ends (issue 13).
    let partial = || {
        std::fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .filter_map(Result::ok)
            .filter(|e| {
                e.file_name()
                    .to_string_lossy()
                    .starts_with(".s.csv.hydrobond-")
            })
            .map(|e| std::fs::read_to_string(e.path()).map_or(0, |t| t.lines().count()))
            .max()
            .unwrap_or(0)
    };
    let started = std::time::Instant::now();
    while partial() < 3 {
        assert!(started.elapsed().as_secs() < 120, "no rows written");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(kill.success());
    let out = child.wait_with_output().expect("the sweep ends");
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let summary = text(&out_path);
    let rows: Vec<usize> = summary
        .lines()
        .skip(2)
        .map(|l| {
            l.split(',')
                .next()
                .and_then(|k| k.parse().ok())
                .expect("a point index")
        })
        .collect();
    assert!(
        !rows.is_empty() && rows.len() < 20_000,
        "{} rows",
        rows.len()
    );
    assert_eq!(
        rows,
        (0..rows.len()).collect::<Vec<_>>(),
        "a prefix, in order"
    );
    assert!(
        err.contains(&format!("sweep: {} of 20000 points run", rows.len())),
        "{err}"
    );
}
