//! Integrator benchmarks (being written).
fn main() {}
