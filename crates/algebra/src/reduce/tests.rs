//! The reduced models against the textbook equations, by numeric evaluation at seeded random
//! points (never by comparing strings).

use crate::fixtures::{self, Fixture, Rng, close, eval, point};
use crate::{DeriveConfig, PositionRequest, StateKind, StateModel, reduce};
use graph::ElementKind::*;
use graph::{Law, Signal, SignalSource};
use std::collections::BTreeMap;

/// `Fixture` → state model, through the book's strokes.
fn model(f: &Fixture) -> StateModel {
    reduce(&f.derive()).unwrap()
}

/// `dx/dt` of state `name` at `at`.
fn rate(m: &StateModel, name: &str, at: &BTreeMap<String, f64>) -> f64 {
    let i = m
        .state_index(name)
        .unwrap_or_else(|| panic!("no state {name}"));
    eval(m, m.rhs[i], at)
}

/// Mass–spring–damper: a force F on a mass m with a damper b and a spring of compliance Ck
/// (stiffness 1/Ck), all on one 1-junction (common velocity v).
fn mass_spring_damper() -> Fixture {
    let mut f = Fixture::new();
    f.param("m", 2.0)
        .param("b", 0.5)
        .param("Ck", 0.01)
        .input("F", "sine(t, 1, 2, 0, 0)");
    f.law("Fin", EffortSource, Law::Source, "F")
        .el("J", OneJunction)
        .law("mass", Inertia, Law::Inertance, "m")
        .law("damper", Resistor, Law::EffortOfFlow, "b*v")
        .law("spring", Capacitor, Law::Capacitance, "Ck");
    f.bond("b1", "Fin", "J", "F", "v", "J")
        .bond("b2", "J", "mass", "Fm", "v", "mass")
        .bond("b3", "J", "damper", "Fb", "v", "J")
        .bond("b4", "J", "spring", "Fk", "v", "J");
    f
}

#[test]
fn mass_spring_damper_is_the_textbook_one() {
    let f = mass_spring_damper();
    let config = DeriveConfig {
        positions: vec![PositionRequest {
            element: "mass".into(),
            name: "x".into(),
        }],
    };
    let m = reduce(&f.derive_with(&config)).unwrap();
    assert_eq!(m.state_names(), ["v", "Fk", "x"]);
    let mut rng = Rng::new(11);
    for _ in 0..50 {
        let (v, fk, x, force) = (
            rng.uniform(-3.0, 3.0),
            rng.uniform(-50.0, 50.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-10.0, 10.0),
        );
        let (mass, b, ck) = (
            rng.uniform(0.5, 5.0),
            rng.uniform(0.0, 2.0),
            rng.uniform(1e-3, 1e-1),
        );
        let at = point(
            &m,
            &[
                ("v", v),
                ("Fk", fk),
                ("x", x),
                ("F", force),
                ("m", mass),
                ("b", b),
                ("Ck", ck),
            ],
        );
        // m·dv/dt = F − b·v − Fk, dFk/dt = v/Ck (Fk = k·x with k = 1/Ck), dx/dt = v.
        assert!(close(
            rate(&m, "v", &at),
            (force - b * v - fk) / mass,
            1e-12
        ));
        assert!(close(rate(&m, "Fk", &at), v / ck, 1e-12));
        assert!(close(rate(&m, "x", &at), v, 1e-12));
    }
}

/// Series RLC driven by a voltage V: common current i through R, L and C.
#[test]
fn series_rlc_is_the_textbook_one() {
    let mut f = Fixture::new();
    f.param("R", 10.0)
        .param("L", 1e-3)
        .param("C", 1e-6)
        .input("V", "step(t, 0, 0, 12)");
    f.law("Vs", EffortSource, Law::Source, "V")
        .el("J", OneJunction)
        .law("Rr", Resistor, Law::EffortOfFlow, "R*i")
        .law("Ll", Inertia, Law::Inertance, "L")
        .law("Cc", Capacitor, Law::Capacitance, "C");
    f.bond("b1", "Vs", "J", "V", "i", "J")
        .bond("b2", "J", "Rr", "VR", "i", "J")
        .bond("b3", "J", "Ll", "VL", "i", "Ll")
        .bond("b4", "J", "Cc", "VC", "i", "J");
    let m = model(&f);
    assert_eq!(m.state_names(), ["i", "VC"]);
    let mut rng = Rng::new(12);
    for _ in 0..50 {
        let (i, vc, v) = (
            rng.uniform(-1.0, 1.0),
            rng.uniform(-20.0, 20.0),
            rng.uniform(-20.0, 20.0),
        );
        let (r, l, c) = (
            rng.uniform(1.0, 100.0),
            rng.uniform(1e-4, 1e-2),
            rng.uniform(1e-7, 1e-5),
        );
        let at = point(
            &m,
            &[("i", i), ("VC", vc), ("V", v), ("R", r), ("L", l), ("C", c)],
        );
        // L·di/dt = V − R·i − VC, C·dVC/dt = i.
        assert!(close(rate(&m, "i", &at), (v - r * i - vc) / l, 1e-12));
        assert!(close(rate(&m, "VC", &at), i / c, 1e-12));
    }
}

