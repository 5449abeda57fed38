//! A small XML writer: elements with attributes and children, escaped, indented by two
//! spaces. Numbers are written with Rust's shortest round-trip representation ([`num`]), so
//! that every `f64` parses back bit for bit.

use std::fmt::Write as _;

/// One XML element.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Element {
    /// Its tag.
    pub name: String,
    /// Its attributes, in the order written.
    pub attrs: Vec<(String, String)>,
    /// Its child elements.
    pub children: Vec<Element>,
}

impl Element {
    /// An element without attributes or children.
    pub fn new(name: &str) -> Element {
        Element {
            name: name.to_string(),
            ..Element::default()
        }
    }

    /// With one more attribute.
    pub fn attr(mut self, key: &str, value: impl Into<String>) -> Element {
        self.attrs.push((key.to_string(), value.into()));
        self
    }

    /// With one more numeric attribute, written by [`num`].
    pub fn num(self, key: &str, value: f64) -> Element {
        self.attr(key, num(value))
    }

    /// With one more child.
    pub fn child(mut self, c: Element) -> Element {
        self.children.push(c);
        self
    }

    /// With more children.
    pub fn children(mut self, cs: impl IntoIterator<Item = Element>) -> Element {
        self.children.extend(cs);
        self
    }

    /// The document: an XML declaration and this element as its root.
    pub fn document(&self) -> String {
        let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        self.write(&mut out, 0);
        out
    }

    fn write(&self, out: &mut String, depth: usize) {
        let pad = "  ".repeat(depth);
        let _ = write!(out, "{pad}<{}", self.name);
        for (k, v) in &self.attrs {
            let _ = write!(out, " {k}=\"{}\"", escape(v));
        }
        if self.children.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for c in &self.children {
            c.write(out, depth + 1);
        }
        let _ = writeln!(out, "{pad}</{}>", self.name);
    }
}

/// `s` escaped for an attribute value (or text): `& < > " '`.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// A number as XML text: the shortest decimal that parses back to the same `f64` (Rust's
/// `{}`), never an exponent; `-0` is written `0`.
pub fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    format!("{x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(escape(r#"a<b>&"c'"#), "a&lt;b&gt;&amp;&quot;c&apos;");
        let e = Element::new("A").attr("k", "x\"y").child(Element::new("B"));
        assert_eq!(
            e.document(),
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<A k=\"x&quot;y\">\n  <B/>\n</A>\n"
        );
    }

    #[test]
    fn numbers_parse_back_bit_for_bit() {
        for x in [
            0.1,
            1.0 / 3.0,
            -2.95,
            1e-20,
            123456789.123,
            50.0 / 3.6,
            -0.0,
        ] {
            let back: f64 = num(x).parse().unwrap();
            assert_eq!(back.to_bits(), (x + 0.0).to_bits(), "{x}");
        }
        assert_eq!(num(20.0), "20");
        assert!(!num(1e-20).contains('e'));
    }
}
