//! Port declarations and the domains of connected ports.

use super::Flattener;
use crate::document::{ComponentDecl, Domain};
use crate::suggest::did_you_mean;
use std::collections::BTreeMap;

impl Flattener<'_> {
    /// Each port names an element of its component, once.
    pub(super) fn check_port_declarations(&mut self, component: &ComponentDecl) {
        let mut seen: BTreeMap<&str, crate::span::Span> = BTreeMap::new();
        for port in &component.ports {
            if let Some(first) = seen.get(port.name.as_str()) {
                let help = format!(
                    "`{}` is already a port{}; port names are unique",
                    port.name,
                    self.on_line(*first)
                );
                self.problem(port.name_span, format!("duplicate port `{}`", port.name))
                    .help = Some(help);
                continue;
            }
            seen.insert(&port.name, port.name_span);
            if component.elements.iter().any(|e| e.name == port.at) {
                continue;
            }
            let hint = did_you_mean(&port.at, component.elements.iter().map(|e| e.name.as_str()));
            self.problem(
                port.at_span,
                format!(
                    "port `{}` is at `{}`, which is no element of component `{}`{hint}",
                    port.name, port.at, component.name
                ),
            )
            .help = Some(
                "a port is bonded to an element of its component, usually a junction: `port inlet: hydraulic at J0` with `0:J0` in a bond"
                    .to_string(),
            );
        }
    }

    /// Ports joined by a bond, or through junctions, must share a domain: a hydraulic port
    /// bonded to a mechanical one is reported at the bond.
    pub(super) fn check_domains(&mut self) {
        let junctions: BTreeMap<&str, ()> = self
            .out
            .elements
            .iter()
            .filter(|e| e.kind == "0" || e.kind == "1")
            .map(|e| (e.name.as_str(), ()))
            .collect();
        // Union–find over element names joined by junction-to-junction bonds.
        let mut parent: BTreeMap<String, String> = BTreeMap::new();
        fn find(parent: &mut BTreeMap<String, String>, name: &str) -> String {
            let mut current = name.to_string();
            while let Some(next) = parent.get(&current) {
                if *next == current {
                    break;
                }
                current = next.clone();
            }
            current
        }
        for bond in &self.out.bonds {
            if junctions.contains_key(bond.from.as_str())
                && junctions.contains_key(bond.to.as_str())
            {
                let (a, b) = (find(&mut parent, &bond.from), find(&mut parent, &bond.to));
                if a != b {
                    let (low, high) = if a < b { (a, b) } else { (b, a) };
                    parent.insert(high, low);
                }
            }
        }
        let mut first: BTreeMap<String, usize> = BTreeMap::new();
        let mut found = Vec::new();
        // The power ports on each bond, so a port-to-port bond is found without a search.
        let mut on_bond: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        for (i, connection) in self.ports.iter().enumerate() {
            if connection.domain != Domain::Signal {
                on_bond.entry(connection.bond.as_str()).or_default().push(i);
            }
        }
        for (i, connection) in self.ports.iter().enumerate() {
            if connection.domain == Domain::Signal {
                continue;
            }
            // Port to port on one bond: compare the two directly.
            let other = on_bond
                .get(connection.bond.as_str())
                .and_then(|ports| ports.iter().copied().find(|&j| j != i));
            if let Some(j) = other {
                if j < i && self.ports[j].domain != connection.domain {
                    found.push((j, i));
                }
                continue;
            }
            if !junctions.contains_key(connection.outer.as_str()) {
                continue; // Bonded straight to an element, which has no domain of its own.
            }
            let key = find(&mut parent, &connection.outer);
            match first.get(&key) {
                None => {
                    first.insert(key, i);
                }
                Some(&j) if self.ports[j].domain != connection.domain => found.push((j, i)),
                Some(_) => {}
            }
        }
        for (j, i) in found {
            let (a, b) = (&self.ports[j], &self.ports[i]);
            let through = if a.bond == b.bond {
                String::new()
            } else {
                format!(" through `{}`", b.outer)
            };
            let message = format!(
                "port `{}` is {}, but it is connected{through} to port `{}`, which is {}",
                b.port_path(),
                b.domain.describe(),
                a.port_path(),
                a.domain.describe()
            );
            let help = "bonds join like domains; put the element that converts between them in between (a TF of area A turns pressure into force, a GY of displacement turns pressure into torque)".to_string();
            let span = b.span;
            self.problem(span, message).help = Some(help);
        }
    }
}
