//! "Did you mean" suggestions for misspelled names.

/// The edit distance between two strings (insertions, deletions, substitutions and swaps of
/// two neighbouring chars, each one edit; the optimal string alignment distance), in chars,
/// ignoring ASCII case.
#[must_use]
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().map(|c| c.to_ascii_lowercase()).collect();
    let b: Vec<char> = b.chars().map(|c| c.to_ascii_lowercase()).collect();
    // Three rows of the table: two back (for swaps), the previous one and the current one.
    let mut before: Vec<usize> = vec![0; b.len() + 1];
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 0..a.len() {
        cur[0] = i + 1;
        for j in 0..b.len() {
            let cost = usize::from(a[i] != b[j]);
            let mut d = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
            if i > 0 && j > 0 && a[i] == b[j - 1] && a[i - 1] == b[j] {
                d = d.min(before[j - 1] + 1);
            }
            cur[j + 1] = d;
        }
        std::mem::swap(&mut before, &mut prev);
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
        // A swap of neighbours is one edit; case does not count.
        assert_eq!(edit_distance("Rigth", "Right"), 1);
        assert_eq!(edit_distance("blakc", "black"), 1);
        assert_eq!(edit_distance("ca", "abc"), 3);
        assert_eq!(edit_distance("SRGB", "Srgb"), 0);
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
