//! The fixed-width text form of a [`CausalityReport`]: what `hydrobond check MODEL` prints.

use crate::causal_graph::Causality;
use crate::report::{
    AlgebraicLoop, CausalityReport, Conflict, ConflictKind, LoopChoice, OverriddenPreference,
    StorageKind,
};
use graph::RPreference;
use std::fmt::{self, Display, Formatter, Write as _};

/// A name split into its text and its trailing number, so `b2` sorts before `b10`.
fn natural_key(name: &str) -> (&str, u64, &str) {
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (text, number) = name.split_at(name.len() - digits);
    (text, number.parse().unwrap_or(u64::MAX), name)
}

impl Display for CausalityReport {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        writeln!(f, "causality of {} bonds", self.bonds.len())?;
        writeln!(f)?;
        // Rows in natural order of bond name (b2 before b10), so chain-declared models read in
        // the book's bond order; the JSON form keeps bond index order.
        let mut ordered: Vec<_> = self.bonds.iter().collect();
        ordered.sort_by(|a, b| natural_key(&a.bond).cmp(&natural_key(&b.bond)));
        let bond_rows = ordered.into_iter().map(|b| {
            vec![
                b.bond.clone(),
                format!("{} → {}", b.from, b.to),
                b.stroke_at.clone(),
                b.effort_set_by.clone(),
                b.basis.clone(),
            ]
        });
        let header = [
            "bond",
            "power (from → to)",
            "stroke at",
            "effort set by",
            "basis",
        ];
        write_table(f, &header, bond_rows)?;
        writeln!(f)?;
        if self.storage.is_empty() {
            writeln!(f, "storage: none")?;
        } else {
            let storage_rows = self.storage.iter().map(|s| {
                vec![
                    s.element.clone(),
                    match s.kind {
                        StorageKind::C => "C".to_string(),
                        StorageKind::I => "I".to_string(),
                    },
                    s.bond.clone(),
                    causality_text(s.causality).to_string(),
                    s.tied_to.clone().unwrap_or_else(|| "-".to_string()),
                    if s.path.is_empty() {
                        "-".to_string()
                    } else {
                        path_text(&s.path)
                    },
                ]
            });
            let header = ["storage", "kind", "bond", "causality", "tied to", "path"];
            write_table(f, &header, storage_rows)?;
        }
        writeln!(f)?;
        write_loops(f, &self.algebraic_loops)?;
        write_overridden(f, &self.overridden_preferences)?;
        write_conflicts(f, &self.conflicts)?;
        writeln!(f)?;
        write_summary(f, self)
    }
}

/// A path alternating element, bond, element, … as `Se1 -b1- J0 -b2- Se2`.
pub(crate) fn path_text(path: &[String]) -> String {
    let mut text = String::new();
    for (k, step) in path.iter().enumerate() {
        if k % 2 == 1 {
            let _ = write!(text, " -{step}- ");
        } else {
            text.push_str(step);
        }
    }
    text
}

fn causality_text(causality: Causality) -> &'static str {
    match causality {
        Causality::Integral => "integral",
        Causality::Derivative => "derivative",
    }
}

fn form_text(form: RPreference) -> &'static str {
    match form {
        RPreference::Conductance => "conductance, flow = φ(effort)",
        RPreference::Resistance => "resistance, effort = φ(flow)",
    }
}

fn kind_text(kind: ConflictKind) -> &'static str {
    match kind {
        ConflictKind::Source => "source conflict",
        ConflictKind::Storage => "storage conflict",
        ConflictKind::Resistor => "resistor conflict",
        ConflictKind::Bond => "junction-structure conflict",
        ConflictKind::Structure => "structure",
    }
}

