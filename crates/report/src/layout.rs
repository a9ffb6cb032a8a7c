//! hydrobond's own layered layout of a bond graph.
//!
//! Hydraulic bond graphs are mostly chains from a source to a load with R, C and I elements
//! hanging off the junctions. The layout follows that shape, one connected component at a
//! time, in linear time plus a capped number of sorting sweeps:
//! 1. The *root* is the first source whose power flows out, else the first element that only
//!    gives power, else the first element.
//! 2. *Columns* are breadth-first distances from the root over the bonds (either direction).
//! 3. The *main power path* is the longest path from the root in the power direction along
//!    bonds that step one column to the right; ties go to the later bond, which in a graph
//!    written source to load is the load. It is drawn as one straight row.
//! 4. *Side elements* (an R, C or I whose one bond goes to a junction, off the main path) are
//!    drawn above and below their junction, alternately, fanned out sideways when there are
//!    several on one side.
//! 5. The other elements of a column are ordered by barycentre sweeps (crossing reduction)
//!    and stacked above and below the main path with room for their side elements, each as
//!    level with its left neighbours as the stack allows.
//!
//! Components are stacked top to bottom; every position lies on a 10-unit grid.

use crate::geometry::{HalfSize, Point};
use crate::topology::Topology;
use graph::ElementKind;

/// Left-to-right plus right-to-left barycentre passes; more rarely changes a bond graph.
const SWEEPS: usize = 2;
/// Distance between rows.
pub(crate) const ROW_HEIGHT: f64 = 80.0;
/// Sideways distance between two fanned side elements is two of these.
const FAN_HALF_STEP: f64 = 40.0;
/// The shortest visible bond between two columns.
const MIN_BOND: f64 = 50.0;
/// Space left between a bond label and the elements at the ends of its bond.
const LABEL_CLEARANCE: f64 = 14.0;
/// How far a bond label sits from its line.
pub(crate) const LABEL_OFFSET: f64 = 6.0;
/// Positions are multiples of this.
const GRID: f64 = 10.0;

const UNSEEN: usize = usize::MAX;

/// Where an element sits on the layout grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Placement {
    /// The column: the breadth-first distance from the component's root; a side element
    /// takes its junction's column.
    pub(crate) column: usize,
    /// The row; the main power path of a component is one row.
    pub(crate) row: i64,
    /// A side element's sideways offset from its junction, in half fan steps.
    pub(crate) fan: i64,
    /// Whether this is a side element hanging above or below its junction.
    pub(crate) side: bool,
}

/// The sizes the layout needs from the drawing, by dense index.
#[derive(Debug, Clone)]
pub(crate) struct Metrics {
    /// Each element's box.
    pub(crate) half_sizes: Vec<HalfSize>,
    /// Each bond's widest label (effort or flow).
    pub(crate) label_widths: Vec<f64>,
}

/// Place every element of the graph on the grid.
pub(crate) fn place(topology: &Topology) -> Vec<Placement> {
    let mut grid = Grid::new(topology);
    let mut next_row = 0;
    for members in components(topology) {
        let Some(root) = grid.root(&members) else {
            continue;
        };
        let order = grid.breadth_first(root);
        grid.mark_main_path(root, &order);
        grid.mark_sides(&order);
        let mut columns = grid.columns(&order);
        grid.reduce_crossings(&mut columns);
        grid.assign_rows(&columns);
        next_row = grid.shift_rows(&order, next_row);
    }
    grid.placements
}

/// The connected components, each as ascending dense indices, in order of their first element.
fn components(topology: &Topology) -> Vec<Vec<usize>> {
    let mut seen = vec![false; topology.elements.len()];
    let mut components = Vec::new();
    for start in 0..topology.elements.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut members = vec![start];
        let mut head = 0;
        while let Some(&element) = members.get(head) {
            head += 1;
            for incidence in &topology.adjacency[element] {
                if !seen[incidence.other] {
                    seen[incidence.other] = true;
                    members.push(incidence.other);
                }
            }
        }
        members.sort_unstable();
        components.push(members);
    }
    components
}

/// Which neighbours an element is pulled level with when its column is placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pull {
    Left,
    Right,
}

/// Layout state for the whole graph; each pass touches one component's elements only.
struct Grid<'a> {
    topology: &'a Topology,
    /// Breadth-first distance from the component's root.
    distance: Vec<usize>,
    /// Length of the longest forward power path from the root, and the bond it arrives by.
    longest: Vec<Option<(usize, usize)>>,
    /// The element the longest path arrives from.
    predecessor: Vec<usize>,
    on_main_path: Vec<bool>,
    side: Vec<bool>,
    /// Index within the column, during crossing reduction.
    position: Vec<usize>,
    placements: Vec<Placement>,
}

