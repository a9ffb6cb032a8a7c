//! "Did you mean …?" by edit distance, for names in diagnostics (the distance is expr's).

use expr::suggest::edit_distance;

/// The candidate closest to `word`: a case-insensitive match first, else the smallest edit
/// distance within 1 (short words) or 2; ties go to the earlier candidate.
pub(crate) fn closest<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let limit = if word.chars().count() <= 3 { 1 } else { 2 };
    let lower = word.to_lowercase();
    let mut best: Option<(usize, &str)> = None;
    for candidate in candidates {
        if candidate == word {
            continue;
        }
        let score = if candidate.to_lowercase() == lower {
            0
        } else {
            edit_distance(word, candidate) + 1
        };
        if score <= limit + 1 && best.is_none_or(|(s, _)| score < s) {
            best = Some((score, candidate));
        }
    }
    best.map(|(_, c)| c)
}

/// `; did you mean `x`?` for the closest candidate, or nothing.
pub(crate) fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> String {
    closest(word, candidates).map_or(String::new(), |c| format!("; did you mean `{c}`?"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_prefers_case_then_distance() {
        assert_eq!(closest("Kx", ["A", "K", "Kf"]), Some("K"));
        assert_eq!(closest("mtf", ["MTF", "TF"]), Some("MTF"));
        assert_eq!(closest("zzzz", ["A", "B"]), None);
        assert_eq!(
            did_you_mean("parm", ["param", "bond"]),
            "; did you mean `param`?"
        );
    }
}
