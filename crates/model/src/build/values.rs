//! Tables, parameters, derived parameters and inputs: units to SI, inputs to expressions of `t`.

use super::{Builder, ValueKind};
use crate::diagnostic::Decorate;
use crate::document::{InputDecl, InputFunction, Point, Quantity};
use crate::span::Span;
use crate::suggest::did_you_mean;
use expr::units::{Dimension, Unit, parse_unit};
use expr::{ExprId, Func};
use graph::{DerivedParameter, Input, Parameter};

/// A quantity converted to SI.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Si {
    pub(crate) value: f64,
    pub(crate) dimension: Dimension,
}

/// Unit words that would make an angular frequency look like Hz.
const ANGULAR_UNITS: [&str; 4] = ["rad", "rpm", "rev", "deg"];

impl Builder<'_> {
    /// Convert a quantity to SI, reporting a bad unit at its span.
    pub(crate) fn si(&mut self, q: &Quantity) -> Option<Si> {
        let unit = if q.unit.trim().is_empty() {
            Unit::ONE
        } else {
            match parse_unit(&q.unit) {
                Ok(unit) => unit,
                Err(e) => {
                    let span = q.unit_span.sub(e.span.start, e.span.len().max(1));
                    let span = if span.is_known() { span } else { q.span };
                    let whole = e.span.start == 0 && e.span.end >= q.unit.len();
                    let message = if whole {
                        e.to_string()
                    } else {
                        format!("{e}, in the unit `{}`", q.unit)
                    };
                    self.sink
                        .error(span, message)
                        .help("units are listed in docs/model-format.md (SI symbols with prefixes, bar, L, rpm, psi, …)");
                    return None;
                }
            }
        };
        Some(Si {
            value: unit.to_si(q.value),
            dimension: unit.dimension,
        })
    }

    /// Convert to SI and require `dimension`; `what` names the value in the message.
    fn si_of(&mut self, q: &Quantity, dimension: Dimension, what: &str) -> Option<f64> {
        let si = self.si(q)?;
        if si.dimension != dimension {
            self.sink
                .error(
                    q.span,
                    format!(
                        "{what} must be {}, but `{q}` is in {}",
                        describe(dimension),
                        si.dimension
                    ),
                )
                .help(format!("use a unit with the dimension {dimension}"));
            return None;
        }
        Some(si.value)
    }

    pub(super) fn tables(&mut self) {
        for (index, table) in self.model.tables.iter().enumerate() {
            if !self.owns(&table.name, ValueKind::Table, index) {
                continue;
            }
            let Some((xs, ys)) = self.points(&table.points, &table.name, table.name_span, None)
            else {
                continue;
            };
            if let Err(e) = self.graph.exprs.define_table(&table.name, xs, ys) {
                let span = match &e {
                    expr::TableError::NotIncreasing { index, .. } => table
                        .points
                        .get(*index)
                        .map_or(table.name_span, |p| p.0.span),
                    _ => table.name_span,
                };
                self.sink.error(span, e.to_string());
            }
        }
    }

    /// Convert a table's points to SI, checking that x values share one dimension (or have
    /// `x_dimension`) and y values share one.
    fn points(
        &mut self,
        points: &[Point],
        name: &str,
        span: Span,
        x_dimension: Option<Dimension>,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        if points.len() < 2 {
            self.sink
                .error(
                    span,
                    format!(
                        "table `{name}` needs at least 2 points, found {}",
                        points.len()
                    ),
                )
                .help("write points as `[x1: y1, x2: y2, …]`");
            return None;
        }
        let mut xs = Vec::with_capacity(points.len());
        let mut ys = Vec::with_capacity(points.len());
        let mut x_dim = x_dimension;
        let mut y_dim = None;
        let mut ok = true;
        for Point(x, y) in points {
            for (q, axis, expected, values) in
                [(x, "x", &mut x_dim, &mut xs), (y, "y", &mut y_dim, &mut ys)]
            {
                let Some(si) = self.si(q) else {
                    ok = false;
                    continue;
                };
                match expected {
                    Some(d) if *d != si.dimension => {
                        self.sink.error(
                            q.span,
                            format!(
                                "table `{name}`: every {axis} value must be {}, but `{q}` is in {}",
                                describe(*d),
                                si.dimension
                            ),
                        );
                        ok = false;
                    }
                    Some(_) => {}
                    None => *expected = Some(si.dimension),
                }
                values.push(si.value);
            }
        }
        ok.then_some((xs, ys))
    }

    pub(super) fn params(&mut self) {
        for (index, param) in self.model.params.iter().enumerate() {
            if !self.owns(&param.name, ValueKind::Param, index) {
                continue;
            }
            let Some(si) = self.si(&param.value) else {
                continue;
            };
            let parameter = Parameter {
                name: param.name.clone(),
                value: si.value,
                dimension: si.dimension,
                unit: param.value.unit.clone(),
                description: param.description.clone(),
            };
            if let Err(e) = self.graph.add_parameter(parameter) {
                self.sink.error(param.name_span, e.to_string());
            }
        }
    }

    /// Whether the value namespace entry `name` is declaration `index` of `kind` (and not a
    /// rejected duplicate or reserved name).
    fn owns(&self, name: &str, kind: ValueKind, index: usize) -> bool {
        self.values
            .get(name)
            .is_some_and(|v| v.kind == kind && v.index == index)
    }

    pub(super) fn derived(&mut self) {
        let mut defined: Vec<&str> = Vec::new();
        for (index, derived) in self.model.derived.iter().enumerate() {
            if !self.owns(&derived.name, ValueKind::Derived, index) {
                continue;
            }
            let Some(id) = self.parse_expr(&derived.expr, derived.expr_span, None) else {
                continue;
            };
            let id = self.scoped(id, derived.expr_span, &["t"]);
            let mut ok = true;
            for name in self.graph.exprs.free_vars(id) {
                let value = self.values.get(&name).map(|v| v.kind);
                let known = match value {
                    Some(ValueKind::Param) => true,
                    Some(ValueKind::Derived) => defined.contains(&name.as_str()),
                    _ => false,
                };
                if !known {
                    ok = false;
                    self.derived_unknown(
                        &derived.name,
                        &derived.expr,
                        derived.expr_span,
                        &name,
                        value,
                        &defined,
                    );
                }
            }
            defined.push(&derived.name);
            if !ok {
                continue;
            }
            let parameter = DerivedParameter {
                name: derived.name.clone(),
                value: id,
                description: derived.description.clone(),
            };
            if let Err(e) = self.graph.add_derived_parameter(parameter) {
                self.sink.error(derived.name_span, e.to_string());
            }
        }
    }

    fn derived_unknown(
        &mut self,
        derived: &str,
        text: &str,
        expr_span: Span,
        name: &str,
        value: Option<ValueKind>,
        defined: &[&str],
    ) {
        let span = crate::build::laws::name_span(text, expr_span, name);
        let (message, help) = match value {
            Some(ValueKind::Input) => (
                format!("derived parameter `{derived}` reads input `{name}`, which varies in time"),
                "a derived parameter is computed once per parameter set; use the expression in the law instead".to_string(),
            ),
            Some(ValueKind::Derived) => (
                format!("derived parameter `{derived}` reads `{name}` before it is defined"),
                format!("define `{name}` above `{derived}`"),
            ),
            _ => {
                let params = self.model.params.iter().map(|p| p.name.as_str());
                let known: Vec<&str> = params.chain(defined.iter().copied()).collect();
                let hint = did_you_mean(name, known.iter().copied());
                (
                    format!("unknown name `{name}` in derived parameter `{derived}` (known: {})", list(&known)),
                    format!("declare it with `param {name} = …`{hint}"),
                )
            }
        };
        self.sink.error(span, message).help(help);
    }

    pub(super) fn inputs(&mut self) {
        for (index, decl) in self.model.inputs.iter().enumerate() {
            if !self.owns(&decl.name, ValueKind::Input, index) {
                continue;
            }
            let Some((value, dimension)) = self.lower_input(decl) else {
                continue;
            };
            let input = Input {
                name: decl.name.clone(),
                value,
                dimension,
                description: decl.description.clone(),
            };
            if let Err(e) = self.graph.add_input(input) {
                self.sink.error(decl.name_span, e.to_string());
            }
        }
    }

    /// The input as an expression of `t` in SI units, and its dimension.
    fn lower_input(&mut self, input: &InputDecl) -> Option<(ExprId, Dimension)> {
        match &input.function {
            InputFunction::Step { at, from, to } => {
                let at = self.time_or_zero(at.as_ref(), "`at`");
                let (from, to, dim) = self.levels(from.as_ref(), to, "`from`", "`to`");
                let args = [at?, from?, to?];
                Some((self.call_of_time(Func::Step, &args), dim?))
            }
            InputFunction::Ramp { at, over, from, to } => {
                let at = self.time_or_zero(at.as_ref(), "`at`");
                let over = self.si_of(over, Dimension::TIME, "`over`");
                let (from, to, dim) = self.levels(from.as_ref(), to, "`from`", "`to`");
                let args = [at?, over?, from?, to?];
                Some((self.call_of_time(Func::Ramp, &args), dim?))
            }
            InputFunction::Sine {
                amplitude,
                frequency,
                phase,
                offset,
            } => {
                let frequency = self.frequency(frequency);
                let phase = match phase {
                    Some(q) => self.si_of(q, Dimension::DIMENSIONLESS, "`phase`"),
                    None => Some(0.0),
                };
                let (offset, amplitude, dim) =
                    self.levels(offset.as_ref(), amplitude, "`offset`", "`amplitude`");
                let args = [amplitude?, frequency?, phase?, offset?];
                Some((self.call_of_time(Func::Sine, &args), dim?))
            }
            InputFunction::Table(points) => {
                let (xs, ys) = self.points(
                    points,
                    &input.name,
                    input.function_span,
                    Some(Dimension::TIME),
                )?;
                let y_dim = self.si(&points[0].1)?.dimension;
                match self.graph.exprs.define_table(&input.name, xs, ys) {
                    Ok(table) => {
                        let t = self.graph.exprs.var("t");
                        Some((self.graph.exprs.table_lookup(table, t), y_dim))
                    }
                    Err(e) => {
                        self.sink.error(input.function_span, e.to_string());
                        None
                    }
                }
            }
        }
    }

    fn time_or_zero(&mut self, q: Option<&Quantity>, what: &str) -> Option<f64> {
        match q {
            Some(q) => self.si_of(q, Dimension::TIME, what),
            None => Some(0.0),
        }
    }

    /// Two levels of one quantity (`from`/`to`, `offset`/`amplitude`): the second is required
    /// and sets the dimension; the first defaults to 0 and must match it.
    fn levels(
        &mut self,
        first: Option<&Quantity>,
        second: &Quantity,
        first_name: &str,
        second_name: &str,
    ) -> (Option<f64>, Option<f64>, Option<Dimension>) {
        let Some(second_si) = self.si(second) else {
            return (None, None, None);
        };
        let first = match first {
            Some(q) => {
                let what = format!("{first_name} (like {second_name}, `{second}`)");
                self.si_of(q, second_si.dimension, &what)
            }
            None => Some(0.0),
        };
        (first, Some(second_si.value), Some(second_si.dimension))
    }

    fn frequency(&mut self, q: &Quantity) -> Option<f64> {
        if ANGULAR_UNITS.iter().any(|w| q.unit.contains(w)) {
            self.sink
                .error(
                    q.unit_span,
                    format!("`frequency` is in cycles per second, but `{q}` is an angular speed"),
                )
                .help("give the frequency in Hz (an angular frequency ω is ω/2π Hz)");
            return None;
        }
        self.si_of(q, Dimension::FREQUENCY, "`frequency`")
    }

    /// `func(t, args…)` with SI constants.
    fn call_of_time(&mut self, func: Func, args: &[f64]) -> ExprId {
        let pool = &mut self.graph.exprs;
        let mut ids = vec![pool.var("t")];
        ids.extend(args.iter().map(|&v| pool.num(v)));
        // The arities match the input functions' definitions in expr::func.
        match pool.try_call(func, &ids) {
            Ok(id) => id,
            Err(_) => pool.num(f64::NAN),
        }
    }
}

/// A dimension for messages: "a time (s)", "in N".
fn describe(dimension: Dimension) -> String {
    let named = [
        (Dimension::TIME, "a time (s)"),
        (Dimension::FREQUENCY, "a frequency (Hz)"),
        (Dimension::DIMENSIONLESS, "a plain number or an angle"),
    ];
    match named.iter().find(|(d, _)| *d == dimension) {
        Some((_, name)) => name.to_string(),
        None => format!("in {dimension}"),
    }
}

/// A comma-separated list, shortened after 12 names.
pub(crate) fn list(names: &[&str]) -> String {
    if names.is_empty() {
        return "none".to_string();
    }
    let mut out = names
        .iter()
        .take(12)
        .copied()
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > 12 {
        out.push_str(&format!(", … ({} more)", names.len() - 12));
    }
    out
}
