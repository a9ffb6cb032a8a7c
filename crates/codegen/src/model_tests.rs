//! Tests of [`CompiledModel`]: every case states its expected values once and runs them
//! through both back ends.

use super::*;
use crate::fixtures::{self, Spec};
use expr::func;

const BACKENDS: [Backend; 2] = [Backend::Jit, Backend::Interpreter];

/// Compiled with divisions kept, so that results compare bit for bit with the equations
/// written out by hand (`reciprocals_of_parameters_are_hoisted` covers the default).
fn compiled(model: &StateModel, backend: Backend) -> CompiledModel {
    let config = ModelConfig {
        keep_divisions: true,
        ..ModelConfig::with_backend(backend)
    };
    CompiledModel::new(model, &config).expect("the fixture compiles")
}

fn parameters(m: &CompiledModel, ws: &mut Workspace) -> Vec<f64> {
    let mut p_all = vec![0.0; m.parameter_names().len()];
    m.prelude(m.default_parameters(), &mut p_all, ws)
        .expect("prelude lengths match");
    p_all
}

/// The valve–cylinder equations by hand, in the same operation order as the model text.
fn valve_cylinder_by_hand(t: f64, s: &[f64], p: &[f64]) -> [f64; 3] {
    let [ps, k, v0, b, a, kf, im, ca] = [p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]];
    assert_eq!(ca, v0 / b);
    let xv = func::ramp(t, 0.01, 0.05, 0.0, 0.002);
    let (pa, v) = (s[0], s[1]);
    [
        (k * xv * func::ssqrt(ps - pa) - a * v) / ca,
        (a * pa - kf * v) / im,
        v,
    ]
}

#[test]
fn valve_cylinder_rhs_outputs_and_jacobian() {
    let model = fixtures::valve_cylinder();
    for backend in BACKENDS {
        let m = compiled(&model, backend);
        assert_eq!(m.backend(), backend);
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        assert_eq!(m.parameter_names().last().map(String::as_str), Some("Ca"));
        assert_eq!(p[7], 2.5e-4 / 1.38e9);
        for (t, x) in [
            (0.0, [0.0, 0.0, 0.0]),
            (0.03, [5e6, 0.2, 0.01]),
            (0.5, [1.5e7, -0.1, 0.3]),
        ] {
            let mut dx = [0.0; 3];
            m.rhs(t, &x, &p, &mut dx, &mut ws).expect("lengths match");
            let expected = valve_cylinder_by_hand(t, &x, &p);
            assert_eq!(
                dx.map(f64::to_bits),
                expected.map(f64::to_bits),
                "{backend:?} at t = {t}"
            );
            let mut y = [0.0; 3];
            m.outputs(t, &x, &p, &mut y, &mut ws)
                .expect("lengths match");
            let xv = func::ramp(t, 0.01, 0.05, 0.0, 0.002);
            assert_eq!(
                y,
                [
                    p[1] * xv * func::ssqrt(p[0] - x[0]),
                    p[4] * x[0],
                    p[0] - x[0]
                ]
            );
            check_jacobian(&m, t, &x, &p, &mut ws);
        }
        assert_eq!(
            m.jacobian_pattern(),
            [(0, 0), (0, 1), (1, 0), (1, 1), (2, 1)]
        );
    }
}

