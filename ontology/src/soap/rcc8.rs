//! The RCC-8 sets of SOAP state relations (`X-EC or Y-EC or Z-EC`, `Z-EC and Z-Minus and (...)`),
//! parsed into expressions.

pub use crate::skill::basis::{Axis, Rcc8};

/// One term of an RCC-8 set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rcc8Term {
    /// `X-EC`: an RCC-8 relation of the projections on one axis.
    Relation(Axis, Rcc8),
    /// `Z-Plus` / `Z-Minus`: which side along the axis the target lies on.
    Direction(Axis, bool),
    /// `Greater-Z` / `Smaller-Z`: comparison of positions along the axis.
    Compare(Axis, bool),
}

/// A boolean combination of RCC-8 terms.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Rcc8Expr {
    /// A single term.
    Term(Rcc8Term),
    /// All must hold.
    And(Vec<Rcc8Expr>),
    /// One must hold.
    Or(Vec<Rcc8Expr>),
    /// Must not hold.
    Not(Box<Rcc8Expr>),
}

/// Parse an RCC-8 set; the error says which token is wrong.
pub fn parse(text: &str) -> Result<Rcc8Expr, String> {
    let spaced = text.replace('(', " ( ").replace(')', " ) ");
    let tokens: Vec<&str> = spaced.split_whitespace().collect();
    let mut p = Parser { tokens, at: 0 };
    let e = p.or()?;
    match p.peek() {
        None => Ok(e),
        Some(t) => Err(format!("unexpected `{t}`")),
    }
}

struct Parser<'a> {
    tokens: Vec<&'a str>,
    at: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&str> {
        self.tokens.get(self.at).copied()
    }

    fn next(&mut self) -> Option<&str> {
        let t = self.tokens.get(self.at).copied();
        self.at += 1;
        t
    }

    fn or(&mut self) -> Result<Rcc8Expr, String> {
        self.list("or", Self::and, Rcc8Expr::Or)
    }

    fn and(&mut self) -> Result<Rcc8Expr, String> {
        self.list("and", Self::unary, Rcc8Expr::And)
    }

    fn list(
        &mut self,
        word: &str,
        item: fn(&mut Self) -> Result<Rcc8Expr, String>,
        wrap: fn(Vec<Rcc8Expr>) -> Rcc8Expr,
    ) -> Result<Rcc8Expr, String> {
        let mut items = vec![item(self)?];
        while self.peek().is_some_and(|t| t.eq_ignore_ascii_case(word)) {
            self.at += 1;
            items.push(item(self)?);
        }
        Ok(if items.len() == 1 {
            items.remove(0)
        } else {
            wrap(items)
        })
    }

    fn unary(&mut self) -> Result<Rcc8Expr, String> {
        match self.next() {
            Some(t) if t.eq_ignore_ascii_case("not") => Ok(Rcc8Expr::Not(Box::new(self.unary()?))),
            Some("(") => {
                let e = self.or()?;
                match self.next() {
                    Some(")") => Ok(e),
                    other => Err(format!("expected `)`, found {other:?}")),
                }
            }
            Some(t) => term(t).map(Rcc8Expr::Term),
            None => Err("the set ends too early".into()),
        }
    }
}

fn axis(s: &str) -> Option<Axis> {
    match s {
        "X" | "x" => Some(Axis::X),
        "Y" | "y" => Some(Axis::Y),
        "Z" | "z" => Some(Axis::Z),
        _ => None,
    }
}

fn term(t: &str) -> Result<Rcc8Term, String> {
    let (a, b) = t
        .split_once('-')
        .ok_or_else(|| format!("`{t}` is not an RCC-8 term"))?;
    let found = match (axis(a), axis(b)) {
        (Some(ax), None) => match b {
            "Plus" => Some(Rcc8Term::Direction(ax, true)),
            "Minus" => Some(Rcc8Term::Direction(ax, false)),
            r => Rcc8::from_name(r).map(|r| Rcc8Term::Relation(ax, r)),
        },
        (None, Some(ax)) => match a {
            "Greater" => Some(Rcc8Term::Compare(ax, true)),
            "Smaller" => Some(Rcc8Term::Compare(ax, false)),
            _ => None,
        },
        _ => None,
    };
    found.ok_or_else(|| format!("`{t}` is not an RCC-8 term"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_sets() {
        let e = parse("Z-EC and Z-Minus and (X-NTPP or X-TPPi) and not(Y-DC)").unwrap();
        let Rcc8Expr::And(items) = e else { panic!() };
        assert_eq!(items.len(), 4);
        assert_eq!(
            items[1],
            Rcc8Expr::Term(Rcc8Term::Direction(Axis::Z, false))
        );
        assert!(parse("X-EC or Q-EC").unwrap_err().contains("Q-EC"));
        assert_eq!(
            parse("Greater-Z").unwrap(),
            Rcc8Expr::Term(Rcc8Term::Compare(Axis::Z, true))
        );
    }
}