/// §7.5 reduced: the seed's test equations for Fig. 5.12d.
#[test]
fn valve_cylinder_load_reduces_to_the_books_state_equations() {
    let m = model(&fixtures::valve_cylinder_load());
    assert_eq!(m.state_names(), ["Xm_dot", "Pa"]);
    assert_eq!(m.states[0].kind, StateKind::InertiaFlow);
    assert_eq!(m.states[1].kind, StateKind::CapacitorEffort);
    assert!(m.implicit.is_empty() && m.algebraic_loops.is_empty() && m.eliminations.is_empty());
    let mut rng = Rng::new(13);
    for _ in 0..50 {
        let (v, pa, xv) = (
            rng.uniform(-0.5, 0.5),
            rng.uniform(-20e6, 20e6),
            rng.uniform(-2e-3, 2e-3),
        );
        let at = point(&m, &[("Xm_dot", v), ("Pa", pa), ("xv", xv)]);
        let p = |n: &str| at[n];
        let dp = p("SP") - pa;
        let ca = p("V0") / p("B");
        let qs = p("K") * xv * dp.signum() * dp.abs().sqrt();
        assert!(close(rate(&m, "Pa", &at), (qs - p("A") * v) / ca, 1e-12));
        assert!(close(
            rate(&m, "Xm_dot", &at),
            (p("A") * pa - p("Kf") * v) / p("Im"),
            1e-12
        ));
    }
}

/// §7.4 with the chamber volume moving with the piston: `C = (V0 + A·Xm)/B` reads the piston
/// position through a displacement signal, and the pressure state obeys the book's
/// `dPa/dt = B/V(Xm)·(Qs − Qa)`.
#[test]
fn modulated_chamber_capacitance_gives_b_over_v_of_x() {
    let mut f = fixtures::cylinder_load();
    f.param("V0", 2.5e-4).param("B", 1.4e9);
    let ca = f.graph.element_by_name("Ca").unwrap();
    let law = f.graph.exprs.parse("(V0 + A*Xm)/B").unwrap();
    let element = f.graph.element_mut(ca).unwrap();
    element.law = Some(Law::Capacitance(law));
    element.modulated = true;
    let b6 = f.graph.bond_by_name("b6").unwrap();
    f.graph
        .add_signal(Signal {
            name: "Xm".into(),
            source: SignalSource::Displacement(b6),
            target: ca,
        })
        .unwrap();
    let f = {
        // `Ca` is now an expression, not a parameter: drop the parameter by rebuilding the graph.
        let mut g = f;
        let json = serde_json::to_value(&g.graph).unwrap();
        let mut json = json;
        json["parameters"].as_object_mut().unwrap().remove("Ca");
        g.graph = serde_json::from_value(json).unwrap();
        g
    };
    let m = model(&f);
    assert_eq!(m.state_names(), ["Xm_dot", "Pa", "Xm"]);
    assert_eq!(m.states[2].kind, StateKind::Displacement);
    let mut rng = Rng::new(14);
    for _ in 0..50 {
        let (v, pa, x, qs) = (
            rng.uniform(-0.5, 0.5),
            rng.uniform(0.0, 2e7),
            rng.uniform(0.0, 0.2),
            rng.uniform(0.0, 1e-3),
        );
        let at = point(&m, &[("Xm_dot", v), ("Pa", pa), ("Xm", x), ("Qs", qs)]);
        let p = |n: &str| at[n];
        let volume = p("V0") + p("A") * x;
        assert!(close(
            rate(&m, "Pa", &at),
            p("B") / volume * (qs - p("A") * v),
            1e-12
        ));
        assert!(close(rate(&m, "Xm", &at), v, 1e-12));
    }
}

/// Two masses rigidly coupled through a TF, the second with viscous friction: the second
/// inertia is in derivative causality (stroke at its 1-junction).
fn two_inertias_through_tf() -> Fixture {
    let mut f = Fixture::new();
    f.param("I1", 2.0)
        .param("I2", 30.0)
        .param("K", 0.1)
        .param("b2", 4.0)
        .input("F", "0");
    f.law("Fin", EffortSource, Law::Source, "F")
        .el("J1a", OneJunction)
        .law("I1", Inertia, Law::Inertance, "I1")
        .law("tf", Transformer, Law::Modulus, "K")
        .el("J1b", OneJunction)
        .law("I2", Inertia, Law::Inertance, "I2")
        .law("R2", Resistor, Law::EffortOfFlow, "b2*v2");
    f.bond("b1", "Fin", "J1a", "F", "v1", "J1a")
        .bond("b2", "J1a", "I1", "F1", "v1", "I1")
        .bond("b3", "J1a", "tf", "E1", "v1", "J1a")
        .bond("b4", "tf", "J1b", "E2", "v2", "tf")
        .bond("b5", "J1b", "I2", "F2", "v2", "J1b")
        .bond("b6", "J1b", "R2", "Fr", "v2", "J1b");
    f
}

