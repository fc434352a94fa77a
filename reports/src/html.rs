//! Small HTML writing helpers: escaping and relative links. The page is written as
//! XHTML-style markup (void elements closed with `/>`, every attribute quoted) so that
//! `xml::check_well_formed` can verify it.

use std::fmt::Write as _;
use std::path::{Component, Path};

/// Escapes text for element content and attribute values.
pub fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A relative URL from a file in the report folder to `rel` (a path relative to the same
/// folder): forward slashes, each segment percent-encoded, and never absolute or escaping
/// upwards (`..`), so the report can be moved or zipped as a whole.
pub fn rel_url(rel: &Path) -> String {
    let mut out = String::new();
    for comp in rel.components() {
        let Component::Normal(seg) = comp else {
            continue;
        };
        if !out.is_empty() {
            out.push('/');
        }
        for b in seg.to_string_lossy().bytes() {
            if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
                out.push(b as char);
            } else {
                let _ = write!(out, "%{b:02X}");
            }
        }
    }
    out
}

/// Turns arbitrary labels (pair ids, config names) into safe file-name segments; distinct
/// labels that collide after cleaning are told apart by the caller.
pub fn slug(label: &str) -> String {
    let mut out: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with('-') {
        // A leading dash reads like an option on command lines that get these paths.
        out.insert(0, 'c');
    }
    out
}

/// A `<table>` builder: header cells and rows of already-escaped HTML cells.
pub struct Table {
    class: String,
    head: Vec<String>,
    rows: Vec<(String, Vec<String>)>,
}

impl Table {
    pub fn new(class: &str, head: &[&str]) -> Self {
        Table {
            class: class.to_string(),
            head: head.iter().map(|h| esc(h)).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row; `row_class` is empty or a CSS class (for example `fail`).
    pub fn row(&mut self, row_class: &str, cells: Vec<String>) {
        self.rows.push((row_class.to_string(), cells));
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    pub fn render(&self) -> String {
        let mut s = format!("<table class=\"{}\">\n<thead><tr>", esc(&self.class));
        for h in &self.head {
            let _ = write!(s, "<th>{h}</th>");
        }
        s.push_str("</tr></thead>\n<tbody>\n");
        for (class, cells) in &self.rows {
            if class.is_empty() {
                s.push_str("<tr>");
            } else {
                let _ = write!(s, "<tr class=\"{}\">", esc(class));
            }
            for c in cells {
                let _ = write!(s, "<td>{c}</td>");
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</tbody>\n</table>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            esc(r#"<b>"Tom" & 'Jerry'</b>"#),
            "&lt;b&gt;&quot;Tom&quot; &amp; &#39;Jerry&#39;&lt;/b&gt;"
        );
        assert_eq!(esc("plain −PAC ✓"), "plain −PAC ✓");
    }

    #[test]
    fn urls_are_relative_and_encoded() {
        assert_eq!(
            rel_url(Path::new("assets/pair 1/a#b.png")),
            "assets/pair%201/a%23b.png"
        );
        assert_eq!(rel_url(Path::new("/abs/../x.png")), "abs/x.png");
    }

    #[test]
    fn slugs_are_safe_file_names() {
        assert_eq!(slug("-PAC"), "c-PAC");
        assert_eq!(slug("a/b c"), "a_b_c");
        assert_eq!(slug(""), "c");
    }

    #[test]
    fn table_escapes_header_and_marks_rows() {
        let mut t = Table::new("t", &["a<b", "c"]);
        t.row("fail", vec!["1".into(), "2".into()]);
        let html = t.render();
        assert!(html.contains("<th>a&lt;b</th>"));
        assert!(html.contains("<tr class=\"fail\"><td>1</td><td>2</td></tr>"));
        crate::xml::check_well_formed(&html).unwrap();
    }
}
