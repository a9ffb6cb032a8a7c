//! Diagnostic: where hydrobond Dopri5's error at rtol 1e-6 comes from. The spool input
//! `ramp(t, 10 ms, 50 ms, 0, 2 mm)` has corners at 10 and 60 ms that neither library is told
//! about; this solves the same model in three pieces split at the corners (each a fresh solve
//! from the previous piece's end state) and compares with the reference.
//!
//! Run: `cargo run --release --example kink_probe`.

use hydrobond_bench_diffsol::{Equations, Hand, Run, Setup, accuracy, reference};

struct AsRhs<'a>(&'a Hand, &'a [f64]);

impl solve::Rhs for AsRhs<'_> {
    fn n_states(&self) -> usize {
        2
    }
    fn eval(&self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), solve::RhsError> {
        self.0.rhs(t, x, self.1, dxdt);
        Ok(())
    }
}

fn main() {
    let setup = Setup::new();
    let reference = reference(&setup);
    let hand = Hand::new(&setup);
    let rhs = AsRhs(&hand, &setup.p);
    let config = solve::Config::with_tolerances(1e-6, 1e-9);
    let one =
        solve::solve(&rhs, &setup.x0, &setup.grid, solve::Solver::Dopri5, &config).expect("solves");
    let (mut states, mut x, mut calls) = (setup.x0.clone(), setup.x0.clone(), 0);
    // Grid indices of 0, 10, 60 and 500 ms.
    for (a, b) in [(0, 10), (10, 60), (60, setup.grid.len() - 1)] {
        let piece = solve::solve(&rhs, &x, &setup.grid[a..=b], solve::Solver::Dopri5, &config)
            .expect("solves");
        calls += piece.stats.rhs_calls;
        states.extend_from_slice(&piece.states[2..]);
        x = piece.final_state().expect("final state").to_vec();
    }
    let run = |states, rhs_calls| Run {
        states,
        rhs_calls,
        jac_calls: 0,
        steps: 0,
        rejected: 0,
    };
    for (label, r) in [
        (
            "one solve over 0–0.5 s",
            run(one.states, one.stats.rhs_calls),
        ),
        ("split at 10 and 60 ms", run(states, calls)),
    ] {
        let acc = accuracy(&r, &reference);
        println!(
            "hydrobond Dopri5 rtol 1e-6, {label}: {} RHS calls, max error v {:.1e}, Pa {:.1e} (t ≥ 0.1 s: {:.1e}, {:.1e})",
            r.rhs_calls, acc.max_rel[0], acc.max_rel[1], acc.late_rel[0], acc.late_rel[1]
        );
    }
}
