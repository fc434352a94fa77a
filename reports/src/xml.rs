//! A small well-formedness check for the XHTML-style pages and SVG files this crate writes:
//! balanced and properly nested tags, quoted attributes, no duplicate attributes, no raw `<`
//! or stray `&` in text. `script` and `style` hold raw text up to their end tag, as in HTML.
//! It returns every element with its (entity-decoded) attributes, so tests can check links.

/// One element of a checked document.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
}

impl Element {
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// Elements whose content is raw text (not parsed for tags or entities).
const RAW_TEXT: [&str; 2] = ["script", "style"];

/// Checks `text`; on success returns the elements in document order, on failure the byte
/// offset and what is wrong.
pub fn check_well_formed(text: &str) -> Result<Vec<Element>, XmlError> {
    check(text)
}

/// Where and why a text is not well-formed XML (byte offset and problem, in words).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct XmlError(pub String);

impl From<String> for XmlError {
    fn from(message: String) -> Self {
        XmlError(message)
    }
}

fn err<T>(message: impl Into<String>) -> Result<T, XmlError> {
    Err(XmlError(message.into()))
}

fn check(text: &str) -> Result<Vec<Element>, XmlError> {
    let bytes = text.as_bytes();
    let mut stack: Vec<String> = Vec::new();
    let mut elements = Vec::new();
    let mut i = 0;
    let mut roots = 0usize;
    while i < bytes.len() {
        match bytes[i] {
            b'<' => {
                let rest = &text[i..];
                if let Some(body) = rest.strip_prefix("<!--") {
                    let end = body
                        .find("-->")
                        .ok_or(format!("{i}: unterminated comment"))?;
                    i += 4 + end + 3;
                } else if let Some(body) = rest.strip_prefix("<![CDATA[") {
                    let end = body.find("]]>").ok_or(format!("{i}: unterminated CDATA"))?;
                    i += 9 + end + 3;
                } else if rest.starts_with("<!") || rest.starts_with("<?") {
                    let end = rest
                        .find('>')
                        .ok_or(format!("{i}: unterminated declaration"))?;
                    i += end + 1;
                } else if let Some(body) = rest.strip_prefix("</") {
                    let end = body.find('>').ok_or(format!("{i}: unterminated end tag"))?;
                    let name = body[..end].trim();
                    match stack.pop() {
                        Some(open) if open == name => {}
                        Some(open) => {
                            return err(format!("{i}: </{name}> closes <{open}>"));
                        }
                        None => return err(format!("{i}: </{name}> without a start tag")),
                    }
                    i += 2 + end + 1;
                } else {
                    let (el, self_closing, len) =
                        parse_start_tag(&text[i..]).map_err(|m| format!("{i}: {m}"))?;
                    if stack.is_empty() {
                        roots += 1;
                    }
                    i += len;
                    let name = el.name.clone();
                    elements.push(el);
                    if !self_closing {
                        if RAW_TEXT.contains(&name.as_str()) {
                            let close = format!("</{name}");
                            let end = text[i..]
                                .find(&close)
                                .ok_or(format!("{i}: <{name}> is never closed"))?;
                            i += end;
                        }
                        stack.push(name);
                    }
                }
            }
            b'&' => {
                i += check_entity(&text[i..]).map_err(|m| format!("{i}: {m}"))?;
            }
            _ => i += 1,
        }
    }
    if let Some(open) = stack.last() {
        return err(format!("end of input: <{open}> is never closed"));
    }
    if roots != 1 {
        return err(format!("{roots} root elements, expected one"));
    }
    Ok(elements)
}

fn is_name_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b"-_:.".contains(&b)
}

