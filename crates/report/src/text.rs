//! Text helpers shared by the DOT and SVG writers: escaping, number formatting, text widths.

/// `text` escaped for XML character data and attribute values.
///
/// The five special characters become entities. Tabs and line breaks become spaces (a drawing
/// label is one line). Characters XML 1.0 forbids (other control characters, U+FFFE, U+FFFF)
/// become U+FFFD, so the output is always well-formed.
pub(crate) fn xml(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(' '),
            c if is_xml_char(c) => out.push(c),
            _ => out.push('\u{FFFD}'),
        }
    }
    out
}

fn is_xml_char(c: char) -> bool {
    matches!(c, '\u{20}'..='\u{D7FF}' | '\u{E000}'..='\u{FFFD}' | '\u{10000}'..='\u{10FFFF}')
}

/// `text` as the inside of a Graphviz double-quoted string, shown literally.
///
/// `"` and `\` are backslash-escaped (so Graphviz's `\N`, `\G`… escapes cannot fire), a line
/// break becomes Graphviz's `\n`, and `&` becomes `&amp;` because Graphviz decodes HTML
/// entities in every label. Other control characters become spaces.
pub(crate) fn dot(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '&' => out.push_str("&amp;"),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A coordinate with one decimal at most, without a trailing `.0` and never `-0`.
///
/// Fixed formatting keeps the SVG byte-identical from run to run.
pub(crate) fn num(value: f64) -> String {
    // Saturating float-to-int conversion: a non-finite value (never produced by the layout)
    // prints as a finite number instead of `NaN`, which would break the SVG.
    let tenths = (value * 10.0).round() as i64;
    let sign = if tenths < 0 { "-" } else { "" };
    let magnitude = tenths.unsigned_abs();
    if magnitude.is_multiple_of(10) {
        format!("{sign}{}", magnitude / 10)
    } else {
        format!("{sign}{}.{}", magnitude / 10, magnitude % 10)
    }
}

/// An estimate of the width of `text` set in a sans-serif font of `font_size` pixels.
///
/// The drawing has no font metrics; this uses Helvetica's advance widths for ASCII (Arial and
/// Liberation Sans share them) and a generous 0.65 em for anything else.
pub(crate) fn width(text: &str, font_size: f64) -> f64 {
    text.chars().map(char_em).sum::<f64>() * font_size
}

/// Helvetica advance widths in thousandths of an em, from `' '` to `'~'`.
const HELVETICA: [u16; 95] = [
    278, 278, 355, 556, 556, 889, 667, 191, 333, 333, 389, 584, 278, 333, 278,
    278, // ' '..'/'
    556, 556, 556, 556, 556, 556, 556, 556, 556, 556, 278, 278, 584, 584, 584,
    556, // '0'..'?'
    1015, 667, 667, 722, 722, 667, 611, 778, 722, 278, 500, 667, 556, 833, 722,
    778, // '@'..'O'
    667, 778, 722, 667, 611, 722, 667, 944, 667, 667, 611, 278, 278, 278, 469,
    556, // 'P'..'_'
    333, 556, 556, 500, 556, 556, 278, 556, 556, 222, 222, 500, 222, 833, 556,
    556, // '`'..'o'
    556, 556, 333, 500, 278, 556, 500, 722, 500, 500, 500, 334, 260, 334, 584, // 'p'..'~'
];

fn char_em(c: char) -> f64 {
    let index = (c as usize).wrapping_sub(' ' as usize);
    HELVETICA
        .get(index)
        .map_or(0.65, |&thousandths| f64::from(thousandths) / 1000.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xml_escapes_specials_and_replaces_forbidden_characters() {
        assert_eq!(
            xml("a<b>&\"c'\n\u{1}\u{FFFF}Ẋ"),
            "a&lt;b&gt;&amp;&quot;c&apos; \u{FFFD}\u{FFFD}Ẋ"
        );
    }

    #[test]
    fn dot_escapes_quotes_backslashes_entities_and_newlines() {
        assert_eq!(dot("a\"b\\N&amp;\nc\u{7}"), "a\\\"b\\\\N&amp;amp;\\nc ");
    }

    #[test]
    fn widths_follow_helvetica_and_are_generous_elsewhere() {
        let close = |text: &str, expected: f64| (width(text, 10.0) - expected).abs() < 1e-9;
        assert!(close("TF", 12.22));
        assert!(close("Ca", 12.78));
        assert!(close("ω", 6.5));
    }

    #[test]
    fn numbers_print_with_one_decimal_at_most() {
        let printed: Vec<String> = [0.0, -0.04, 12.0, 12.25, -3.26, 1e3, f64::NAN]
            .into_iter()
            .map(num)
            .collect();
        assert_eq!(printed, ["0", "0", "12", "12.3", "-3.3", "1000", "0"]);
    }
}
