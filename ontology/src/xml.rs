//! A small XML element tree that remembers where each element starts, so that every loader
//! can name the file, line and column of what it rejects.

mod lines;

use lines::LineIndex;
use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};
use std::fmt;

/// The deepest element nesting a document may have, the root being level 1: NIST's files and
/// the shipped skills stay under 15, and the limit keeps every recursive walk of a tree small.
pub const MAX_DEPTH: usize = 256;

/// A position in a source document, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Pos {
    /// Line number, starting at 1.
    pub line: u32,
    /// Column number in characters, starting at 1.
    pub col: u32,
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// A location in a named source: what every error carries.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SourceLoc {
    /// The file name (or another label, e.g. `zenoh:kb/skills/x`).
    pub file: String,
    /// Line and column.
    pub pos: Pos,
}

impl fmt::Display for SourceLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file, self.pos)
    }
}

/// A document the tree builder rejects, and where.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{loc}: {problem}")]
pub struct XmlError {
    /// Where the parser stopped.
    pub loc: SourceLoc,
    /// What the parser found wrong.
    pub problem: XmlProblem,
}

/// Why the tree builder rejects a document.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum XmlProblem {
    /// The document is not well formed (or cannot be read).
    #[error("malformed XML: {0}")]
    Malformed(String),
    /// Elements nest deeper than the limit; the error points at the first one past it.
    #[error("elements nest deeper than {limit} levels")]
    TooDeep {
        /// The limit, [`MAX_DEPTH`].
        limit: usize,
    },
}

/// One element with its attributes, text and children.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Local name, without namespace prefix.
    pub name: String,
    /// Attributes by qualified name (e.g. `xsi:type`), in document order.
    pub attrs: Vec<(String, String)>,
    /// Concatenated, trimmed character data directly inside this element.
    pub text: String,
    /// Child elements in document order.
    pub children: Vec<Element>,
    /// Where the start tag begins.
    pub pos: Pos,
}

impl Element {
    /// Attribute value by qualified name, or by local name when no prefix matches.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .or_else(|| {
                self.attrs
                    .iter()
                    .find(|(k, _)| k.rsplit(':').next() == Some(name))
            })
            .map(|(_, v)| v.as_str())
    }

    /// The `xsi:type` of this element with any namespace prefix removed.
    pub fn xsi_type(&self) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == "xsi:type" || k.ends_with(":type") || k == "type")
            .map(|(_, v)| v.rsplit(':').next().unwrap_or(v))
    }

    /// First child with this local name.
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    /// All children with this local name.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// Text of the first child with this name.
    pub fn child_text(&self, name: &str) -> Option<&str> {
        self.child(name).map(|c| c.text.as_str())
    }
}

/// A parsed document: its root element and the label used in errors.
#[derive(Debug, Clone)]
pub struct Document {
    /// The file name or label.
    pub file: String,
    /// The root element.
    pub root: Element,
}

impl Document {
    /// A location inside this document.
    pub fn loc(&self, pos: Pos) -> SourceLoc {
        SourceLoc {
            file: self.file.clone(),
            pos,
        }
    }
}

