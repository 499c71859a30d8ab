//! What the page may publish: the names it links and the images it
//! copies beside itself.
//!
//! * Names: every file the page writes beside itself and links is a name
//!   the page builder checked with [`file_name`] — one path component, not
//!   starting with `.`, no control characters — and every link is that
//!   name percent-encoded ([`href`]: all but `A–Z a–z 0–9 - . _ ~`), so a
//!   figure stem such as `javascript:alert(1)` links as
//!   `javascript%3Aalert%281%29.svg`: a relative file name, never a scheme,
//!   a folder or a path outside the page's folder.
//! * Images: a figure's sidecar lists the images chain-report wrote with
//!   it and their SHA-256 (`images`). The page publishes only those
//!   (`STEM.png`, `STEM.svg`), only when the bytes it read hash to what the
//!   sidecar records (a file changed or left from another run is refused),
//!   and it publishes the very bytes it checked. The sidecar itself is not
//!   signed — whoever can write `STEM.svg` can write `STEM.json` — so the
//!   PNG must decode as a PNG ([`check_png`]) and the SVG must hold only
//!   what chain-report's SVG writer emits ([`check_svg`]): the elements,
//!   attributes and values plotters and the raster embedding write, no
//!   script, event handler, external reference, style sheet or DOCTYPE.
//!   An image that fails is an error: the page is not written.

/// A name the page writes beside itself and links: one path component,
/// not starting with `.`, no control characters, at most 255 bytes.
pub fn file_name(name: &str) -> Result<(), String> {
    let why = if name.is_empty() {
        "it is empty"
    } else if name.contains(['/', '\\']) {
        "it holds a folder separator"
    } else if name.starts_with('.') {
        "it starts with `.`"
    } else if name.chars().any(char::is_control) {
        "it holds a control character"
    } else if name.len() > 255 {
        "it is longer than 255 bytes"
    } else {
        return Ok(());
    };
    Err(format!(
        "`{}` is not a plain file name the page can link ({why})",
        chain_io::clip(name)
    ))
}

/// `name` percent-encoded: every byte but `A–Z a–z 0–9 - . _ ~` as `%XX`.
pub fn href(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~') {
            out.push(char::from(b));
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// Whether `bytes` decode as a PNG image (its header and first frame's
/// information).
pub fn check_png(bytes: &[u8]) -> Result<(), String> {
    png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .map(|_| ())
        .map_err(|e| format!("not a PNG image ({})", chain_io::clip(&e.to_string())))
}

/// The elements chain-report's SVGs hold.
const ELEMENTS: [&str; 8] = [
    "svg", "rect", "line", "polyline", "polygon", "circle", "text", "image",
];

/// The attributes they carry.
const ATTRIBUTES: [&str; 27] = [
    "width",
    "height",
    "viewBox",
    "xmlns",
    "x",
    "y",
    "x1",
    "y1",
    "x2",
    "y2",
    "cx",
    "cy",
    "r",
    "dy",
    "points",
    "fill",
    "stroke",
    "stroke-width",
    "opacity",
    "font-family",
    "font-size",
    "font-weight",
    "font-style",
    "text-anchor",
    "transform",
    "preserveAspectRatio",
    "href",
];

/// The one `style` value: the raster images' (see `figure.rs`).
const RASTER_STYLE: &str = "image-rendering:pixelated;image-rendering:crisp-edges";
const SVG_NS: &str = "http://www.w3.org/2000/svg";
const DATA_PNG: &str = "data:image/png;base64,";

/// Whether `text` is an SVG as chain-report writes it; otherwise the first
/// thing it would not write, and where.
pub fn check_svg(text: &str) -> Result<(), String> {
    // XML 1.0 allows no control character but tab and line breaks, and
    // chain-report writes none but `\n` (`crate::style::printable`).
    if let Some((at, c)) = text
        .char_indices()
        .find(|&(_, c)| c.is_control() && c != '\n')
    {
        return Err(format!(
            "a control character (U+{:04X}) at byte {at}: not well-formed XML",
            u32::from(c)
        ));
    }
    let mut scan = SvgScan {
        text,
        stack: Vec::new(),
        roots: 0,
    };
    let mut rest = text;
    while !rest.is_empty() {
        rest = if let Some(body) = rest.strip_prefix("<!--") {
            scan.comment(rest, body)?
        } else if let Some(body) = rest.strip_prefix("</") {
            scan.closing_tag(rest, body)?
        } else if let Some(body) = rest.strip_prefix('<') {
            scan.opening_tag(rest, body)?
        } else {
            scan.text_chunk(rest)?
        };
    }
    if scan.roots != 1 || !scan.stack.is_empty() {
        return Err("not one closed <svg> element".into());
    }
    Ok(())
}

/// Where [`check_svg`] stands in `text`: the elements open, and how many
/// `<svg>` roots it has met. Each step takes the text from one construct
/// on (`rest`) and returns the text after it.
struct SvgScan<'a> {
    text: &'a str,
    stack: Vec<&'a str>,
    roots: usize,
}

