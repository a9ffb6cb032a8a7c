//! SI units: parse unit text such as `MPa`, `kN*s/m` or `m^2/s/Pa^0.5`, convert to SI, and
//! print dimensions.
//!
//! Symbols: the base units `m`, `g` (SI mass base `kg`), `s`, `A`, `K`, `mol`, `cd`; the derived
//! units `N`, `Pa`, `J`, `W`, `V`, `C`, `Hz`; `bar`, `L` (also `l`), `rad`; and `rev` (2π rad), `deg`,
//! `min`, `h`, `rpm` (rev/min), `cc` (cm³), `psi`, which take no prefix.
//! SI prefixes `p n u µ m c d k M G` go on the others (`mm`, `µm`, `kN`, `MPa`, `mbar`, `mL`).
//! Products are written `*`, `.`, `·` or a space; `/` divides the next factor only (so
//! `m^2/s/Pa^0.5` is m²·s⁻¹·Pa⁻⁰·⁵); exponents are `^2`, `^-1`, `^0.5`, `^(1/2)`; `1` is
//! dimensionless (`1/s`).
//! Radians are dimensionless. Temperatures are absolute (no °C offset).
//!
//! ```
//! use expr::units::{Dimension, parse_quantity, parse_unit};
//!
//! let k = parse_unit("m^2/s/Pa^0.5").unwrap();
//! assert_eq!(k.dimension.to_string(), "kg^-0.5·m^2.5");
//! assert_eq!(parse_unit("kN*s/m").unwrap().to_si(1.57), 1570.0);
//! let q = parse_quantity("1.4 GPa").unwrap();
//! assert_eq!(q.si(), (1.4e9, Dimension::PRESSURE));
//! let err = parse_unit("Mpa").unwrap_err();
//! assert_eq!(err.to_string(), "unknown unit `Mpa`; did you mean `MPa`?");
//! ```

use crate::suggest::{did_you_mean, suggest};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;
use std::ops::{Div, Mul, Range};

/// Exponents of the SI base dimensions (kg, m, s, A, K, mol, cd), in halves so that
/// orifice coefficients (`Pa^0.5`) are exact: `Dimension([2, 0, 0, 0, 0, 0, 0])` is kg¹.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Dimension(pub [i16; 7]);

/// A unit: a scale to SI and a dimension.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    /// Multiply a value in this unit by `scale` to get SI.
    pub scale: f64,
    /// The dimension.
    pub dimension: Dimension,
}

/// Build a dimension from whole exponents of kg, m, s, A, K, mol, cd.
const fn dim(kg: i16, m: i16, s: i16, a: i16, k: i16, mol: i16, cd: i16) -> Dimension {
    Dimension([2 * kg, 2 * m, 2 * s, 2 * a, 2 * k, 2 * mol, 2 * cd])
}

