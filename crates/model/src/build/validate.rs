//! The graph's own validation, its errors mapped back to the declarations at fault.

use super::Builder;
use crate::diagnostic::Decorate;
use crate::span::Span;
use graph::{GraphError, PortCount};

impl Builder<'_> {
    pub(super) fn validate(&mut self) {
        let Err(errors) = self.graph.validate() else {
            return;
        };
        for error in errors.0 {
            let (span, element, help) = self.locate_graph_error(&error);
            let d = self.sink.error(span, error.to_string());
            if let Some(element) = element {
                d.element(&element);
            }
            if let Some(help) = help {
                d.help(help);
            }
        }
    }

    fn element_span(&self, name: &str) -> Span {
        self.model
            .elements
            .iter()
            .find(|e| e.name == name)
            .map_or(Span::NONE, |e| e.name_span)
    }

    fn locate_graph_error(&self, error: &GraphError) -> (Span, Option<String>, Option<String>) {
        match error {
            GraphError::WrongPortCount {
                element, expected, ..
            } => {
                let help = match expected {
                    PortCount::Exactly(1) => format!("bond it once, e.g. `bond J1 -> {element}`"),
                    PortCount::Exactly(_) => format!(
                        "put it between two bonds in the power direction: `bond A -> {element} -> B`"
                    ),
                    PortCount::AtLeast(_) => {
                        "a junction joins two or more bonds; remove it or bond more elements to it"
                            .to_string()
                    }
                };
                (
                    self.element_span(element),
                    Some(element.clone()),
                    Some(help),
                )
            }
            GraphError::TwoPortDirection { element, .. } => (
                self.element_span(element),
                Some(element.clone()),
                Some(format!(
                    "write its bonds in the power direction, one into it and one out: `bond A -> {element} -> B`"
                )),
            ),
            GraphError::CannotBeModulated {
                signal, element, ..
            } => {
                let span = self
                    .model
                    .signals
                    .iter()
                    .find(|s| s.name == *signal && s.to == *element)
                    .map_or_else(|| self.element_span(element), |s| s.to_span);
                (span, Some(element.clone()), None)
            }
            GraphError::LawDoesNotFit { element, .. }
            | GraphError::PreferenceOnNonResistor { element, .. }
            | GraphError::SelfBond { element, .. }
            | GraphError::DuplicateSignal { element, .. } => {
                (self.element_span(element), Some(element.clone()), None)
            }
            GraphError::SignalFromNonJunction { element, .. }
            | GraphError::UnknownElement { name: element } => {
                (self.element_span(element), Some(element.clone()), None)
            }
            _ => (Span::NONE, None, None),
        }
    }
}
