//! Tests of studies against the book's valve–cylinder model.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

use super::*;
use algebra::StateModel;
use std::sync::OnceLock;

const VALVE_CYLINDER: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/valve_cylinder_load.hbm"
));

/// `examples/valve_cylinder_load.hbm` reduced to its state model (once).
fn model() -> &'static StateModel {
    static MODEL: OnceLock<StateModel> = OnceLock::new();
    MODEL.get_or_init(|| {
        let graph = model::build_source("valve_cylinder_load.hbm", VALVE_CYLINDER).unwrap();
        let causal = causality::assign(&graph);
        assert!(causal.is_valid());
        algebra::reduce(&algebra::derive(&graph, &causal).unwrap()).unwrap()
    })
}

const HEADER: &str = "model = \"../examples/valve_cylinder_load.hbm\"\nt_end = \"0.5 s\"\n";

fn parse(text: &str) -> Result<StudySpec, StudyError> {
    StudySpec::parse(Path::new("studies/sweep.toml"), text)
}

fn study(text: &str) -> Study {
    parse(text)
        .and_then(|s| s.resolve(model()))
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The error of a study text, printed (parse or resolve).
fn error(text: &str) -> String {
    match parse(text).and_then(|s| s.resolve(model())) {
        Ok(_) => panic!("no error for\n{text}"),
        Err(e) => e.to_string(),
    }
}

const BRIEF: &str = r#"model = "../examples/valve_cylinder_load.hbm"
t_end = "0.5 s"
points = 201
solver = "dopri5"
rtol = 1e-7
atol = 1e-10
outputs = ["Pa", "Xm_dot"]
combine = "grid"

[[axis]]
name = "B"
values = ["1380 MPa", "1035 MPa", "518 MPa"]

[[axis]]
name = "Kf"
linspace = { from = "1 kN*s/m", to = "3 kN*s/m", n = 11 }

[[axis]]
init = "Pa"
values = ["0 MPa", "7 MPa"]
"#;

#[test]
fn a_study_file_gives_its_settings_axes_and_model_path() {
    let spec = parse(BRIEF).unwrap();
    assert_eq!(
        spec.model,
        Path::new("studies/../examples/valve_cylinder_load.hbm")
    );
    assert_eq!(
        spec.source.as_deref(),
        Some(Path::new("studies/sweep.toml"))
    );
    assert_eq!(spec.axes.len(), 3);
    assert_eq!(spec.axes[2].target.value, Target::Initial("Pa".to_string()));
    assert_eq!(
        spec.axes[1].target.location.to_string(),
        "studies/sweep.toml:15:8"
    );
    let study = spec.resolve(model()).unwrap();
    assert_eq!(study.len(), 3 * 11 * 2);
    assert_eq!(study.outputs(), ["Pa", "Xm_dot"]);
    let run = study.run_input();
    assert_eq!((run.t_end, run.points), (0.5, 201));
    assert_eq!(run.solver, solve::Solver::Dopri5);
    assert_eq!(run.solve.rtol, solve::Tolerance::Scalar(1e-7));
    assert_eq!(run.solve.atol, solve::Tolerance::Scalar(1e-10));
    assert!(run.parameters.is_empty() && run.initial.is_empty());
    assert_eq!(study.axes()[0].values(), [1380e6, 1035e6, 518e6]);
    assert_eq!(study.axes()[0].unit(), "Pa");
    assert_eq!(study.axes()[1].unit(), "kg·s^-1");
    assert_eq!(study.axes()[1].values().len(), 11);
    assert_eq!(study.axes()[1].values()[0], 1000.0);
    assert_eq!(study.axes()[1].values()[10], 3000.0);
    assert!((study.axes()[1].values()[5] - 2000.0).abs() < 1e-9);
    assert_eq!(study.model_path(), spec.model);
}

#[test]
fn a_grid_varies_the_first_axis_slowest() {
    let study = study(BRIEF);
    let (b, kf, pa) = (
        study.axes()[0].values(),
        study.axes()[1].values(),
        study.axes()[2].values(),
    );
    let mut k = 0;
    for &vb in b {
        for &vk in kf {
            for &vp in pa {
                let p = study.point(k).unwrap();
                assert_eq!(p.index, k);
                assert_eq!(p.values, [vb, vk, vp]);
                assert_eq!(p.parameters().len(), 2);
                assert_eq!(p.parameters()["B"], vb);
                assert_eq!(p.parameters()["Kf"], vk);
                assert_eq!(p.initial()["Pa"], vp);
                assert_eq!(p.run.points, 201);
                k += 1;
            }
        }
    }
    assert_eq!(k, study.len());
    assert!(study.point(k).is_none());
    let all: Vec<Point> = study.points().collect();
    assert_eq!(all.len(), k);
    assert_eq!(all[7], study.point(7).unwrap());
}

#[test]
fn zip_takes_the_ith_value_of_every_axis() {
    let study = study(&format!(
        "{HEADER}combine = \"zip\"\n\
         [[axis]]\nname = \"B\"\nvalues = [\"1380 MPa\", 1035e6, \"518 MPa\"]\n\
         [[axis]]\nname = \"Kf\"\nlinspace = {{ from = 1000, to = \"3 kN*s/m\", n = 3 }}\n"
    ));
    assert_eq!(study.len(), 3);
    let points: Vec<Vec<f64>> = study.points().map(|p| p.values).collect();
    assert_eq!(
        points,
        [[1380e6, 1000.0], [1035e6, 2000.0], [518e6, 3000.0]]
    );
}

#[test]
fn logspace_is_geometric_with_exact_ends() {
    let study = study(&format!(
        "{HEADER}[[axis]]\nname = \"K\"\n\
         logspace = {{ from = \"1e-6 m^2/s/Pa^0.5\", to = \"1e-4 m^2/s/Pa^0.5\", n = 5 }}\n"
    ));
    let values = study.axes()[0].values();
    assert_eq!(values.len(), 5);
    assert_eq!((values[0], values[4]), (1e-6, 1e-4));
    for w in values.windows(3) {
        assert!((w[1] / w[0] - w[2] / w[1]).abs() < 1e-12);
    }
    assert!((values[2] - 1e-5).abs() < 1e-18);
    // One point: `from`.
    let one = Spread::Linspace {
        from: 2.0,
        to: 3.0,
        n: 1,
    };
    assert_eq!(one.values(), [2.0]);
}

fn sampled(method: &str, n: usize, seed: u64) -> Study {
    study(&format!(
        "{HEADER}[sample]\nmethod = \"{method}\"\nn = {n}\nseed = {seed}\n\
         [[axis]]\nname = \"B\"\nbounds = {{ from = \"518 MPa\", to = \"1380 MPa\" }}\n\
         [[axis]]\nname = \"K\"\nbounds = {{ from = 1e-6, to = 1e-4, log = true }}\n\
         [[axis]]\ninit = \"Pa\"\nbounds = {{ from = \"0 MPa\", to = \"7 MPa\" }}\n"
    ))
}

fn values(study: &Study) -> Vec<Vec<f64>> {
    study.points().map(|p| p.values).collect()
}

#[test]
fn random_points_are_reproducible_from_the_seed_and_within_bounds() {
    let a = sampled("random", 200, 7);
    assert_eq!(a.len(), 200);
    assert_eq!(values(&a), values(&sampled("random", 200, 7)));
    assert_ne!(values(&a), values(&sampled("random", 200, 8)));
    // Point k does not depend on how many points are drawn after it.
    assert_eq!(values(&a)[..50], values(&sampled("random", 50, 7))[..]);
    let bounds = [(518e6, 1380e6), (1e-6, 1e-4), (0.0, 7e6)];
    for p in a.points() {
        for (v, (lo, hi)) in p.values.iter().zip(bounds) {
            assert!((lo..=hi).contains(v), "{v} outside {lo}..{hi}");
        }
        assert_eq!(p.parameters().len(), 2);
        assert_eq!(p.initial()["Pa"], p.values[2]);
    }
    // Log-uniform: about half of the points below the geometric mean 1e-5.
    let below = a.points().filter(|p| p.values[1] < 1e-5).count();
    assert!((70..130).contains(&below), "{below}");
    // Pinned: the format promises these values for this seed forever (cross-checked with an
    // independent implementation of the documented algorithm).
    let first = a.point(0).unwrap().values;
    assert_eq!(first, PINNED_RANDOM);
}

#[test]
fn a_latin_hypercube_has_one_point_per_stratum_on_every_axis() {
    let n = 50;
    let study = sampled("latin-hypercube", n, 7);
    assert_eq!(values(&study), values(&sampled("latin-hypercube", n, 7)));
    assert_ne!(values(&study), values(&sampled("latin-hypercube", n, 8)));
    let bounds = [
        (518e6, 1380e6, false),
        (1e-6, 1e-4, true),
        (0.0, 7e6, false),
    ];
    for (j, (lo, hi, log)) in bounds.into_iter().enumerate() {
        let mut strata: Vec<usize> = study
            .points()
            .map(|p| {
                let v = p.values[j];
                assert!((lo..=hi).contains(&v));
                let t = if log {
                    (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
                } else {
                    (v - lo) / (hi - lo)
                };
                ((t * n as f64).floor() as usize).min(n - 1)
            })
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "axis {j}");
    }
    assert_eq!(study.point(0).unwrap().values, PINNED_LHS);
}

const PINNED_RANDOM: [f64; 3] = [
    854_033_243.113_276,
    1.080_380_132_165_074_2e-6,
    6_305_324.764_248_184,
];
const PINNED_LHS: [f64; 3] = [
    869_520_664.862_265_6,
    2.758_490_748_711_929_3e-6,
    5_446_106.495_284_964,
];

#[test]
fn fingerprints_ignore_spelling_and_follow_content() {
    let a = study(BRIEF);
    // The same study written otherwise: SI numbers, other key order, comments, spacing.
    let b = study(
        r#"# the same study
combine = "grid"
outputs = ["Pa", "Xm_dot"]
model = "elsewhere/valve.hbm"
t_end = 0.5
atol = 1e-10
rtol = 1.0e-7
points = 201

[[axis]]
name = "B"
values = [1.38e9, "1035e6 Pa", "0.518 GPa"]
[[axis]]
name    = "Kf"
linspace = { n = 11, to = 3000, from = "1 kN*s/m" }
[[axis]]
init = "Pa"
values = [0, "7e6 Pa"]
"#,
    );
    assert_eq!(a.fingerprint(), b.fingerprint());
    assert_eq!(a.canonical_form(), b.canonical_form());
    insta::assert_snapshot!(a.canonical_form());
    // Pinned: the same in every build and on every platform.
    assert_eq!(a.fingerprint().to_string(), PINNED_FINGERPRINT);
    for (from, to) in [
        ("\"518 MPa\"", "\"519 MPa\""),
        ("n = 11", "n = 12"),
        ("points = 201", "points = 202"),
        ("combine = \"grid\"", "combine = \"zip\""),
        ("rtol = 1e-7", "rtol = 1e-8"),
        ("outputs = [\"Pa\", \"Xm_dot\"]", "outputs = [\"Pa\"]"),
        ("init = \"Pa\"", "name = \"Ps\""),
        ("solver = \"dopri5\"", "solver = \"stiff\""),
    ] {
        let text = BRIEF.replace(from, to);
        assert_ne!(text, BRIEF);
        let changed = parse(&text).and_then(|s| s.resolve(model()));
        match changed {
            Ok(c) => assert_ne!(c.fingerprint(), a.fingerprint(), "{from} -> {to}"),
            // zip of unequal axes: not a study at all.
            Err(e) => assert!(from.contains("grid"), "{e}"),
        }
    }
    let seeds = [sampled("random", 10, 1), sampled("random", 10, 2)];
    assert_ne!(seeds[0].fingerprint(), seeds[1].fingerprint());
    assert_ne!(
        sampled("random", 10, 1).fingerprint(),
        sampled("latin-hypercube", 10, 1).fingerprint()
    );
    assert_ne!(
        a.fingerprint_with(b"model 1"),
        a.fingerprint_with(b"model 2")
    );
    assert_ne!(a.fingerprint_with(b""), a.fingerprint());
}

const PINNED_FINGERPRINT: &str = "9c6e6b388608f4e5";

#[test]
fn shards_split_the_points_into_contiguous_blocks() {
    let study = study(BRIEF);
    for count in [1, 2, 5, 7, 66, 100] {
        let ranges: Vec<_> = (0..count).map(|i| study.shard(i, count).unwrap()).collect();
        assert_eq!(ranges[0].start, 0);
        assert_eq!(ranges[count - 1].end, study.len());
        for w in ranges.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
        let sizes: Vec<usize> = ranges.iter().map(ExactSizeIterator::len).collect();
        let (min, max) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
        assert!(max - min <= 1, "{sizes:?}");
    }
    assert!(study.shard(3, 3).is_none());
    assert!(study.shard(0, 0).is_none());
}

#[test]
fn a_large_grid_gives_any_point_alone() {
    let study = study(&format!(
        "{HEADER}[[axis]]\nname = \"B\"\nlinspace = {{ from = \"500 MPa\", to = \"1500 MPa\", n = 1000 }}\n\
         [[axis]]\nname = \"Kf\"\nlinspace = {{ from = 1000, to = 3000, n = 100 }}\n"
    ));
    assert_eq!(study.len(), 100_000);
    let last = study.point(99_999).unwrap();
    assert_eq!(last.values, [1500e6, 3000.0]);
    let p = study.point(12_345).unwrap();
    assert_eq!(p.values[0], study.axes()[0].values()[123]);
    assert_eq!(p.values[1], study.axes()[1].values()[45]);
}

#[test]
fn rk4_takes_its_step_or_a_thousandth_of_the_span() {
    let with = |extra: &str| {
        study(&format!(
            "{HEADER}solver = \"rk4\"\n{extra}[[axis]]\nname = \"B\"\nvalues = [1e9]\n"
        ))
        .run_input()
        .solver
    };
    assert_eq!(with(""), solve::Solver::Rk4 { dt: 0.5e-3 });
    assert_eq!(with("dt = \"0.1 ms\"\n"), solve::Solver::Rk4 { dt: 1e-4 });
    assert_eq!(with("dt = 2e-4\n"), solve::Solver::Rk4 { dt: 2e-4 });
}

#[test]
fn command_line_short_forms() {
    let axis = Axis::parse_cli("B=518 MPa,1035 MPa,1380 MPa").unwrap();
    assert_eq!(axis.target.value, Target::Parameter("B".into()));
    let AxisValues::List(list) = &axis.values else {
        panic!("{axis:?}")
    };
    let si: Vec<f64> = list.iter().map(|v| v.si).collect();
    assert_eq!(si, [518e6, 1035e6, 1380e6]);
    assert_eq!(list[1].text, "1035 MPa");

    for text in [
        "Kf=1..3 kN*s/m:11",
        "Kf = 1 kN*s/m .. 3 kN*s/m : 11",
        "Kf=1000..3000:11",
    ] {
        let axis = Axis::parse_cli(text).unwrap();
        let AxisValues::Linspace(steps) = &axis.values else {
            panic!("{axis:?}")
        };
        assert_eq!(
            (steps.from.si, steps.to.si, steps.n.value),
            (1000.0, 3000.0, 11),
            "{text}"
        );
    }
    let axis = Axis::parse_cli("Kf=1..3 kN*s/m:11").unwrap();
    let AxisValues::Linspace(steps) = &axis.values else {
        panic!()
    };
    assert_eq!(steps.from.text, "1 kN*s/m");
    assert!(steps.from.has_unit());

    let axis = Axis::parse_cli("K=log:1e-6..1e-4 m^2/s/Pa^0.5:5").unwrap();
    assert!(matches!(&axis.values, AxisValues::Logspace(s) if s.n.value == 5 && s.from.si == 1e-6));
    let axis = Axis::parse_cli("B=518..1380 MPa").unwrap();
    assert!(matches!(&axis.values, AxisValues::Bounds(b) if !b.log && b.from.si == 518e6));
    let axis = Axis::parse_cli("K=log:1e-6..1e-4").unwrap();
    assert!(matches!(&axis.values, AxisValues::Bounds(b) if b.log));

    let axis = Axis::parse_cli_init("Pa=0 MPa,7 MPa").unwrap();
    assert_eq!(axis.target.value, Target::Initial("Pa".into()));
    assert_eq!(
        axis.target.location.to_string(),
        "--vary-init \"Pa=0 MPa,7 MPa\""
    );

    let sample = Sample::parse_cli("--sample", "latin-hypercube:100:7").unwrap();
    assert_eq!(
        sample,
        Sample {
            method: SampleMethod::LatinHypercube,
            n: 100,
            seed: 7
        }
    );
    assert_eq!(Sample::parse_cli("--sample", "random:5").unwrap().seed, 0);
}

#[test]
fn a_study_from_command_line_pieces_equals_its_file() {
    let cli = CliStudy {
        model: "examples/valve_cylinder_load.hbm".into(),
        t_end: "0.5 s".into(),
        points: Some(201),
        solver: Some("dopri5".into()),
        rtol: Some(1e-7),
        atol: Some(1e-10),
        outputs: vec!["Pa".into(), "Xm_dot".into()],
        vary: vec![
            "B=1380 MPa,1035 MPa,518 MPa".into(),
            "Kf=1..3 kN*s/m:11".into(),
        ],
        vary_init: vec!["Pa=0 MPa,7 MPa".into()],
        combine: Some("grid".into()),
        ..CliStudy::default()
    };
    let from_cli = cli.to_spec().unwrap().resolve(model()).unwrap();
    let from_file = study(BRIEF);
    assert_eq!(from_cli.fingerprint(), from_file.fingerprint());
    assert_eq!(values(&from_cli), values(&from_file));
    assert!(from_cli.source().is_none());

    let sampled = CliStudy {
        model: "m.hbm".into(),
        t_end: "1".into(),
        vary: vec!["B=518..1380 MPa".into()],
        sample: Some("latin-hypercube:20:3".into()),
        ..CliStudy::default()
    };
    let study = sampled.to_spec().unwrap().resolve(model()).unwrap();
    assert_eq!(study.len(), 20);

    // --yes lifts the limit.
    let big = CliStudy {
        model: "m.hbm".into(),
        t_end: "1".into(),
        vary: vec!["B=1..2 GPa:1000".into(), "Kf=1..2 kN*s/m:1000".into()],
        ..CliStudy::default()
    };
    let err = big.to_spec().unwrap().resolve(model()).unwrap_err();
    assert!(matches!(
        *err.kind,
        StudyErrorKind::TooManyPoints {
            points: 1_000_000,
            ..
        }
    ));
    let yes = CliStudy { yes: true, ..big };
    assert_eq!(
        yes.to_spec().unwrap().resolve(model()).unwrap().len(),
        1_000_000
    );
}

/// Every error case, printed, in one snapshot.
#[test]
fn every_error_names_the_place_and_the_reason() {
    let axis = |body: &str| format!("{HEADER}[[axis]]\n{body}\n");
    let b = |values: &str| axis(&format!("name = \"B\"\nvalues = {values}"));
    let cases: Vec<(&str, String)> = vec![
        ("bad TOML", format!("{HEADER}points = \n")),
        ("unknown key", format!("{HEADER}tend = 1\n")),
        ("wrong type", format!("{HEADER}points = \"many\"\n")),
        ("missing model", "t_end = 1\n".to_string()),
        ("missing t_end", "model = \"m.hbm\"\n".to_string()),
        ("unknown parameter", axis("name = \"Bx\"\nvalues = [1]")),
        ("derived parameter", axis("name = \"Ca\"\nvalues = [1]")),
        (
            "a state as a parameter",
            axis("name = \"Pa\"\nvalues = [1]"),
        ),
        (
            "an input as a parameter",
            axis("name = \"Xv\"\nvalues = [1]"),
        ),
        ("a pure number", axis("name = \"B\"\nvalues = [\"3 rad\"]")),
        ("unknown state", axis("init = \"Pb\"\nvalues = [1]")),
        ("a flow as a state", axis("init = \"Qs\"\nvalues = [1]")),
        ("a parameter as a state", axis("init = \"B\"\nvalues = [1]")),
        ("wrong dimension", b("[\"1380 MPa\", \"1380 m\"]")),
        (
            "wrong dimension of a state",
            axis("init = \"Pa\"\nvalues = [\"7 m\"]"),
        ),
        ("bad unit", b("[\"1380 Mpa\"]")),
        ("not a number", b("[\"lots\"]")),
        ("not a value", b("[true]")),
        ("not finite", b("[nan]")),
        ("empty list", b("[]")),
        (
            "from > to",
            axis("name = \"Kf\"\nlinspace = { from = \"3 kN*s/m\", to = \"1 kN*s/m\", n = 3 }"),
        ),
        (
            "n = 0",
            axis("name = \"Kf\"\nlinspace = { from = 1, to = 3, n = 0 }"),
        ),
        (
            "n < 0",
            axis("name = \"Kf\"\nlogspace = { from = 1, to = 3, n = -2 }"),
        ),
        (
            "logspace from 0",
            axis("name = \"Kf\"\nlogspace = { from = 0, to = 3, n = 4 }"),
        ),
        (
            "zip of unequal lengths",
            format!(
                "{HEADER}combine = \"zip\"\n[[axis]]\nname = \"B\"\nvalues = [1, 2, 3]\n\
                 [[axis]]\nname = \"Kf\"\nlinspace = {{ from = 1, to = 3, n = 11 }}\n"
            ),
        ),
        (
            "too many points",
            format!(
                "{HEADER}[[axis]]\nname = \"B\"\nlinspace = {{ from = 1, to = 3, n = 1000 }}\n\
                 [[axis]]\nname = \"Kf\"\nlinspace = {{ from = 1, to = 3, n = 101 }}\n"
            ),
        ),
        ("unknown solver", format!("{HEADER}solver = \"dopri\"\n")),
        ("unknown combine", format!("{HEADER}combine = \"grids\"\n")),
        (
            "unknown sample method",
            format!("{HEADER}[sample]\nmethod = \"latin_hypercube\"\nn = 3\n"),
        ),
        (
            "bounds in a grid",
            axis("name = \"B\"\nbounds = { from = 1, to = 2 }"),
        ),
        (
            "values in a sample",
            format!(
                "{HEADER}[sample]\nmethod = \"random\"\nn = 3\n[[axis]]\nname = \"B\"\nvalues = [1]\n"
            ),
        ),
        (
            "log bounds from 0",
            format!(
                "{HEADER}[sample]\nmethod = \"random\"\nn = 3\n[[axis]]\nname = \"B\"\n\
                 bounds = {{ from = 0, to = 2, log = true }}\n"
            ),
        ),
        (
            "bounds from > to",
            format!(
                "{HEADER}[sample]\nmethod = \"random\"\nn = 3\n[[axis]]\nname = \"B\"\n\
                 bounds = {{ from = \"2 GPa\", to = \"1 GPa\" }}\n"
            ),
        ),
        (
            "sample n = 0",
            format!(
                "{HEADER}[sample]\nmethod = \"random\"\nn = 0\n[[axis]]\nname = \"B\"\nbounds = {{ from = 1, to = 2 }}\n"
            ),
        ),
        (
            "negative seed",
            format!("{HEADER}[sample]\nmethod = \"random\"\nn = 3\nseed = -1\n"),
        ),
        (
            "combine with sample",
            format!("{HEADER}combine = \"zip\"\n[sample]\nmethod = \"random\"\nn = 3\n"),
        ),
        (
            "name and init",
            axis("name = \"B\"\ninit = \"Pa\"\nvalues = [1]"),
        ),
        ("no name", axis("values = [1]")),
        ("no values", axis("name = \"B\"")),
        (
            "two kinds of values",
            axis("name = \"B\"\nvalues = [1]\nlinspace = { from = 1, to = 2, n = 2 }"),
        ),
        (
            "an axis twice",
            format!(
                "{HEADER}[[axis]]\nname = \"B\"\nvalues = [1]\n[[axis]]\nname = \"B\"\nvalues = [2]\n"
            ),
        ),
        ("no axes", HEADER.to_string()),
        (
            "t_end not a time",
            "model = \"m.hbm\"\nt_end = \"0.5 m\"\n[[axis]]\nname = \"B\"\nvalues = [1]\n"
                .to_string(),
        ),
        (
            "t_end negative",
            "model = \"m.hbm\"\nt_end = -1\n[[axis]]\nname = \"B\"\nvalues = [1]\n".to_string(),
        ),
        ("one output point", format!("{HEADER}points = 1\n")),
        ("dt without rk4", format!("{HEADER}dt = \"1 ms\"\n")),
        ("rtol zero", format!("{HEADER}rtol = 0\n")),
        (
            "unknown output",
            format!("{HEADER}outputs = [\"Pa\", \"Xm_dt\"]\n"),
        ),
        (
            "an output twice",
            format!("{HEADER}outputs = [\"Pa\", \"Pa\"]\n"),
        ),
        ("max_points zero", format!("{HEADER}max_points = 0\n")),
    ];
    let mut out = String::new();
    for (what, text) in &cases {
        // Errors about the run settings need an axis to get past "varies nothing"; add one
        // where the case has none (after the settings, so line numbers stay).
        let text = if text.contains("[[axis]]") || text.contains("[sample]") || *what == "no axes" {
            text.clone()
        } else {
            format!("{text}[[axis]]\nname = \"B\"\nvalues = [1]\n")
        };
        out.push_str(&format!("{what}:\n  {}\n", error(&text)));
    }
    type ParseAxis = fn(&str) -> Result<Axis, StudyError>;
    let cli: &[(&str, ParseAxis, &str)] = &[
        ("no =", Axis::parse_cli, "B"),
        ("no name", Axis::parse_cli, "=1,2"),
        ("count not a number", Axis::parse_cli, "B=1..3 MPa:x"),
        ("log before a list", Axis::parse_cli, "B=log:1,2"),
        ("unit on from only", Axis::parse_cli, "B=1 MPa..3:5"),
        ("mixed units", Axis::parse_cli, "B=1 MPa,2"),
        ("empty value", Axis::parse_cli, "B=1,,2"),
        ("bad unit", Axis::parse_cli, "B=1 Mpa"),
        ("bad bound", Axis::parse_cli_init, "Pa=x..3:2"),
    ];
    for (what, parse, text) in cli {
        out.push_str(&format!("cli {what}:\n  {}\n", parse(text).unwrap_err()));
    }
    let resolved = |axis: &str| {
        CliStudy {
            model: "m.hbm".into(),
            t_end: "1 s".into(),
            vary: vec![axis.to_string()],
            ..CliStudy::default()
        }
        .to_spec()
        .and_then(|s| s.resolve(model()))
        .unwrap_err()
        .to_string()
    };
    for (what, text) in [
        ("cli unknown parameter", "Bb=1,2"),
        ("cli wrong dimension", "B=1..3 m:3"),
        ("cli n = 0", "B=1..3 MPa:0"),
        ("cli empty list", "B="),
        ("cli bounds in a grid", "B=1..3 MPa"),
        ("cli from > to", "Kf=3..1 kN*s/m:5"),
    ] {
        out.push_str(&format!("{what}:\n  {}\n", resolved(text)));
    }
    for (what, text) in [
        ("cli sample method", "lhs:10"),
        ("cli sample count", "random:x"),
    ] {
        out.push_str(&format!(
            "{what}:\n  {}\n",
            Sample::parse_cli("--sample", text).unwrap_err()
        ));
    }
    let t_end = CliStudy {
        model: "m.hbm".into(),
        t_end: "0.5 sec".into(),
        ..CliStudy::default()
    };
    out.push_str(&format!("cli t_end:\n  {}\n", t_end.to_spec().unwrap_err()));
    // The errors `docs/study-format.md` shows are among them, verbatim.
    let doc = include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/study-format.md"
    ));
    let shown = doc
        .split("```text\n")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    for line in shown.lines() {
        assert!(
            out.contains(&format!("  {line}\n")),
            "docs show an error no case gives: {line}"
        );
    }
    insta::assert_snapshot!(out);
}

