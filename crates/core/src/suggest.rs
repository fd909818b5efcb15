//! "Did you mean …?" for unknown keys.

/// Levenshtein edit distance between two strings (by chars).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The candidate nearest to `key`, if it is within a third of the key's length (at least 2 edits),
/// or if one contains the other.
pub fn nearest<'a>(key: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let limit = (key.chars().count() / 3).max(2);
    candidates
        .into_iter()
        .map(|c| {
            let d = edit_distance(key, c);
            let contained = c.contains(key) || key.contains(c);
            (if contained { d.min(limit) } else { d }, c)
        })
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_of_known_pairs() {
        assert_eq!(edit_distance("kappa", "kapa"), 1);
        assert_eq!(edit_distance("tau", "tau"), 0);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn nearest_finds_typo_and_rejects_far() {
        let keys = ["kappa", "tau", "time_dist", "delay"];
        assert_eq!(nearest("kapa", keys), Some("kappa".into()));
        assert_eq!(nearest("timedist", keys), Some("time_dist".into()));
        assert_eq!(nearest("zzzzzzzzzz", keys), None);
    }
}
