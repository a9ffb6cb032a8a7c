//! SCAP, the sequential causality assignment procedure (Karnopp–Rosenberg), in linear time.
//!
//! The steps, each decision followed by propagation to a fixed point:
//! 1. sources (Se: stroke at the far end; Sf: at the Sf end);
//! 2. each C and I in preferred integral causality; one already forced is derivative;
//! 3. R elements with a declared preference; one already forced is an overridden preference;
//! 4. every R still free: an algebraic loop (default form conductance, `flow = φ(effort)`);
//! 5. every bond still free (junction structure with no element to decide): also reported as
//!    an algebraic loop (default stroke at its `To` end).
//!
//! An arbitrary choice (steps 4 and 5) tries both forms and keeps the one whose propagation
//! breaks no rule and strokes more bonds, so fewer choices are left (the default on a tie; if
//! both break a rule, the default and its conflicts). The trial undone never strokes more
//! bonds than the one kept, so this stays linear for models without conflicts.
//!
//! Within a step elements are taken in *name* order (step 5: bonds in bond name order), and
//! propagation runs a FIFO worklist over each element's bonds kept in the name order of their
//! other ends, so the result depends on the names and the structure only, never on insertion
//! order.
//!
//! Cost: each bond is assigned once (up to three times during an arbitrary choice); each
//! assignment updates two O(1) counters and may enqueue an element; a junction scans its bonds
//! at most once (when its variable becomes set, or when one bond is left). So SCAP is linear in
//! bonds + elements; the element name sort is O(n log n), skipped when insertion order already
//! is name order.

use crate::causal_graph::{Basis, CausalGraph, Causality, Choice};
use crate::report::{AlgebraicLoop, Conflict, LoopChoice, OverriddenPreference};
use crate::topology::{NONE, Topology, index};
use graph::{BondEnd, BondGraph, ElementKind, RPreference};
use std::collections::{BTreeMap, VecDeque};

/// Run SCAP on `graph`.
pub(crate) fn run(graph: &BondGraph) -> CausalGraph {
    let mut scap = Scap::new(graph);
    scap.check_port_counts();
    scap.sources();
    scap.storage();
    scap.preferred_resistors();
    scap.free_resistors();
    scap.free_bonds();
    #[cfg(test)]
    scap.assert_counters();
    scap.finish()
}

/// Which SCAP step a decision belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Step {
    Sources,
    Storage,
    PreferredResistors,
    FreeResistors,
    FreeBonds,
}

/// What a decision was made on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Origin {
    Element(u32),
    Bond(u32),
}

/// One SCAP decision: every bond its propagation fixes points back to it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Decision {
    pub(crate) step: Step,
    pub(crate) origin: Origin,
}

/// A derivative storage element's details, for the report.
pub(crate) struct Derivative {
    pub(crate) tied_to: String,
    pub(crate) path: Vec<String>,
}

/// What one trial of an arbitrary choice did.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    /// No rule broke.
    clean: bool,
    /// Bonds stroked, the chosen one included.
    n_bonds: usize,
}

/// One stroke of an arbitrary choice's propagation, with the counters undoing it restores.
struct Stroked {
    bond: u32,
    last_from: u32,
    last_to: u32,
}

/// The working state of one SCAP run.
pub(crate) struct Scap<'g> {
    pub(crate) graph: &'g BondGraph,
    pub(crate) topo: Topology,
    /// Per bond: the stroke end.
    pub(crate) strokes: Vec<Option<BondEnd>>,
    /// Per bond: why.
    pub(crate) basis: Vec<Option<Basis>>,
    /// Per bond: the decision whose propagation fixed it.
    pub(crate) decision_of: Vec<u32>,
    pub(crate) decisions: Vec<Decision>,
    /// Per junction: bonds that set its common variable (0: stroke at it; 1: stroke away).
    setters: Vec<u32>,
    /// Per junction, TF and GY: bonds without a stroke yet.
    unassigned: Vec<u32>,
    /// Per junction: the first bond that set its common variable.
    pub(crate) first_setter: Vec<u32>,
    /// Per junction: the bond assigned most recently at it.
    last: Vec<u32>,
    queue: VecDeque<u32>,
    /// While an arbitrary choice propagates: the bonds it fixes, with what undoing needs.
    collecting: Option<Vec<Stroked>>,
    /// Per element: storage causality.
    pub(crate) storage: Vec<Option<Causality>>,
    pub(crate) derivative: BTreeMap<u32, Derivative>,
    pub(crate) conflicts: Vec<Conflict>,
    pub(crate) loops: Vec<AlgebraicLoop>,
    pub(crate) overridden: Vec<OverriddenPreference>,
    /// Per element: the loop number (1-based) that last listed it, to list an R once.
    loop_mark: Vec<u32>,
}