impl Dimension {
    /// The symbols of the base dimensions, in storage order.
    pub const BASE_SYMBOLS: [&'static str; 7] = ["kg", "m", "s", "A", "K", "mol", "cd"];
    /// A pure number (also angles in radians).
    pub const DIMENSIONLESS: Dimension = dim(0, 0, 0, 0, 0, 0, 0);
    /// kg.
    pub const MASS: Dimension = dim(1, 0, 0, 0, 0, 0, 0);
    /// m.
    pub const LENGTH: Dimension = dim(0, 1, 0, 0, 0, 0, 0);
    /// s.
    pub const TIME: Dimension = dim(0, 0, 1, 0, 0, 0, 0);
    /// A.
    pub const CURRENT: Dimension = dim(0, 0, 0, 1, 0, 0, 0);
    /// K.
    pub const TEMPERATURE: Dimension = dim(0, 0, 0, 0, 1, 0, 0);
    /// mol.
    pub const AMOUNT: Dimension = dim(0, 0, 0, 0, 0, 1, 0);
    /// cd.
    pub const LUMINOUS_INTENSITY: Dimension = dim(0, 0, 0, 0, 0, 0, 1);
    /// m².
    pub const AREA: Dimension = dim(0, 2, 0, 0, 0, 0, 0);
    /// m³.
    pub const VOLUME: Dimension = dim(0, 3, 0, 0, 0, 0, 0);
    /// m/s.
    pub const VELOCITY: Dimension = dim(0, 1, -1, 0, 0, 0, 0);
    /// m/s².
    pub const ACCELERATION: Dimension = dim(0, 1, -2, 0, 0, 0, 0);
    /// 1/s (frequency, angular velocity).
    pub const FREQUENCY: Dimension = dim(0, 0, -1, 0, 0, 0, 0);
    /// m³/s, the flow of hydraulic bonds.
    pub const VOLUME_FLOW: Dimension = dim(0, 3, -1, 0, 0, 0, 0);
    /// kg/m³.
    pub const DENSITY: Dimension = dim(1, -3, 0, 0, 0, 0, 0);
    /// N = kg·m·s⁻².
    pub const FORCE: Dimension = dim(1, 1, -2, 0, 0, 0, 0);
    /// Pa = N/m², the effort of hydraulic bonds.
    pub const PRESSURE: Dimension = dim(1, -1, -2, 0, 0, 0, 0);
    /// J = N·m (also torque).
    pub const ENERGY: Dimension = dim(1, 2, -2, 0, 0, 0, 0);
    /// W = J/s.
    pub const POWER: Dimension = dim(1, 2, -3, 0, 0, 0, 0);
    /// C = A·s.
    pub const CHARGE: Dimension = dim(0, 0, 1, 1, 0, 0, 0);
    /// V = W/A.
    pub const VOLTAGE: Dimension = dim(1, 2, -3, -1, 0, 0, 0);

    /// Dimensions printed by their derived-unit symbol rather than in base form.
    const NAMED: [(Dimension, &'static str); 6] = [
        (Dimension::FORCE, "N"),
        (Dimension::PRESSURE, "Pa"),
        (Dimension::ENERGY, "J"),
        (Dimension::POWER, "W"),
        (Dimension::CHARGE, "C"),
        (Dimension::VOLTAGE, "V"),
    ];

    /// Whether every exponent is zero.
    pub fn is_dimensionless(self) -> bool {
        self == Dimension::DIMENSIONLESS
    }

    /// The exponent of base dimension `i` (in [`BASE_SYMBOLS`](Self::BASE_SYMBOLS) order).
    ///
    /// # Panics
    /// If `i >= 7`.
    pub fn exponent(self, i: usize) -> f64 {
        f64::from(self.0[i]) / 2.0
    }

    fn zip(self, other: Dimension, f: impl Fn(i16, i16) -> Option<i16>) -> Option<Dimension> {
        let mut out = [0i16; 7];
        for (i, o) in out.iter_mut().enumerate() {
            *o = f(self.0[i], other.0[i])?;
        }
        Some(Dimension(out))
    }

    /// The dimension of a product, or `None` on exponent overflow.
    pub fn checked_mul(self, other: Dimension) -> Option<Dimension> {
        self.zip(other, i16::checked_add)
    }

    /// The dimension of a quotient, or `None` on exponent overflow.
    pub fn checked_div(self, other: Dimension) -> Option<Dimension> {
        self.zip(other, i16::checked_sub)
    }

    /// The dimension raised to `halves / 2`, or `None` if an exponent would overflow or not be
    /// a multiple of ½.
    pub fn checked_pow_halves(self, halves: i32) -> Option<Dimension> {
        let mut out = [0i16; 7];
        for (o, &h) in out.iter_mut().zip(&self.0) {
            let twice = i32::from(h).checked_mul(halves)?;
            if twice % 2 != 0 {
                return None;
            }
            *o = i16::try_from(twice / 2).ok()?;
        }
        Some(Dimension(out))
    }

    /// The dimension raised to `exponent` (which must be a multiple of ½), or `None`.
    pub fn checked_pow(self, exponent: f64) -> Option<Dimension> {
        let halves = exponent * 2.0;
        if halves.fract() != 0.0 || halves.abs() > f64::from(i16::MAX) {
            return None;
        }
        self.checked_pow_halves(halves as i32)
    }

    /// The base-unit form, e.g. `kg·m^-1·s^-2`, or `1` when dimensionless.
    pub fn base_form(self) -> String {
        if self.is_dimensionless() {
            return "1".to_string();
        }
        let parts: Vec<String> = (0..7)
            .filter(|&i| self.0[i] != 0)
            .map(|i| {
                let symbol = Dimension::BASE_SYMBOLS[i];
                match self.0[i] {
                    2 => symbol.to_string(),
                    h if h % 2 == 0 => format!("{symbol}^{}", h / 2),
                    h => format!("{symbol}^{}", f64::from(h) / 2.0),
                }
            })
            .collect();
        parts.join("·")
    }
}

impl Mul for Dimension {
    type Output = Dimension;
    /// The dimension of a product (exponents saturate at the `i16` range).
    fn mul(self, other: Dimension) -> Dimension {
        self.zip(other, |a, b| Some(a.saturating_add(b)))
            .unwrap_or_default()
    }
}

impl Div for Dimension {
    type Output = Dimension;
    /// The dimension of a quotient (exponents saturate at the `i16` range).
    fn div(self, other: Dimension) -> Dimension {
        self.zip(other, |a, b| Some(a.saturating_sub(b)))
            .unwrap_or_default()
    }
}

impl fmt::Display for Dimension {
    /// The derived-unit symbol when the dimension is exactly one (`N`, `Pa`, `J`, `W`, `C`, `V`),
    /// else the [base form](Dimension::base_form). Both parse back with [`parse_unit`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match Dimension::NAMED.iter().find(|(d, _)| d == self) {
            Some((_, name)) => f.write_str(name),
            None => f.write_str(&self.base_form()),
        }
    }
}

