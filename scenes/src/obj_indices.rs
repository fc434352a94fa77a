//! A check of an OBJ file's face indices before tobj sees them. tobj turns an index into a
//! `usize` with unchecked arithmetic (`(count as isize + i) as usize`, `i - 1`, then `× 2` or
//! `× 3`): an index of 0, a relative index reaching before the first vertex or one near
//! `isize::MAX` wraps (and with overflow checks, as the fuzz targets build, panics; issue
//! 16). Written by hand because it is a rule of tobj's arithmetic, not of the format.

/// The first face index of `text` that does not name an element: 0, a positive index past
/// the file's last `v`/`vt`/`vn`, or a negative one reaching before the first; as a message
/// with its line. `None` when every index is in range (unparsable ones are left to tobj).
pub(crate) fn bad_face_index(text: &str) -> Option<String> {
    const KINDS: [&str; 3] = ["v", "vt", "vn"];
    let mut total = [0i64; 3];
    for line in text.lines() {
        if let Some(k) = line
            .split_whitespace()
            .next()
            .and_then(|t| KINDS.iter().position(|&k| k == t))
        {
            total[k] += 1;
        }
    }
    let mut so_far = [0i64; 3];
    for (n, line) in text.lines().enumerate() {
        let mut tokens = line.split_whitespace();
        match tokens.next() {
            Some("f") => {}
            Some(t) => {
                if let Some(k) = KINDS.iter().position(|&k| k == t) {
                    so_far[k] += 1;
                }
                continue;
            }
            None => continue,
        }
        for token in tokens {
            for (k, part) in token.split('/').take(3).enumerate() {
                let Ok(i) = part.parse::<i64>() else { continue };
                let ok = if i > 0 {
                    i <= total[k]
                } else {
                    i != 0 && i.checked_neg().is_some_and(|m| m <= so_far[k])
                };
                if !ok {
                    return Some(format!(
                        "line {}: face index {i} names no `{}` (the file has {} of them{})",
                        n + 1,
                        KINDS[k],
                        total[k],
                        if i < 0 {
                            format!(", {} before this line", so_far[k])
                        } else {
                            String::new()
                        }
                    ));
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::bad_face_index;

    #[test]
    fn indices_must_name_an_element() {
        let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n";
        assert_eq!(
            bad_face_index(&format!("{v}f 1 2 3\nf -1 -2 -3\nf 1/1 2/1 3/-1\n")),
            None
        );
        for (face, needle) in [
            ("f 0 1 2", "face index 0"),
            ("f 1 2 4", "face index 4"),
            ("f -4 1 2", "face index -4"),
            ("f 1/2 2/1 3/1", "index 2 names no `vt`"),
            ("f 1/1/1 2 3", "names no `vn`"),
            ("f 1 2 -9223372036854775808", "-9223372036854775808"),
        ] {
            let e = bad_face_index(&format!("{v}{face}\n")).unwrap_or_default();
            assert!(e.contains("line 5") && e.contains(needle), "{face}: {e}");
        }
    }
}
