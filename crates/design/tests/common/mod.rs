//! Shared by the design crate's integration tests: the book's valve–cylinder model.
#![allow(dead_code)]

/// The shipped example `examples/valve_cylinder_load.hbm` (Fig. 5.12d).
pub(crate) const VALVE_CYLINDER: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/valve_cylinder_load.hbm"
));

/// Model text to its reduced state model.
pub(crate) fn state_model(text: &str) -> algebra::StateModel {
    let graph = model::build_source("test.hbm", text).expect("the model builds");
    let causal = causality::assign(&graph);
    assert!(causal.is_valid());
    let set = algebra::derive(&graph, &causal).expect("the model derives");
    algebra::reduce(&set).expect("the model reduces")
}

/// The bits of every number of a run: times, rows and states.
pub(crate) fn bits(sim: &design::Simulation) -> Vec<u64> {
    let mut out: Vec<u64> = sim.times.iter().map(|t| t.to_bits()).collect();
    out.extend(sim.values.iter().map(|v| v.to_bits()));
    out.extend(sim.trajectory.states.iter().map(|v| v.to_bits()));
    out
}