/// Book TF convention: `E2 = K·E1`, `Q1 = K·Q2`, so `v2 = v1/K` and the force on the first mass
/// is `E1 = E2/K`: the effective inertia on `v1` is `I1 + I2/K²` (the textbook `m1 + n²·m2`
/// with `n = 1/K`), and the friction seen on `v1` is `b2/K²`.
#[test]
fn rigidly_coupled_inertias_give_one_state_with_the_effective_inertia() {
    let set = two_inertias_through_tf().derive();
    insta::assert_snapshot!(set.to_string(), @r"
    source Fin:     F = F(t)
    I1:             v1 = 1/I1 ∫ F1 dt + v1(0)
    I2:             F2 = I2*dv2/dt
    R2:             Fr = b2*v2
    tf:             E1 = E2/K
                    v2 = v1/K
    1-junction J1a: F1 = F - E1
    1-junction J1b: E2 = F2 + Fr

    8 power variables, 8 equations
    ");
    let m = reduce(&set).unwrap();
    assert_eq!(m.state_names(), ["v1"]);
    assert_eq!(m.eliminations.len(), 1, "{:?}", m.eliminations);
    let line = &m.eliminations[0];
    assert!(
        line.starts_with("I2 is rigidly tied to I1 through TF tf: effective inertia "),
        "{line}"
    );
    assert!(line.ends_with(" on state v1"), "{line}");
    let effective_text = &line["I2 is rigidly tied to I1 through TF tf: effective inertia ".len()
        ..line.len() - " on state v1".len()];
    let mut pool = expr::ExprPool::new();
    let effective = pool.parse(effective_text).unwrap();
    let mut rng = Rng::new(15);
    for _ in 0..50 {
        let (v1, force) = (rng.uniform(-2.0, 2.0), rng.uniform(-10.0, 10.0));
        let (i1, i2, k, b2) = (
            rng.uniform(0.5, 5.0),
            rng.uniform(0.5, 50.0),
            rng.uniform(0.05, 3.0),
            rng.uniform(0.0, 5.0),
        );
        let at = point(
            &m,
            &[
                ("v1", v1),
                ("F", force),
                ("I1", i1),
                ("I2", i2),
                ("K", k),
                ("b2", b2),
            ],
        );
        let inertia = i1 + i2 / (k * k);
        assert!(close(
            rate(&m, "v1", &at),
            (force - b2 * v1 / (k * k)) / inertia,
            1e-12
        ));
        assert!(close(
            pool.eval_map(effective, &at).unwrap(),
            inertia,
            1e-12
        ));
        // The eliminated inertia's effort is I2·dv2/dt with dv2/dt = (dv1/dt)/K.
        let f2 = eval(&m, m.output("F2").unwrap().value, &at);
        assert!(close(f2, i2 * rate(&m, "v1", &at) / k, 1e-12));
    }
}

/// Two capacitances on one 0-junction: the second is in derivative causality and the state
/// sees `C1 + C2`.
#[test]
fn parallel_capacitances_add() {
    let mut f = Fixture::new();
    f.param("C1", 1e-12).param("C2", 3e-12).input("Q", "0");
    f.law("Qin", FlowSource, Law::Source, "Q")
        .el("J0", ZeroJunction)
        .law("C1", Capacitor, Law::Capacitance, "C1")
        .law("C2", Capacitor, Law::Capacitance, "C2");
    f.bond("b1", "Qin", "J0", "P", "Q", "Qin")
        .bond("b2", "J0", "C1", "P", "Q1", "J0")
        .bond("b3", "J0", "C2", "P", "Q2", "C2");
    let m = model(&f);
    assert_eq!(m.state_names(), ["P"]);
    assert_eq!(m.eliminations.len(), 1);
    assert!(
        m.eliminations[0].starts_with("C2 is rigidly tied to C1: effective capacitance "),
        "{}",
        m.eliminations[0]
    );
    let at = point(&m, &[("P", 1e6), ("Q", 2e-4)]);
    assert!(close(rate(&m, "P", &at), 2e-4 / 4e-12, 1e-12));
}

/// Resistors only between junctions: Se → 1-junction with R1 → 0-junction with R2 and R3 to
/// ground, no storage. SCAP leaves a loop (`q1 → e1 → e0 → q2 → q1`); it is linear and solved.
fn resistor_divider() -> Fixture {
    let mut f = Fixture::new();
    f.param("E", 10.0)
        .param("R1", 3.0)
        .param("R2", 6.0)
        .param("R3", 2.0);
    f.law("Se", EffortSource, Law::Source, "E")
        .el("J1", OneJunction)
        .law("R1", Resistor, Law::FlowOfEffort, "e1/R1")
        .el("J0", ZeroJunction)
        .law("R2", Resistor, Law::EffortOfFlow, "R2*q2")
        .law("R3", Resistor, Law::FlowOfEffort, "e0/R3");
    f.bond("b1", "Se", "J1", "E", "q1", "J1")
        .bond("b2", "J1", "R1", "e1", "q1", "R1")
        .bond("b3", "J1", "J0", "e0", "q1", "J1")
        .bond("b4", "J0", "R2", "e0", "q2", "J0")
        .bond("b5", "J0", "R3", "e0", "q3", "R3");
    f
}

#[test]
fn linear_algebraic_loop_is_solved_symbolically() {
    let m = model(&resistor_divider());
    assert!(m.states.is_empty() && m.implicit.is_empty());
    assert_eq!(m.algebraic_loops.len(), 1, "{:?}", m.algebraic_loops);
    assert!(
        m.algebraic_loops[0].starts_with("linear algebraic loop in "),
        "{}",
        m.algebraic_loops[0]
    );
    let mut rng = Rng::new(16);
    for _ in 0..50 {
        let (e, r1, r2, r3) = (
            rng.uniform(-10.0, 10.0),
            rng.uniform(0.1, 10.0),
            rng.uniform(0.1, 10.0),
            rng.uniform(0.1, 10.0),
        );
        let at = point(&m, &[("E", e), ("R1", r1), ("R2", r2), ("R3", r3)]);
        // By hand: R2 ∥ R3 in series with R1.
        let parallel = r2 * r3 / (r2 + r3);
        let q1 = e / (r1 + parallel);
        let e0 = q1 * parallel;
        let out = |n: &str| eval(&m, m.output(n).unwrap().value, &at);
        assert!(close(out("q1"), q1, 1e-10));
        assert!(close(out("e0"), e0, 1e-10));
        assert!(close(out("e1"), e - e0, 1e-10));
        assert!(close(out("q2"), e0 / r2, 1e-10));
        assert!(close(out("q3"), e0 / r3, 1e-10));
    }
}

/// Two orifices in series with no volume between: Se → 1-junction with R1 (`q = K1·ssqrt(dp1)`)
/// → 0-junction with R2 (`q2 = K2·ssqrt(p0)`, whose causality wants `p0` from `q2`).
fn series_orifices() -> Fixture {
    let mut f = Fixture::new();
    f.param("Ps", 1e7).param("K1", 2e-5).param("K2", 3e-5);
    f.law("Se", EffortSource, Law::Source, "Ps")
        .el("J1", OneJunction)
        .law("R1", Resistor, Law::FlowOfEffort, "K1*ssqrt(dp1)")
        .el("J0", ZeroJunction)
        .law("R2", Resistor, Law::FlowOfEffort, "K2*ssqrt(p0)");
    f.bond("b1", "Se", "J1", "Ps", "q", "J1")
        .bond("b2", "J1", "R1", "dp1", "q", "R1")
        .bond("b3", "J1", "J0", "p0", "q", "J1")
        .bond("b4", "J0", "R2", "p0", "q2", "J0");
    f
}

#[test]
fn nonlinear_loop_is_kept_implicit_with_a_correct_jacobian() {
    let set = series_orifices().derive();
    assert!(
        set.to_string()
            .contains("R2:            q2 = K2*ssqrt(p0)    (implicit: solved numerically for p0)"),
        "{set}"
    );
    let m = reduce(&set).unwrap();
    assert_eq!(m.implicit.len(), 1);
    assert!(
        m.algebraic_loops[0].starts_with("nonlinear algebraic loop in "),
        "{}",
        m.algebraic_loops[0]
    );
    let block = &m.implicit[0];
    // Torn to one unknown: dp1 = Ps - p0, q = K1*ssqrt(dp1), q2 = q, and R2's law is the
    // residual `q2 - K2*ssqrt(p0)` in p0 alone.
    assert_eq!(block.unknowns, ["p0"]);
    assert_eq!(block.elements, ["R1", "R2", "J1", "J0"]);
    assert_eq!(
        m.pool.display(block.residuals[0]).to_string(),
        "K1*ssqrt(Ps - p0) - K2*ssqrt(p0)"
    );
    // ∂g/∂z against central differences, at random points away from the kinks of ssqrt.
    let n = block.unknowns.len();
    let dense = block.jacobian.dense();
    let mut rng = Rng::new(17);
    for _ in 0..20 {
        let mut at = point(&m, &[]);
        for u in &block.unknowns {
            at.insert(u.clone(), rng.uniform(1e5, 5e6));
        }
        for (j, u) in block.unknowns.iter().enumerate() {
            let h = 1e-6 * at[u].abs();
            let mut plus = at.clone();
            let mut minus = at.clone();
            *plus.get_mut(u).unwrap() += h;
            *minus.get_mut(u).unwrap() -= h;
            for i in 0..n {
                let fd = (eval(&m, block.residuals[i], &plus)
                    - eval(&m, block.residuals[i], &minus))
                    / (2.0 * h);
                let exact = eval(&m, dense[i * n + j], &at);
                assert!(close(exact, fd, 1e-5), "∂g{i}/∂{u}: {exact} vs {fd}");
            }
        }
    }
    // Newton with that Jacobian finds the hand solution p0 = Ps·K1²/(K1² + K2²).
    let mut at = point(&m, &[("p0", 1e6)]);
    for _ in 0..60 {
        let g: Vec<f64> = block.residuals.iter().map(|r| eval(&m, *r, &at)).collect();
        let jac: Vec<f64> = dense.iter().map(|d| eval(&m, *d, &at)).collect();
        let step = solve_dense(jac, g, n);
        for (u, s) in block.unknowns.iter().zip(step) {
            *at.get_mut(u).unwrap() -= s;
        }
    }
    let (ps, k1, k2) = (1e7, 2e-5, 3e-5);
    let p0 = ps * k1 * k1 / (k1 * k1 + k2 * k2);
    assert!(close(at["p0"], p0, 1e-9), "{} vs {p0}", at["p0"]);
    assert!(close(
        eval(&m, m.output("q").unwrap().value, &at),
        k2 * p0.sqrt(),
        1e-9
    ));
}

/// Solve `a·x = b` by Gaussian elimination with partial pivoting (test helper).
fn solve_dense(mut a: Vec<f64>, mut b: Vec<f64>, n: usize) -> Vec<f64> {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))
            .unwrap();
        for j in 0..n {
            a.swap(k * n + j, p * n + j);
        }
        b.swap(k, p);
        for r in k + 1..n {
            let f = a[r * n + k] / a[k * n + k];
            for j in k..n {
                a[r * n + j] -= f * a[k * n + j];
            }
            b[r] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k * n + j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k * n + k];
    }
    x
}