/// The compiled Jacobian against central differences of the compiled RHS.
fn check_jacobian(m: &CompiledModel, t: f64, x: &[f64], p: &[f64], ws: &mut Workspace) {
    let n = m.n_states();
    let mut jac = vec![0.0; n * n];
    m.jacobian(t, x, p, &mut jac, ws).expect("lengths match");
    // The sparse values are the dense matrix's entries on the pattern, and nothing is outside it.
    let pattern = m.jacobian_pattern();
    let mut values = vec![0.0; pattern.len()];
    m.jacobian_values(t, x, p, &mut values, ws)
        .expect("lengths match");
    let mut on_pattern = vec![false; n * n];
    for (&(i, k), v) in pattern.iter().zip(&values) {
        let dense = jac[i as usize * n + k as usize];
        on_pattern[i as usize * n + k as usize] = true;
        assert!(
            (dense - v).abs() <= 1e-12 * dense.abs().max(1e-300),
            "J[{i}][{k}]: dense {dense}, sparse {v}"
        );
    }
    assert!(jac.iter().zip(&on_pattern).all(|(v, on)| *on || *v == 0.0));
    for k in 0..n {
        let h = 1e-6 * x[k].abs().max(1e-3);
        let (mut plus, mut minus) = (x.to_vec(), x.to_vec());
        plus[k] += h;
        minus[k] -= h;
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        m.rhs(t, &plus, p, &mut fp, ws).expect("lengths match");
        m.rhs(t, &minus, p, &mut fm, ws).expect("lengths match");
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let exact = jac[i * n + k];
            let scale = exact.abs().max(fd.abs()).max(1e-300);
            assert!(
                (exact - fd).abs() <= 1e-5 * scale + 1e-9,
                "J[{i}][{k}] = {exact}, differences give {fd}"
            );
        }
    }
}

#[test]
fn parameters_are_run_time_data() {
    let model = fixtures::valve_cylinder();
    for backend in BACKENDS {
        let m = compiled(&model, backend);
        let mut ws = m.workspace();
        let x = [1e6, 0.0, 0.0];
        let mut p_user = m.default_parameters().to_vec();
        let mut p_all = vec![0.0; 8];
        let mut dx = [0.0; 3];
        let mut rates = Vec::new();
        for ps in [7e6, 14e6, 21e6] {
            p_user[0] = ps;
            p_user[3] = ps * 100.0; // B, so the derived Ca changes too
            m.prelude(&p_user, &mut p_all, &mut ws)
                .expect("lengths match");
            assert_eq!(p_all[7], p_user[2] / p_user[3]);
            m.rhs(0.06, &x, &p_all, &mut dx, &mut ws)
                .expect("lengths match");
            assert_eq!(dx, valve_cylinder_by_hand(0.06, &x, &p_all));
            rates.push(dx[0]);
        }
        assert!(rates[0] != rates[1] && rates[1] != rates[2]);
    }
}

/// `Pa(0) = Ps/2` and `x(0) = V0/(B*Ca)` (a division by parameters, left alone by hoisting),
/// on both back ends, with and without hoisting, for two supply pressures.
#[test]
fn initial_state_follows_the_parameters() {
    let mut model = fixtures::valve_cylinder();
    let pa0 = model.pool.parse("Ps/2").expect("parses");
    let x0 = model.pool.parse("V0/(B*Ca)").expect("parses");
    model.states[0].initial = pa0;
    model.states[2].initial = x0;
    let mut results = Vec::new();
    for backend in BACKENDS {
        for keep_divisions in [true, false] {
            let config = ModelConfig {
                keep_divisions,
                ..ModelConfig::with_backend(backend)
            };
            let m = CompiledModel::new(&model, &config).expect("the fixture compiles");
            let mut ws = m.workspace();
            let mut p_all = vec![0.0; m.parameter_names().len()];
            for ps in [14e6, 21e6] {
                let mut p_user = m.default_parameters().to_vec();
                p_user[0] = ps;
                m.prelude(&p_user, &mut p_all, &mut ws)
                    .expect("lengths match");
                let mut x = [f64::NAN; 3];
                m.initial_state(&p_all, &mut x, &mut ws)
                    .expect("lengths match");
                assert_eq!(x[..2], [ps / 2.0, 0.0], "{backend:?}");
                assert!((x[2] - 1.0).abs() < 1e-15, "{backend:?}: {}", x[2]);
                results.push(x.map(f64::to_bits));
            }
        }
    }
    // JIT and interpreter, hoisted or not: the same bits.
    assert!(results.chunks(2).all(|r| r == &results[..2]), "{results:?}");
    assert_ne!(results[0], results[1]);

    let m = compiled(&model, Backend::Jit);
    let mut ws = m.workspace();
    let p_all = parameters(&m, &mut ws);
    let err = m
        .initial_state(&p_all, &mut [0.0; 2], &mut ws)
        .expect_err("x0 is too short");
    assert_eq!(
        err,
        CodegenError::LengthMismatch {
            function: "initial_state".into(),
            argument: "x0".into(),
            expected: 3,
            found: 2,
        }
    );
    let err = m
        .initial_state(&p_all[1..], &mut [0.0; 3], &mut ws)
        .expect_err("p_all is too short");
    assert!(err.to_string().contains("p_all"), "{err}");
    let other = compiled(&model, Backend::Jit);
    let err = other
        .initial_state(&p_all, &mut [0.0; 3], &mut ws)
        .expect_err("a workspace of another model");
    assert_eq!(err, CodegenError::ForeignWorkspace);
}