impl Unit {
    /// The unit `1`.
    pub const ONE: Unit = Unit {
        scale: 1.0,
        dimension: Dimension::DIMENSIONLESS,
    };

    /// A unit from its scale to SI and its dimension.
    pub const fn new(scale: f64, dimension: Dimension) -> Unit {
        Unit { scale, dimension }
    }

    /// Convert `value` in this unit to SI.
    pub fn to_si(self, value: f64) -> f64 {
        value * self.scale
    }

    /// Convert an SI `value` to this unit.
    pub fn from_si(self, value: f64) -> f64 {
        value / self.scale
    }

    /// The product unit, or `None` on exponent overflow.
    pub fn checked_mul(self, other: Unit) -> Option<Unit> {
        Some(Unit::new(
            self.scale * other.scale,
            self.dimension.checked_mul(other.dimension)?,
        ))
    }

    /// The quotient unit, or `None` on exponent overflow.
    pub fn checked_div(self, other: Unit) -> Option<Unit> {
        Some(Unit::new(
            self.scale / other.scale,
            self.dimension.checked_div(other.dimension)?,
        ))
    }

    /// The unit raised to `exponent` (a multiple of ½), or `None`.
    pub fn checked_pow(self, exponent: f64) -> Option<Unit> {
        Some(Unit::new(
            self.scale.powf(exponent),
            self.dimension.checked_pow(exponent)?,
        ))
    }
}

/// A unit text that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
#[error("{kind}")]
pub struct UnitError {
    /// Byte range into the parsed text.
    pub span: Range<usize>,
    /// What is wrong.
    pub kind: UnitErrorKind,
}

/// The ways a unit text can be wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum UnitErrorKind {
    /// A symbol that is not a unit, with close known symbols.
    #[error("unknown unit `{symbol}`{}", did_you_mean(.suggestions))]
    UnknownSymbol {
        /// The symbol as written.
        symbol: String,
        /// Close known symbols, best first.
        suggestions: Vec<String>,
    },
    /// A prefix on a unit that takes none (`krpm`).
    #[error("unit `{unit}` takes no SI prefix (found `{symbol}`)")]
    PrefixNotAllowed {
        /// The symbol as written.
        symbol: String,
        /// The unit without the prefix.
        unit: String,
    },
    /// An exponent that is not a multiple of ½, or too large.
    #[error("exponent `{exponent}` {reason}")]
    BadExponent {
        /// The exponent as written.
        exponent: String,
        /// Why it is rejected.
        reason: String,
    },
    /// Anything else: a missing unit, an unclosed parenthesis, a stray character.
    #[error("{message}")]
    Syntax {
        /// What was expected and found.
        message: String,
    },
}

impl UnitError {
    fn syntax(span: Range<usize>, message: impl Into<String>) -> UnitError {
        UnitError {
            span,
            kind: UnitErrorKind::Syntax {
                message: message.into(),
            },
        }
    }

    /// The same error with its span moved by `offset` bytes.
    pub fn offset(mut self, offset: usize) -> Self {
        self.span = self.span.start + offset..self.span.end + offset;
        self
    }
}

struct Symbol {
    name: &'static str,
    scale: f64,
    dimension: Dimension,
    prefixable: bool,
}

const fn sym(name: &'static str, scale: f64, dimension: Dimension, prefixable: bool) -> Symbol {
    Symbol {
        name,
        scale,
        dimension,
        prefixable,
    }
}

const SYMBOLS: [Symbol; 23] = [
    sym("m", 1.0, Dimension::LENGTH, true),
    sym("g", 1e-3, Dimension::MASS, true),
    sym("s", 1.0, Dimension::TIME, true),
    sym("A", 1.0, Dimension::CURRENT, true),
    sym("K", 1.0, Dimension::TEMPERATURE, true),
    sym("mol", 1.0, Dimension::AMOUNT, true),
    sym("cd", 1.0, Dimension::LUMINOUS_INTENSITY, true),
    sym("N", 1.0, Dimension::FORCE, true),
    sym("Pa", 1.0, Dimension::PRESSURE, true),
    sym("bar", 1e5, Dimension::PRESSURE, true),
    sym("J", 1.0, Dimension::ENERGY, true),
    sym("W", 1.0, Dimension::POWER, true),
    sym("V", 1.0, Dimension::VOLTAGE, true),
    sym("C", 1.0, Dimension::CHARGE, true),
    sym("Hz", 1.0, Dimension::FREQUENCY, true),
    sym("rad", 1.0, Dimension::DIMENSIONLESS, true),
    sym("L", 1e-3, Dimension::VOLUME, true),
    sym("l", 1e-3, Dimension::VOLUME, true),
    sym("rev", 2.0 * PI, Dimension::DIMENSIONLESS, false),
    sym("deg", PI / 180.0, Dimension::DIMENSIONLESS, false),
    sym("min", 60.0, Dimension::TIME, false),
    sym("h", 3600.0, Dimension::TIME, false),
    sym("rpm", 2.0 * PI / 60.0, Dimension::FREQUENCY, false),
];