impl<'a> Grid<'a> {
    fn new(topology: &'a Topology) -> Self {
        let n = topology.elements.len();
        Grid {
            topology,
            distance: vec![UNSEEN; n],
            longest: vec![None; n],
            predecessor: vec![UNSEEN; n],
            on_main_path: vec![false; n],
            side: vec![false; n],
            position: vec![0; n],
            placements: vec![Placement::default(); n],
        }
    }

    fn root(&self, members: &[usize]) -> Option<usize> {
        let adjacency = &self.topology.adjacency;
        let gives = |v: &usize| adjacency[*v].iter().any(|incidence| incidence.outgoing);
        let takes = |v: &usize| adjacency[*v].iter().any(|incidence| !incidence.outgoing);
        let kinds = &self.topology.kinds;
        members
            .iter()
            .copied()
            .find(|v| kinds[*v].is_source() && gives(v))
            .or_else(|| members.iter().copied().find(|v| gives(v) && !takes(v)))
            .or_else(|| members.first().copied())
    }

    /// Breadth-first distances from `root`; returns the component in discovery order.
    fn breadth_first(&mut self, root: usize) -> Vec<usize> {
        self.distance[root] = 0;
        let mut order = vec![root];
        let mut head = 0;
        while let Some(&element) = order.get(head) {
            head += 1;
            for incidence in &self.topology.adjacency[element] {
                if self.distance[incidence.other] == UNSEEN {
                    self.distance[incidence.other] = self.distance[element] + 1;
                    order.push(incidence.other);
                }
            }
        }
        order
    }

    /// Mark the main power path: the longest path from the root in the power direction over
    /// bonds that step one column right (so it is acyclic), ties to the later bond.
    fn mark_main_path(&mut self, root: usize, order: &[usize]) {
        let topology = self.topology;
        self.longest[root] = Some((0, 0));
        for &element in order {
            let Some((length, _)) = self.longest[element] else {
                continue;
            };
            for incidence in &topology.adjacency[element] {
                let next = incidence.other;
                if !incidence.outgoing || self.distance[next] != self.distance[element] + 1 {
                    continue;
                }
                let candidate = Some((length + 1, incidence.bond));
                if candidate > self.longest[next] {
                    self.longest[next] = candidate;
                    self.predecessor[next] = element;
                }
            }
        }
        let end = order
            .iter()
            .copied()
            .filter(|&element| self.longest[element].is_some())
            .max_by_key(|&element| self.longest[element]);
        let mut walk = end;
        while let Some(element) = walk {
            self.on_main_path[element] = true;
            walk = (element != root).then(|| self.predecessor[element]);
        }
    }

    fn mark_sides(&mut self, order: &[usize]) {
        let kinds = &self.topology.kinds;
        for &element in order {
            let [only] = self.topology.adjacency[element].as_slice() else {
                continue;
            };
            let one_port = matches!(
                kinds[element],
                ElementKind::Resistor | ElementKind::Capacitor | ElementKind::Inertia
            );
            self.side[element] =
                one_port && kinds[only.other].is_junction() && !self.on_main_path[element];
        }
    }

    /// The side elements hanging off `element`, in bond order.
    fn sides_of(&self, element: usize) -> Vec<usize> {
        self.topology.adjacency[element]
            .iter()
            .map(|incidence| incidence.other)
            .filter(|&other| self.side[other])
            .collect()
    }

    /// The elements that are not side elements, by column, in discovery order.
    fn columns(&mut self, order: &[usize]) -> Vec<Vec<usize>> {
        let depth = order.iter().map(|&v| self.distance[v]).max().unwrap_or(0);
        let mut columns = vec![Vec::new(); depth + 1];
        for &element in order {
            if !self.side[element] {
                self.position[element] = columns[self.distance[element]].len();
                columns[self.distance[element]].push(element);
            }
        }
        while columns.last().is_some_and(Vec::is_empty) {
            columns.pop();
        }
        columns
    }

    fn reduce_crossings(&mut self, columns: &mut [Vec<usize>]) {
        for _ in 0..SWEEPS {
            for (c, column) in columns.iter_mut().enumerate().skip(1) {
                self.order_by_barycentre(column, c - 1);
            }
            for (c, column) in columns.iter_mut().enumerate().rev().skip(1) {
                self.order_by_barycentre(column, c + 1);
            }
        }
    }

