//! One simulation through the `design` crate's [`Simulator`](design::Simulator): compile the
//! derived model once and run it once (the CLI's `simulate`).

use crate::Derived;
pub use design::{Column, FUSE_AFTER_CALLS, SimulateError, Simulation, SimulationConfig};

/// Compile `derived`'s state model and simulate it once.
///
/// To run one model many times, build a [`design::Simulator`] instead: it compiles once.
pub fn simulate(derived: &Derived, config: &SimulationConfig) -> Result<Simulation, SimulateError> {
    let simulator = design::Simulator::new(&derived.state, &config.simulator_config())?;
    simulator.run(&config.run_input())
}