#[test]
fn derived_parameters_read_earlier_ones() {
    let model = fixtures::state_model(&Spec {
        states: &[("x", "-x/tau + u", 1.0)],
        parameters: &[("R", 2.0), ("C", 3.0)],
        prelude: &[("tau", "R*C"), ("rate", "1/tau")],
        inputs: &[("u", "rate*step(t, 1, 0, 1)")],
        ..Spec::default()
    });
    for backend in BACKENDS {
        let m = compiled(&model, backend);
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        assert_eq!(p, [2.0, 3.0, 6.0, 1.0 / 6.0]);
        let mut x0 = [0.0];
        m.initial_state(&p, &mut x0, &mut ws)
            .expect("lengths match");
        assert_eq!(x0, [1.0]);
        let mut dx = [0.0];
        m.rhs(0.5, &[1.0], &p, &mut dx, &mut ws)
            .expect("lengths match");
        assert_eq!(dx, [-1.0 / 6.0]);
        m.rhs(1.0, &[1.0], &p, &mut dx, &mut ws)
            .expect("lengths match");
        assert_eq!(dx, [-1.0 / 6.0 + 1.0 / 6.0]);
    }
}

/// A pump filling a chamber `P` that drains through two orifices in series, with no volume
/// between them: the middle pressure `p0` is a nonlinear algebraic loop,
/// `K1·ssqrt(P − p0) = K2·ssqrt(p0)`, so `p0 = P·K1²/(K1² + K2²)`.
fn series_orifices() -> StateModel {
    fixtures::state_model(&Spec {
        states: &[("P", "(Q - K2*ssqrt(p0))/C", 1e6)],
        parameters: &[("Q", 1e-4), ("K1", 2e-5), ("K2", 3e-5), ("C", 1e-11)],
        blocks: &[(&["p0"], &["K1*ssqrt(P - p0) - K2*ssqrt(p0)"], &[0.0])],
        outputs: &[("q2", "K2*ssqrt(p0)")],
        ..Spec::default()
    })
}

#[test]
fn newton_solves_a_nonlinear_loop_inside_the_rhs() {
    let model = series_orifices();
    let (q, k1, k2, c) = (1e-4, 2e-5, 3e-5, 1e-11);
    // Both with the model's divisions and with `1/C` hoisted into the prelude (the default),
    // which rewrites the RHS, the loop's residual and the sensitivity the Jacobian goes through.
    let configs = BACKENDS.into_iter().flat_map(|backend| {
        [true, false].map(|keep_divisions| ModelConfig {
            keep_divisions,
            ..ModelConfig::with_backend(backend)
        })
    });
    for config in configs {
        let backend = config.compile.backend;
        let m = CompiledModel::new(&model, &config).expect("the fixture compiles");
        let hoisted = m.parameter_names().iter().any(|n| n == "1/C");
        assert_eq!(hoisted, !config.keep_divisions);
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        assert_eq!(m.unknown_names(), ["p0"]);
        let mut dx = [0.0];
        for big_p in [1e6, 5e6, 2e7] {
            m.rhs(0.0, &[big_p], &p, &mut dx, &mut ws)
                .expect("Newton converges");
            let p0 = big_p * k1 * k1 / (k1 * k1 + k2 * k2);
            assert!(
                (ws.unknowns()[0] - p0).abs() <= 1e-9 * p0,
                "{backend:?}: {} vs {p0}",
                ws.unknowns()[0]
            );
            let expected = (q - k2 * p0.sqrt()) / c;
            assert!(
                (dx[0] - expected).abs() <= 1e-9 * expected.abs(),
                "{} vs {expected}",
                dx[0]
            );
            // The total Jacobian goes through the loop: ∂f/∂P = −K2/(2√p0)·dp0/dP / C.
            let mut jac = [0.0];
            m.jacobian(0.0, &[big_p], &p, &mut jac, &mut ws)
                .expect("lengths match");
            let exact = -k2 / (2.0 * p0.sqrt()) * (k1 * k1 / (k1 * k1 + k2 * k2)) / c;
            assert!(
                (jac[0] - exact).abs() <= 1e-9 * exact.abs(),
                "{} vs {exact}",
                jac[0]
            );
            let mut y = [0.0];
            m.outputs(0.0, &[big_p], &p, &mut y, &mut ws)
                .expect("lengths match");
            assert!((y[0] - k2 * p0.sqrt()).abs() <= 1e-9 * y[0]);
        }
        assert_eq!(m.jacobian_pattern(), [(0, 0)]);
        // Warm start: the same point again needs at most one more iteration.
        let before = ws.newton_iterations();
        m.rhs(0.0, &[2e7], &p, &mut dx, &mut ws)
            .expect("Newton converges");
        assert!(ws.newton_iterations() - before <= 1);
    }
}