/// `∂f/∂x` of the Fig. 5.12d model (with the position state) against central differences.
#[test]
fn valve_cylinder_load_jacobian_matches_finite_differences() {
    let config = DeriveConfig {
        positions: vec![PositionRequest {
            element: "Im".into(),
            name: "Xm".into(),
        }],
    };
    let m = reduce(&fixtures::valve_cylinder_load().derive_with(&config)).unwrap();
    let n = m.states.len();
    assert_eq!(n, 3);
    // Structure: dv/dt reads v and Pa, dPa/dt reads v and Pa, dXm/dt reads v.
    assert_eq!(m.jacobian.pattern, [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0)]);
    let dense = m.jacobian.dense();
    let mut rng = Rng::new(18);
    for _ in 0..30 {
        let values = [
            ("Xm_dot", rng.uniform(-0.5, 0.5)),
            ("Pa", rng.uniform(1e6, 1.2e7)),
            ("Xm", rng.uniform(0.0, 0.1)),
            ("xv", rng.uniform(-2e-3, 2e-3)),
        ];
        let at = point(&m, &values);
        for (j, s) in m.states.iter().enumerate() {
            let h = 1e-6 * at[&s.name].abs().max(1e-3);
            let mut plus = at.clone();
            let mut minus = at.clone();
            *plus.get_mut(&s.name).unwrap() += h;
            *minus.get_mut(&s.name).unwrap() -= h;
            for i in 0..n {
                let fd = (eval(&m, m.rhs[i], &plus) - eval(&m, m.rhs[i], &minus)) / (2.0 * h);
                let exact = eval(&m, dense[i * n + j], &at);
                assert!(close(exact, fd, 1e-6), "∂f{i}/∂{}: {exact} vs {fd}", s.name);
            }
        }
    }
}

