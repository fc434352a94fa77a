//! Validation helpers of scene files: a collector of (field, message) problems and the
//! best-effort line of a field in the TOML text, so messages can name where it is.

use glam::Vec3;

/// Largest coordinate or length a scene may hold, metres: 100 km, far beyond room scale
/// and the 2 km of an orthographic viewer (`paper_ortho.toml`); 1e30 was accepted and
/// overflowed f32 geometry (squared lengths) into infinities.
pub const MAX_LENGTH_M: f32 = 1e5;
/// Largest light or environment radiance per channel: far brighter than any lamp or window
/// a scene needs, small enough that sums over millions of samples stay finite in f32.
pub const MAX_RADIANCE: f32 = 1e6;
/// Longest light path a scene or the render settings may ask for, in segments (the
/// integrator's cost grows with it; Mitsuba's scenes rarely exceed 100).
pub const MAX_DEPTH: u32 = 1024;

#[derive(Default)]
pub(crate) struct Validator {
    pub(crate) problems: Vec<(String, String)>,
}

impl Validator {
    pub(crate) fn push(&mut self, field: &str, message: String) {
        self.problems.push((field.to_string(), message));
    }
    pub(crate) fn finite(&mut self, field: &str, x: f32) -> bool {
        if !x.is_finite() {
            self.push(field, format!("{x} is not a finite number"));
            return false;
        }
        true
    }
    pub(crate) fn vec3(&mut self, field: &str, x: Vec3) -> bool {
        if !x.is_finite() {
            self.push(
                field,
                format!("{:?} contains a non-finite number", x.to_array()),
            );
            return false;
        }
        if x.abs().max_element() > MAX_LENGTH_M {
            self.push(
                field,
                format!(
                    "{:?} has a component beyond ±{MAX_LENGTH_M:e} (scene values are metres)",
                    x.to_array()
                ),
            );
            return false;
        }
        true
    }
    pub(crate) fn positive(&mut self, field: &str, x: f32) {
        if self.finite(field, x) && x <= 0.0 {
            self.push(field, format!("{x} must be greater than zero"));
        } else if x > MAX_LENGTH_M {
            self.push(
                field,
                format!("{x} m exceeds the largest length a scene may hold, {MAX_LENGTH_M:e} m"),
            );
        }
    }
    pub(crate) fn direction(&mut self, field: &str, x: Vec3) {
        if self.vec3(field, x) && x.length() < 1e-9 {
            self.push(field, "is a zero vector; a direction is needed".into());
        }
    }
    pub(crate) fn colour(&mut self, field: &str, c: [f32; 3], at_most_one: bool) {
        if !c.iter().all(|x| x.is_finite()) {
            self.push(field, format!("{c:?} contains a non-finite number"));
        } else if c.iter().any(|&x| x < 0.0) {
            self.push(field, format!("{c:?} has a negative component"));
        } else if at_most_one && c.iter().any(|&x| x > 1.0) {
            self.push(field, format!("{c:?}: reflectances must lie in [0, 1]"));
        } else if c.iter().any(|&x| x > MAX_RADIANCE) {
            self.push(
                field,
                format!("{c:?}: a radiance may be at most {MAX_RADIANCE:e} per channel"),
            );
        }
    }
    pub(crate) fn range(&mut self, field: &str, r: [f32; 2], lo: f32, hi: f32) {
        if !(self.finite(field, r[0]) & self.finite(field, r[1])) {
            return;
        }
        if r[0] > r[1] {
            self.push(
                field,
                format!(
                    "range [{}, {}] is inverted: the first value must not exceed the second",
                    r[0], r[1]
                ),
            );
        }
        if r[0] < lo || r[1] > hi {
            self.push(
                field,
                format!(
                    "range [{}, {}] must lie within [{lo}, {hi}] degrees",
                    r[0], r[1]
                ),
            );
        }
    }
}

/// Best-effort 1-based line of a dotted field path (`mirror.radius`, `lights[1].size`) in TOML
/// text: finds the table header, then the key below it. `None` when not found (for example for
/// inline tables), in which case messages give the field without a line.
pub fn find_line(text: &str, field: &str) -> Option<usize> {
    let (table, key) = match field.rfind('.') {
        Some(i) => (&field[..i], &field[i + 1..]),
        None => ("", field),
    };
    let (table_name, index) = match table.find('[') {
        Some(i) => (
            &table[..i],
            table[i + 1..table.len() - 1].parse::<usize>().ok()?,
        ),
        None => (table, 0),
    };
    let mut current = String::new();
    let mut occurrence: Option<usize> = None;
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut header_line = None;
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(rest) = line.strip_prefix("[[") {
            let name = rest.split("]]").next()?.trim().to_string();
            let c = counts.entry(name.clone()).or_insert(0);
            occurrence = Some(*c);
            *c += 1;
            current = name;
            if current == table_name && occurrence == Some(index) {
                header_line = Some(n + 1);
            }
            continue;
        }
        if let Some(rest) = line.strip_prefix('[') {
            current = rest.split(']').next()?.trim().to_string();
            occurrence = None;
            if current == table_name && index == 0 {
                header_line = Some(n + 1);
            }
            continue;
        }
        let in_table = current == table_name && (occurrence.is_none() || occurrence == Some(index));
        if in_table {
            if let Some((k, _)) = line.split_once('=') {
                if k.trim() == key {
                    return Some(n + 1);
                }
            }
        }
    }
    if key.is_empty() || table.is_empty() {
        return header_line;
    }
    // The key may be missing (a default) or the field may name a whole table.
    header_line.or_else(|| find_line(text, table))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\n[mirror]\ncenter = [0, 0, 0]\nradius = 1\n\n[[lights]]\nsize = [1, 1]\n[[lights]]\nsize = [2, 2]\n";

    #[test]
    pub(crate) fn finds_lines_of_fields() {
        assert_eq!(find_line(TEXT, "mirror.radius"), Some(4));
        assert_eq!(find_line(TEXT, "lights[1].size"), Some(9));
        assert_eq!(find_line(TEXT, "lights[0].size"), Some(7));
        assert_eq!(find_line(TEXT, "mirror.normal"), Some(2));
        assert_eq!(find_line(TEXT, "name"), Some(1));
    }
}