/// Parse a whole document. `file` labels every error.
pub fn parse(file: &str, text: &str) -> Result<Document, XmlError> {
    let index = LineIndex::new(text);
    let at = |offset: usize, problem: XmlProblem| XmlError {
        loc: SourceLoc {
            file: file.to_string(),
            pos: index.pos(offset),
        },
        problem,
    };
    let err = |offset: usize, message: String| at(offset, XmlProblem::Malformed(message));
    let too_deep = |offset: usize| at(offset, XmlProblem::TooDeep { limit: MAX_DEPTH });
    let mut reader = Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader
            .read_event()
            .map_err(|e| err(reader.error_position() as usize, e.to_string()))?;
        // quick-xml reports the position after leading whitespace only once the tag is read;
        // skip whitespace so that the position points at `<`.
        let tag_at = before + text[before..].len() - text[before..].trim_start().len();
        match event {
            // Checked before the element is read, so that no deep tree is ever built.
            Event::Start(_) | Event::Empty(_) if stack.len() >= MAX_DEPTH => {
                return Err(too_deep(tag_at));
            }
            Event::Start(start) => {
                let el = open(&start, index.pos(tag_at)).map_err(|m| err(tag_at, m))?;
                stack.push(el);
            }
            Event::Empty(start) => {
                let el = open(&start, index.pos(tag_at)).map_err(|m| err(tag_at, m))?;
                close(el, &mut stack, &mut root).map_err(|m| err(tag_at, m))?;
            }
            Event::End(_) => {
                let mut el = stack
                    .pop()
                    .ok_or_else(|| err(tag_at, "closing tag without an opening tag".into()))?;
                trim_in_place(&mut el.text);
                close(el, &mut stack, &mut root).map_err(|m| err(tag_at, m))?;
            }
            Event::Text(t) => {
                let s = t
                    .xml10_content()
                    .map_err(|e| err(before, format!("bad text encoding: {e}")))?;
                push_text(&mut stack, &s, || {
                    err(before, "text outside the root element".into())
                })?;
            }
            Event::CData(c) => {
                let s = String::from_utf8_lossy(&c.into_inner()).into_owned();
                push_text(&mut stack, &s, || {
                    err(before, "text outside the root element".into())
                })?;
            }
            Event::GeneralRef(r) => {
                let s = resolve_ref(&r).map_err(|m| err(before, m))?;
                push_text(&mut stack, &s, || {
                    err(before, "text outside the root element".into())
                })?;
            }
            Event::Eof => break,
            Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(err(
            text.len(),
            format!(
                "document ends inside <{}> opened at {}",
                open.name, open.pos
            ),
        ));
    }
    let root = root.ok_or_else(|| err(0, "document has no root element".into()))?;
    Ok(Document {
        file: file.to_string(),
        root,
    })
}

/// Read a file and parse it; the file name labels every error.
pub fn parse_file(path: &std::path::Path) -> Result<Document, XmlError> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| XmlError {
        loc: SourceLoc {
            file: label.clone(),
            pos: Pos::default(),
        },
        problem: XmlProblem::Malformed(format!("cannot read file: {e}")),
    })?;
    parse(&label, &text)
}

fn open(start: &BytesStart<'_>, pos: Pos) -> Result<Element, String> {
    let qname = start.name();
    let name = String::from_utf8_lossy(start.local_name().as_ref()).into_owned();
    let mut attrs = Vec::new();
    for a in start.attributes() {
        let a = a.map_err(|e| {
            format!(
                "bad attribute in <{}>: {e}",
                String::from_utf8_lossy(qname.as_ref())
            )
        })?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = a
            .unescape_value()
            .map_err(|e| format!("bad attribute value {key}: {e}"))?
            .into_owned();
        attrs.push((key, value));
    }
    Ok(Element {
        name,
        attrs,
        text: String::new(),
        children: Vec::new(),
        pos,
    })
}

fn close(el: Element, stack: &mut [Element], root: &mut Option<Element>) -> Result<(), String> {
    match stack.last_mut() {
        Some(parent) => {
            parent.children.push(el);
            Ok(())
        }
        None if root.is_none() => {
            *root = Some(el);
            Ok(())
        }
        None => Err(format!("a second root element <{}>", el.name)),
    }
}

fn push_text(
    stack: &mut [Element],
    s: &str,
    outside: impl FnOnce() -> XmlError,
) -> Result<(), XmlError> {
    match stack.last_mut() {
        // Leading whitespace is trimmed at the end tag anyway; skipping it here spares the
        // copy of every indentation run between child elements.
        Some(el) if el.text.is_empty() && s.trim_start().is_empty() => Ok(()),
        Some(el) => {
            el.text.push_str(s);
            Ok(())
        }
        None if s.trim().is_empty() => Ok(()),
        None => Err(outside()),
    }
}