#[test]
fn newton_solves_a_two_unknown_loop() {
    // Three orifices in series: q = Keq·√P with 1/Keq² = Σ 1/Ki².
    let model = fixtures::state_model(&Spec {
        states: &[("P", "(Q - K3*ssqrt(p2))/C", 1e6)],
        parameters: &[
            ("Q", 1e-4),
            ("K1", 2e-5),
            ("K2", 3e-5),
            ("K3", 4e-5),
            ("C", 1e-11),
        ],
        blocks: &[(
            &["p1", "p2"],
            &[
                "K1*ssqrt(P - p1) - K2*ssqrt(p1 - p2)",
                "K2*ssqrt(p1 - p2) - K3*ssqrt(p2)",
            ],
            &[5e5, 1e5],
        )],
        ..Spec::default()
    });
    let (k1, k2, k3) = (2e-5f64, 3e-5f64, 4e-5f64);
    let keq = 1.0 / (1.0 / (k1 * k1) + 1.0 / (k2 * k2) + 1.0 / (k3 * k3)).sqrt();
    for backend in BACKENDS {
        let m = compiled(&model, backend);
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        let mut dx = [0.0];
        m.rhs(0.0, &[1e7], &p, &mut dx, &mut ws)
            .expect("Newton converges");
        let flow = keq * 1e7f64.sqrt();
        let p2 = flow * flow / (k3 * k3);
        let p1 = p2 + flow * flow / (k2 * k2);
        let z = ws.unknowns();
        assert!(
            (z[0] - p1).abs() <= 1e-9 * p1 && (z[1] - p2).abs() <= 1e-9 * p2,
            "{z:?} vs {p1}, {p2}"
        );
        check_jacobian(&m, 0.0, &[1e7], &p, &mut ws);
    }
}

#[test]
fn a_block_reading_an_earlier_block_chains_the_jacobian() {
    // Block 1 reads block 0's unknown p0; the model carries no ∂g1/∂p0, so it is derived here.
    let mut model = fixtures::state_model(&Spec {
        states: &[("P", "(Q - K4*ssqrt(w))/C", 1e6)],
        parameters: &[
            ("Q", 1e-4),
            ("K1", 2e-5),
            ("K2", 3e-5),
            ("K3", 1e-5),
            ("K4", 2e-5),
            ("C", 1e-11),
        ],
        blocks: &[
            (&["p0"], &["K1*ssqrt(P - p0) - K2*ssqrt(p0)"], &[0.0]),
            (&["w"], &["K3*ssqrt(p0 - w) - K4*ssqrt(w)"], &[0.0]),
        ],
        ..Spec::default()
    });
    for backend in BACKENDS {
        let m = compiled(&model, backend);
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        let mut dx = [0.0];
        m.rhs(0.0, &[8e6], &p, &mut dx, &mut ws)
            .expect("Newton converges");
        let p0 = 8e6 * 4.0 / 13.0;
        let w = p0 * 1.0 / 5.0;
        let z = ws.unknowns();
        assert!(
            (z[0] - p0).abs() <= 1e-9 * p0 && (z[1] - w).abs() <= 1e-9 * w,
            "{z:?}"
        );
        check_jacobian(&m, 0.0, &[8e6], &p, &mut ws);
    }
    // Without `unknown_jacobian` (an older model), ∂f/∂z is derived here too.
    model.unknown_jacobian.rows = 0;
    model.unknown_jacobian.cols = 0;
    model.unknown_jacobian.pattern.clear();
    model.unknown_jacobian.values.clear();
    let m = compiled(&model, Backend::Jit);
    let mut ws = m.workspace();
    let p = parameters(&m, &mut ws);
    check_jacobian(&m, 0.0, &[8e6], &p, &mut ws);
}