impl<'a> SvgScan<'a> {
    /// The byte offset of `rest` in the text.
    fn at(&self, rest: &str) -> usize {
        self.text.len() - rest.len()
    }

    /// A comment (`body` follows its `<!--`): closed, with no `--` inside.
    fn comment(&self, rest: &str, body: &'a str) -> Result<&'a str, String> {
        let end = body
            .find("-->")
            .ok_or_else(|| format!("an unclosed comment at byte {}", self.at(rest)))?;
        if body[..end].contains("--") {
            return Err(format!("`--` inside a comment at byte {}", self.at(rest)));
        }
        Ok(&body[end + 3..])
    }

    /// A closing tag (`body` follows its `</`): the innermost open element's.
    fn closing_tag(&mut self, rest: &str, body: &'a str) -> Result<&'a str, String> {
        let (name, after) = split_name(body);
        let after = after
            .strip_prefix('>')
            .ok_or_else(|| format!("a malformed closing tag at byte {}", self.at(rest)))?;
        if self.stack.pop() != Some(name) {
            return Err(format!(
                "`</{}>` closes no open element at byte {}",
                chain_io::clip(name),
                self.at(rest)
            ));
        }
        Ok(after)
    }

    /// An opening or empty-element tag (`body` follows its `<`): one of
    /// [`ELEMENTS`], `<svg>` only as the root and nowhere else, its
    /// attributes ones chain-report writes.
    fn opening_tag(&mut self, rest: &str, body: &'a str) -> Result<&'a str, String> {
        let (name, mut after) = split_name(body);
        if !ELEMENTS.contains(&name) {
            let shown: String = body
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '>')
                .take(20)
                .collect();
            return Err(format!(
                "element <{}> at byte {}: chain-report writes only {}",
                chain_io::clip(&shown),
                self.at(rest),
                ELEMENTS.join(", ")
            ));
        }
        if (name == "svg") != self.stack.is_empty() {
            return Err(format!("<{name}> out of place at byte {}", self.at(rest)));
        }
        if name == "svg" {
            self.roots += 1;
        }
        loop {
            after = after.trim_start_matches([' ', '\n']);
            if let Some(a) = after.strip_prefix("/>") {
                return Ok(a);
            }
            if let Some(a) = after.strip_prefix('>') {
                self.stack.push(name);
                return Ok(a);
            }
            after = self.attribute(after)?;
        }
    }

    /// One `name="value"` attribute at the start of `after`, checked
    /// ([`check_attribute`]).
    fn attribute(&self, after: &'a str) -> Result<&'a str, String> {
        let (attr, a) = split_name(after);
        let pos = self.at(after);
        let value_and_more = a
            .strip_prefix("=\"")
            .ok_or_else(|| format!("a malformed attribute at byte {pos}"))?;
        let end = value_and_more
            .find('"')
            .ok_or_else(|| format!("an unclosed attribute at byte {pos}"))?;
        check_attribute(attr, &value_and_more[..end]).map_err(|e| format!("{e} at byte {pos}"))?;
        Ok(&value_and_more[end + 1..])
    }

    /// Text up to the next tag: only inside `<text>` (else blank), its
    /// entities ones chain-report writes ([`check_entities`]).
    fn text_chunk(&self, rest: &'a str) -> Result<&'a str, String> {
        let end = rest.find('<').unwrap_or(rest.len());
        let chunk = &rest[..end];
        if self.stack.last() != Some(&"text") && !chunk.trim().is_empty() {
            return Err(format!("text outside <text> at byte {}", self.at(rest)));
        }
        check_entities(chunk).map_err(|e| format!("{e} at byte {}", self.at(rest)))?;
        Ok(&rest[end..])
    }
}

/// A name (`[A-Za-z0-9:_-]*`) at the start of `s`, and what follows.
fn split_name(s: &str) -> (&str, &str) {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || matches!(c, ':' | '_' | '-')))
        .unwrap_or(s.len());
    s.split_at(end)
}

fn check_attribute(name: &str, value: &str) -> Result<(), String> {
    let ok = match name {
        "xmlns" => value == SVG_NS,
        "style" => value == RASTER_STYLE,
        "href" => value.strip_prefix(DATA_PNG).is_some_and(|b64| {
            b64.bytes()
                .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'+' | b'/' | b'='))
        }),
        _ if ATTRIBUTES.contains(&name) => value
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b" .,#()+-".contains(&b)),
        _ => {
            return Err(format!(
                "attribute `{}`, which chain-report never writes",
                chain_io::clip(name)
            ));
        }
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "attribute `{name}` = `{}`, not a value chain-report writes",
            chain_io::clip(value)
        ))
    }
}