impl<'g> Scap<'g> {
    fn new(graph: &'g BondGraph) -> Self {
        let topo = Topology::new(graph);
        let n_bonds = topo.ends.len();
        let n_elements = topo.kinds.len();
        let unassigned = (0..n_elements).map(|e| topo.degree(index(e))).collect();
        Scap {
            graph,
            topo,
            strokes: vec![None; n_bonds],
            basis: vec![None; n_bonds],
            decision_of: vec![NONE; n_bonds],
            decisions: Vec::new(),
            setters: vec![0; n_elements],
            unassigned,
            first_setter: vec![NONE; n_elements],
            last: vec![NONE; n_elements],
            queue: VecDeque::new(),
            collecting: None,
            storage: vec![None; n_elements],
            derivative: BTreeMap::new(),
            conflicts: Vec::new(),
            loops: Vec::new(),
            overridden: Vec::new(),
            loop_mark: vec![0; n_elements],
        }
    }

    /// Step 1: every source, in name order.
    fn sources(&mut self) {
        for k in 0..self.topo.element_order.len() {
            let e = self.topo.element_order[k];
            let want_at_self = match self.topo.kind(e) {
                Some(ElementKind::EffortSource) => false,
                Some(ElementKind::FlowSource) => true,
                _ => continue,
            };
            self.begin(Step::Sources, Origin::Element(e));
            for b in self.bond_indices(e) {
                // An already-stroked source bond that disagrees was reported when it was
                // stroked (see `touch`); one that agrees needs nothing.
                if self.strokes[b as usize].is_none() {
                    let end = self.end_at(b, e, want_at_self);
                    self.set(b, end, Basis::Source(id(e)));
                    self.propagate();
                }
            }
        }
    }

    /// Step 2: every C and I in preferred integral causality, in name order.
    fn storage(&mut self) {
        for k in 0..self.topo.element_order.len() {
            let e = self.topo.element_order[k];
            let want_at_self = match self.topo.kind(e) {
                Some(ElementKind::Capacitor) => false,
                Some(ElementKind::Inertia) => true,
                _ => continue,
            };
            self.begin(Step::Storage, Origin::Element(e));
            let mut causality = Causality::Integral;
            for b in self.bond_indices(e) {
                let want = self.end_at(b, e, want_at_self);
                match self.strokes[b as usize] {
                    None => {
                        self.set(b, want, Basis::Storage(id(e)));
                        self.propagate();
                    }
                    Some(end) if end == want => {}
                    Some(_) => {
                        if causality == Causality::Integral {
                            let derivative = Derivative {
                                tied_to: self.origin_name(b),
                                path: self.path_to(b, e),
                            };
                            self.derivative.insert(e, derivative);
                        }
                        causality = Causality::Derivative;
                    }
                }
            }
            self.storage[e as usize] = Some(causality);
        }
    }

    /// Step 3: R elements with a declared preference, in name order.
    fn preferred_resistors(&mut self) {
        for k in 0..self.topo.element_order.len() {
            let e = self.topo.element_order[k];
            if self.topo.kind(e) != Some(ElementKind::Resistor) {
                continue;
            }
            let Some(preferred) = self.graph.try_element(id(e)).and_then(|el| el.preference) else {
                continue;
            };
            self.begin(Step::PreferredResistors, Origin::Element(e));
            let want_at_self = preferred == RPreference::Conductance;
            for b in self.bond_indices(e) {
                let want = self.end_at(b, e, want_at_self);
                match self.strokes[b as usize] {
                    None => {
                        self.set(b, want, Basis::Preferred(id(e)));
                        self.propagate();
                    }
                    Some(end) if end == want => {}
                    Some(_) => self.record_override(e, b, preferred),
                }
            }
        }
    }

