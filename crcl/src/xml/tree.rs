//! A small element tree parsed with quick-xml, and a cursor that walks children in XSD order.

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

use super::value::XmlValue;
use crate::error::DecodeError;

/// The deepest element nesting a CRCL document may have, the root being level 1: the schemas
/// nest under 10 levels, and the limit keeps a hostile message from building a deep tree.
pub const MAX_DEPTH: usize = 256;

/// One element: its name, `xsi:type`, direct text and child elements.
#[derive(Debug, Default)]
pub struct Node {
    /// Element name (no namespace: CRCL declares none).
    pub name: String,
    /// The `xsi:type` attribute with any prefix removed.
    pub xsi_type: Option<String>,
    /// Concatenated direct text (entities resolved).
    pub text: String,
    /// Child elements in document order.
    pub children: Vec<Node>,
}

/// Parse a whole document into its root element.
pub fn parse(text: &str) -> Result<Node, DecodeError> {
    let mut reader = Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<Node> = Vec::new();
    loop {
        let before = reader.buffer_position();
        let event = reader.read_event().map_err(|e| DecodeError::Syntax {
            position: reader.error_position(),
            message: e.to_string(),
        })?;
        let syntax = |message: String| DecodeError::Syntax {
            position: reader.buffer_position(),
            message,
        };
        match event {
            // Checked before the element is read, so that no deep tree is ever built.
            Event::Start(_) | Event::Empty(_) if stack.len() >= MAX_DEPTH => {
                return Err(DecodeError::TooDeep {
                    limit: MAX_DEPTH,
                    position: tag_start(text, before),
                });
            }
            Event::Start(start) => stack.push(open(&start)),
            Event::Empty(start) => {
                let node = open(&start);
                if let Some(done) = attach(&mut stack, node) {
                    return finish(&mut reader, done);
                }
            }
            Event::End(_) => {
                let node = stack
                    .pop()
                    .ok_or_else(|| syntax("end tag without start".into()))?;
                if let Some(done) = attach(&mut stack, node) {
                    return finish(&mut reader, done);
                }
            }
            Event::Text(t) => {
                let s = t.xml10_content().map_err(|e| syntax(e.to_string()))?;
                push_text(&mut stack, &s, &syntax)?;
            }
            Event::CData(c) => {
                let s = c.xml10_content().map_err(|e| syntax(e.to_string()))?;
                push_text(&mut stack, &s, &syntax)?;
            }
            Event::GeneralRef(r) => {
                let name = r.decode().map_err(|e| syntax(e.to_string()))?;
                let ch = resolve_entity(&r, &name)
                    .ok_or_else(|| syntax(format!("unknown entity &{name};")))?;
                push_text(&mut stack, ch.encode_utf8(&mut [0; 4]), &syntax)?;
            }
            Event::Eof => {
                return Err(syntax(
                    "document ends before the root element closes".into(),
                ));
            }
            Event::Decl(_) | Event::PI(_) | Event::Comment(_) | Event::DocType(_) => {}
        }
    }
}

/// The byte offset of the `<` of a tag read from `before`: quick-xml's position is before
/// the whitespace that precedes it.
fn tag_start(text: &str, before: u64) -> u64 {
    let rest = text.get(before as usize..).unwrap_or("");
    before + (rest.len() - rest.trim_start().len()) as u64
}

/// Resolve `&name;`: the five predefined entities and character references.
fn resolve_entity(r: &quick_xml::events::BytesRef<'_>, name: &str) -> Option<char> {
    if let Ok(Some(c)) = r.resolve_char_ref() {
        return Some(c);
    }
    match name {
        "amp" => Some('&'),
        "lt" => Some('<'),
        "gt" => Some('>'),
        "quot" => Some('"'),
        "apos" => Some('\''),
        _ => None,
    }
}

/// Text outside the root is only whitespace in a well-formed document.
fn push_text(
    stack: &mut [Node],
    s: &str,
    syntax: &dyn Fn(String) -> DecodeError,
) -> Result<(), DecodeError> {
    match stack.last_mut() {
        Some(top) => top.text.push_str(s),
        None if s.trim().is_empty() => {}
        None => {
            return Err(syntax(format!(
                "text {:?} outside the root element",
                s.trim()
            )));
        }
    }
    Ok(())
}

/// Add a finished node to its parent; returns it when it was the root.
fn attach(stack: &mut [Node], node: Node) -> Option<Node> {
    match stack.last_mut() {
        Some(parent) => {
            parent.children.push(node);
            None
        }
        None => Some(node),
    }
}

/// Only whitespace, comments and PIs may follow the root.
fn finish(reader: &mut Reader<&[u8]>, root: Node) -> Result<Node, DecodeError> {
    loop {
        let position = reader.buffer_position();
        match reader.read_event() {
            Ok(Event::Eof) => return Ok(root),
            Ok(Event::Text(t)) if t.iter().all(|b| b.is_ascii_whitespace() || *b == 0) => {}
            Ok(Event::Comment(_) | Event::PI(_)) => {}
            Ok(_) => {
                return Err(DecodeError::Syntax {
                    position,
                    message: "content after the root element".into(),
                });
            }
            Err(e) => {
                return Err(DecodeError::Syntax {
                    position: reader.error_position(),
                    message: e.to_string(),
                });
            }
        }
    }
}