#[test]
fn newton_failure_names_the_block_and_the_time() {
    let model = fixtures::state_model(&Spec {
        states: &[("x", "w", 0.0)],
        parameters: &[("a", 1.0)],
        blocks: &[(&["w"], &["w*w + a"], &[1.0])],
        ..Spec::default()
    });
    for backend in BACKENDS {
        let m = compiled(&model, backend);
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        let err = m.rhs(2.5, &[0.0], &p, &mut [0.0], &mut ws).unwrap_err();
        let CodegenError::NewtonFailed {
            block,
            ref unknowns,
            time,
            ..
        } = err
        else {
            panic!("expected a Newton failure, got {err}");
        };
        assert_eq!((block, unknowns.as_str(), time), (0, "w", 2.5));
        assert!(
            err.to_string()
                .starts_with("Newton failed on implicit block 0 (w) at t = 2.5: residual"),
            "{err}"
        );
    }
}

#[test]
fn wrong_lengths_and_workspaces_are_errors() {
    let model = fixtures::valve_cylinder();
    for backend in BACKENDS {
        let m = compiled(&model, backend);
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        let err = m
            .rhs(0.0, &[0.0; 2], &p, &mut [0.0; 3], &mut ws)
            .unwrap_err();
        assert_eq!(err.to_string(), "`x` of `rhs` has length 2, expected 3");
        let err = m
            .rhs(0.0, &[0.0; 3], &p[..7], &mut [0.0; 3], &mut ws)
            .unwrap_err();
        assert_eq!(err.to_string(), "`p` of `rhs` has length 7, expected 8");
        let err = m
            .outputs(0.0, &[0.0; 3], &p, &mut [0.0; 2], &mut ws)
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "`out` of `outputs` has length 2, expected 3"
        );
        let err = m
            .jacobian(0.0, &[0.0; 3], &p, &mut [0.0; 3], &mut ws)
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "`J` of `jacobian` has length 3, expected 9"
        );
        let err = m
            .jacobian_values(0.0, &[0.0; 3], &p, &mut [0.0; 1], &mut ws)
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "`values` of `jacobian_values` has length 1, expected {}",
                m.jacobian_pattern().len()
            )
        );
        let err = m.prelude(&[0.0; 6], &mut [0.0; 8], &mut ws).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`p_user` of `prelude` has length 6, expected 7"
        );
        let other = compiled(&model, backend);
        let err = other
            .rhs(0.0, &[0.0; 3], &p, &mut [0.0; 3], &mut ws)
            .unwrap_err();
        assert_eq!(err, CodegenError::ForeignWorkspace);
    }
}

#[test]
fn outputs_are_chosen_by_name() {
    let model = fixtures::valve_cylinder();
    let config = ModelConfig {
        outputs: Some(vec!["dPv".to_string(), "Xv".to_string()]),
        ..ModelConfig::default()
    };
    let m = CompiledModel::new(&model, &config).expect("the outputs exist");
    assert_eq!(m.output_names(), ["dPv", "Xv"]);
    let mut ws = m.workspace();
    let p = parameters(&m, &mut ws);
    let mut y = [0.0; 2];
    m.outputs(0.035, &[4e6, 0.0, 0.0], &p, &mut y, &mut ws)
        .expect("lengths match");
    assert_eq!(y, [10e6, func::ramp(0.035, 0.01, 0.05, 0.0, 0.002)]);
    let config = ModelConfig {
        outputs: Some(vec!["Qz".to_string()]),
        ..ModelConfig::default()
    };
    let err = CompiledModel::new(&model, &config).unwrap_err();
    assert_eq!(err.to_string(), "`Qz` is not an output of the model");
}