#[test]
fn error_kinds_and_positions() {
    let text = format!("{HEADER}[[axis]]\nname = \"B\"\nvalues = [\"1380 Mpa\"]\n");
    let err = parse(&text).unwrap_err();
    // Line 5, the `M` of `Mpa`: `values = ["1380 ` is 16 characters.
    assert_eq!(
        err.location,
        Location::file(
            "studies/sweep.toml",
            Position {
                line: 5,
                column: 17
            }
        )
    );
    assert_eq!(err.item, "axis 1 (B), value 1");
    assert!(matches!(*err.kind, StudyErrorKind::Quantity { .. }));
    assert!(std::error::Error::source(&err).is_some());

    let err = parse(&format!("{HEADER}[[axis]]\nname = \"Bx\"\nvalues = [1]\n"))
        .unwrap()
        .resolve(model())
        .unwrap_err();
    assert!(
        matches!(&*err.kind, StudyErrorKind::UnknownParameter { hint, .. } if hint.contains("`B`"))
    );
    assert_eq!(err.location.to_string(), "studies/sweep.toml:4:8");

    let err = StudySpec::read(Path::new("/nonexistent/study.toml")).unwrap_err();
    assert!(matches!(*err.kind, StudyErrorKind::Io { .. }));
    assert!(
        err.to_string()
            .starts_with("/nonexistent/study.toml: cannot read")
    );
}

