//! Parallel sweeps over one simulator: point order and bits independent of the thread count,
//! failures delivered as results, cancellation between chunks, a failing sink stops the sweep.

mod common;

use design::{
    RunInput, Simulator, SimulatorConfig, SweepError, SweepObserver, SweepOptions, Unobserved,
    run_points,
};
use std::sync::atomic::{AtomicUsize, Ordering};

fn input(k: usize) -> RunInput {
    // Point 7 has no valid friction: its run fails, and the sweep goes on.
    let kf = if k == 7 {
        f64::NAN
    } else {
        1.0e3 + 50.0 * k as f64
    };
    RunInput::new(0.1).with_points(21).with_parameter("Kf", kf)
}

/// The bits of the last row of each run (or the error text).
fn summaries(simulator: &Simulator, threads: usize, chunk: usize) -> Vec<(usize, String)> {
    let indices: Vec<usize> = (0..40).collect();
    let mut got = Vec::new();
    let outcome = run_points(
        simulator,
        &indices,
        input,
        |_, _, result| match result {
            Ok(sim) => {
                let last = sim.rows().last().map(<[f64]>::to_vec).unwrap_or_default();
                let bits: Vec<String> = last.iter().map(|v| format!("{:x}", v.to_bits())).collect();
                (bits.join(","), true)
            }
            Err(e) => (format!("error: {e}"), false),
        },
        |k, text| {
            got.push((k, text));
            Ok::<(), std::convert::Infallible>(())
        },
        &SweepOptions {
            threads: Some(threads),
            chunk,
        },
        &Unobserved,
    )
    .expect("the sweep runs");
    assert_eq!(outcome.completed, 40);
    assert_eq!(outcome.failed, 1);
    assert!(!outcome.cancelled);
    got
}

#[test]
fn results_come_in_point_order_and_equal_for_one_and_two_threads() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let one = summaries(&simulator, 1, 16);
    let two = summaries(&simulator, 2, 7);
    assert_eq!(one, two);
    assert_eq!(
        one.iter().map(|(k, _)| *k).collect::<Vec<_>>(),
        (0..40).collect::<Vec<_>>()
    );
    assert!(one[7].1.contains("parameter `Kf` = NaN"), "{}", one[7].1);
    assert!(!one[8].1.starts_with("error"));
}

/// Stops after the first chunk it sees finish.
struct StopAfter(AtomicUsize, usize);

impl SweepObserver for StopAfter {
    fn point_done(&self, _index: usize, _succeeded: bool) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed) >= self.1
    }
}

#[test]
fn a_cancelled_sweep_delivers_the_points_it_finished() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let indices: Vec<usize> = (0..40).collect();
    let observer = StopAfter(AtomicUsize::new(0), 10);
    let mut delivered = Vec::new();
    let outcome = run_points(
        &simulator,
        &indices,
        input,
        |_, _, result| ((), result.is_ok()),
        |k, ()| {
            delivered.push(k);
            Ok::<(), std::convert::Infallible>(())
        },
        &SweepOptions {
            threads: Some(2),
            chunk: 5,
        },
        &observer,
    )
    .expect("the sweep runs");
    assert!(outcome.cancelled);
    assert_eq!(outcome.completed, 10);
    assert_eq!(delivered, (0..10).collect::<Vec<_>>());
}

#[test]
fn a_failing_sink_stops_the_sweep_with_its_error() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let indices: Vec<usize> = (0..40).collect();
    let mut seen = 0;
    let result = run_points(
        &simulator,
        &indices,
        input,
        |_, _, result| ((), result.is_ok()),
        |k, ()| {
            seen += 1;
            if k == 3 { Err("disk full") } else { Ok(()) }
        },
        &SweepOptions {
            threads: Some(2),
            chunk: 8,
        },
        &Unobserved,
    );
    assert!(matches!(result, Err(SweepError::Sink("disk full"))));
    assert_eq!(seen, 4);
}

#[test]
fn summary_rows_have_the_points_values_metrics_and_errors() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let layout = design::SummaryLayout::new(
        &simulator,
        vec![("Kf".into(), "kg·s^-1".into())],
        &["Xm_dot".into(), "Pa".into()],
        design::MetricsConfig::default(),
    )
    .expect("a layout");
    let header = layout.header();
    assert!(header.starts_with("point,Kf [kg·s^-1],status,Xm_dot.final_value [m·s^-1],"));
    assert!(header.contains(",Xm_dot.rise_time [s],"));
    assert!(header.contains(",Pa.overshoot_percent [%],"));
    assert!(header.ends_with(",error\n"));
    let n_fields = header.split(',').count();

    let good = simulator.run(&RunInput::new(0.5).with_parameter("Kf", 1570.0));
    let (row, ok) = layout.row(3, &[1570.0], &good);
    assert!(ok);
    let fields: Vec<&str> = row.trim_end().split(',').collect();
    assert_eq!(fields.len(), n_fields, "{row}");
    assert_eq!(&fields[..3], ["3", "1570", "ok"]);
    let v_final: f64 = fields[3].parse().expect("a number");
    assert!((v_final - 0.0687).abs() < 1e-3, "{v_final}");
    assert_eq!(*fields.last().expect("an error field"), "");

    let bad = simulator.run(&RunInput::new(0.5).with_parameter("Kf", f64::NAN));
    let (row, ok) = layout.row(4, &[f64::NAN], &bad);
    assert!(!ok);
    assert!(row.starts_with("4,NaN,failed,,"), "{row}");
    assert!(
        row.trim_end()
            .ends_with("\"parameter `Kf` = NaN is not a finite number\""),
        "{row}"
    );

    let unknown = design::SummaryLayout::new(
        &simulator,
        Vec::new(),
        &["Xm".into()],
        design::MetricsConfig::default(),
    );
    assert!(unknown.is_err());
}