#[test]
fn initial_values_default_to_zero_and_can_be_overridden() {
    let set = fixtures::valve_cylinder_load().derive();
    let config = crate::ReduceConfig {
        initial: [("Pa".to_string(), 5e6)].into(),
        ..Default::default()
    };
    let m = crate::reduce_with(&set, &config).unwrap();
    assert_eq!(m.pool.const_value(m.states[0].initial), Some(0.0));
    assert_eq!(m.pool.const_value(m.states[1].initial), Some(5e6));
    let config = crate::ReduceConfig {
        initial: [("Px".to_string(), 1.0)].into(),
        ..Default::default()
    };
    let err = crate::reduce_with(&set, &config).unwrap_err();
    assert_eq!(
        err.to_string(),
        "`Px` is not a variable of the model, so it is not a state; the states are Xm_dot, Pa"
    );
}

/// The printed state models: the book's Fig. 5.12d (its seed test equations), the motor of
/// §7.3, the rigidly coupled inertias and the two orifices.
#[test]
fn printed_state_models() {
    let m = model(&fixtures::valve_cylinder_load());
    insta::assert_snapshot!(m.to_string(), @r"
    dXm_dot/dt = (A*Pa - Kf*Xm_dot)/Im
    dPa/dt = (K*xv*ssqrt(SP - Pa) - A*Xm_dot)/Ca
    event: t = 0 (from `ramp(t, 0, 0.05, 0, 0.002)`)
    event: t - 0.05 = 0 (from `ramp(t, 0, 0.05, 0, 0.002)`)
    ");
    let m = model(&fixtures::induction_motor());
    insta::assert_snapshot!(m.to_string(), @r"
    dwx/dt = (Kw*(E*K - wx) - Kf*wx - To)/Ix
    dTo/dt = (wx - wo)/Ck
    ");
    let m = model(&two_inertias_through_tf());
    insta::assert_snapshot!(m.to_string(), @r"
    dv1/dt = (F - b2*v1/K^2)/(I1 + I2/K^2)
    note: I2 is rigidly tied to I1 through TF tf: effective inertia I1 + I2/K^2 on state v1
    ");
    let m = model(&series_orifices());
    insta::assert_snapshot!(m.to_string(), @r"
    implicit block 1 in p0:
      0 = K1*ssqrt(Ps - p0) - K2*ssqrt(p0)
    note: nonlinear algebraic loop in q, p0, dp1, q2 (elements R1, R2, J1, J0) kept implicit in p0: g(z, x, u, p) = 0, solved by Newton in the compiled RHS
    ");
    assert_eq!(
        m.execution_order,
        [vec!["Ps"], vec!["q", "p0", "dp1", "q2"]]
    );
}

/// The motor of §7.3 against the seed's derived equations, numerically.
#[test]
fn induction_motor_reduces_to_the_derived_equations() {
    let m = model(&fixtures::induction_motor());
    let mut rng = Rng::new(19);
    for _ in 0..50 {
        let (wx, to, wo) = (
            rng.uniform(0.0, 200.0),
            rng.uniform(-50.0, 50.0),
            rng.uniform(0.0, 200.0),
        );
        let at = point(&m, &[("wx", wx), ("To", to), ("wo", wo)]);
        let p = |n: &str| at[n];
        // Sω = K·E, Ti = Kw·(Sω − ωx), Tx = Ti − Kf·ωx − To; ωk = ωx − ωo.
        let ti = p("Kw") * (p("K") * p("E") - wx);
        assert!(close(
            rate(&m, "wx", &at),
            (ti - p("Kf") * wx - to) / p("Ix"),
            1e-12
        ));
        assert!(close(rate(&m, "To", &at), (wx - wo) / p("Ck"), 1e-12));
        assert!(close(
            eval(&m, m.output("i").unwrap().value, &at),
            p("K") * ti,
            1e-12
        ));
    }
}

#[test]
fn state_model_serde_round_trip() {
    let m = model(&fixtures::valve_cylinder_load());
    let json = serde_json::to_string(&m).unwrap();
    let back: StateModel = serde_json::from_str(&json).unwrap();
    assert_eq!(back.to_string(), m.to_string());
    assert_eq!(serde_json::to_string(&back).unwrap(), json);
}

/// The loop and derivative-causality cases through the public pipeline (`causality::assign`,
/// `derive`, `reduce`): SCAP may choose other R forms than the fixtures, so the models are
/// compared numerically with the fixtures' at random points.
#[test]
fn scap_strokes_give_the_same_models() {
    for (name, f, states) in [
        ("divider", resistor_divider(), vec![]),
        ("orifices", series_orifices(), vec![]),
        ("two inertias", two_inertias_through_tf(), vec!["v1"]),
        ("mass-spring-damper", mass_spring_damper(), vec!["v", "Fk"]),
    ] {
        let causal = causality::assign(&f.graph);
        assert!(causal.is_valid(), "{name}: {}", causal.report());
        let ours = reduce(&crate::derive(&f.graph, &causal).unwrap()).unwrap();
        let book = model(&f);
        assert_eq!(ours.state_names(), states, "{name}");
        assert_eq!(ours.implicit.len(), book.implicit.len(), "{name}");
        let mut rng = Rng::new(20);
        for _ in 0..20 {
            let mut values: Vec<(&str, f64)> = ours
                .states
                .iter()
                .map(|s| (s.name.as_str(), rng.uniform(-1.0, 1.0)))
                .collect();
            values.push(("F", rng.uniform(-5.0, 5.0)));
            if name == "orifices" {
                values.push(("p0", rng.uniform(1e5, 9e6)));
            }
            let at = point(&ours, &values);
            for (a, b) in ours.rhs.iter().zip(&book.rhs) {
                assert!(
                    close(eval(&ours, *a, &at), eval(&book, *b, &at), 1e-10),
                    "{name}"
                );
            }
            for (a, b) in ours.outputs.iter().zip(&book.outputs) {
                assert!(
                    close(eval(&ours, a.value, &at), eval(&book, b.value, &at), 1e-10),
                    "{name}: {}",
                    a.name
                );
            }
        }
    }
}

/// A capacitance straight across an effort source is in derivative causality with its effort
/// set by the input alone: its flow is `C·du/dt`, through `expr`'s derivative of the ramp.
#[test]
fn capacitance_across_a_source_follows_the_inputs_derivative() {
    let mut f = Fixture::new();
    f.param("C", 2e-3)
        .param("R", 50.0)
        .input("u", "ramp(t, 0, 2, 0, 10)");
    f.law("Se", EffortSource, Law::Source, "u")
        .el("J0", ZeroJunction)
        .law("Cx", Capacitor, Law::Capacitance, "C")
        .law("Rx", Resistor, Law::FlowOfEffort, "u/R");
    f.bond("b1", "Se", "J0", "u", "q", "J0")
        .bond("b2", "J0", "Cx", "u", "qc", "Cx")
        .bond("b3", "J0", "Rx", "u", "qr", "Rx");
    let m = model(&f);
    assert!(m.states.is_empty());
    assert_eq!(
        m.eliminations,
        [
            "C Cx is in derivative causality with its effort set by the inputs alone: it adds no state"
        ]
    );
    for (t, slope) in [(1.0, 5.0), (3.0, 0.0)] {
        let u = if t < 2.0 { 5.0 * t } else { 10.0 };
        let at = point(&m, &[("t", t), ("u", u)]);
        let q = eval(&m, m.output("q").unwrap().value, &at);
        assert!(close(q, 2e-3 * slope + u / 50.0, 1e-12), "t = {t}: {q}");
    }
}

/// A nonlinear spring `Fk = k·q + k3·q³` keeps its generalised displacement `q` as the state.
#[test]
fn nonlinear_spring_keeps_a_displacement_state() {
    let mut f = Fixture::new();
    f.param("m", 2.0)
        .param("b", 0.5)
        .param("k", 100.0)
        .param("k3", 4e4)
        .input("F", "0");
    f.law("Fin", EffortSource, Law::Source, "F")
        .el("J", OneJunction)
        .law("mass", Inertia, Law::Inertance, "m")
        .law("damper", Resistor, Law::EffortOfFlow, "b*v")
        .law(
            "spring",
            Capacitor,
            Law::EffortOfDisplacement,
            "k*q + k3*q^3",
        );
    f.bond("b1", "Fin", "J", "F", "v", "J")
        .bond("b2", "J", "mass", "Fm", "v", "mass")
        .bond("b3", "J", "damper", "Fb", "v", "J")
        .bond("b4", "J", "spring", "Fk", "v", "J");
    let set = f.derive();
    let text = set.to_string();
    assert!(
        text.contains("spring:       Fk = k*q_spring + k3*q_spring^3\n"),
        "{text}"
    );
    assert!(
        text.contains("              q_spring = ∫ v dt + q_spring(0)\n"),
        "{text}"
    );
    assert!(
        text.ends_with("5 power variables, 5 equations (+1 auxiliary)\n"),
        "{text}"
    );
    let m = reduce(&set).unwrap();
    assert_eq!(m.state_names(), ["v", "q_spring"]);
    assert_eq!(m.states[1].kind, StateKind::GeneralisedDisplacement);
    let mut rng = Rng::new(21);
    for _ in 0..20 {
        let (v, q, force) = (
            rng.uniform(-1.0, 1.0),
            rng.uniform(-0.1, 0.1),
            rng.uniform(-5.0, 5.0),
        );
        let at = point(&m, &[("v", v), ("q_spring", q), ("F", force)]);
        let spring = 100.0 * q + 4e4 * q.powi(3);
        assert!(close(
            rate(&m, "v", &at),
            (force - 0.5 * v - spring) / 2.0,
            1e-12
        ));
        assert!(close(rate(&m, "q_spring", &at), v, 1e-12));
    }
}

/// A lumped hydraulic line of `n` segments with its own parameters per segment:
/// Sf → 0(C0) → 1(R0, I0) → 0(C1) → … → 0(Cn) → R load.
fn line(n: usize) -> Fixture {
    let mut f = Fixture::new();
    f.input("Qin", "0").param("Rload", 1.0).param("C0", 1.0);
    f.law("src", FlowSource, Law::Source, "Qin")
        .el("P0", ZeroJunction)
        .law("C0", Capacitor, Law::Capacitance, "C0");
    f.bond("in", "src", "P0", "P0", "Qin", "src")
        .bond("c0", "P0", "C0", "P0", "qc0", "P0");
    for k in 0..n {
        let (q, p, next) = (format!("Q{k}"), format!("P{k}"), format!("P{}", k + 1));
        let (r, i, c) = (format!("R{k}"), format!("I{k}"), format!("C{}", k + 1));
        f.param(&r, 1.0).param(&i, 1.0).param(&c, 1.0);
        f.el(&q, OneJunction)
            .law(&r, Resistor, Law::EffortOfFlow, &format!("{r}*{q}"))
            .law(&i, Inertia, Law::Inertance, &i)
            .el(&next, ZeroJunction)
            .law(&c, Capacitor, Law::Capacitance, &c);
        f.bond(&format!("a{k}"), &p, &q, &p, &q, &q)
            .bond(&format!("r{k}"), &q, &r, &format!("pr{k}"), &q, &q)
            .bond(&format!("i{k}"), &q, &i, &format!("pi{k}"), &q, &i)
            .bond(&format!("b{k}"), &q, &next, &next, &q, &q)
            .bond(
                &format!("c{}", k + 1),
                &next,
                &c,
                &next,
                &format!("qc{}", k + 1),
                &next,
            );
    }
    f.law("load", Resistor, Law::FlowOfEffort, &format!("P{n}/Rload"));
    f.bond(
        "out",
        &format!("P{n}"),
        "load",
        &format!("P{n}"),
        "qload",
        "load",
    );
    f
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// Lines of 1 to 6 segments through the public pipeline: SCAP's strokes are the book's,
    /// and every right-hand side is the hand-written lumped-line equation at a random point.
    #[test]
    fn lumped_lines_reduce_to_the_line_equations(n in 1usize..7, seed in 1u64..u64::MAX) {
        let f = line(n);
        let causal = causality::assign(&f.graph);
        let book = f.strokes();
        for (b, _) in f.graph.bonds() {
            proptest::prop_assert_eq!(causal.stroke(b), Some(book.end(b)));
        }
        let m = reduce(&crate::derive(&f.graph, &causal).unwrap()).unwrap();
        proptest::prop_assert_eq!(m.states.len(), 2 * n + 1);
        proptest::prop_assert_eq!(m.jacobian.nnz(), 1 + 5 * n);
        let mut rng = Rng::new(seed);
        let mut values: Vec<(String, f64)> = vec![("Qin".into(), rng.uniform(-1.0, 1.0)), ("Rload".into(), rng.uniform(0.5, 2.0))];
        for k in 0..=n {
            values.push((format!("P{k}"), rng.uniform(-1.0, 1.0)));
            values.push((format!("C{k}"), rng.uniform(0.5, 2.0)));
            if k < n {
                values.push((format!("Q{k}"), rng.uniform(-1.0, 1.0)));
                values.push((format!("R{k}"), rng.uniform(0.5, 2.0)));
                values.push((format!("I{k}"), rng.uniform(0.5, 2.0)));
            }
        }
        let pairs: Vec<(&str, f64)> = values.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        let at = point(&m, &pairs);
        let v = |name: String| at[&name];
        let q = |k: usize| if k < n { v(format!("Q{k}")) } else { v(format!("P{n}")) / v("Rload".into()) };
        for k in 0..=n {
            let inflow = if k == 0 { v("Qin".into()) } else { q(k - 1) };
            let expected = (inflow - q(k)) / v(format!("C{k}"));
            let pressure = format!("P{k}");
            proptest::prop_assert!(close(rate(&m, &pressure, &at), expected, 1e-12));
            if k < n {
                let drive = v(format!("P{k}")) - v(format!("R{k}")) * q(k) - v(format!("P{}", k + 1));
                let flow = format!("Q{k}");
                let (got, want) = (rate(&m, &flow, &at), drive / v(format!("I{k}")));
                proptest::prop_assert!(close(got, want, 1e-12));
            }
        }
    }
}

/// Two orifices feeding a line inertance: the loop is torn to `p0`, the state's right-hand side
/// reads the unknown, and `∂f/∂x + ∂f/∂z·dz/dx` (from `unknown_jacobian` and the block's
/// `∂g/∂z`, `∂g/∂x`) matches central differences of the Newton-solved right-hand side.
#[test]
fn implicit_block_gives_the_total_jacobian() {
    let mut f = Fixture::new();
    f.param("Ps", 1e7)
        .param("Pt", 1e5)
        .param("K1", 2e-5)
        .param("K2", 3e-5)
        .param("L", 1e8);
    f.law("Se", EffortSource, Law::Source, "Ps")
        .el("J1", OneJunction)
        .law("R1", Resistor, Law::FlowOfEffort, "K1*ssqrt(dp1)")
        .el("J0", ZeroJunction)
        .law("R2", Resistor, Law::FlowOfEffort, "K2*ssqrt(p0)")
        .el("J1b", OneJunction)
        .law("L", Inertia, Law::Inertance, "L")
        .law("Tank", EffortSource, Law::Source, "Pt");
    f.bond("b1", "Se", "J1", "Ps", "q", "J1")
        .bond("b2", "J1", "R1", "dp1", "q", "R1")
        .bond("b3", "J1", "J0", "p0", "q", "J1")
        .bond("b4", "J0", "R2", "p0", "q2", "J0")
        .bond("b5", "J0", "J1b", "p0", "ql", "J1b")
        .bond("b6", "J1b", "L", "pl", "ql", "L")
        .bond("b7", "J1b", "Tank", "Pt", "ql", "J1b");
    let m = model(&f);
    assert_eq!(m.state_names(), ["ql"]);
    assert_eq!(m.implicit.len(), 1);
    let block = &m.implicit[0];
    assert_eq!(block.unknowns, ["p0"]);
    assert_eq!(m.jacobian.nnz(), 0);
    assert_eq!(m.unknown_jacobian.pattern, [(0, 0)]);
    // Newton on the block for a given ql; then f(ql).
    let solve = |ql: f64| {
        let mut at = point(&m, &[("ql", ql), ("p0", 5e6)]);
        for _ in 0..50 {
            let g = eval(&m, block.residuals[0], &at);
            let dg = eval(&m, block.jacobian.values[0], &at);
            *at.get_mut("p0").unwrap() -= g / dg;
        }
        at
    };
    for ql in [-2e-4, 1e-5, 3e-4] {
        let at = solve(ql);
        let h = 1e-9;
        let fd =
            (eval(&m, m.rhs[0], &solve(ql + h)) - eval(&m, m.rhs[0], &solve(ql - h))) / (2.0 * h);
        let dfdz = eval(&m, m.unknown_jacobian.values[0], &at);
        let dgdz = eval(&m, block.jacobian.values[0], &at);
        let dgdx = eval(&m, block.state_jacobian.get(0, 0).unwrap(), &at);
        let total = -dfdz * dgdx / dgdz;
        assert!(close(total, fd, 1e-5), "ql = {ql}: {total} vs {fd}");
    }
}

/// Two inertias on one 1-junction (no TF): the second is rigidly tied to the first and the
/// effective inertia is the plain sum.
#[test]
fn inertias_on_one_junction_add() {
    let mut f = Fixture::new();
    f.param("I1", 1.0)
        .param("I2", 2.0)
        .param("C1", 3.0)
        .input("F", "0");
    f.law("Fin", EffortSource, Law::Source, "F")
        .el("J1", OneJunction)
        .law("I1", Inertia, Law::Inertance, "I1")
        .law("I2", Inertia, Law::Inertance, "I2")
        .law("C1", Capacitor, Law::Capacitance, "C1");
    f.bond("b1", "Fin", "J1", "F", "v", "J1")
        .bond("b2", "J1", "I1", "F1", "v", "I1")
        .bond("b3", "J1", "I2", "F2", "v", "J1")
        .bond("b4", "J1", "C1", "Fc", "v", "J1");
    let m = model(&f);
    assert_eq!(m.state_names(), ["v", "Fc"]);
    assert_eq!(
        m.eliminations,
        ["I2 is rigidly tied to I1: effective inertia I1 + I2 on state v"]
    );
    let err = crate::AlgebraError::SecondDerivative {
        element: "I3".into(),
        variable: "v3".into(),
    };
    assert!(
        err.to_string()
            .starts_with("I3 is in derivative causality but `v3` depends on another")
    );
}