#[test]
fn an_unknown_name_in_the_model_is_an_error() {
    let model = fixtures::state_model(&Spec {
        states: &[("x", "-k*x + typo", 0.0)],
        parameters: &[("k", 1.0)],
        ..Spec::default()
    });
    // Found by algebra's check, which names the expression.
    let err = CompiledModel::new(&model, &ModelConfig::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid state model: rhs[0] (dx/dt) reads `typo`, which is not a state, parameter, \
         derived parameter, input, implicit unknown or `t`"
    );
}

#[test]
fn one_model_many_threads() {
    let model = series_orifices();
    let m = compiled(&model, Backend::Jit);
    let results: Vec<f64> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..4)
            .map(|i| {
                let m = &m;
                scope.spawn(move || {
                    let mut ws = m.workspace();
                    let p = parameters(m, &mut ws);
                    let mut dx = [0.0];
                    let big_p = 1e6 * (i + 1) as f64;
                    for _ in 0..100 {
                        m.rhs(0.0, &[big_p], &p, &mut dx, &mut ws)
                            .expect("Newton converges");
                    }
                    dx[0]
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("no thread panics"))
            .collect()
    });
    let mut ws = m.workspace();
    let p = parameters(&m, &mut ws);
    for (i, r) in results.iter().enumerate() {
        let mut dx = [0.0];
        m.rhs(0.0, &[1e6 * (i + 1) as f64], &p, &mut dx, &mut ws)
            .expect("Newton converges");
        assert!((dx[0] - r).abs() <= 1e-9 * r.abs(), "{} vs {r}", dx[0]);
    }
}

#[test]
fn an_inconsistent_model_is_an_error() {
    let mut model = fixtures::valve_cylinder();
    model.jacobian.pattern[0] = (7, 0);
    let err = CompiledModel::new(&model, &ModelConfig::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid state model: jacobian is 3×3 with 5 entries for 5 positions, expected 3×3, and has an entry at (7, 0)"
    );
    let mut model = fixtures::valve_cylinder();
    model.rhs.pop();
    let err = CompiledModel::new(&model, &ModelConfig::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid state model: 3 states but 2 right-hand sides"
    );
}

#[test]
fn time_switches_are_stop_times_and_state_switches_are_events() {
    let mut model = fixtures::valve_cylinder();
    let mut switch = |value: &str, at: Option<&str>, origin: &str| algebra::SwitchingFunction {
        value: model.pool.parse(value).expect("parses"),
        at: at.map(|at| model.pool.parse(at).expect("parses")),
        origin: origin.to_owned(),
    };
    let events = vec![
        switch("t - 0.01", Some("0.01"), "ramp start"),
        switch("Pa - Ps", None, "relief"),
        switch("t - 1e9*Ca", Some("1e9*Ca"), "derived"),
    ];
    model.events = events;
    for backend in BACKENDS {
        let m = compiled(&model, backend);
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        assert_eq!((m.n_events(), m.n_stop_times()), (1, 2));
        assert_eq!(m.event_origins(), ["relief"]);
        assert_eq!(m.stop_time_origins(), ["ramp start", "derived"]);
        let mut times = [0.0; 2];
        m.stop_times(&p, &mut times, &mut ws)
            .expect("lengths match");
        assert_eq!(times, [0.01, 1e9 * p[7]]);
        let mut g = [0.0];
        m.events(0.0, &[3e6, 0.0, 0.0], &p, &mut g, &mut ws)
            .expect("lengths match");
        assert_eq!(g, [3e6 - 14e6]);
        assert!(m.stop_times(&p, &mut [0.0; 3], &mut ws).is_err());
    }
}