/// A node for a start tag, keeping only the `xsi:type` attribute (CRCL has no others).
fn open(start: &BytesStart<'_>) -> Node {
    let name = String::from_utf8_lossy(start.name().as_ref()).into_owned();
    let xsi_type = start.attributes().flatten().find_map(|a| {
        let key = a.key.as_ref();
        let is_type = key == b"type" || key.ends_with(b":type");
        is_type.then(|| {
            let v = String::from_utf8_lossy(&a.value).into_owned();
            match v.rsplit_once(':') {
                Some((_, local)) => local.trim().to_owned(),
                None => v.trim().to_owned(),
            }
        })
    });
    Node {
        name,
        xsi_type,
        ..Node::default()
    }
}

/// Walks an element's children in order, as an XSD sequence reads them.
pub struct Cursor<'a> {
    node: &'a Node,
    /// Path of this element, for error messages.
    pub path: String,
    next: usize,
}

impl<'a> Cursor<'a> {
    /// A cursor over `node`, whose parent is at `parent` ("" for the root).
    pub fn new(node: &'a Node, parent: &str) -> Self {
        let path = match (&node.xsi_type, parent.is_empty()) {
            (Some(t), true) => format!("{}[{t}]", node.name),
            (Some(t), false) => format!("{parent}/{}[{t}]", node.name),
            (None, true) => node.name.clone(),
            (None, false) => format!("{parent}/{}", node.name),
        };
        Cursor {
            node,
            path,
            next: 0,
        }
    }

    /// The element itself.
    pub fn node(&self) -> &'a Node {
        self.node
    }

    /// The next child if it is named `name`.
    pub fn opt_node(&mut self, name: &str) -> Option<&'a Node> {
        let child = self.node.children.get(self.next)?;
        (child.name == name).then(|| {
            self.next += 1;
            child
        })
    }

    /// The next child, which must be named `name`.
    pub fn req_node(&mut self, name: &str) -> Result<&'a Node, DecodeError> {
        self.opt_node(name).ok_or_else(|| DecodeError::Missing {
            path: self.path.clone(),
            element: name.to_owned(),
        })
    }

    /// All consecutive next children named `name`.
    pub fn many_nodes(&mut self, name: &str) -> Vec<&'a Node> {
        std::iter::from_fn(|| self.opt_node(name)).collect()
    }

    /// The optional `Name` every DataThingType starts with.
    pub fn name(&mut self) -> Result<Option<String>, DecodeError> {
        self.opt_val("Name")
    }

    /// An optional leaf value.
    pub fn opt_val<T: XmlValue>(&mut self, name: &str) -> Result<Option<T>, DecodeError> {
        self.opt_node(name).map(|n| self.leaf(n)).transpose()
    }

    /// A required leaf value.
    pub fn req_val<T: XmlValue>(&mut self, name: &str) -> Result<T, DecodeError> {
        let node = self.req_node(name)?;
        self.leaf(node)
    }

    /// A required token (`xs:token`, `xs:NMTOKEN`): surrounding whitespace dropped.
    pub fn req_token(&mut self, name: &str) -> Result<String, DecodeError> {
        Ok(self.req_node(name)?.text.trim().to_owned())
    }

    /// An optional token.
    pub fn opt_token(&mut self, name: &str) -> Option<String> {
        self.opt_node(name).map(|n| n.text.trim().to_owned())
    }

    /// A fresh cursor for a child element.
    pub fn child(&self, node: &'a Node) -> Cursor<'a> {
        Cursor::new(node, &self.path)
    }

    /// Fails when children remain that the sequence did not consume.
    pub fn end(self) -> Result<(), DecodeError> {
        match self.node.children.get(self.next) {
            None => Ok(()),
            Some(extra) => Err(DecodeError::Unexpected {
                path: self.path,
                element: extra.name.clone(),
            }),
        }
    }

    fn leaf<T: XmlValue>(&self, node: &Node) -> Result<T, DecodeError> {
        let path = || format!("{}/{}", self.path, node.name);
        if let Some(extra) = node.children.first() {
            return Err(DecodeError::Unexpected {
                path: path(),
                element: extra.name.clone(),
            });
        }
        T::from_xml(&node.text).ok_or_else(|| DecodeError::BadValue {
            path: path(),
            value: node.text.clone(),
            kind: T::KIND,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(depth: usize) -> String {
        format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth))
    }

    #[test]
    fn nesting_at_the_limit_parses_and_one_more_level_is_too_deep() {
        let root = parse(&nested(MAX_DEPTH)).unwrap();
        assert_eq!(root.name, "a");
        let e = parse(&nested(MAX_DEPTH + 1)).unwrap_err();
        let position = (MAX_DEPTH * 3) as u64;
        assert_eq!(
            e,
            DecodeError::TooDeep {
                limit: MAX_DEPTH,
                position
            }
        );
    }

    #[test]
    fn an_empty_element_past_the_limit_points_at_its_tag() {
        let text = format!(
            "{}\n  <b/>{}",
            "<a>".repeat(MAX_DEPTH),
            "</a>".repeat(MAX_DEPTH)
        );
        let e = parse(&text).unwrap_err();
        let position = text.find("<b/>").unwrap() as u64;
        assert_eq!(
            e,
            DecodeError::TooDeep {
                limit: MAX_DEPTH,
                position
            }
        );
    }
}
