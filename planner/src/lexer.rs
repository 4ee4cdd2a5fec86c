//! PDDL text as s-expressions, each atom and list carrying its line and column.
//!
//! PDDL is case-insensitive, so atoms are lower-cased here once and compared plainly later.

use crate::error::PlanError;

/// The deepest list nesting a text may have: NIST's and the generated PDDL stay under 20,
/// and the limit bounds every recursive walk of the formulas parsed from it.
pub const MAX_DEPTH: usize = 512;

/// A 1-based line and column in a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Pos {
    /// 1-based line.
    pub line: u32,
    /// 1-based column.
    pub col: u32,
}

/// An atom or a parenthesised list.
#[derive(Debug, Clone)]
pub enum SExpr {
    /// A symbol or number, lower-cased.
    Atom(String, Pos),
    /// A list and the position of its opening parenthesis.
    List(Vec<SExpr>, Pos),
}

impl SExpr {
    /// Where this expression starts.
    pub fn pos(&self) -> Pos {
        match self {
            SExpr::Atom(_, p) | SExpr::List(_, p) => *p,
        }
    }

    /// The atom's text, if this is an atom.
    pub fn atom(&self) -> Option<&str> {
        match self {
            SExpr::Atom(s, _) => Some(s),
            SExpr::List(..) => None,
        }
    }

    /// A short rendering for error messages.
    pub fn describe(&self) -> String {
        match self {
            SExpr::Atom(s, _) => format!("`{s}`"),
            SExpr::List(items, _) => match items.first().and_then(SExpr::atom) {
                Some(head) => format!("a list starting with `{head}`"),
                None => "a list".to_string(),
            },
        }
    }
}

/// Read a whole text as a sequence of top-level s-expressions.
pub fn read_all(label: &str, text: &str) -> Result<Vec<SExpr>, PlanError> {
    let mut reader = Reader {
        label,
        chars: text.chars().collect(),
        at: 0,
        pos: Pos { line: 1, col: 1 },
    };
    let mut out = Vec::new();
    loop {
        reader.skip_blank();
        if reader.at >= reader.chars.len() {
            return Ok(out);
        }
        out.push(reader.expr()?);
    }
}

/// Read a text that must hold exactly one list, such as a domain or problem.
pub fn read_one(label: &str, text: &str) -> Result<SExpr, PlanError> {
    let mut all = read_all(label, text)?;
    match all.len() {
        0 => Err(PlanError::syntax(
            label,
            Pos { line: 1, col: 1 },
            "expected `(define ...)`, found an empty text",
        )),
        1 => Ok(all.remove(0)),
        _ => Err(PlanError::syntax(
            label,
            all[1].pos(),
            format!(
                "expected the end of the text after `(define ...)`, found {}",
                all[1].describe()
            ),
        )),
    }
}

struct Reader<'a> {
    label: &'a str,
    chars: Vec<char>,
    at: usize,
    pos: Pos,
}

impl Reader<'_> {
    fn bump(&mut self) -> Option<char> {
        let c = *self.chars.get(self.at)?;
        self.at += 1;
        if c == '\n' {
            self.pos.line += 1;
            self.pos.col = 1;
        } else {
            self.pos.col += 1;
        }
        Some(c)
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.at).copied()
    }

    /// Skip whitespace and `;` comments.
    fn skip_blank(&mut self) {
        while let Some(c) = self.peek() {
            if c.is_whitespace() {
                self.bump();
            } else if c == ';' {
                while let Some(c) = self.bump() {
                    if c == '\n' {
                        break;
                    }
                }
            } else {
                break;
            }
        }
    }

    /// One expression, its open lists kept on the heap so that nesting never grows the stack.
    fn expr(&mut self) -> Result<SExpr, PlanError> {
        let mut open: Vec<(Vec<SExpr>, Pos)> = Vec::new();
        loop {
            let start = self.pos;
            let done = match self.peek() {
                Some('(') if open.len() >= MAX_DEPTH => {
                    return Err(PlanError::too_deep(self.label, start, "lists", MAX_DEPTH));
                }
                Some('(') => {
                    self.bump();
                    open.push((Vec::new(), start));
                    None
                }
                Some(')') => {
                    let Some((items, list_start)) = open.pop() else {
                        return Err(PlanError::syntax(
                            self.label,
                            start,
                            "expected an expression, found an unmatched `)`",
                        ));
                    };
                    self.bump();
                    Some(SExpr::List(items, list_start))
                }
                None => {
                    let at = open.last().map_or(start, |(_, p)| *p);
                    return Err(PlanError::syntax(
                        self.label,
                        at,
                        "expected `)` to close this list, found the end of the text",
                    ));
                }
                Some(_) => Some(self.atom(start)),
            };
            if let Some(e) = done {
                match open.last_mut() {
                    Some((items, _)) => items.push(e),
                    None => return Ok(e),
                }
            }
            self.skip_blank();
        }
    }

    fn atom(&mut self, start: Pos) -> SExpr {
        let mut s = String::new();
        while let Some(c) = self.peek() {
            if c.is_whitespace() || c == '(' || c == ')' || c == ';' {
                break;
            }
            s.extend(c.to_lowercase());
            self.bump();
        }
        SExpr::Atom(s, start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(depth: usize) -> String {
        format!("{}x{}", "(".repeat(depth), ")".repeat(depth))
    }

    #[test]
    fn lists_at_the_limit_read_and_one_more_level_is_too_deep() {
        let top = read_one("edge", &nested(MAX_DEPTH)).unwrap();
        assert_eq!(top.pos(), Pos { line: 1, col: 1 });
        match read_one("edge", &nested(MAX_DEPTH + 1)).unwrap_err() {
            PlanError::TooDeep {
                line, col, limit, ..
            } => {
                assert_eq!((line, col, limit), (1, MAX_DEPTH as u32 + 1, MAX_DEPTH))
            }
            other => panic!("expected too deep, got {other}"),
        }
    }

    #[test]
    fn lists_and_atoms_keep_their_positions() {
        let all = read_all("t", "(a (B c)\n ; note\n d) e").unwrap();
        let SExpr::List(items, pos) = &all[0] else {
            panic!("a list first");
        };
        assert_eq!(*pos, Pos { line: 1, col: 1 });
        assert_eq!(items[1].pos(), Pos { line: 1, col: 4 });
        assert_eq!(items[2].atom(), Some("d"));
        assert_eq!(items[2].pos(), Pos { line: 3, col: 2 });
        assert_eq!(all[1].atom(), Some("e"));
        let SExpr::List(inner, _) = &items[1] else {
            panic!("a nested list");
        };
        assert_eq!(inner[0].atom(), Some("b"));
    }
}
