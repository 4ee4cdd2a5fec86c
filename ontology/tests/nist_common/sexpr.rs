//! A small PDDL reader for tests: s-expressions, then the parts of a domain or problem the
//! tests compare. PDDL is case-insensitive, so everything is lower-cased.

#![allow(dead_code)]

use std::collections::{BTreeMap, BTreeSet};

/// An s-expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Sx {
    Atom(String),
    List(Vec<Sx>),
}

impl Sx {
    pub fn list(&self) -> &[Sx] {
        match self {
            Sx::List(l) => l,
            Sx::Atom(_) => &[],
        }
    }
    pub fn atom(&self) -> &str {
        match self {
            Sx::Atom(a) => a,
            Sx::List(_) => "",
        }
    }
    /// Canonical text: numbers normalised, one space between items.
    pub fn canon(&self) -> String {
        match self {
            Sx::Atom(a) => a
                .parse::<f64>()
                .map(|n| format!("{n}"))
                .unwrap_or_else(|_| a.clone()),
            Sx::List(l) => format!(
                "({})",
                l.iter().map(Sx::canon).collect::<Vec<_>>().join(" ")
            ),
        }
    }
}

pub fn parse(text: &str) -> Sx {
    let cleaned: String = text
        .lines()
        .map(|l| l.split(';').next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
        .to_lowercase();
    let spaced = cleaned.replace('(', " ( ").replace(')', " ) ");
    let mut tokens = spaced.split_whitespace();
    read(&mut tokens).expect("one expression")
}

fn read<'a>(tokens: &mut impl Iterator<Item = &'a str>) -> Option<Sx> {
    match tokens.next()? {
        "(" => {
            let mut items = Vec::new();
            loop {
                match read(tokens) {
                    Some(Sx::Atom(a)) if a == ")" => return Some(Sx::List(items)),
                    Some(x) => items.push(x),
                    None => panic!("unbalanced parentheses"),
                }
            }
        }
        t => Some(Sx::Atom(t.to_string())),
    }
}

/// `a b - T c - U` as (name, type) pairs.
pub fn typed_list(items: &[Sx]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut pending = Vec::new();
    let mut it = items.iter();
    while let Some(x) = it.next() {
        if x.atom() == "-" {
            let ty = it.next().expect("type after -").atom().to_string();
            out.extend(pending.drain(..).map(|n: String| (n, ty.clone())));
        } else {
            pending.push(x.atom().to_string());
        }
    }
    out.extend(pending.into_iter().map(|n| (n, "object".to_string())));
    out
}

fn section<'a>(root: &'a Sx, key: &str) -> Option<&'a [Sx]> {
    root.list()
        .iter()
        .find(|s| s.list().first().is_some_and(|h| h.atom() == key))
        .map(|s| &s.list()[1..])
}

/// A conjunction's conjuncts, canonical.
fn conjuncts(x: &Sx) -> BTreeSet<String> {
    match x.list() {
        [h, rest @ ..] if h.atom() == "and" => rest.iter().map(Sx::canon).collect(),
        [] => BTreeSet::new(),
        _ => [x.canon()].into(),
    }
}

#[derive(Debug, PartialEq)]
pub struct Action {
    pub params: Vec<(String, String)>,
    pub pre: BTreeSet<String>,
    pub eff: BTreeSet<String>,
}

#[derive(Debug, PartialEq)]
pub struct Domain {
    pub requirements: BTreeSet<String>,
    pub types: BTreeSet<String>,
    pub predicates: BTreeSet<(String, Vec<String>)>,
    pub functions: BTreeSet<(String, Vec<String>)>,
    pub actions: BTreeMap<String, Action>,
}

fn signatures(items: Option<&[Sx]>) -> BTreeSet<(String, Vec<String>)> {
    items
        .unwrap_or(&[])
        .iter()
        .map(|s| {
            let l = s.list();
            let types = typed_list(&l[1..]).into_iter().map(|(_, t)| t).collect();
            (l[0].atom().to_string(), types)
        })
        .collect()
}

pub fn domain(text: &str) -> Domain {
    let root = parse(text);
    let actions = root
        .list()
        .iter()
        .filter(|s| s.list().first().is_some_and(|h| h.atom() == ":action"))
        .map(|s| {
            let l = s.list();
            let key = |k: &str| l.iter().position(|x| x.atom() == k).map(|i| &l[i + 1]);
            let action = Action {
                params: typed_list(key(":parameters").map_or(&[][..], |p| p.list())),
                pre: key(":precondition").map(conjuncts).unwrap_or_default(),
                eff: key(":effect").map(conjuncts).unwrap_or_default(),
            };
            (l[1].atom().to_string(), action)
        })
        .collect();
    Domain {
        requirements: section(&root, ":requirements")
            .unwrap_or(&[])
            .iter()
            .map(|r| r.atom().to_string())
            .collect(),
        types: typed_list(section(&root, ":types").unwrap_or(&[]))
            .into_iter()
            .map(|(n, _)| n)
            .collect(),
        predicates: signatures(section(&root, ":predicates")),
        functions: signatures(section(&root, ":functions")),
        actions,
    }
}

#[derive(Debug, PartialEq)]
pub struct Problem {
    pub objects: BTreeSet<(String, String)>,
    pub init: BTreeSet<String>,
    pub numeric: BTreeMap<String, f64>,
    pub goal: BTreeSet<String>,
}

pub fn problem(text: &str) -> Problem {
    let root = parse(text);
    let mut init = BTreeSet::new();
    let mut numeric = BTreeMap::new();
    for f in section(&root, ":init").unwrap_or(&[]) {
        match f.list() {
            [eq, atom, value] if eq.atom() == "=" => {
                numeric.insert(atom.canon(), value.atom().parse().expect("a number"));
            }
            _ => {
                init.insert(f.canon());
            }
        }
    }
    Problem {
        objects: typed_list(section(&root, ":objects").unwrap_or(&[]))
            .into_iter()
            .collect(),
        init,
        numeric,
        goal: section(&root, ":goal")
            .and_then(|g| g.first())
            .map(conjuncts)
            .unwrap_or_default(),
    }
}