/// Parses `<name attr="v" ...>` or `.../>`; returns the element, whether it closed itself,
/// and its length in bytes.
fn parse_start_tag(s: &str) -> Result<(Element, bool, usize), XmlError> {
    let b = s.as_bytes();
    let mut i = 1;
    while i < b.len() && is_name_byte(b[i]) {
        i += 1;
    }
    if i == 1 {
        return err("raw `<` in text");
    }
    let name = s[1..i].to_string();
    let mut attrs: Vec<(String, String)> = Vec::new();
    loop {
        let ws = i;
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        match b.get(i) {
            None => return err(format!("<{name}> is not terminated")),
            Some(b'>') => return Ok((Element { name, attrs }, false, i + 1)),
            Some(b'/') if b.get(i + 1) == Some(&b'>') => {
                return Ok((Element { name, attrs }, true, i + 2))
            }
            Some(_) if ws == i => {
                return err(format!("<{name}>: attributes must be separated by spaces"))
            }
            Some(_) => {}
        }
        let start = i;
        while i < b.len() && is_name_byte(b[i]) {
            i += 1;
        }
        if start == i {
            return err(format!("<{name}>: bad character in tag"));
        }
        let key = s[start..i].to_string();
        if b.get(i) != Some(&b'=') {
            return err(format!("<{name}>: attribute `{key}` has no value"));
        }
        i += 1;
        let quote = match b.get(i) {
            Some(&q) if q == b'"' || q == b'\'' => q,
            _ => return err(format!("<{name}>: attribute `{key}` is not quoted")),
        };
        i += 1;
        let vstart = i;
        while i < b.len() && b[i] != quote {
            if b[i] == b'<' {
                return err(format!("<{name}>: raw `<` in attribute `{key}`"));
            }
            i += 1;
        }
        if i >= b.len() {
            return err(format!("<{name}>: attribute `{key}` is not terminated"));
        }
        let raw = &s[vstart..i];
        i += 1;
        if attrs.iter().any(|(k, _)| *k == key) {
            return err(format!("<{name}>: duplicate attribute `{key}`"));
        }
        attrs.push((key, decode_entities(raw)?));
    }
}

/// Length of a valid entity reference at the start of `s` (`&amp;`, `&#39;`, `&#x2212;`).
fn check_entity(s: &str) -> Result<usize, XmlError> {
    let end = s
        .find(';')
        .filter(|&e| e <= 10)
        .ok_or_else(|| "stray `&` (not an entity)".to_string())?;
    let body = &s[1..end];
    let ok = match body.strip_prefix('#') {
        Some(num) => match num.strip_prefix('x').or_else(|| num.strip_prefix('X')) {
            Some(hex) => !hex.is_empty() && hex.bytes().all(|b| b.is_ascii_hexdigit()),
            None => !num.is_empty() && num.bytes().all(|b| b.is_ascii_digit()),
        },
        None => [
            "amp", "lt", "gt", "quot", "apos", "nbsp", "middot", "plusmn", "times",
        ]
        .contains(&body),
    };
    if ok {
        Ok(end + 1)
    } else {
        err(format!("unknown entity `&{body};`"))
    }
}

fn decode_entities(raw: &str) -> Result<String, XmlError> {
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(pos) = rest.find('&') {
        out.push_str(&rest[..pos]);
        let len = check_entity(&rest[pos..])?;
        let body = &rest[pos + 1..pos + len - 1];
        let decoded = match body {
            "amp" => '&',
            "lt" => '<',
            "gt" => '>',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = match body.strip_prefix("#x").or_else(|| body.strip_prefix("#X")) {
                    Some(hex) => u32::from_str_radix(hex, 16).ok(),
                    None => body.strip_prefix('#').and_then(|d| d.parse().ok()),
                };
                code.and_then(char::from_u32).unwrap_or('\u{fffd}')
            }
        };
        out.push(decoded);
        rest = &rest[pos + len..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_nested_markup_and_reports_attributes() {
        let doc = "<!DOCTYPE html>\n<html><head><style>a>b{}</style>\
                   <script>if (a < b && c) {}</script></head>\
                   <body><a href=\"x.png?a=1&amp;b=2\"><img src='x.png' /></a><!-- c --></body></html>";
        let els = check_well_formed(doc).unwrap();
        let a = els.iter().find(|e| e.name == "a").unwrap();
        assert_eq!(a.attr("href"), Some("x.png?a=1&b=2"));
        assert_eq!(els.iter().filter(|e| e.name == "img").count(), 1);
    }

    #[test]
    fn rejects_broken_markup() {
        for bad in [
            "<a><b></a></b>",
            "<a>",
            "<a></a><b></b>",
            "<a>x < y</a>",
            "<a>Tom & Jerry</a>",
            "<a href=x></a>",
            "<a href=\"1\" href=\"2\"></a>",
            "<a>&bogus;</a>",
            "</a>",
            "<a><script>x</a>",
        ] {
            assert!(check_well_formed(bad).is_err(), "accepted {bad:?}");
        }
    }
}