#[test]
fn reciprocals_of_parameters_are_hoisted() {
    let model = fixtures::valve_cylinder();
    for backend in BACKENDS {
        let m = CompiledModel::new(&model, &ModelConfig::with_backend(backend))
            .expect("the fixture compiles");
        let exact = compiled(&model, backend);
        // `/Ca` and `/Im` in the RHS wait for the state; `A/Im` in the Jacobian does not.
        assert_eq!(
            m.parameter_names()[exact.parameter_names().len()..],
            ["1/Ca", "1/Im"]
        );
        let mut ws = m.workspace();
        let p = parameters(&m, &mut ws);
        assert_eq!(p[8..], [1.0 / p[7], 1.0 / p[6]]);
        let mut ws_exact = exact.workspace();
        let p_exact = parameters(&exact, &mut ws_exact);
        for (t, x) in [(0.03, [5e6, 0.2, 0.01]), (0.5, [1.5e7, -0.1, 0.3])] {
            let (mut fast, mut slow) = ([0.0; 3], [0.0; 3]);
            m.rhs(t, &x, &p, &mut fast, &mut ws).expect("lengths match");
            exact
                .rhs(t, &x, &p_exact, &mut slow, &mut ws_exact)
                .expect("lengths match");
            for (a, b) in fast.iter().zip(&slow) {
                // a·(1/c) against a/c: at most a couple of units in the last place.
                assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
            }
            assert_ne!(fast, [0.0; 3]);
        }
    }
}

/// A tableau of the Dormand–Prince shape with made-up coefficients (the real one belongs to
/// `solve`; the `design` crate tests it): what this test checks is that the fused code computes
/// exactly what the data says, in the order it says.
fn test_tableau() -> crate::FusedTableau {
    let stage = |node, prefix: &[(usize, f64)], split_first, last| crate::FusedStage {
        node,
        prefix: prefix.to_vec(),
        split_first,
        last,
    };
    crate::FusedTableau {
        stages: vec![
            stage(Some(0.3), &[], false, (0, 0.3)),
            stage(Some(0.4), &[(0, 0.1)], true, (1, 0.3)),
            stage(Some(0.7), &[(0, 0.2), (1, -0.6)], false, (2, 1.1)),
            stage(
                Some(0.9),
                &[(0, 1.5), (1, -2.25), (2, 1.75)],
                false,
                (3, -0.1),
            ),
            stage(
                None,
                &[(0, 0.5), (1, -1.0), (2, 0.75), (3, 0.5)],
                false,
                (4, 0.25),
            ),
            stage(
                None,
                &[(0, 0.125), (2, 0.375), (3, 0.25), (4, 0.125)],
                false,
                (5, 0.125),
            ),
        ],
        error_prefix: vec![(0, 1e-3), (2, -2e-3), (3, 3e-3), (4, -1e-3), (5, 5e-4)],
        error_last: (6, -5e-4),
    }
}

/// The stage sums the tableau data states, evaluated with six `rhs` calls.
fn dopri5_by_calls(
    m: &CompiledModel,
    tableau: &crate::FusedTableau,
    (t, h, t_right): (f64, f64, f64),
    x: &[f64],
    p: &[f64],
    (rtol, atol): (&[f64], &[f64]),
    ws: &mut Workspace,
) -> Vec<f64> {
    let n = x.len();
    let mut k1 = vec![0.0; n];
    m.rhs(t, x, p, &mut k1, ws).expect("lengths match");
    let mut k = vec![k1];
    let weighted = |terms: &[(usize, f64)], k: &[Vec<f64>], i: usize| {
        let sum = terms
            .iter()
            .map(|&(j, a)| a * k[j][i])
            .reduce(|s, term| s + term)
            .unwrap_or(0.0);
        h * sum
    };
    let mut y1 = Vec::new();
    for row in &tableau.stages {
        let point: Vec<f64> = (0..n)
            .map(|i| {
                let base = match &row.prefix[..] {
                    [] => x[i],
                    [(j, a)] if row.split_first => x[i] + (h * a) * k[*j][i],
                    terms => x[i] + weighted(terms, &k, i),
                };
                base + (h * row.last.1) * k[row.last.0][i]
            })
            .collect();
        let time = row.node.map_or(t_right, |c| t + c * h);
        let mut stage = vec![0.0; n];
        m.rhs(time, &point, p, &mut stage, ws)
            .expect("lengths match");
        y1 = point;
        k.push(stage);
    }
    let mut sum = 0.0;
    for i in 0..n {
        let (j, e) = tableau.error_last;
        let err = weighted(&tableau.error_prefix, &k, i) + (h * e) * k[j][i];
        let sk = atol[i] + rtol[i] * x[i].abs().max(y1[i].abs());
        let r = err / sk;
        sum += r * r;
    }
    let mut out: Vec<f64> = k[1..].concat();
    out.extend_from_slice(&y1);
    out.push(sum);
    out
}