/// Units whose symbols are not built from a prefix and a base: `cc` (cm³) and `psi` (lbf/in²).
const EXTRA: [Symbol; 2] = [
    sym("cc", 1e-6, Dimension::VOLUME, false),
    sym(
        "psi",
        0.453_592_37 * 9.806_65 / (0.0254 * 0.0254),
        Dimension::PRESSURE,
        false,
    ),
];

/// Spellings people write for units, with the symbol to suggest instead.
const ALIASES: [(&str, &str); 11] = [
    ("sec", "s"),
    ("secs", "s"),
    ("hr", "h"),
    ("hrs", "h"),
    ("hour", "h"),
    ("lpm", "L/min"),
    ("ltr", "L"),
    ("kgs", "kg"),
    ("rps", "rev/s"),
    ("Nm", "N*m"),
    ("degC", "K"),
];

const PREFIXES: [(&str, f64); 11] = [
    ("p", 1e-12),
    ("n", 1e-9),
    ("u", 1e-6),
    ("\u{b5}", 1e-6),
    ("\u{3bc}", 1e-6),
    ("m", 1e-3),
    ("c", 1e-2),
    ("k", 1e3),
    ("M", 1e6),
    ("G", 1e9),
    ("d", 1e-1),
];

fn all_symbols() -> impl Iterator<Item = &'static Symbol> {
    SYMBOLS.iter().chain(EXTRA.iter())
}

/// Every unit symbol spelled out with the common prefixes, for suggestions.
fn spellings() -> Vec<String> {
    let mut out: Vec<String> = all_symbols().map(|s| s.name.to_string()).collect();
    for s in SYMBOLS.iter().filter(|s| s.prefixable) {
        for (p, _) in PREFIXES.iter().filter(|(p, _)| p.is_ascii()) {
            out.push(format!("{p}{}", s.name));
        }
    }
    out
}

/// The unit of one symbol such as `MPa`.
fn resolve(word: &str, span: Range<usize>) -> Result<Unit, UnitError> {
    if let Some(s) = all_symbols().find(|s| s.name == word) {
        return Ok(Unit::new(s.scale, s.dimension));
    }
    for (prefix, factor) in PREFIXES {
        let Some(rest) = word.strip_prefix(prefix) else {
            continue;
        };
        if let Some(s) = all_symbols().find(|s| s.name == rest) {
            if !s.prefixable {
                return Err(UnitError {
                    span,
                    kind: UnitErrorKind::PrefixNotAllowed {
                        symbol: word.to_string(),
                        unit: rest.to_string(),
                    },
                });
            }
            return Ok(Unit::new(factor * s.scale, s.dimension));
        }
    }
    let suggestions = match ALIASES.iter().find(|(alias, _)| *alias == word) {
        Some((_, symbol)) => vec![symbol.to_string()],
        None => {
            let spellings = spellings();
            suggest(word, spellings.iter().map(String::as_str))
        }
    };
    Err(UnitError {
        span,
        kind: UnitErrorKind::UnknownSymbol {
            symbol: word.to_string(),
            suggestions,
        },
    })
}

fn is_symbol_char(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '\u{b5}' || c == '\u{3bc}'
}

struct UnitParser<'a> {
    text: &'a str,
    pos: usize,
    depth: usize,
}

