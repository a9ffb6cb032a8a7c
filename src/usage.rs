//! The CLI's usage rules, shared by its verbs: clap's own errors in the house format and exit
//! code, plain numbers refused where a unit is needed, and the size limit of one run's output.
//!
//! Everything here is checked before a verb writes anything or allocates a run's output.

use hydrobond::expr::units::Dimension;
use std::io::Write;
use std::process::ExitCode;

/// Parse the command line with clap, keeping the README's contract: `--help` and `--version`
/// print to stdout and exit 0; every other clap error (an unknown verb or option, a missing
/// argument, a value that does not parse) goes to stderr, each line prefixed `hydrobond: `,
/// and exits 2.
pub(crate) fn parse<T: clap::Parser>() -> Result<T, ExitCode> {
    use clap::error::ErrorKind;
    let error = match T::try_parse() {
        Ok(cli) => return Ok(cli),
        Err(error) => error,
    };
    let text = error.render().to_string();
    match error.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = std::io::stdout().lock().write_all(text.as_bytes());
            Err(ExitCode::SUCCESS)
        }
        _ => {
            let mut stderr = std::io::stderr().lock();
            for line in text.lines().filter(|l| !l.trim().is_empty()) {
                let _ = writeln!(stderr, "hydrobond: {line}");
            }
            Err(ExitCode::from(2))
        }
    }
}

/// What people call a quantity of `dimension`, for messages (`a pressure`).
pub(crate) fn quantity_name(dimension: Dimension) -> Option<&'static str> {
    const NAMES: [(Dimension, &str); 14] = [
        (Dimension::PRESSURE, "a pressure"),
        (Dimension::VOLUME_FLOW, "a volume flow rate"),
        (Dimension::VOLUME, "a volume"),
        (Dimension::AREA, "an area"),
        (Dimension::LENGTH, "a length"),
        (Dimension::TIME, "a time"),
        (Dimension::MASS, "a mass"),
        (Dimension::VELOCITY, "a velocity"),
        (Dimension::ACCELERATION, "an acceleration"),
        (Dimension::FORCE, "a force"),
        (Dimension::ENERGY, "a torque or an energy"),
        (Dimension::FREQUENCY, "an angular speed or a frequency"),
        (Dimension::DENSITY, "a density"),
        (Dimension::POWER, "a power"),
    ];
    NAMES.iter().find(|(d, _)| *d == dimension).map(|(_, n)| *n)
}

/// The error for `NAME=VALUE` given as a plain number where `NAME` has a dimension: a plain
/// number would be read in SI units, which is rarely what a user who copies a value from the
/// model file means (`B = 1035 MPa` in the file, `--param B=1035` on the command line).
/// `unit` is the unit the model writes the name in, or the SI unit.
///
/// A plain `0` is not an error: it is the same in every unit.
pub(crate) fn plain_number(
    option: &str,
    name: &str,
    value: &str,
    dimension: Dimension,
    unit: &str,
) -> String {
    let what = quantity_name(dimension).map_or_else(
        || format!("has the dimension {dimension}"),
        |q| format!("is {q}"),
    );
    format!(
        "{option} {name}={value}: {name} {what}; did you mean `{name}={value} {unit}`? \
         A number without a unit is taken only for a dimensionless value; write the unit \
         (`{name}={value} {si}` for SI)",
        si = dimension
    )
}

/// The default most output points of one `simulate` run (`--max-points` raises it).
pub(crate) const DEFAULT_MAX_POINTS: usize = 1_000_000;

/// The default most memory one `simulate` run's output may take, in MiB (`--max-memory`
/// raises it).
pub(crate) const DEFAULT_MAX_MEMORY_MIB: u64 = 2048;

/// What a run's output of `points` times costs in memory, in bytes, before it is allocated:
/// the grid, the trajectory's states, the output columns (8 bytes each), the CSV text (about
/// 24 bytes a number) and the plot (about 40 bytes a plotted number).
pub(crate) fn output_bytes(points: usize, states: usize, columns: usize, plotted: usize) -> u128 {
    let per_point = 8 * (2 + states + columns) + 24 * (1 + columns) + 40 * plotted;
    points as u128 * per_point as u128
}

/// Check `points` against the limits before anything is allocated; the error says the limit
/// and how to raise it.
pub(crate) fn check_output_size(
    points: usize,
    bytes: u128,
    max_points: usize,
    max_memory_mib: u64,
) -> Result<(), String> {
    if points > max_points {
        return Err(format!(
            "--points {points}: more than the limit of {max_points} output points; lower \
             --points, or raise the limit with --max-points {points}"
        ));
    }
    let mib = bytes.div_ceil(1 << 20);
    if mib > u128::from(max_memory_mib) {
        return Err(format!(
            "--points {points}: the output would take about {mib} MiB, more than the limit of \
             {max_memory_mib} MiB; lower --points, or raise the limit with --max-memory {mib}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plain_pressure_suggests_the_model_unit() {
        let message = plain_number("--param", "B", "1035", Dimension::PRESSURE, "MPa");
        assert!(
            message.contains("B is a pressure; did you mean `B=1035 MPa`?"),
            "{message}"
        );
    }

    #[test]
    fn output_size_limits_name_the_way_to_raise_them() {
        let bytes = output_bytes(100_000_000, 4, 20, 4);
        let error = check_output_size(100_000_000, bytes, DEFAULT_MAX_POINTS, 2048);
        assert!(
            error.is_err_and(|e| e.contains("--max-points 100000000")),
            "points"
        );
        let error = check_output_size(100_000_000, bytes, usize::MAX, 2048);
        assert!(error.is_err_and(|e| e.contains("--max-memory")), "memory");
        assert_eq!(
            check_output_size(501, output_bytes(501, 4, 20, 4), 1000, 1),
            Ok(())
        );
    }
}