    /// Step 4: every R still free, in name order: algebraic loops.
    fn free_resistors(&mut self) {
        for k in 0..self.topo.element_order.len() {
            let e = self.topo.element_order[k];
            if self.topo.kind(e) != Some(ElementKind::Resistor) {
                continue;
            }
            for b in self.bond_indices(e) {
                if self.strokes[b as usize].is_none() {
                    self.begin(Step::FreeResistors, Origin::Element(e));
                    let conductance = self.topo.side(b, e);
                    self.choose(b, conductance, Basis::Arbitrary(Choice::Resistor(id(e))));
                    self.record_loop(LoopChoice::Resistor, Some(e));
                }
            }
        }
    }

    /// Step 5: every bond still free, in name order: algebraic loops too.
    fn free_bonds(&mut self) {
        let free: Vec<u32> = (0..index(self.strokes.len()))
            .filter(|&b| {
                self.strokes[b as usize].is_none() && self.topo.ends[b as usize][0] != NONE
            })
            .collect();
        let names = free.iter().map(|&b| (self.bond_name(b), b as usize));
        for b in crate::topology::name_order(names) {
            if self.strokes[b as usize].is_none() {
                self.begin(Step::FreeBonds, Origin::Bond(b));
                self.choose(b, BondEnd::To, Basis::Arbitrary(Choice::Bond(bond_id(b))));
                self.record_loop(LoopChoice::Bond, None);
            }
        }
    }

    /// An arbitrary choice on `bond`: try both ends and keep the one whose propagation breaks
    /// no rule and strokes more bonds (so fewer choices are left), `first` on a tie or when
    /// both break a rule (their conflicts are then reported). The bonds the kept choice fixed
    /// are left in `self.collecting`.
    ///
    /// Linear when no rule breaks: the trial undone strokes at most as many bonds as the
    /// one kept, and each is stroked at most three times.
    fn choose(&mut self, bond: u32, first: BondEnd, basis: Basis) {
        let n_conflicts = self.conflicts.len();
        let first_trial = self.trial(bond, first, basis);
        self.undo();
        self.conflicts.truncate(n_conflicts);
        let second_trial = self.trial(bond, first.opposite(), basis);
        let keep_second = match (first_trial, second_trial) {
            (Outcome { clean: true, .. }, Outcome { clean: false, .. }) => false,
            (Outcome { clean: false, .. }, Outcome { clean: true, .. }) => true,
            (Outcome { clean: true, .. }, Outcome { clean: true, .. }) => {
                second_trial.n_bonds > first_trial.n_bonds
            }
            _ => false,
        };
        if !keep_second {
            self.undo();
            self.conflicts.truncate(n_conflicts);
            self.trial(bond, first, basis);
        }
    }

    /// Stroke `bond` at `end` and propagate, logging every stroke so it can be undone.
    fn trial(&mut self, bond: u32, end: BondEnd, basis: Basis) -> Outcome {
        let n_conflicts = self.conflicts.len();
        self.collecting = Some(Vec::new());
        self.set(bond, end, basis);
        self.propagate();
        Outcome {
            clean: self.conflicts.len() == n_conflicts,
            n_bonds: self.collecting.as_ref().map_or(0, Vec::len),
        }
    }

    /// Take back every stroke of the current trial, newest first, restoring the counters.
    fn undo(&mut self) {
        let log = self.collecting.take().unwrap_or_default();
        for entry in log.iter().rev() {
            let b = entry.bond;
            let [from, to] = self.topo.ends[b as usize];
            self.untouch(to, b, entry.last_to);
            self.untouch(from, b, entry.last_from);
            let i = b as usize;
            self.strokes[i] = None;
            self.basis[i] = None;
            self.decision_of[i] = NONE;
        }
        self.queue.clear();
    }