    /// Sort one column by the mean position of each element's neighbours in column
    /// `neighbour_column`; an element without such neighbours keeps its position as its key.
    fn order_by_barycentre(&mut self, column: &mut [usize], neighbour_column: usize) {
        if column.len() < 2 {
            return;
        }
        let mut keyed: Vec<(f64, usize, usize)> = column
            .iter()
            .map(|&element| {
                let (sum, count) = self.topology.adjacency[element]
                    .iter()
                    .map(|incidence| incidence.other)
                    .filter(|&o| !self.side[o] && self.distance[o] == neighbour_column)
                    .fold((0.0, 0usize), |(sum, count), o| {
                        (sum + self.position[o] as f64, count + 1)
                    });
                let own = self.position[element];
                let key = if count > 0 {
                    sum / count as f64
                } else {
                    own as f64
                };
                (key, own, element)
            })
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (index, (slot, (_, _, element))) in column.iter_mut().zip(keyed).enumerate() {
            *slot = element;
            self.position[element] = index;
        }
    }

    /// Rows, column by column: left to right, each element pulled level with its left
    /// neighbours; then right to left, pulled level with its right neighbours, so a branch
    /// whose far end needs room for side elements runs straight.
    fn assign_rows(&mut self, columns: &[Vec<usize>]) {
        for (c, column) in columns.iter().enumerate() {
            self.place_column(column, c, Pull::Left);
        }
        for (c, column) in columns.iter().enumerate().rev() {
            self.place_column(column, c, Pull::Right);
        }
    }

    fn place_column(&mut self, column: &[usize], c: usize, pull: Pull) {
        let rows = self.column_rows(column, c, pull);
        for (&element, (row, first_below)) in column.iter().zip(rows) {
            self.placements[element] = Placement {
                column: c,
                row,
                fan: 0,
                side: false,
            };
            self.place_sides(element, c, row, first_below);
        }
    }

    /// The row of each element of a column, and whether its first side element goes below.
    ///
    /// The main-path element sits on row 0 with its first side element above. Elements
    /// before it in the column's order stack upwards from it, elements after it downwards,
    /// each as close to the mean row of its neighbours on the `pull` side as the stack
    /// allows, with its first side element on the side away from the main path.
    fn column_rows(&self, column: &[usize], c: usize, pull: Pull) -> Vec<(i64, bool)> {
        let mut rows = vec![(0, false); column.len()];
        let main = column
            .iter()
            .position(|&element| self.on_main_path[element]);
        let mut floor = i64::MIN / 2;
        if let Some(index) = main {
            let n_sides = self.sides_of(column[index]).len();
            floor = i64::from(n_sides > 1) + 1;
            let mut ceiling = -i64::from(n_sides > 0);
            for k in (0..index).rev() {
                let (above, below) = Self::side_rows(self.sides_of(column[k]).len(), false);
                let highest = ceiling - 1 - below;
                let row = self
                    .desired_row(column[k], c, pull)
                    .map_or(highest, |r| r.min(highest));
                rows[k] = (row, false);
                ceiling = row - above;
            }
        }
        for k in main.map_or(0, |index| index + 1)..column.len() {
            let desired = self.desired_row(column[k], c, pull);
            let first_below = main.is_some() || desired.is_some_and(|row| row > 0);
            let (above, below) = Self::side_rows(self.sides_of(column[k]).len(), first_below);
            let row = desired.unwrap_or(0).max(floor + above);
            rows[k] = (row, first_below);
            floor = row + below + 1;
        }
        rows
    }

    /// Rows taken above and below an element by `n_sides` side elements.
    fn side_rows(n_sides: usize, first_below: bool) -> (i64, i64) {
        let (first, second) = (i64::from(n_sides > 0), i64::from(n_sides > 1));
        if first_below {
            (second, first)
        } else {
            (first, second)
        }
    }

    /// The mean row of an element's neighbours in the column on the `pull` side, if it has
    /// any; pulling right, an element without such neighbours wants to stay where it is.
    fn desired_row(&self, element: usize, c: usize, pull: Pull) -> Option<i64> {
        let neighbour_column = match pull {
            Pull::Left => c.checked_sub(1)?,
            Pull::Right => c + 1,
        };
        let (sum, count) = self.topology.adjacency[element]
            .iter()
            .map(|incidence| incidence.other)
            .filter(|&other| !self.side[other] && self.distance[other] == neighbour_column)
            .fold((0, 0), |(sum, count), other| {
                (sum + self.placements[other].row, count + 1)
            });
        match (count, pull) {
            (0, Pull::Left) => None,
            (0, Pull::Right) => Some(self.placements[element].row),
            _ => Some((sum as f64 / f64::from(count)).round() as i64),
        }
    }