impl UnitParser<'_> {
    fn peek(&self) -> Option<char> {
        self.text[self.pos..].chars().next()
    }

    fn skip_ws(&mut self) {
        while let Some(c) = self.peek().filter(|c| c.is_whitespace()) {
            self.pos += c.len_utf8();
        }
    }

    fn here(&self) -> Range<usize> {
        let len = self.peek().map_or(0, char::len_utf8);
        self.pos..self.pos + len
    }

    fn found(&self) -> String {
        match self.peek() {
            Some(c) => format!("`{c}`"),
            None => "the end of the unit".to_string(),
        }
    }

    /// `term (sep term)*`.
    fn product(&mut self) -> Result<Unit, UnitError> {
        let mut acc = self.term()?;
        loop {
            let start = self.pos;
            self.skip_ws();
            let divide = match self.peek() {
                Some('*' | '.' | '\u{b7}') => false,
                Some('/') => true,
                Some(c) if is_symbol_char(c) || c == '(' || c == '1' => {
                    // Juxtaposition needs the space: `N m`.
                    if self.pos == start {
                        return Err(UnitError::syntax(
                            self.here(),
                            format!("expected an operator, found {}", self.found()),
                        ));
                    }
                    let rhs = self.term()?;
                    acc = acc.checked_mul(rhs).ok_or_else(|| self.overflow(start))?;
                    continue;
                }
                _ => {
                    self.pos = start;
                    return Ok(acc);
                }
            };
            self.pos += self.peek().map_or(0, char::len_utf8);
            self.skip_ws();
            let rhs = self.term()?;
            let combined = if divide {
                acc.checked_div(rhs)
            } else {
                acc.checked_mul(rhs)
            };
            acc = combined.ok_or_else(|| self.overflow(start))?;
        }
    }

    fn overflow(&self, start: usize) -> UnitError {
        UnitError::syntax(start..self.pos, "unit exponents overflow")
    }

    /// `factor ['^' exponent]`.
    fn term(&mut self) -> Result<Unit, UnitError> {
        let start = self.pos;
        let base = self.factor()?;
        let save = self.pos;
        self.skip_ws();
        if self.peek() != Some('^') {
            self.pos = save;
            return Ok(base);
        }
        self.pos += 1;
        self.skip_ws();
        let exp_start = self.pos;
        let exponent = self.exponent()?;
        let exp_span = exp_start..self.pos;
        let exp_text = self.text[exp_span.clone()].to_string();
        base.checked_pow(exponent).ok_or_else(|| UnitError {
            span: start..self.pos,
            kind: UnitErrorKind::BadExponent {
                exponent: exp_text,
                reason:
                    "would give a power of a base unit that is not a multiple of 1/2, or too large"
                        .to_string(),
            },
        })
    }

    fn factor(&mut self) -> Result<Unit, UnitError> {
        let start = self.pos;
        match self.peek() {
            Some('(') => {
                if self.depth >= 50 {
                    return Err(UnitError::syntax(self.here(), "unit nests too deeply"));
                }
                self.depth += 1;
                self.pos += 1;
                self.skip_ws();
                let inner = self.product()?;
                self.skip_ws();
                if self.peek() != Some(')') {
                    return Err(UnitError::syntax(
                        self.here(),
                        format!(
                            "expected `)` to close the `(` at byte {start}, found {}",
                            self.found()
                        ),
                    ));
                }
                self.pos += 1;
                self.depth -= 1;
                Ok(inner)
            }
            Some(c) if is_symbol_char(c) => {
                while let Some(c) = self.peek().filter(|&c| is_symbol_char(c)) {
                    self.pos += c.len_utf8();
                }
                resolve(&self.text[start..self.pos], start..self.pos)
            }
            Some(c) if c.is_ascii_digit() => {
                let end = start
                    + self.text[start..]
                        .find(|c: char| !c.is_ascii_digit() && c != '.')
                        .unwrap_or(self.text.len() - start);
                if &self.text[start..end] == "1" {
                    self.pos = end;
                    Ok(Unit::ONE)
                } else {
                    Err(UnitError::syntax(
                        start..end,
                        "a unit may contain no number except `1` (as in `1/s`)",
                    ))
                }
            }
            _ => Err(UnitError::syntax(
                self.here(),
                format!("expected a unit, found {}", self.found()),
            )),
        }
    }

    /// `[+|-] number` or `( [+|-] number [/ number] )`.
    fn exponent(&mut self) -> Result<f64, UnitError> {
        if self.peek() != Some('(') {
            return self.signed_number();
        }
        let open = self.pos;
        self.pos += 1;
        self.skip_ws();
        let mut value = self.signed_number()?;
        self.skip_ws();
        if self.peek() == Some('/') {
            self.pos += 1;
            self.skip_ws();
            let den_start = self.pos;
            let den = self.signed_number()?;
            if den == 0.0 {
                return Err(UnitError::syntax(
                    den_start..self.pos,
                    "division by zero in an exponent",
                ));
            }
            value /= den;
        }
        self.skip_ws();
        if self.peek() != Some(')') {
            return Err(UnitError::syntax(
                self.here(),
                format!(
                    "expected `)` to close the `(` at byte {open}, found {}",
                    self.found()
                ),
            ));
        }
        self.pos += 1;
        Ok(value)
    }

    fn signed_number(&mut self) -> Result<f64, UnitError> {
        let start = self.pos;
        if matches!(self.peek(), Some('-' | '+')) {
            self.pos += 1;
        }
        let bytes = self.text.as_bytes();
        let digits_start = self.pos;
        while self.pos < bytes.len() && bytes[self.pos].is_ascii_digit() {
            self.pos += 1;
        }
        // A fraction only when a digit follows the point, so `m^2.s` is m²·s.
        if bytes.get(self.pos) == Some(&b'.')
            && bytes.get(self.pos + 1).is_some_and(u8::is_ascii_digit)
        {
            self.pos += 1;
            while self.pos < bytes.len() && bytes[self.pos].is_ascii_digit() {
                self.pos += 1;
            }
        }
        if self.pos == digits_start {
            return Err(UnitError::syntax(
                self.here(),
                format!("expected an exponent, found {}", self.found()),
            ));
        }
        let slice = &self.text[start..self.pos];
        slice
            .parse()
            .map_err(|_| UnitError::syntax(start..self.pos, format!("invalid exponent `{slice}`")))
    }
}

