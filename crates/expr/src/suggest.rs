//! "Did you mean …?" suggestions by edit distance, shared by every crate that names things
//! back to the user (units, functions, model names).

/// The Levenshtein distance between `a` and `b`, counted in chars.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// Up to three candidates close to `word`.
///
/// If some candidates differ from `word` only in case, those with the fewest case differences
/// are given; otherwise those within an edit distance of 1 (words of up to three chars) or 2,
/// closest first, ties in candidate order.
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let limit = if word.chars().count() <= 3 { 1 } else { 2 };
    let mut by_case: Vec<(usize, usize, &str)> = Vec::new();
    let mut by_edit: Vec<(usize, usize, &str)> = Vec::new();
    for (order, c) in candidates.into_iter().enumerate() {
        if c == word || by_case.iter().chain(&by_edit).any(|s| s.2 == c) {
            continue;
        }
        if c.to_lowercase() == word.to_lowercase() && c.chars().count() == word.chars().count() {
            let diffs = c.chars().zip(word.chars()).filter(|(a, b)| a != b).count();
            by_case.push((diffs, order, c));
        } else {
            let d = edit_distance(word, c);
            if d <= limit {
                by_edit.push((d, order, c));
            }
        }
    }
    let case_only = !by_case.is_empty();
    let mut chosen = if case_only { by_case } else { by_edit };
    chosen.sort();
    if let Some(best) = chosen
        .first()
        .map(|s| s.0)
        .filter(|_| case_only || chosen.len() > 3)
    {
        chosen.retain(|s| s.0 == best);
    }
    chosen
        .into_iter()
        .take(3)
        .map(|(_, _, c)| c.to_string())
        .collect()
}

/// Format suggestions as `; did you mean `a` or `b`?`, or nothing.
pub fn did_you_mean(suggestions: &[String]) -> String {
    match suggestions {
        [] => String::new(),
        [one] => format!("; did you mean `{one}`?"),
        [init @ .., last] => {
            let init: Vec<String> = init.iter().map(|s| format!("`{s}`")).collect();
            format!("; did you mean {} or `{last}`?", init.join(", "))
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("sqrt", "sqrt"), 0);
        assert_eq!(edit_distance("sqtr", "sqrt"), 2);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }

    #[test]
    fn suggestions() {
        let c = ["sqrt", "ssqrt", "sin", "sine", "MPa", "Pa"];
        assert_eq!(suggest("sqr", c), vec!["sqrt"]);
        assert_eq!(suggest("Mpa", c), vec!["MPa"]);
        assert_eq!(suggest("zzzz", c), Vec::<String>::new());
        assert_eq!(
            did_you_mean(&["a".into(), "b".into(), "c".into()]),
            "; did you mean `a`, `b` or `c`?"
        );
    }
}