/// Every `&` starts an entity XML predefines or a character reference.
fn check_entities(text: &str) -> Result<(), String> {
    let mut rest = text;
    while let Some(i) = rest.find('&') {
        let tail = &rest[i + 1..];
        let end = tail.find(';').filter(|&e| e <= 10).ok_or("a bare `&`")?;
        let ent = &tail[..end];
        // A character reference must name a character XML allows.
        let allowed = |code: Option<u32>| {
            code.and_then(char::from_u32)
                .is_some_and(|c| !c.is_control() || matches!(c, '\t' | '\n' | '\r'))
        };
        let ok = matches!(ent, "amp" | "lt" | "gt" | "quot" | "apos")
            || ent.strip_prefix("#x").is_some_and(|h| {
                h.bytes().all(|b| b.is_ascii_hexdigit()) && allowed(u32::from_str_radix(h, 16).ok())
            })
            || ent
                .strip_prefix('#')
                .is_some_and(|d| d.bytes().all(|b| b.is_ascii_digit()) && allowed(d.parse().ok()));
        if !ok {
            return Err(format!("the entity `&{};`", chain_io::clip(ent)));
        }
        rest = &tail[end + 1..];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_links() {
        assert!(file_name("fig1.svg").is_ok() && file_name("σ fig.png").is_ok());
        for bad in ["", "a/b", "..", ".hidden", "a\nb", "a\\b"] {
            assert!(file_name(bad).is_err(), "{bad:?}");
        }
        assert_eq!(href("fig5a.png"), "fig5a.png");
        assert_eq!(
            href("javascript:alert(1)%2F.svg"),
            "javascript%3Aalert%281%29%252F.svg"
        );
        assert_eq!(href("σ b"), "%CF%83%20b");
    }

    const SVG: &str = "<svg width=\"10\" height=\"10\" viewBox=\"0 0 10 10\" xmlns=\"http://www.w3.org/2000/svg\">\n\
        <!-- chain-report 0.1.0 series; inputs: a.parquet -->\n\
        <rect x=\"0\" y=\"0\" width=\"10\" height=\"10\" opacity=\"1\" fill=\"#FFFFFF\" stroke=\"none\"/>\n\
        <text x=\"5\" y=\"5\" dy=\"0.76em\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"12\" opacity=\"1\" fill=\"#000000\" transform=\"rotate(270, 5, 5)\">\n\
        |v_max| &lt;a&gt; &amp; &#39; ρD\n</text>\n\
        <image x=\"0\" y=\"0\" width=\"4\" height=\"4\" preserveAspectRatio=\"none\" style=\"image-rendering:pixelated;image-rendering:crisp-edges\" href=\"data:image/png;base64,iVBORw0KGgo=\"/>\n\
        <polyline fill=\"none\" opacity=\"1\" stroke=\"#0072B2\" stroke-width=\"1\" points=\"1,2 3,4 \"/>\n\
        </svg>\n";

    #[test]
    fn svgs_as_chain_report_writes_them_pass() {
        check_svg(SVG).unwrap();
    }

    #[test]
    fn anything_else_is_refused() {
        let bad = |from: &str, to: &str| {
            let s = SVG.replacen(from, to, 1);
            assert_ne!(s, SVG, "{to}");
            check_svg(&s).unwrap_err()
        };
        assert!(bad("</svg>", "<script>alert(1)</script></svg>").contains("<script>"));
        assert!(bad("<rect ", "<rect onload=\"alert(1)\" ").contains("onload"));
        assert!(bad("data:image/png", "javascript:alert(1)//").contains("href"));
        assert!(bad("stroke=\"none\"", "stroke=\"url(http://x/y)\"").contains("stroke"));
        assert!(bad("<svg ", "<!DOCTYPE svg [<!ENTITY x \"y\">]>\n<svg ").contains("<!DOCTYPE"));
        assert!(bad("<svg ", "<?xml-stylesheet href=\"x\"?><svg ").contains("<?xml-stylesheet"));
        assert!(bad("</svg>", "<foreignObject/></svg>").contains("foreignObject"));
        assert!(bad("<rect ", "<a href=\"javascript:x\"><rect ").contains("<a>"));
        assert!(bad("&amp;", "&x;").contains("entity"));
        assert!(bad("&amp;", "&#27;").contains("entity"));
        assert!(bad("&amp;", "&#x1b;").contains("entity"));
        assert!(bad("&amp;", "&#x+1b;").contains("entity"));
        assert!(bad("|v_max|", "a\x1bb").contains("U+001B"));
        assert!(bad("|v_max|", "a\u{85}b").contains("U+0085"));
        assert!(bad("|v_max|", "a <b>").contains("<b>"));
        assert!(bad("</svg>\n", "</svg>\n<svg/>").contains("<svg>"));
        assert!(bad("</text>", "</rect>").contains("</rect>"));
        assert!(
            bad(
                "style=\"image-rendering:pixelated;",
                "style=\"background:url(x);"
            )
            .contains("style")
        );
        assert!(bad("<!-- chain", "<!-- -- chain").contains("--"));
        assert!(check_svg("").is_err() && check_svg("<svg>").is_err());
        assert!(check_svg(&SVG.replace("</svg>\n", "")).is_err());
        assert!(check_svg(&format!("{SVG}trailing")).is_err());
    }
}
