//! The statement parser: logical lines into a [`Model`], collecting every syntax error.

mod components;
mod elements;
mod values;

use crate::diagnostic::{Decorate, Diagnostics, Sink};
use crate::document::{ElementDecl, Model};
use crate::lexer::{Cursor, LogicalLine, lex};
use crate::span::{Source, Span};
use crate::suggest::did_you_mean;
use std::collections::BTreeMap;

/// The statement keywords, in the order the format documents them.
pub(crate) const KEYWORDS: [&str; 11] = [
    "title",
    "param",
    "input",
    "table",
    "bond",
    "signal",
    "init",
    "component",
    "port",
    "use",
    "end",
];

/// A syntax error that ends the statement it is in.
pub(crate) struct Syntax {
    pub(crate) span: Span,
    pub(crate) message: String,
    pub(crate) help: Option<String>,
}

pub(crate) type PResult<T> = Result<T, Syntax>;

/// `expected …, found …` at the cursor.
pub(crate) fn expected(cursor: &mut Cursor<'_>, what: &str) -> Syntax {
    let found = cursor.found();
    Syntax {
        span: cursor.next_span(),
        message: format!("expected {what}, found {found}"),
        help: None,
    }
}

impl Syntax {
    pub(crate) fn new(span: Span, message: impl Into<String>) -> Syntax {
        Syntax {
            span,
            message: message.into(),
            help: None,
        }
    }

    pub(crate) fn help(mut self, help: impl Into<String>) -> Syntax {
        self.help = Some(help.into());
        self
    }
}

/// A junction declared inline in a bond chain (`1:J1L`).
struct InlineJunction {
    kind: String,
    name: String,
    kind_span: Span,
    name_span: Span,
}

/// The parser's state over one file.
pub(crate) struct Parser<'a> {
    pub(crate) sink: Sink<'a>,
    pub(crate) model: Model,
    inline: Vec<InlineJunction>,
    title_span: Span,
    /// The component being read, between `component` and `end`.
    open: Option<components::Open>,
}

/// Parse model text; `path` names the file in diagnostics.
pub(crate) fn parse(path: &str, text: &str) -> Result<Model, Diagnostics> {
    let source = Source::new(path, text);
    let lexed = lex(text);
    let mut parser = Parser {
        sink: Sink::new(&source),
        model: Model::default(),
        inline: Vec::new(),
        title_span: Span::NONE,
        open: None,
    };
    for line in &lexed.lines {
        let mut cursor = Cursor::new(&lexed.masked, line.start, line.end);
        if let Err(e) = parser.statement(&mut cursor, line) {
            let d = parser.sink.error(e.span, e.message);
            if let Some(help) = e.help {
                d.help(help);
            }
        }
    }
    parser.close_unended();
    parser.declare_inline_junctions();
    let Parser {
        sink, mut model, ..
    } = parser;
    sink.finish()?;
    model.source = source.clone();
    Ok(model)
}

impl Parser<'_> {
    fn statement(&mut self, cursor: &mut Cursor<'_>, line: &LogicalLine) -> PResult<()> {
        let Some((word, span)) = cursor.word() else {
            return Err(expected(
                cursor,
                "a statement (title, param, input, table, bond, signal, init, component, use) or an element kind",
            ));
        };
        let description = line.comment.clone();
        if self.open.is_some() && matches!(word.as_str(), "title" | "input" | "table" | "component")
        {
            return Err(components::not_in_component(&word, span));
        }
        match word.as_str() {
            "title" => self.title(cursor, span),
            "param" => self.param(cursor, description),
            "input" => self.input(cursor, description),
            "table" => self.table(cursor, description),
            "component" => self.component(cursor, span, description),
            "port" => self.port(cursor, span, description),
            "use" => self.use_statement(cursor, description),
            "end" => self.end(cursor, span),
            "bond" => self.bond(cursor),
            "signal" => self.signal(cursor),
            "init" => self.init(cursor, description),
            _ if graph::ElementKind::from_symbol(&word).is_some() => {
                self.element(cursor, word, span, description)
            }
            _ => Err(unknown_statement(&word, span)),
        }
    }

    fn title(&mut self, cursor: &mut Cursor<'_>, span: Span) -> PResult<()> {
        let (text, text_span) = cursor.rest();
        if text.is_empty() {
            return Err(Syntax::new(
                text_span,
                "expected the model's title after `title`",
            ));
        }
        if self.model.title.is_some() {
            let first = self.sink.source.locate(self.title_span).map(|l| l.line);
            let help = match first {
                Some(line) => format!("keep one `title` line (the first is on line {line})"),
                None => "keep one `title` line".to_string(),
            };
            self.sink
                .error(span, "the model already has a title")
                .help(help);
            return Ok(());
        }
        self.model.title = Some(text.to_string());
        self.title_span = span;
        Ok(())
    }

    /// Record a junction written inline in a bond (`1:J1L`).
    pub(crate) fn inline_junction(&mut self, kind: &str, kind_span: Span, name: &str, span: Span) {
        self.inline.push(InlineJunction {
            kind: kind.to_string(),
            name: name.to_string(),
            kind_span,
            name_span: span,
        });
    }

    /// Turn the first inline use of each undeclared junction into a declaration, check that
    /// every inline use agrees with the declaration, and order elements by position.
    pub(crate) fn declare_inline_junctions(&mut self) {
        let mut declared: BTreeMap<String, (String, Span)> = self
            .model
            .elements
            .iter()
            .map(|e| (e.name.clone(), (e.kind.clone(), e.name_span)))
            .collect();
        for inline in std::mem::take(&mut self.inline) {
            match declared.get(&inline.name) {
                Some((kind, _)) if *kind == inline.kind => {}
                Some((kind, _)) => {
                    let message = format!(
                        "`{}` is declared as {kind}, but written here as a {}-junction",
                        inline.name, inline.kind
                    );
                    self.sink
                        .error(inline.kind_span.to(inline.name_span), message)
                        .element(&inline.name)
                        .help(format!("write `{}` alone to refer to it", inline.name));
                }
                None => {
                    declared.insert(inline.name.clone(), (inline.kind.clone(), inline.name_span));
                    self.model.elements.push(ElementDecl {
                        kind: inline.kind,
                        name: inline.name,
                        prefers: None,
                        law: None,
                        description: None,
                        kind_span: inline.kind_span,
                        name_span: inline.name_span,
                        prefers_span: Span::NONE,
                    });
                }
            }
        }
        self.model
            .elements
            .sort_by_key(|e| e.kind_span.range().map_or(usize::MAX, |r| r.start));
    }
}

fn unknown_statement(word: &str, span: Span) -> Syntax {
    let symbols = [
        "Se", "SE", "SP", "ST", "SF", "MSe", "Sf", "SQ", "Sw", "Sv", "MSf", "R", "MR", "C", "MC",
        "I", "MI", "TF", "MTF", "GY", "MGY",
    ];
    let candidates = KEYWORDS.iter().chain(symbols.iter()).copied();
    let hint = did_you_mean(word, candidates);
    Syntax::new(
        span,
        format!("unknown statement or element kind `{word}`{hint}"),
    )
    .help(format!(
        "a line starts with a statement ({}) or an element kind: {}",
        KEYWORDS.join(", "),
        graph::ElementKind::SYMBOLS
    ))
}