    /// The inverse of [`Scap::touch`] for a stroke about to be taken back.
    fn untouch(&mut self, element: u32, bond: u32, last: u32) {
        let e = element as usize;
        let zero = match self.topo.kind(element) {
            Some(ElementKind::ZeroJunction) => true,
            Some(ElementKind::OneJunction) => false,
            Some(ElementKind::Transformer | ElementKind::Gyrator) => {
                if self.topo.degree(element) == 2 {
                    self.unassigned[e] += 1;
                }
                return;
            }
            _ => return,
        };
        self.unassigned[e] += 1;
        self.last[e] = last;
        if self.stroke_is_at(bond, element) == zero {
            self.setters[e] -= 1;
            if self.first_setter[e] == bond {
                self.first_setter[e] = NONE;
            }
        }
    }

    /// Start a new decision.
    fn begin(&mut self, step: Step, origin: Origin) {
        self.decisions.push(Decision { step, origin });
    }

    /// The step of the decision being propagated.
    pub(crate) fn current_step(&self) -> Step {
        self.decisions.last().map_or(Step::Sources, |d| d.step)
    }

    /// The bonds of `element`, by value, so the caller may stroke bonds while iterating.
    /// One-port elements have one bond in a well-formed graph: that case does not allocate.
    fn bond_indices(&self, element: u32) -> impl Iterator<Item = u32> + use<> {
        let (single, many) = match self.topo.bonds_of(element) {
            &[bond] => (Some(bond), Vec::new()),
            bonds => (None, bonds.to_vec()),
        };
        single.into_iter().chain(many)
    }

    /// The end of `bond` at `element` if `at_element`, else the other end.
    fn end_at(&self, bond: u32, element: u32, at_element: bool) -> BondEnd {
        let side = self.topo.side(bond, element);
        if at_element { side } else { side.opposite() }
    }

    /// Stroke `bond` at `end` and update both ends' counters; conflicts are recorded here.
    fn set(&mut self, bond: u32, end: BondEnd, basis: Basis) {
        let i = bond as usize;
        self.strokes[i] = Some(end);
        self.basis[i] = Some(basis);
        self.decision_of[i] = index(self.decisions.len().saturating_sub(1));
        let [from, to] = self.topo.ends[i];
        if let Some(log) = &mut self.collecting {
            let last_of = |e: u32| self.last.get(e as usize).copied().unwrap_or(NONE);
            log.push(Stroked {
                bond,
                last_from: last_of(from),
                last_to: last_of(to),
            });
        }
        self.touch(from, bond);
        self.touch(to, bond);
    }

    /// `bond` at `element` was just stroked: update the element's counters, check its rule,
    /// and enqueue it when its rule now forces a stroke.
    fn touch(&mut self, element: u32, bond: u32) {
        match self.topo.kind(element) {
            Some(ElementKind::ZeroJunction) => self.touch_junction(element, bond, true),
            Some(ElementKind::OneJunction) => self.touch_junction(element, bond, false),
            Some(ElementKind::Transformer | ElementKind::Gyrator) => {
                self.touch_two_port(element, bond)
            }
            Some(ElementKind::EffortSource) if self.stroke_is_at(bond, element) => {
                self.source_conflict(element, bond);
            }
            Some(ElementKind::FlowSource) if !self.stroke_is_at(bond, element) => {
                self.source_conflict(element, bond);
            }
            _ => {}
        }
    }

    fn touch_junction(&mut self, element: u32, bond: u32, zero: bool) {
        let e = element as usize;
        self.unassigned[e] -= 1;
        self.last[e] = bond;
        let unassigned = self.unassigned[e];
        if self.stroke_is_at(bond, element) == zero {
            self.setters[e] += 1;
            if self.setters[e] == 1 {
                self.first_setter[e] = bond;
                if unassigned > 0 {
                    self.queue.push_back(element);
                }
            } else {
                self.junction_conflict(element, bond, true);
            }
        } else if self.setters[e] == 0 {
            match unassigned {
                0 => self.junction_conflict(element, bond, false),
                1 => self.queue.push_back(element),
                _ => {}
            }
        }
    }