/// Every TOML example of `docs/study-format.md` (sweep and optimisation studies) parses and
/// resolves against the valve–cylinder model.
#[test]
fn the_documented_examples_resolve() {
    let doc = include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/study-format.md"
    ));
    let mut checked = 0;
    for (i, block) in doc.split("```toml\n").skip(1).enumerate() {
        let body = block.split("```").next().unwrap_or_default();
        if body.contains("[objective]") {
            // An optimisation study (the section "Optimisation studies").
            let spec = super::OptimizationSpec::parse(Path::new("examples/study.toml"), body)
                .unwrap_or_else(|e| panic!("example {}: {e}\n{body}", i + 1));
            let study = spec
                .resolve(model())
                .unwrap_or_else(|e| panic!("example {}: {e}\n{body}", i + 1));
            assert_eq!(study.parameters.len(), 2);
            checked += 1;
            continue;
        }
        let spec = StudySpec::parse(Path::new("examples/study.toml"), body)
            .unwrap_or_else(|e| panic!("example {}: {e}\n{body}", i + 1));
        let study = spec
            .resolve(model())
            .unwrap_or_else(|e| panic!("example {}: {e}\n{body}", i + 1));
        assert!(!study.is_empty());
        checked += 1;
    }
    assert!(checked >= 3, "{checked}");
}