    fn place_sides(&mut self, junction: usize, column: usize, row: i64, first_below: bool) {
        let sides = self.sides_of(junction);
        let first: Vec<usize> = sides.iter().copied().step_by(2).collect();
        let second: Vec<usize> = sides.iter().copied().skip(1).step_by(2).collect();
        let (above, below) = if first_below {
            (second, first)
        } else {
            (first, second)
        };
        for (group, side_row) in [(above, row - 1), (below, row + 1)] {
            let spread = group.len() as i64 - 1;
            for (k, element) in group.into_iter().enumerate() {
                let fan = 2 * k as i64 - spread;
                self.placements[element] = Placement {
                    column,
                    row: side_row,
                    fan,
                    side: true,
                };
            }
        }
    }

    /// Move a component's rows so its top row is `top`; returns the top row for the next.
    fn shift_rows(&mut self, order: &[usize], top: i64) -> i64 {
        let rows = || order.iter().map(|&element| self.placements[element].row);
        let (Some(min), Some(max)) = (rows().min(), rows().max()) else {
            return top;
        };
        for &element in order {
            self.placements[element].row += top - min;
        }
        top + (max - min) + 2
    }
}

/// Pixel centres of the elements: columns as narrow as their elements and labels allow,
/// rows [`ROW_HEIGHT`] apart, all on the grid.
pub(crate) fn positions(
    topology: &Topology,
    placements: &[Placement],
    metrics: &Metrics,
) -> Vec<Point> {
    let n_columns = placements.iter().map(|p| p.column + 1).max().unwrap_or(0);
    let side_label = |element: usize| {
        topology.adjacency[element]
            .first()
            .map_or(0.0, |incidence| metrics.label_widths[incidence.bond])
    };
    // Fanned side elements sit far enough apart that the labels between their bonds fit.
    let mut fan_step = vec![FAN_HALF_STEP; n_columns];
    for (element, placement) in placements.iter().enumerate() {
        if placement.side && placement.fan != 0 {
            let needed = 2.0 * (LABEL_OFFSET + side_label(element)) + 8.0;
            fan_step[placement.column] = fan_step[placement.column].max(snap(needed));
        }
    }
    let mut reach = vec![0.0f64; n_columns];
    for (element, placement) in placements.iter().enumerate() {
        let mut extent = metrics.half_sizes[element].w;
        if placement.side {
            extent = extent.max(LABEL_OFFSET + side_label(element));
        }
        let offset = placement.fan.unsigned_abs() as f64 * fan_step[placement.column];
        reach[placement.column] = reach[placement.column].max(offset + extent);
    }
    let gaps = column_gaps(topology, placements, metrics, &reach);
    let mut x = Vec::with_capacity(n_columns);
    let mut next = 0.0;
    for c in 0..n_columns {
        x.push(next);
        next += gaps.get(c).map_or(0.0, |&gap| snap(gap));
    }
    placements
        .iter()
        .map(|p| {
            let offset = p.fan as f64 * fan_step[p.column];
            Point::new(x[p.column] + offset, p.row as f64 * ROW_HEIGHT)
        })
        .collect()
}

/// The distance between each column and the next: room for both columns' reach and a
/// visible bond, and for the labels of the bonds that cross the gap.
fn column_gaps(
    topology: &Topology,
    placements: &[Placement],
    metrics: &Metrics,
    reach: &[f64],
) -> Vec<f64> {
    let mut gaps: Vec<f64> = reach.windows(2).map(|w| w[0] + w[1] + MIN_BOND).collect();
    for (bond, &(a, b)) in topology.bond_ends.iter().enumerate() {
        let (pa, pb) = (placements[a], placements[b]);
        if pa.side || pb.side || pa.column.abs_diff(pb.column) != 1 {
            continue;
        }
        let needed = metrics.half_sizes[a].w
            + metrics.half_sizes[b].w
            + metrics.label_widths[bond]
            + 2.0 * LABEL_CLEARANCE;
        let left = pa.column.min(pb.column);
        gaps[left] = gaps[left].max(needed);
    }
    gaps
}