    fn touch_two_port(&mut self, element: u32, bond: u32) {
        if self.topo.degree(element) != 2 {
            return; // Reported as a port-count conflict; nothing to propagate.
        }
        let e = element as usize;
        self.unassigned[e] -= 1;
        match self.unassigned[e] {
            1 => self.queue.push_back(element),
            0 => self.check_two_port(element, bond),
            _ => {}
        }
    }

    /// Whether `bond`'s stroke is at `element`'s end.
    pub(crate) fn stroke_is_at(&self, bond: u32, element: u32) -> bool {
        self.strokes[bond as usize] == Some(self.topo.side(bond, element))
    }

    /// Run the worklist to a fixed point.
    fn propagate(&mut self) {
        while let Some(element) = self.queue.pop_front() {
            match self.topo.kind(element) {
                Some(ElementKind::ZeroJunction) => self.fire_junction(element, true),
                Some(ElementKind::OneJunction) => self.fire_junction(element, false),
                Some(ElementKind::Transformer) => self.fire_two_port(element, false),
                Some(ElementKind::Gyrator) => self.fire_two_port(element, true),
                _ => {}
            }
        }
    }

    /// A junction's rule: once a bond sets its variable, every other bond gets the other
    /// stroke; with no setter and one bond left, that bond must set it.
    fn fire_junction(&mut self, element: u32, zero: bool) {
        let e = element as usize;
        if self.unassigned[e] == 0 {
            return;
        }
        let (start, end) = self.topo.range(element);
        if self.setters[e] > 0 {
            let from_bond = self.first_setter[e];
            for k in start..end {
                let b = self.topo.adjacency_at(k);
                if self.strokes[b as usize].is_none() {
                    // Not a setter: at a 0-junction the stroke goes away from it, at a
                    // 1-junction it goes at it.
                    let stroke = self.end_at(b, element, !zero);
                    self.set(b, stroke, propagated(element, from_bond));
                }
            }
        } else if self.unassigned[e] == 1 {
            let from_bond = self.last[e];
            let free = (start..end)
                .map(|k| self.topo.adjacency_at(k))
                .find(|&b| self.strokes[b as usize].is_none());
            if let Some(b) = free {
                let stroke = self.end_at(b, element, zero);
                self.set(b, stroke, propagated(element, from_bond));
            }
        }
    }

    /// TF: exactly one stroke at it; GY: zero or two. One bond fixed fixes the other.
    fn fire_two_port(&mut self, element: u32, gyrator: bool) {
        let bonds = self.topo.bonds_of(element);
        let &[first, second] = bonds else {
            return;
        };
        let (fixed, free) = match (self.strokes[first as usize], self.strokes[second as usize]) {
            (Some(_), None) => (first, second),
            (None, Some(_)) => (second, first),
            _ => return,
        };
        let fixed_at = self.stroke_is_at(fixed, element);
        let free_at = if gyrator { fixed_at } else { !fixed_at };
        let stroke = self.end_at(free, element, free_at);
        self.set(free, stroke, propagated(element, fixed));
    }

    /// Both bonds of a TF or GY are stroked: check its rule.
    fn check_two_port(&mut self, element: u32, bond: u32) {
        let &[first, second] = self.topo.bonds_of(element) else {
            return;
        };
        let n_at = [first, second]
            .iter()
            .filter(|&&b| self.stroke_is_at(b, element))
            .count();
        let broken = match self.topo.kind(element) {
            Some(ElementKind::Transformer) => n_at != 1,
            Some(ElementKind::Gyrator) => n_at == 1,
            _ => false,
        };
        if broken {
            let other = if first == bond { second } else { first };
            self.two_port_conflict(element, bond, other, n_at);
        }
    }

