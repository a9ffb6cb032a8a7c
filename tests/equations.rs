//! End-to-end: the book's Chapter 5 systems from `examples/*.hbm` through to their equation
//! sets (one equation per power variable, the book's order and signs) and reduced state models.
//!
//! Each snapshot was checked against the book's text (seed-bondgraphs.md §7) term by term and
//! sign by sign before it was accepted. Names are ASCII: `Xm_dot` is the book's Ẋm, `dPv` its
//! ΔPv, `w…` its ω…. Errata of the book noted where they touch an equation:
//! - §5.5.2 (Fig. 5.10): "causal bar being away from Im" for the Rf equation reads "away from
//!   Rf"; `Ff = Kf*Xm_dot` is the resistance form the strokes give.
//! - §5.5.4 (Fig. 5.12d): the OCR loses `|ΔPv|^0.5` in the Rv law; `ssqrt(dPv)` is
//!   `sgn(ΔPv)·|ΔPv|^0.5` as eq. 5.3 and eq. 7.20 write it.
//! - Fig. 5.7: the effort labels of b4 and b6 are illegible (`F`, `F1` are the seed's guesses),
//!   and the OCR's `Fo` on b8 is taken as `Fa`.

use std::path::PathBuf;

fn derive(name: &str) -> hydrobond::Derived {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    match hydrobond::derive_file(&path) {
        Ok(derived) => derived,
        Err(error) => panic!("{name}: {error}"),
    }
}

fn both_forms(name: &str) -> String {
    let d = derive(name);
    format!("{}\n{}", d.equations, d.state)
}

#[test]
fn inertia_load_fig_5_10() {
    insta::assert_snapshot!(both_forms("inertia_load.hbm"));
}

#[test]
fn detailed_cylinder_fig_5_7() {
    insta::assert_snapshot!(both_forms("cylinder_detailed.hbm"));
}

#[test]
fn induction_motor_fig_5_8() {
    insta::assert_snapshot!(both_forms("induction_motor.hbm"));
}

#[test]
fn cylinder_load_fig_5_5e() {
    insta::assert_snapshot!(both_forms("cylinder_load.hbm"));
}

#[test]
fn valve_cylinder_load_fig_5_12d() {
    insta::assert_snapshot!(both_forms("valve_cylinder_load.hbm"));
}

/// Every example's equation count equals its distinct power variables (seed §9.1).
#[test]
fn every_power_variable_is_the_object_of_one_equation() {
    for (name, n) in [
        ("inertia_load.hbm", 4),
        ("cylinder_detailed.hbm", 10),
        ("induction_motor.hbm", 12),
        ("cylinder_load.hbm", 8),
        ("valve_cylinder_load.hbm", 10),
    ] {
        let d = derive(name);
        let check = d.equations.check().expect("complete equation set");
        assert_eq!(check.power_variables, n, "{name}");
        assert_eq!(check.power_equations, n, "{name}");
    }
}

/// The derivative-causality example reduces to one inertial state with the effective inertia.
#[test]
fn rigidly_coupled_inertias_reduce_to_one_state() {
    let d = derive("diagnostics/derivative_causality.hbm");
    assert_eq!(d.state.states.len(), 1, "{}", d.state);
    assert_eq!(d.state.eliminations.len(), 1, "{}", d.state);
    assert!(
        d.state.eliminations[0].contains("I2"),
        "{:?}",
        d.state.eliminations
    );
}

/// The algebraic-loop example (the pump node of §8.4 without capacitance) is nonlinear (the
/// relief valve's `if`, the load valve's square root): it is reported and kept implicit.
#[test]
fn pump_node_loop_is_kept_implicit() {
    let d = derive("diagnostics/algebraic_loop.hbm");
    assert!(!d.state.algebraic_loops.is_empty(), "{}", d.state);
    insta::assert_snapshot!(d.state.to_string());
}

/// The dimension of every power variable of Fig. 5.12d follows from the model's units.
#[test]
fn valve_cylinder_load_variables_carry_si_dimensions() {
    use hydrobond::expr::units::Dimension;
    let d = derive("valve_cylinder_load.hbm");
    let dims = d.equations.dimensions();
    for (name, dim) in [
        ("SP", Dimension::PRESSURE),
        ("dPv", Dimension::PRESSURE),
        ("Pa", Dimension::PRESSURE),
        ("Qs", Dimension::VOLUME_FLOW),
        ("Qc", Dimension::VOLUME_FLOW),
        ("Qa", Dimension::VOLUME_FLOW),
        ("Fa", Dimension::FORCE),
        ("Ff", Dimension::FORCE),
        ("Fm", Dimension::FORCE),
        ("Xm_dot", Dimension::VELOCITY),
        (
            "Ca",
            Dimension::VOLUME.checked_div(Dimension::PRESSURE).unwrap(),
        ),
    ] {
        assert_eq!(dims.get(name), Some(&dim), "{name}: {dims:?}");
    }
}