/// `value` rounded up to the grid.
fn snap(value: f64) -> f64 {
    (value / GRID).ceil() * GRID
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures;
    use std::fmt::Write as _;

    /// The grid placement of every element, one line each, as a snapshot.
    fn check(name: &str, graph: &graph::BondGraph) {
        let topology = Topology::new(graph);
        let mut text = String::new();
        for (element, placement) in place(&topology).iter().enumerate() {
            let id = topology.elements[element];
            let side = if placement.side { " side" } else { "" };
            let _ = writeln!(
                text,
                "{:<8} column {:>2}  row {:>2}  fan {:>2}{side}",
                graph.element(id).name,
                placement.column,
                placement.row,
                placement.fan
            );
        }
        insta::assert_snapshot!(name, text);
    }

    #[test]
    fn book_systems_are_laid_out_along_their_main_power_path() {
        check("cylinder_load", &fixtures::cylinder_load());
        check("valve_cylinder", &fixtures::valve_cylinder());
        check("motor", &fixtures::motor());
        check("relief_valve_cylinder", &fixtures::relief_valve_cylinder());
    }

    #[test]
    fn components_are_stacked() {
        check("components", &fixtures::components());
    }

    #[test]
    fn several_side_elements_alternate_above_and_below_and_fan_out() {
        let graph = fixtures::build(
            &[
                ("S", ElementKind::EffortSource, false),
                ("J", ElementKind::ZeroJunction, false),
                ("C1", ElementKind::Capacitor, false),
                ("R1", ElementKind::Resistor, false),
                ("R2", ElementKind::Resistor, false),
                ("R3", ElementKind::Resistor, false),
                ("I1", ElementKind::Inertia, false),
            ],
            &[
                ("S", "J", "P", "Q"),
                ("J", "C1", "P", "Q1"),
                ("J", "R1", "P", "Q2"),
                ("J", "R2", "P", "Q3"),
                ("J", "R3", "P", "Q4"),
                ("J", "I1", "P", "Q5"),
            ],
        );
        check("fan", &graph);
    }

    #[test]
    fn two_branches_run_straight() {
        // A valve feeding two cylinders: each branch stays on its row.
        let graph = fixtures::build(
            &[
                ("SP", ElementKind::EffortSource, false),
                ("J0", ElementKind::ZeroJunction, false),
                ("TFa", ElementKind::Transformer, false),
                ("TFb", ElementKind::Transformer, false),
                ("J1a", ElementKind::OneJunction, false),
                ("J1b", ElementKind::OneJunction, false),
                ("Ia", ElementKind::Inertia, false),
                ("Ib", ElementKind::Inertia, false),
                ("Ra", ElementKind::Resistor, false),
            ],
            &[
                ("SP", "J0", "P", "Q"),
                ("J0", "TFa", "P", "Qa"),
                ("J0", "TFb", "P", "Qb"),
                ("TFb", "J1b", "Fb", "vb"),
                ("TFa", "J1a", "Fa", "va"),
                ("J1a", "Ia", "Fa", "va"),
                ("J1b", "Ib", "Fb", "vb"),
                ("J1a", "Ra", "Fr", "va"),
            ],
        );
        check("branches", &graph);
    }

    #[test]
    fn crossing_reduction_orders_a_column_by_its_neighbours() {
        // X is found first (from A) but also hangs off B below A, so by barycentre Y, which
        // hangs off A only, goes above X and the bonds A–Y and B–X do not cross.
        use ElementKind::*;
        let graph = fixtures::build(
            &[
                ("S", EffortSource, false),
                ("J", ZeroJunction, false),
                ("A", OneJunction, false),
                ("B", OneJunction, false),
                ("X", ZeroJunction, false),
                ("Y", ZeroJunction, false),
                ("RX", Resistor, false),
                ("RY", Resistor, false),
                ("RB", Resistor, false),
            ],
            &[
                ("S", "J", "P", "Q"),
                ("J", "A", "P", "Qa"),
                ("J", "B", "P", "Qb"),
                ("A", "X", "Pa", "Qa"),
                ("A", "Y", "Pb", "Qa"),
                ("B", "X", "Pc", "Qb"),
                ("B", "RB", "Pd", "Qb"),
                ("X", "RX", "Px", "Qx"),
                ("Y", "RY", "Py", "Qy"),
            ],
        );
        let topology = Topology::new(&graph);
        let placements = place(&topology);
        let row = |name: &str| {
            let id = graph
                .element_by_name(name)
                .expect("the graph has this element");
            topology.index_of(id).map(|index| placements[index].row)
        };
        assert!(row("A") < row("B"));
        assert!(
            row("Y") < row("X"),
            "Y at {:?}, X at {:?}",
            row("Y"),
            row("X")
        );
    }
}