/// Parse unit text (`MPa`, `kN*s/m`, `m^2/s/Pa^0.5`, `1/s`, `rpm`) into its scale and dimension.
///
/// Surrounding whitespace is ignored. Errors carry a byte span into `text`; an unknown symbol
/// comes with close known ones.
pub fn parse_unit(text: &str) -> Result<Unit, UnitError> {
    let mut p = UnitParser {
        text,
        pos: 0,
        depth: 0,
    };
    p.skip_ws();
    let unit = p.product()?;
    p.skip_ws();
    if p.pos < text.len() {
        let message = if p.peek() == Some(')') {
            "unmatched `)`".to_string()
        } else {
            format!("unexpected {} in a unit", p.found())
        };
        return Err(UnitError::syntax(p.here(), message));
    }
    Ok(unit)
}

/// A number with an optional unit, as written: `14 MPa`, `2.2e-5 m^2/s/Pa^0.5`, `-3`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quantity {
    /// The number as written, in `unit`.
    pub value: f64,
    /// The unit ([`Unit::ONE`] when none is written).
    pub unit: Unit,
    /// Byte range of the number in the text.
    pub value_span: Range<usize>,
    /// Byte range of the unit in the text (empty, at the end of the number, when there is none).
    pub unit_span: Range<usize>,
}

impl Quantity {
    /// The value in SI units.
    pub fn si_value(&self) -> f64 {
        self.unit.to_si(self.value)
    }

    /// The SI value and its dimension.
    pub fn si(&self) -> (f64, Dimension) {
        (self.si_value(), self.unit.dimension)
    }
}

