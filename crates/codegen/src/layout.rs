//! The inputs of a compiled function: which variable name reads which slot.

use crate::error::CodegenError;
use expr::ExprId;
use std::collections::BTreeMap;

/// Where a variable's value comes from when a compiled function runs.
///
/// A compiled function has the signature
/// `extern "C" fn(t: f64, x: *const f64, p: *const f64, z: *const f64, out: *mut f64)`:
/// the time, the states, the parameters (user and derived), the implicit-block unknowns and
/// the outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// The time argument `t`.
    Time,
    /// `x[i]`, a state.
    State(usize),
    /// `p[i]`, a parameter (user or derived).
    Parameter(usize),
    /// `z[i]`, an unknown of an implicit block.
    Unknown(usize),
    /// The value of this expression, computed inside the function before anything that reads
    /// the variable (an input such as `Xv = ramp(t, …)`, or a derived parameter in the
    /// prelude).
    Bound(ExprId),
}

/// The names a compiled function can read, each mapped to a [`Slot`].
///
/// States, parameters and unknowns get consecutive indices in the order they are added;
/// bindings are computed in the order they are added, so a binding may read earlier bindings
/// but not later ones.
///
/// ```
/// let mut pool = expr::ExprPool::new();
/// let xv = pool.parse("ramp(t, 0.01, 0.05, 0, 0.002)").unwrap();
/// let mut layout = codegen::Layout::new();
/// layout.time("t")?;
/// layout.states(["Pa", "v"])?;
/// layout.parameters(["A", "Kf"])?;
/// layout.bind("Xv", xv)?;
/// assert_eq!(layout.slot("v"), Some(codegen::Slot::State(1)));
/// assert_eq!((layout.n_states(), layout.n_parameters(), layout.n_unknowns()), (2, 2, 0));
/// # Ok::<(), codegen::CodegenError>(())
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Layout {
    slots: BTreeMap<String, Slot>,
    bindings: Vec<(String, ExprId)>,
    n_states: usize,
    n_parameters: usize,
    n_unknowns: usize,
}

impl Layout {
    /// A layout that names nothing (a function of constants only).
    pub fn new() -> Layout {
        Layout::default()
    }

    fn insert(&mut self, name: &str, slot: Slot) -> Result<(), CodegenError> {
        if self.slots.contains_key(name) {
            return Err(CodegenError::DuplicateName {
                name: name.to_string(),
            });
        }
        self.slots.insert(name.to_string(), slot);
        Ok(())
    }

    /// Name the time argument.
    pub fn time(&mut self, name: &str) -> Result<(), CodegenError> {
        self.insert(name, Slot::Time)
    }

    /// Add a state, `x[n_states]`; returns its index.
    pub fn state(&mut self, name: &str) -> Result<usize, CodegenError> {
        self.insert(name, Slot::State(self.n_states))?;
        self.n_states += 1;
        Ok(self.n_states - 1)
    }

    /// Add states in order.
    pub fn states<S: AsRef<str>>(
        &mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Result<(), CodegenError> {
        names
            .into_iter()
            .try_for_each(|n| self.state(n.as_ref()).map(drop))
    }

    /// Add a parameter, `p[n_parameters]`; returns its index.
    pub fn parameter(&mut self, name: &str) -> Result<usize, CodegenError> {
        self.insert(name, Slot::Parameter(self.n_parameters))?;
        self.n_parameters += 1;
        Ok(self.n_parameters - 1)
    }

    /// Add parameters in order.
    pub fn parameters<S: AsRef<str>>(
        &mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Result<(), CodegenError> {
        names
            .into_iter()
            .try_for_each(|n| self.parameter(n.as_ref()).map(drop))
    }

    /// Add an implicit-block unknown, `z[n_unknowns]`; returns its index.
    pub fn unknown(&mut self, name: &str) -> Result<usize, CodegenError> {
        self.insert(name, Slot::Unknown(self.n_unknowns))?;
        self.n_unknowns += 1;
        Ok(self.n_unknowns - 1)
    }

    /// Add unknowns in order.
    pub fn unknowns<S: AsRef<str>>(
        &mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Result<(), CodegenError> {
        names
            .into_iter()
            .try_for_each(|n| self.unknown(n.as_ref()).map(drop))
    }

    /// Bind `name` to the expression `value` (of the same pool as the compiled roots), computed
    /// inside the function after every earlier binding.
    pub fn bind(&mut self, name: &str, value: ExprId) -> Result<(), CodegenError> {
        self.insert(name, Slot::Bound(value))?;
        self.bindings.push((name.to_string(), value));
        Ok(())
    }

    /// The slot of `name`.
    pub fn slot(&self, name: &str) -> Option<Slot> {
        self.slots.get(name).copied()
    }

    /// The bindings in the order they are computed.
    pub fn bindings(&self) -> &[(String, ExprId)] {
        &self.bindings
    }

    /// Length of the `x` slice.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Length of the `p` slice.
    pub fn n_parameters(&self) -> usize {
        self.n_parameters
    }

    /// Length of the `z` slice.
    pub fn n_unknowns(&self) -> usize {
        self.n_unknowns
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn slots_in_order_and_duplicates_refused() {
        let mut layout = Layout::new();
        layout.time("t").unwrap();
        layout.states(["a", "b"]).unwrap();
        assert_eq!(layout.parameter("k").unwrap(), 0);
        assert_eq!(layout.unknown("q").unwrap(), 0);
        assert_eq!(layout.slot("b"), Some(Slot::State(1)));
        assert_eq!(layout.slot("t"), Some(Slot::Time));
        assert_eq!(layout.slot("nope"), None);
        let e = layout.parameter("a").unwrap_err();
        assert_eq!(e.to_string(), "`a` is named twice in the layout");
        assert_eq!(layout.n_parameters(), 1);
    }
}