/// Columns padded to their widest cell (in characters); the last column is not padded.
fn write_table(
    f: &mut Formatter<'_>,
    header: &[&str],
    rows: impl Iterator<Item = Vec<String>>,
) -> fmt::Result {
    let rows: Vec<Vec<String>> = rows.collect();
    let mut widths: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for row in &rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.chars().count());
        }
    }
    let header: Vec<String> = header.iter().map(|h| h.to_string()).collect();
    let rule: Vec<String> = widths.iter().map(|&w| "-".repeat(w)).collect();
    for row in std::iter::once(&header)
        .chain(std::iter::once(&rule))
        .chain(&rows)
    {
        let mut line = String::new();
        for (k, (cell, width)) in row.iter().zip(&widths).enumerate() {
            if k + 1 == row.len() {
                line.push_str(cell);
            } else {
                let _ = write!(line, "{cell:<width$}  ");
            }
        }
        writeln!(f, "{}", line.trim_end())?;
    }
    Ok(())
}

fn write_loops(f: &mut Formatter<'_>, loops: &[AlgebraicLoop]) -> fmt::Result {
    if loops.is_empty() {
        return writeln!(f, "algebraic loops: none");
    }
    writeln!(f, "algebraic loops: {}", loops.len())?;
    for (k, algebraic_loop) in loops.iter().enumerate() {
        let chosen = match (algebraic_loop.choice, algebraic_loop.form) {
            (LoopChoice::Resistor, Some(form)) => {
                format!(
                    "arbitrary R {} ({})",
                    algebraic_loop.chosen,
                    form_text(form)
                )
            }
            _ => format!(
                "arbitrary {} {} (stroke at {})",
                match algebraic_loop.choice {
                    LoopChoice::Resistor => "R",
                    LoopChoice::Bond => "bond",
                },
                algebraic_loop.chosen,
                algebraic_loop.stroke_at
            ),
        };
        writeln!(f, "  loop {}: {chosen}", k + 1)?;
        writeln!(f, "    bonds: {}", algebraic_loop.bonds.join(" "))?;
        if !algebraic_loop.resistors.is_empty() {
            writeln!(f, "    R elements: {}", algebraic_loop.resistors.join(" "))?;
        }
    }
    Ok(())
}

fn write_overridden(f: &mut Formatter<'_>, overridden: &[OverriddenPreference]) -> fmt::Result {
    if overridden.is_empty() {
        return writeln!(f, "overridden preferences: none");
    }
    writeln!(f, "overridden preferences: {}", overridden.len())?;
    for o in overridden {
        writeln!(
            f,
            "  {} ({}): prefers {}, gets {}; forced by {}",
            o.element,
            o.bond,
            form_text(o.preferred),
            form_text(o.actual),
            o.forced_by
        )?;
        writeln!(f, "    path: {}", path_text(&o.path))?;
    }
    Ok(())
}

fn write_conflicts(f: &mut Formatter<'_>, conflicts: &[Conflict]) -> fmt::Result {
    if conflicts.is_empty() {
        return writeln!(f, "conflicts: none");
    }
    writeln!(f, "conflicts: {}", conflicts.len())?;
    for (k, conflict) in conflicts.iter().enumerate() {
        let at = match &conflict.bond {
            Some(bond) => format!("{} (bond {bond})", conflict.element),
            None => conflict.element.clone(),
        };
        writeln!(
            f,
            "  conflict {}: {} at {at}: {}",
            k + 1,
            kind_text(conflict.kind),
            conflict.message
        )?;
        if !conflict.path.is_empty() {
            writeln!(f, "    path: {}", path_text(&conflict.path))?;
        }
    }
    Ok(())
}

fn write_summary(f: &mut Formatter<'_>, report: &CausalityReport) -> fmt::Result {
    let derivative = report.derivative_storage().count();
    let verdict = if report.is_valid() {
        "valid"
    } else {
        "INVALID (causal conflicts)"
    };
    writeln!(
        f,
        "summary: {verdict}; power variables {}, states {}, derivative storage {}, algebraic loops {}, overridden preferences {}, conflicts {}",
        report.power_variables,
        report.states,
        derivative,
        report.algebraic_loops.len(),
        report.overridden_preferences.len(),
        report.conflicts.len()
    )
}

#[cfg(test)]
mod natural_order_tests {
    use super::natural_key;

    #[test]
    fn trailing_numbers_sort_numerically() {
        let mut names = vec!["b10", "b2", "a", "b1", "x3y"];
        names.sort_by_key(|n| natural_key(n));
        assert_eq!(names, ["a", "b1", "b2", "b10", "x3y"]);
    }
}