/// A point's run is what the simulator takes: the zip of two bulk moduli and two initial
/// pressures runs as the same hand-written inputs do.
#[test]
fn points_run_on_the_simulator() {
    let study = study(&format!(
        "{HEADER}points = 51\ncombine = \"zip\"\n\
         [[axis]]\nname = \"B\"\nvalues = [\"1380 MPa\", \"518 MPa\"]\n\
         [[axis]]\ninit = \"Pa\"\nvalues = [\"0 MPa\", \"7 MPa\"]\n"
    ));
    let simulator = crate::Simulator::new(model(), &crate::SimulatorConfig::default()).unwrap();
    let initial_pa = |sim: &crate::Simulation| sim.column("Pa").unwrap()[0];
    let runs: Vec<crate::Simulation> = study
        .points()
        .map(|p| simulator.run(&p.run).unwrap())
        .collect();
    let by_hand = RunInput::new(0.5)
        .with_points(51)
        .with_parameter("B", 518e6)
        .with_initial("Pa", 7e6);
    assert_eq!(runs[1].values, simulator.run(&by_hand).unwrap().values);
    assert_eq!((initial_pa(&runs[0]), initial_pa(&runs[1])), (0.0, 7e6));
    assert_ne!(runs[0].values, runs[1].values);
}

mod robustness {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// Any text gives an axis or an error, never a panic; a parsed axis resolves or
        /// errs, never panics either.
        #[test]
        fn command_line_axes_never_panic(text in "[BKfPa]{0,3}=?(log:)?[0-9. ,:eE+-]{0,12}(\\.\\.)?[0-9 .]{0,4}( ?[kMG]?(Pa|m|s|N))?(:[0-9-]{0,3})?") {
            if let Ok(axis) = Axis::parse_cli(&text) {
                let spec = StudySpec::new("m.hbm", Value::si(1.0)).with_axis(axis);
                let _ = spec.resolve(model());
            }
        }

        /// Any bytes of TOML-ish text give a study or an error, never a panic.
        #[test]
        fn study_files_never_panic(tail in "[\\[\\]a-z_=\" 0-9.,{}\n-]{0,80}") {
            let text = format!("{HEADER}{tail}");
            if let Ok(spec) = parse(&text) {
                let _ = spec.resolve(model());
            }
        }
    }
}
