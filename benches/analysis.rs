//! The analysis verbs' costs.
//!
//! - `linearize_valve_cylinder`: model text → steady state → `A, B, C, D` and the modes of the
//!   valve–cylinder example (what `hydrobond linearize` does after reading the file), against
//!   the baseline `text_to_simulator`: model text → a compiled `design::Simulator` (what
//!   `hydrobond simulate` does before integrating).
//! - `bode_line`: 1 000 frequencies of a lumped hydraulic line of 25 segments (51 states) on
//!   its linear model, the Hessenberg method (`LinearModel::frequency_response`), against the
//!   baseline of one dense complex LU of `jωI − A` per frequency (nalgebra). Target ≤ 50 ms.
//!
//! Run with `cargo bench --bench analysis`.

#[path = "../tests/common/lumped_line.rs"]
mod lumped_line;

use criterion::{Criterion, criterion_group, criterion_main};
use hydrobond::analysis::{Analysis, AnalysisConfig, LinearModel, log_frequencies};
use lumped_line::{LineParameters, lumped_line};
use nalgebra::{Complex, DMatrix, DVector};
use std::hint::black_box;
use std::time::Duration;

const VALVE_CYLINDER: &str = include_str!("../examples/valve_cylinder_load.hbm");

fn linearize_from_text(text: &str) -> LinearModel {
    let derived = hydrobond::derive_source("valve_cylinder_load.hbm", text).expect("derives");
    let config = AnalysisConfig {
        input_dimensions: derived.equations.input_dimensions.clone(),
        ..AnalysisConfig::default()
    };
    let analysis = Analysis::new(&derived.state, &config).expect("compiles");
    let point = analysis.steady().expect("a steady state");
    let linear = analysis
        .linearize(&point, &["Xv".into()], &["Xm_dot".into(), "Pa".into()])
        .expect("linearises");
    let modes = linear.modes().expect("modes");
    assert_eq!(modes.modes.len(), 1);
    linear
}

fn linearize(c: &mut Criterion) {
    let mut group = c.benchmark_group("linearize_valve_cylinder");
    group.sample_size(30);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(5));
    group.bench_function("text_to_simulator", |b| {
        b.iter(|| {
            let derived =
                hydrobond::derive_source("valve_cylinder_load.hbm", black_box(VALVE_CYLINDER))
                    .expect("derives");
            hydrobond::design::Simulator::new(&derived.state, &Default::default())
                .expect("compiles")
        })
    });
    group.bench_function("text_to_linear_model_and_modes", |b| {
        b.iter(|| linearize_from_text(black_box(VALVE_CYLINDER)))
    });
    group.finish();
}

/// The 25-segment line's linear model at its steady state (the inflow on), input the inflow,
/// output the far-end pressure.
fn line_model() -> LinearModel {
    let g = lumped_line(
        25,
        LineParameters {
            c: 1e-13,
            r: 1e9,
            i: 1e6,
            r_load: 1e10,
            q_in: 1e-4,
        },
    );
    let causal = hydrobond::causality::assign(&g);
    let set = hydrobond::algebra::derive(&g, &causal).expect("the line derives");
    let model = hydrobond::algebra::reduce(&set).expect("the line reduces");
    assert_eq!(model.states.len(), 51);
    let analysis = Analysis::new(&model, &AnalysisConfig::default()).expect("compiles");
    let point = analysis.steady().expect("a steady state");
    let output = model.states.last().expect("states").name.clone();
    analysis
        .linearize(&point, &["Qin".into()], &[output])
        .expect("linearises")
}

/// The baseline: `c·(jωI − A)⁻¹·b + d` by a dense complex LU at every frequency.
fn dense_response(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &DVector<f64>,
    d: f64,
    omega: f64,
) -> Complex<f64> {
    let n = a.nrows();
    let m = DMatrix::from_fn(n, n, |r, k| {
        Complex::new(-a[(r, k)], if r == k { omega } else { 0.0 })
    });
    let rhs = b.map(|v| Complex::new(v, 0.0));
    let z = m.lu().solve(&rhs).expect("regular");
    z.iter()
        .zip(c.iter())
        .map(|(z, c)| z * *c)
        .sum::<Complex<f64>>()
        + d
}

fn bode(c: &mut Criterion) {
    let linear = line_model();
    let output = linear.outputs[0].name.clone();
    let frequencies = log_frequencies(0.1, 1000.0, 1000).expect("a range");
    let a = linear.a.to_dmatrix();
    let b = DVector::from_fn(a.nrows(), |r, _| linear.b.values[r][0]);
    let cv = DVector::from_fn(a.nrows(), |k, _| linear.c.values[0][k]);
    let d = linear.d.values[0][0];
    // The two methods agree before either is timed.
    let response = linear
        .frequency_response("Qin", &output, &frequencies)
        .expect("a response");
    for (p, &f) in response.points.iter().zip(&frequencies).step_by(97) {
        let g = dense_response(&a, &b, &cv, d, 2.0 * std::f64::consts::PI * f);
        assert!(
            (Complex::new(p.real, p.imag) - g).norm() <= 1e-9 * g.norm(),
            "{f} Hz"
        );
    }
    let mut group = c.benchmark_group("bode_line_51_states_1000_frequencies");
    group.sample_size(20);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(5));
    group.bench_function("dense_lu_per_frequency", |bench| {
        bench.iter(|| {
            frequencies
                .iter()
                .map(|&f| dense_response(&a, &b, &cv, d, 2.0 * std::f64::consts::PI * f))
                .fold(0.0, |s, g| s + g.norm())
        })
    });
    group.bench_function("hessenberg", |bench| {
        bench.iter(|| {
            linear
                .frequency_response("Qin", black_box(&output), black_box(&frequencies))
                .expect("a response")
        })
    });
    group.finish();
}

criterion_group!(benches, linearize, bode);
criterion_main!(benches);