#[test]
fn fused_dopri5_stages_match_six_rhs_calls_bit_for_bit() {
    let model = fixtures::valve_cylinder();
    let tableau = test_tableau();
    let with_tableau = |backend| ModelConfig {
        fused_stages: Some(tableau.clone()),
        ..ModelConfig::with_backend(backend)
    };
    let jit = CompiledModel::new(&model, &with_tableau(Backend::Jit)).unwrap();
    let interp = CompiledModel::new(&model, &with_tableau(Backend::Interpreter)).unwrap();
    let without = CompiledModel::new(&model, &ModelConfig::with_backend(Backend::Jit)).unwrap();
    assert!(jit.has_dopri5_stages());
    assert!(!without.has_dopri5_stages());
    assert!(!interp.has_dopri5_stages());
    let mut ws = jit.workspace();
    let p = parameters(&jit, &mut ws);
    let (rtol, atol) = ([1e-6, 1e-7, 1e-6], [1e-9, 1e-9, 1e-12]);
    let mut out = vec![0.0; 7 * 3 + 1];
    // Before, on and after the spool ramp's corners, with t_right just left of a corner.
    for (t, h, x) in [
        (0.0, 1e-3, [0.0, 0.0, 0.0]),
        (0.009, 1e-3, [1e5, 0.01, 0.0]),
        (0.03, 2.5e-4, [5e6, 0.2, 0.01]),
        (0.059, 1e-3, [1.5e7, -0.1, 0.3]),
    ] {
        let t_right = if (t + h - 0.06f64).abs() < 1e-12 {
            0.06f64.next_down()
        } else {
            t + h
        };
        let mut k1 = [0.0; 3];
        jit.rhs(t, &x, &p, &mut k1, &mut ws).unwrap();
        assert!(
            jit.dopri5_stages((t, h, t_right), &x, &k1, &p, (&rtol, &atol), &mut out)
                .unwrap()
        );
        let expected = dopri5_by_calls(
            &jit,
            &tableau,
            (t, h, t_right),
            &x,
            &p,
            (&rtol, &atol),
            &mut ws,
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&out), bits(&expected), "t = {t}");
    }
    // Wrong lengths are errors, and a model without the fused step says so.
    let err = jit.dopri5_stages(
        (0.0, 1e-3, 1e-3),
        &[0.0; 2],
        &[0.0; 3],
        &p,
        (&rtol, &atol),
        &mut out,
    );
    assert!(err.is_err());
    let mut ws_i = interp.workspace();
    let p_i = parameters(&interp, &mut ws_i);
    let none = interp.dopri5_stages(
        (0.0, 1e-3, 1e-3),
        &[0.0; 3],
        &[0.0; 3],
        &p_i,
        (&rtol, &atol),
        &mut out,
    );
    assert_eq!(none.ok(), Some(false));
}

#[test]
fn a_tableau_of_the_wrong_shape_is_refused() {
    let model = fixtures::valve_cylinder();
    let mut tableau = test_tableau();
    tableau.stages[2].prefix.push((3, 0.5));
    let config = ModelConfig {
        fused_stages: Some(tableau),
        ..ModelConfig::with_backend(Backend::Jit)
    };
    let err = CompiledModel::new(&model, &config).map(|_| ()).unwrap_err();
    assert!(err.to_string().contains("stage 4 reads stage 3"), "{err}");
    let mut short = test_tableau();
    short.stages.pop();
    let config = ModelConfig {
        fused_stages: Some(short),
        ..ModelConfig::with_backend(Backend::Jit)
    };
    assert!(CompiledModel::new(&model, &config).is_err());
}