/// Parse a quantity: a number (`-3`, `2.2e-5`, `.5`) then, optionally after whitespace, a unit.
pub fn parse_quantity(text: &str) -> Result<Quantity, UnitError> {
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() && bytes[i].is_ascii_whitespace() {
        i += 1;
    }
    let start = i;
    if matches!(bytes.get(i), Some(b'-' | b'+')) {
        i += 1;
    }
    let mantissa = i;
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        i += 1;
    }
    if bytes.get(i) == Some(&b'.') {
        i += 1;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
    }
    if !bytes[mantissa..i].iter().any(u8::is_ascii_digit) {
        let len = text[start..].chars().next().map_or(0, char::len_utf8);
        return Err(UnitError::syntax(start..start + len, "expected a number"));
    }
    if matches!(bytes.get(i), Some(b'e' | b'E')) {
        let mut j = i + 1;
        if matches!(bytes.get(j), Some(b'+' | b'-')) {
            j += 1;
        }
        if bytes.get(j).is_some_and(u8::is_ascii_digit) {
            i = j;
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
        }
    }
    let number = &text[start..i];
    let value: f64 = number
        .parse()
        .map_err(|_| UnitError::syntax(start..i, format!("invalid number `{number}`")))?;
    if !value.is_finite() {
        return Err(UnitError::syntax(
            start..i,
            format!("number `{number}` is too large"),
        ));
    }
    let rest = &text[i..];
    let unit_start = i + (rest.len() - rest.trim_start().len());
    let unit_text = text[unit_start..].trim_end();
    if unit_text.is_empty() {
        return Ok(Quantity {
            value,
            unit: Unit::ONE,
            value_span: start..i,
            unit_span: i..i,
        });
    }
    let unit = parse_unit(unit_text).map_err(|e| e.offset(unit_start))?;
    Ok(Quantity {
        value,
        unit,
        value_span: start..i,
        unit_span: unit_start..unit_start + unit_text.len(),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn si(text: &str) -> (f64, String) {
        let u = parse_unit(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        (u.scale, u.dimension.to_string())
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
    }

    #[test]
    fn symbols_and_prefixes() {
        let cases: &[(&str, f64, &str)] = &[
            ("m", 1.0, "m"),
            ("mm", 1e-3, "m"),
            ("cm", 1e-2, "m"),
            ("um", 1e-6, "m"),
            ("\u{b5}m", 1e-6, "m"),
            ("\u{3bc}m", 1e-6, "m"),
            ("kg", 1.0, "kg"),
            ("g", 1e-3, "kg"),
            ("ms", 1e-3, "s"),
            ("min", 60.0, "s"),
            ("h", 3600.0, "s"),
            ("mol", 1.0, "mol"),
            ("mmol", 1e-3, "mol"),
            ("cd", 1.0, "cd"),
            ("kN", 1e3, "N"),
            ("MPa", 1e6, "Pa"),
            ("GPa", 1e9, "Pa"),
            ("bar", 1e5, "Pa"),
            ("mbar", 100.0, "Pa"),
            ("kJ", 1e3, "J"),
            ("kW", 1e3, "W"),
            ("mV", 1e-3, "V"),
            ("mA", 1e-3, "A"),
            ("kHz", 1e3, "s^-1"),
            ("rad", 1.0, "1"),
            ("mrad", 1e-3, "1"),
            ("rev", 2.0 * PI, "1"),
            ("deg", PI / 180.0, "1"),
            ("L", 1e-3, "m^3"),
            ("mL", 1e-6, "m^3"),
            ("cc", 1e-6, "m^3"),
            ("rpm", 2.0 * PI / 60.0, "s^-1"),
            ("K", 1.0, "K"),
            ("psi", 6894.757293168361, "Pa"),
            ("1", 1.0, "1"),
        ];
        for &(text, scale, dimension) in cases {
            let (s, d) = si(text);
            assert!(close(s, scale), "{text}: {s} vs {scale}");
            assert_eq!(d, dimension, "{text}");
        }
    }

    #[test]
    fn compound_units() {
        let cases: &[(&str, f64, &str)] = &[
            ("m^2/s/Pa^0.5", 1.0, "kg^-0.5·m^2.5"),
            ("kN*s/m", 1e3, "kg·s^-1"),
            ("kN.s/m", 1e3, "kg·s^-1"),
            ("kN\u{b7}s/m", 1e3, "kg·s^-1"),
            ("N m", 1.0, "J"),
            ("m^3/s", 1.0, "m^3·s^-1"),
            ("L/min", 1e-3 / 60.0, "m^3·s^-1"),
            ("cc/rev", 1e-6 / (2.0 * PI), "m^3"),
            ("1/s", 1.0, "s^-1"),
            ("s^-1", 1.0, "s^-1"),
            ("Pa^(1/2)", 1.0, "kg^0.5·m^-0.5·s^-1"),
            ("Pa^(-1/2)", 1.0, "kg^-0.5·m^0.5·s"),
            ("(m/s)^2", 1.0, "m^2·s^-2"),
            ("W/(m*K)", 1.0, "kg·m·s^-3·K^-1"),
            ("kg/m^3", 1.0, "kg·m^-3"),
            ("N/m^2", 1.0, "Pa"),
            ("m^2.s", 1.0, "m^2·s"),
            ("  MPa  ", 1e6, "Pa"),
            ("mm^2", 1e-6, "m^2"),
            ("kg*m^2", 1.0, "kg·m^2"),
            ("N*m/rad", 1.0, "J"),
            ("m^+2", 1.0, "m^2"),
        ];
        for &(text, scale, dimension) in cases {
            let (s, d) = si(text);
            assert!(close(s, scale), "{text}: {s} vs {scale}");
            assert_eq!(d, dimension, "{text}");
        }
    }

    #[test]
    fn display_parses_back() {
        for text in [
            "m^2/s/Pa^0.5",
            "kN*s/m",
            "MPa",
            "1",
            "W/(m*K)",
            "V",
            "A*s",
            "Pa^0.5",
        ] {
            let u = parse_unit(text).unwrap();
            for printed in [u.dimension.to_string(), u.dimension.base_form()] {
                let back = parse_unit(&printed).unwrap();
                assert_eq!(back.dimension, u.dimension, "{text} -> {printed}");
                assert_eq!(back.scale, 1.0, "{printed}");
            }
        }
        assert_eq!(Dimension::PRESSURE.base_form(), "kg·m^-1·s^-2");
        assert_eq!(Dimension::PRESSURE.to_string(), "Pa");
        assert_eq!(Dimension::default().to_string(), "1");
    }

    #[test]
    fn errors() {
        let cases: &[(&str, Range<usize>, &str)] = &[
            ("Mpa", 0..3, "unknown unit `Mpa`; did you mean `MPa`?"),
            ("m/sec", 2..5, "unknown unit `sec`; did you mean `s`"),
            ("krpm", 0..4, "unit `rpm` takes no SI prefix (found `krpm`)"),
            ("m^(1/3)", 0..7, "exponent `(1/3)` would give"),
            ("Pa^0.25", 0..7, "exponent `0.25` would give"),
            (
                "m^",
                2..2,
                "expected an exponent, found the end of the unit",
            ),
            ("", 0..0, "expected a unit, found the end of the unit"),
            ("m/", 2..2, "expected a unit, found the end of the unit"),
            ("(m", 2..2, "expected `)` to close the `(` at byte 0"),
            ("m)", 1..2, "unmatched `)`"),
            ("2*m", 0..1, "a unit may contain no number except `1`"),
            ("m^(1/0)", 5..6, "division by zero in an exponent"),
            ("m#", 1..2, "unexpected `#` in a unit"),
            ("m^99999", 0..7, "exponent `99999` would give"),
        ];
        for (text, span, message) in cases {
            let e = parse_unit(text).unwrap_err();
            assert!(e.to_string().starts_with(message), "{text}: {e}");
            assert_eq!(&e.span, span, "{text}: {e}");
        }
        let e = parse_unit("kpA").unwrap_err();
        match e.kind {
            UnitErrorKind::UnknownSymbol {
                symbol,
                suggestions,
            } => {
                assert_eq!(symbol, "kpA");
                assert!(suggestions.contains(&"kPa".to_string()), "{suggestions:?}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn quantities() {
        let q = parse_quantity("14 MPa").unwrap();
        assert_eq!(q.si(), (14e6, Dimension::PRESSURE));
        assert_eq!((q.value_span.clone(), q.unit_span.clone()), (0..2, 3..6));
        let q = parse_quantity("2.2e-5 m^2/s/Pa^0.5").unwrap();
        assert!(close(q.si_value(), 2.2e-5));
        assert_eq!(q.unit_span, 7..19);
        let q = parse_quantity("-3").unwrap();
        assert_eq!(q.si(), (-3.0, Dimension::DIMENSIONLESS));
        assert_eq!(q.unit_span, 2..2);
        let q = parse_quantity("  .5mm ").unwrap();
        assert_eq!(q.si_value(), 0.5e-3);
        assert_eq!((q.value_span.clone(), q.unit_span.clone()), (2..4, 4..6));
        let q = parse_quantity("1.57 kN*s/m").unwrap();
        assert!(close(q.si_value(), 1570.0));
        let q = parse_quantity("1e3").unwrap();
        assert_eq!(q.value, 1000.0);
        let q = parse_quantity("2 e").unwrap_err();
        assert_eq!(q.span, 2..3);
        let e = parse_quantity("14 Mpa").unwrap_err();
        assert_eq!(e.span, 3..6);
        let e = parse_quantity("MPa").unwrap_err();
        assert_eq!(
            (e.span.clone(), e.to_string()),
            (0..1, "expected a number".to_string())
        );
        assert!(parse_quantity("1e999 m").is_err());
        assert!(parse_quantity("").is_err());
    }

    #[test]
    fn dimension_arithmetic() {
        assert_eq!(Dimension::FORCE / Dimension::AREA, Dimension::PRESSURE);
        assert_eq!(
            Dimension::PRESSURE * Dimension::VOLUME_FLOW,
            Dimension::POWER
        );
        assert_eq!(
            Dimension::PRESSURE
                .checked_pow(0.5)
                .and_then(|d| d.checked_pow(2.0)),
            Some(Dimension::PRESSURE)
        );
        assert_eq!(Dimension::LENGTH.checked_pow(1.0 / 3.0), None);
        assert_eq!(Dimension::LENGTH.exponent(1), 1.0);
        let u = parse_unit("MPa").unwrap();
        assert_eq!(u.from_si(u.to_si(14.0)), 14.0);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn never_panics(text in "\\PC{0,30}") {
            let _ = parse_unit(&text);
            let _ = parse_quantity(&text);
        }

        #[test]
        fn never_panics_on_unit_like_text(text in "[-+0-9.eE ]{0,4}[kmMGuµ]?(m|s|Pa|N|g|rpm|cd|x)?[ ^()/*.·0-9-]{0,12}") {
            for result in [parse_unit(&text).map(|_| ()), parse_quantity(&text).map(|_| ())] {
                if let Err(e) = result {
                    prop_assert!(e.span.start <= e.span.end && e.span.end <= text.len());
                    prop_assert!(text.is_char_boundary(e.span.start) && text.is_char_boundary(e.span.end));
                }
            }
        }
    }
}