    /// The algebraic loop the last arbitrary choice made.
    fn record_loop(&mut self, choice: LoopChoice, chosen_resistor: Option<u32>) {
        let bonds: Vec<u32> = self
            .collecting
            .take()
            .unwrap_or_default()
            .iter()
            .map(|t| t.bond)
            .collect();
        let stamp = index(self.loops.len() + 1);
        let mut resistors = Vec::new();
        if let Some(r) = chosen_resistor {
            self.loop_mark[r as usize] = stamp;
            resistors.push(self.element_name(r).to_string());
        }
        for &b in &bonds {
            for e in self.topo.ends[b as usize] {
                if self.topo.kind(e) == Some(ElementKind::Resistor)
                    && self.loop_mark[e as usize] != stamp
                {
                    self.loop_mark[e as usize] = stamp;
                    resistors.push(self.element_name(e).to_string());
                }
            }
        }
        let chosen = match (chosen_resistor, bonds.first()) {
            (Some(r), _) => self.element_name(r).to_string(),
            (None, Some(&b)) => self.bond_name(b).to_string(),
            (None, None) => String::new(),
        };
        let (form, stroke_at) = match bonds.first() {
            Some(&b) => {
                let end = self.strokes[b as usize].unwrap_or(BondEnd::To);
                let at = self.topo.element_at(b, end);
                let form = chosen_resistor.map(|r| {
                    if at == r {
                        RPreference::Conductance
                    } else {
                        RPreference::Resistance
                    }
                });
                (form, self.element_name(at).to_string())
            }
            None => (None, String::new()),
        };
        let bonds = bonds
            .iter()
            .map(|&b| self.bond_name(b).to_string())
            .collect();
        self.loops.push(AlgebraicLoop {
            choice,
            chosen,
            form,
            stroke_at,
            bonds,
            resistors,
        });
    }

    fn record_override(&mut self, element: u32, bond: u32, preferred: RPreference) {
        let actual = match preferred {
            RPreference::Conductance => RPreference::Resistance,
            RPreference::Resistance => RPreference::Conductance,
        };
        self.overridden.push(OverriddenPreference {
            element: self.element_name(element).to_string(),
            bond: self.bond_name(bond).to_string(),
            preferred,
            actual,
            forced_by: self.origin_name(bond),
            path: self.path_to(bond, element),
        });
    }
}

#[cfg(test)]
impl Scap<'_> {
    /// Every counter agrees with the strokes recomputed from scratch (after step 5, and so
    /// after every undo of an arbitrary choice).
    fn assert_counters(&self) {
        for e in 0..index(self.topo.kinds.len()) {
            let bonds = self.topo.bonds_of(e);
            let stroked = bonds
                .iter()
                .filter(|&&b| self.strokes[b as usize].is_some());
            let n_unassigned = bonds.len() - stroked.count();
            let at = bonds.iter().filter(|&&b| self.stroke_is_at(b, e)).count();
            match self.topo.kind(e) {
                Some(ElementKind::ZeroJunction) => {
                    assert_eq!(self.unassigned[e as usize] as usize, n_unassigned);
                    assert_eq!(self.setters[e as usize] as usize, at);
                }
                Some(ElementKind::OneJunction) => {
                    assert_eq!(self.unassigned[e as usize] as usize, n_unassigned);
                    assert_eq!(self.setters[e as usize] as usize, bonds.len() - at);
                }
                Some(ElementKind::Transformer | ElementKind::Gyrator) if bonds.len() == 2 => {
                    assert_eq!(self.unassigned[e as usize] as usize, n_unassigned);
                }
                _ => {}
            }
            assert_eq!(n_unassigned, 0, "step 5 strokes every bond");
        }
        assert!(self.queue.is_empty());
    }
}

fn propagated(through: u32, from_bond: u32) -> Basis {
    Basis::Propagated {
        through: id(through),
        from_bond: bond_id(from_bond),
    }
}

/// An element id from a dense index.
pub(crate) fn id(element: u32) -> graph::ElementId {
    graph::ElementId::new(element as usize)
}

/// A bond id from a dense index.
pub(crate) fn bond_id(bond: u32) -> graph::BondId {
    graph::BondId::new(bond as usize)
}
