//! The SI dimension of every variable of an equation set, found from the parameters' and
//! inputs' units through the equations and the power product `effort · flow = W`.

use crate::equations::{EquationSet, Form};
use crate::variables::VariableKind;
use expr::Dim;
use expr::units::Dimension;
use std::collections::{BTreeMap, HashMap};

impl EquationSet {
    /// The SI dimension of each variable (and alias), parameter, derived parameter and input
    /// whose dimension follows from the units the model gives; names whose dimension cannot be
    /// told are absent. Used for unit-bearing output headers.
    ///
    /// Propagation: a parameter or input has its declared dimension; an equation
    /// `object = rhs` gives the object the dimension of `rhs` (`∫ rhs dt / C` for integral
    /// storage, `C · d(rhs)/dt` for derivative storage); on each bond `effort · flow` is a power.
    /// Inconsistent laws are not judged here: where two dimensions disagree the name is left out.
    pub fn dimensions(&self) -> BTreeMap<String, Dimension> {
        let mut known: HashMap<String, Dimension> = HashMap::new();
        known.insert("t".into(), Dimension::TIME);
        for p in &self.parameters {
            known.insert(p.name.clone(), p.dimension);
        }
        known.extend(self.input_dimensions.clone());
        for d in &self.prelude {
            if let Some(dim) = self.dim(d.value, &known) {
                known.insert(d.name.clone(), dim);
            }
        }
        let pairs = self.bond_pairs();
        for _ in 0..=self.variables.len() {
            if !self.propagate(&mut known, &pairs) {
                break;
            }
        }
        let mut out = BTreeMap::new();
        for v in &self.variables {
            if let Some(&d) = known.get(&v.name) {
                for alias in &v.aliases {
                    out.insert(alias.clone(), d);
                }
            }
        }
        out.extend(known);
        out
    }

    fn dim(&self, id: expr::ExprId, known: &HashMap<String, Dimension>) -> Option<Dimension> {
        let env = |name: &str| known.get(name).copied();
        match self.pool.dimension_of(id, &env) {
            Ok(Dim::Known(d)) => Some(d),
            Ok(Dim::Number) => Some(Dimension::DIMENSIONLESS),
            _ => None,
        }
    }

    /// The effort and flow variable of each bond.
    fn bond_pairs(&self) -> Vec<(usize, usize)> {
        let mut by_bond: BTreeMap<&str, (Option<usize>, Option<usize>)> = BTreeMap::new();
        for (i, v) in self.variables.iter().enumerate() {
            for b in &v.bonds {
                let slot = by_bond.entry(b.as_str()).or_default();
                match v.kind {
                    VariableKind::Effort => slot.0 = Some(i),
                    VariableKind::Flow => slot.1 = Some(i),
                    VariableKind::Displacement | VariableKind::Momentum => {}
                }
            }
        }
        by_bond
            .values()
            .filter_map(|&(e, f)| Some((e?, f?)))
            .collect()
    }

    /// One sweep over the equations and bonds; whether anything new was learnt.
    fn propagate(&self, known: &mut HashMap<String, Dimension>, pairs: &[(usize, usize)]) -> bool {
        let mut changed = false;
        for e in &self.equations {
            let object = &self.variables[e.object.index()].name;
            if known.contains_key(object) {
                continue;
            }
            let Some(rhs) = self.dim(e.rhs, known) else {
                continue;
            };
            let coefficient = |c: Option<expr::ExprId>| match c {
                Some(c) => self.dim(c, known),
                None => Some(Dimension::DIMENSIONLESS),
            };
            let dim = match e.form {
                Form::Explicit => Some(rhs),
                Form::Integral { coefficient: c } => coefficient(c).and_then(|c| {
                    rhs.checked_mul(Dimension::TIME)
                        .and_then(|x| x.checked_div(c))
                }),
                Form::Derivative { coefficient: c } => coefficient(Some(c)).and_then(|c| {
                    c.checked_mul(rhs)
                        .and_then(|x| x.checked_div(Dimension::TIME))
                }),
                Form::Implicit => None,
            };
            if let Some(d) = dim {
                known.insert(object.clone(), d);
                changed = true;
            }
        }
        for &(e, f) in pairs {
            let (en, fln) = (&self.variables[e].name, &self.variables[f].name);
            match (known.get(en).copied(), known.get(fln).copied()) {
                (Some(de), None) => {
                    if let Some(df) = Dimension::POWER.checked_div(de) {
                        known.insert(fln.clone(), df);
                        changed = true;
                    }
                }
                (None, Some(df)) => {
                    if let Some(de) = Dimension::POWER.checked_div(df) {
                        known.insert(en.clone(), de);
                        changed = true;
                    }
                }
                _ => {}
            }
        }
        changed
    }
}