/// Trim `text` without a new allocation when it is already trimmed (nearly always).
fn trim_in_place(text: &mut String) {
    let trimmed = text.trim();
    if trimmed.len() != text.len() {
        *text = trimmed.to_string();
    }
}

fn resolve_ref(r: &quick_xml::events::BytesRef<'_>) -> Result<String, String> {
    if let Some(c) = r.resolve_char_ref().map_err(|e| e.to_string())? {
        return Ok(c.to_string());
    }
    let name = String::from_utf8_lossy(r.as_ref()).into_owned();
    match name.as_str() {
        "amp" => Ok("&".into()),
        "lt" => Ok("<".into()),
        "gt" => Ok(">".into()),
        "quot" => Ok("\"".into()),
        "apos" => Ok("'".into()),
        other => Err(format!("unknown entity &{other};")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_point_at_tags() {
        let doc = parse(
            "t.xml",
            "<?xml version=\"1.0\"?>\n<a x=\"1\">\n  <b>hi &amp; bye</b>\n</a>",
        )
        .unwrap();
        assert_eq!(doc.root.name, "a");
        assert_eq!(doc.root.pos, Pos { line: 2, col: 1 });
        let b = doc.root.child("b").unwrap();
        assert_eq!(b.pos, Pos { line: 3, col: 3 });
        assert_eq!(b.text, "hi & bye");
        assert_eq!(doc.root.attr("x"), Some("1"));
    }

    #[test]
    fn text_is_trimmed_around_children_and_kept_between_runs() {
        let doc = parse("t.xml", "<a>\n  <b/>\n  hi <!-- c --> <c/> there\n</a>").unwrap();
        assert_eq!(doc.root.text, "hi   there");
        let doc = parse("t.xml", "<a>x<!-- c --> <b/>y</a>").unwrap();
        assert_eq!(doc.root.text, "x y");
        let doc = parse("t.xml", "<a>\n   </a>").unwrap();
        assert_eq!(doc.root.text, "");
    }

    #[test]
    fn malformed_names_line() {
        let e = parse("bad.xml", "<a>\n<b></c>\n</a>").unwrap_err();
        assert_eq!(e.loc.file, "bad.xml");
        assert_eq!(e.loc.pos.line, 2, "{e}");
        let e = parse("cut.xml", "<a>\n<b>").unwrap_err();
        assert!(e.to_string().contains("ends inside"), "{e}");
    }

    /// A document `depth` elements deep, each level on a line of its own.
    fn nested(depth: usize) -> String {
        let mut text = "<a>\n".repeat(depth);
        text.push_str(&"</a>".repeat(depth));
        text
    }

    #[test]
    fn nesting_at_the_limit_parses_and_one_more_level_is_too_deep() {
        let doc = parse("edge.xml", &nested(MAX_DEPTH)).unwrap();
        assert_eq!(doc.root.name, "a");
        let e = parse("edge.xml", &nested(MAX_DEPTH + 1)).unwrap_err();
        assert_eq!(e.problem, XmlProblem::TooDeep { limit: MAX_DEPTH });
        let line = MAX_DEPTH as u32 + 1;
        assert_eq!(e.loc.pos, Pos { line, col: 1 });
        assert!(
            e.to_string().starts_with(&format!("edge.xml:{line}:1: ")),
            "{e}"
        );
    }

    #[test]
    fn an_empty_element_past_the_limit_is_too_deep() {
        let text = format!(
            "{}<b/>{}",
            "<a>".repeat(MAX_DEPTH),
            "</a>".repeat(MAX_DEPTH)
        );
        let e = parse("empty.xml", &text).unwrap_err();
        assert_eq!(e.problem, XmlProblem::TooDeep { limit: MAX_DEPTH });
        assert_eq!(e.loc.pos.col as usize, MAX_DEPTH * 3 + 1, "{e}");
    }
}
