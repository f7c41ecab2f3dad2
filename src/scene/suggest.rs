//! "Did you mean" suggestions for misspelled names.

/// The edit distance between two strings (insertions, deletions, substitutions), in chars.
#[must_use]
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cost = usize::from(!ca.eq_ignore_ascii_case(&cb));
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The known name closest to `found`, if it is close enough to be a likely typo (at most a
/// third of its length wrong, and at least one edit allowed).
#[must_use]
pub fn nearest<'a>(found: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (found.chars().count() / 3).max(1);
    known
        .into_iter()
        .map(|k| (edit_distance(found, k), k))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, k)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("radus", "radius"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("Sphre", "Sphere"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }

    #[test]
    fn suggestions_only_for_close_names() {
        assert_eq!(
            nearest("radus", ["center", "radius", "shader"]),
            Some("radius")
        );
        assert_eq!(nearest("sphere", ["Sphere", "Plane"]), Some("Sphere"));
        assert_eq!(nearest("xyz", ["center", "radius"]), None);
        assert_eq!(nearest("flor", ["floor", "blue"]), Some("floor"));
    }
}
