//! PDDL domains and problems from text into the checked lifted form of [`crate::ast`].
//!
//! Names are checked while parsing (predicates, arities, variables in scope, types), so that
//! each error can point at the exact line and column.

use crate::ast::*;
use crate::error::PlanError;
use crate::lexer::{MAX_DEPTH, Pos, SExpr, read_one};

/// Requirements the planner implements (`:adl` and `:quantified-preconditions` are groups of them).
const SUPPORTED: &[&str] = &[
    ":strips",
    ":typing",
    ":equality",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
    ":fluents",
    ":numeric-fluents",
    ":action-costs",
];

/// Requirements it does not implement; a file may declare one only if it uses nothing of it.
const UNSUPPORTED: &[&str] = &[
    ":derived-predicates",
    ":durative-actions",
    ":duration-inequalities",
    ":continuous-effects",
    ":timed-initial-literals",
    ":preferences",
    ":constraints",
    ":object-fluents",
];

/// Parse a domain; `label` names the text in error messages (usually its path).
pub fn parse_domain(label: &str, text: &str) -> Result<Domain, PlanError> {
    let top = read_one(label, text)?;
    let mut p = Parser {
        label,
        declared_unsupported: Vec::new(),
    };
    p.domain(&top)
}

/// Parse a problem for a domain; `label` names the text in error messages.
pub fn parse_problem(label: &str, text: &str, domain: &Domain) -> Result<Problem, PlanError> {
    let top = read_one(label, text)?;
    let mut p = Parser {
        label,
        declared_unsupported: Vec::new(),
    };
    p.problem(&top, domain)
}

struct Parser<'a> {
    label: &'a str,
    /// Unsupported requirements this file declared, with where.
    declared_unsupported: Vec<(String, Pos)>,
}

/// Names visible while parsing a formula: variables in scope and known constants.
struct Scope<'d> {
    domain: &'d Domain,
    vars: Vec<TypedName>,
    /// Objects and constants with their types.
    objects: &'d [TypedName],
}

impl Scope<'_> {
    fn term_types(&self, t: &Term) -> Option<&[String]> {
        let name = match t {
            Term::Var(v) | Term::Const(v) => v,
        };
        let list = if matches!(t, Term::Var(_)) {
            // Inner quantifiers shadow outer names, so search from the end.
            self.vars.iter().rev().find(|v| &v.name == name)
        } else {
            self.objects.iter().find(|o| &o.name == name)
        };
        list.map(|tn| tn.types.as_slice())
    }
}

fn is_number(s: &str) -> bool {
    s.parse::<f64>().is_ok()
}

impl<'a> Parser<'a> {
    fn err(&self, pos: Pos, msg: impl Into<String>) -> PlanError {
        PlanError::syntax(self.label, pos, msg)
    }

    fn list<'s>(&self, e: &'s SExpr, what: &str) -> Result<(&'s [SExpr], Pos), PlanError> {
        match e {
            SExpr::List(items, pos) => Ok((items, *pos)),
            SExpr::Atom(s, pos) => Err(self.err(*pos, format!("expected {what}, found `{s}`"))),
        }
    }

    fn atom<'s>(&self, e: &'s SExpr, what: &str) -> Result<(&'s str, Pos), PlanError> {
        match e {
            SExpr::Atom(s, pos) => Ok((s, *pos)),
            SExpr::List(_, pos) => Err(self.err(*pos, format!("expected {what}, found a list"))),
        }
    }

    /// A list whose head is `keyword`, e.g. `(domain NAME)`; returns the tail.
    fn headed<'s>(&self, e: &'s SExpr, keyword: &str) -> Result<&'s [SExpr], PlanError> {
        let (items, pos) = self.list(e, &format!("`({keyword} ...)`"))?;
        match items.first().and_then(SExpr::atom) {
            Some(h) if h == keyword => Ok(&items[1..]),
            _ => Err(self.err(
                pos,
                format!("expected `({keyword} ...)`, found {}", e.describe()),
            )),
        }
    }

    fn name_after(&self, tail: &[SExpr], at: Pos, what: &str) -> Result<String, PlanError> {
        match tail {
            [one] => Ok(self.atom(one, what)?.0.to_string()),
            _ => Err(self.err(at, format!("expected exactly one {what}"))),
        }
    }

    /// `(define (KIND NAME) sections...)`: the name and the sections.
    fn define<'s>(&self, top: &'s SExpr, kind: &str) -> Result<(String, &'s [SExpr]), PlanError> {
        let (items, pos) = self.list(top, "`(define ...)`")?;
        if items.first().and_then(SExpr::atom) != Some("define") {
            return Err(self.err(pos, format!("expected `(define ({kind} NAME) ...)`")));
        }
        let head = items
            .get(1)
            .ok_or_else(|| self.err(pos, format!("expected `({kind} NAME)` after `define`")))?;
        let tail = self.headed(head, kind)?;
        let name = self.name_after(tail, head.pos(), &format!("{kind} name"))?;
        Ok((name, &items[2..]))
    }

    fn section_key<'s>(&self, s: &'s SExpr) -> Result<(&'s str, &'s [SExpr], Pos), PlanError> {
        let (items, pos) = self.list(s, "a section such as `(:predicates ...)`")?;
        let key = items
            .first()
            .and_then(SExpr::atom)
            .ok_or_else(|| self.err(pos, "expected a section keyword such as `:action`"))?;
        Ok((key, &items[1..], pos))
    }

    fn requirements(&mut self, tail: &[SExpr]) -> Result<Vec<String>, PlanError> {
        let mut out = Vec::new();
        for r in tail {
            let (name, pos) = self.atom(r, "a requirement such as `:strips`")?;
            if SUPPORTED.contains(&name) {
            } else if UNSUPPORTED.contains(&name) {
                self.declared_unsupported.push((name.to_string(), pos));
            } else {
                return Err(self.err(pos, format!("unknown requirement `{name}`")));
            }
            out.push(name.to_string());
        }
        Ok(out)
    }

    /// Fail if `req` is not supported: used where the file needs it.
    fn needs_unsupported(&self, req: &str, pos: Pos) -> PlanError {
        let detail = match self.declared_unsupported.iter().find(|(n, _)| n == req) {
            Some((_, at)) => format!(" (declared at line {}, used here)", at.line),
            None => " (used here)".to_string(),
        };
        PlanError::Unsupported {
            file: self.label.to_string(),
            line: pos.line,
            col: pos.col,
            name: req.to_string(),
            detail,
        }
    }

    /// `a b - t c - (either t1 t2) d`, each name checked by `check_name`.
    fn typed_list(&self, items: &[SExpr], vars: bool) -> Result<Vec<(TypedName, Pos)>, PlanError> {
        let mut out: Vec<(TypedName, Pos)> = Vec::new();
        let mut pending: Vec<(String, Pos)> = Vec::new();
        let mut i = 0;
        while i < items.len() {
            let (s, pos) = self.atom(&items[i], if vars { "a variable `?x`" } else { "a name" })?;
            if s == "-" {
                let ty = items
                    .get(i + 1)
                    .ok_or_else(|| self.err(pos, "expected a type after `-`"))?;
                let types = self.type_spec(ty)?;
                if pending.is_empty() {
                    return Err(self.err(pos, "expected a name before `-`"));
                }
                for (n, p) in pending.drain(..) {
                    out.push((
                        TypedName {
                            name: n,
                            types: types.clone(),
                        },
                        p,
                    ));
                }
                i += 2;
                continue;
            }
            if vars != s.starts_with('?') {
                let want = if vars {
                    "a variable starting with `?`"
                } else {
                    "a name without `?`"
                };
                return Err(self.err(pos, format!("expected {want}, found `{s}`")));
            }
            pending.push((s.to_string(), pos));
            i += 1;
        }
        for (n, p) in pending {
            out.push((
                TypedName {
                    name: n,
                    types: vec!["object".into()],
                },
                p,
            ));
        }
        Ok(out)
    }

    fn type_spec(&self, e: &SExpr) -> Result<Vec<String>, PlanError> {
        match e {
            SExpr::Atom(s, _) => Ok(vec![s.clone()]),
            SExpr::List(items, pos) => {
                if items.first().and_then(SExpr::atom) != Some("either") || items.len() < 2 {
                    return Err(self.err(*pos, "expected a type name or `(either TYPE...)`"));
                }
                items[1..]
                    .iter()
                    .map(|t| self.atom(t, "a type name").map(|(s, _)| s.to_string()))
                    .collect()
            }
        }
    }

    fn check_types_known(&self, d: &Domain, tn: &TypedName, pos: Pos) -> Result<(), PlanError> {
        for t in &tn.types {
            if t != "object" && !d.types.iter().any(|(n, _)| n == t) {
                return Err(self.err(
                    pos,
                    format!(
                        "unknown type `{t}` of `{}`; declare it in `:types`",
                        tn.name
                    ),
                ));
            }
        }
        Ok(())
    }

    fn domain(&mut self, top: &SExpr) -> Result<Domain, PlanError> {
        let (name, sections) = self.define(top, "domain")?;
        let mut d = Domain {
            label: self.label.to_string(),
            name,
            requirements: Vec::new(),
            types: Vec::new(),
            constants: Vec::new(),
            predicates: Vec::new(),
            functions: Vec::new(),
            actions: Vec::new(),
        };
        for s in sections {
            let (key, tail, pos) = self.section_key(s)?;
            match key {
                ":requirements" => d.requirements = self.requirements(tail)?,
                ":types" => self.types(&mut d, tail)?,
                ":constants" => {
                    for (tn, p) in self.typed_list(tail, false)? {
                        self.check_types_known(&d, &tn, p)?;
                        d.constants.push(tn);
                    }
                }
                ":predicates" => d.predicates = self.signatures(&d, tail, false)?,
                ":functions" => d.functions = self.signatures(&d, tail, true)?,
                ":action" => {
                    let a = self.action(&d, tail, pos)?;
                    if d.action(&a.name).is_some() {
                        return Err(self.err(pos, format!("action `{}` is defined twice", a.name)));
                    }
                    d.actions.push(a);
                }
                ":derived" => return Err(self.needs_unsupported(":derived-predicates", pos)),
                ":durative-action" => return Err(self.needs_unsupported(":durative-actions", pos)),
                ":constraints" => return Err(self.needs_unsupported(":constraints", pos)),
                other => {
                    return Err(self.err(
                        pos,
                        format!("unknown domain section `{other}`; expected :requirements, :types, :constants, :predicates, :functions or :action"),
                    ));
                }
            }
        }
        Ok(d)
    }

    fn types(&self, d: &mut Domain, tail: &[SExpr]) -> Result<(), PlanError> {
        let list = self.typed_list(tail, false)?;
        for (tn, pos) in &list {
            if tn.types.len() != 1 {
                return Err(self.err(
                    *pos,
                    format!("type `{}` must have one parent, not `either`", tn.name),
                ));
            }
            if tn.name != "object" && !d.types.iter().any(|(n, _)| n == &tn.name) {
                d.types.push((tn.name.clone(), tn.types[0].clone()));
            }
        }
        // Parents may be declared after their children, so check them once all are known.
        for (tn, pos) in &list {
            let parent = &tn.types[0];
            if parent != "object" && !d.types.iter().any(|(n, _)| n == parent) {
                // Undeclared parents are implicitly types deriving from `object`, as most planners accept.
                d.types.push((parent.clone(), "object".into()));
            }
            if d.is_subtype(parent, &tn.name) && parent != "object" {
                return Err(self.err(*pos, format!("type `{}` is its own ancestor", tn.name)));
            }
        }
        Ok(())
    }

    fn signatures(
        &self,
        d: &Domain,
        tail: &[SExpr],
        functions: bool,
    ) -> Result<Vec<Signature>, PlanError> {
        let mut out: Vec<Signature> = Vec::new();
        let mut i = 0;
        while i < tail.len() {
            let what = if functions {
                "a function `(name ?x - type ...)`"
            } else {
                "a predicate `(name ?x - type ...)`"
            };
            let (items, pos) = self.list(&tail[i], what)?;
            let (name, _) = self.atom(
                items
                    .first()
                    .ok_or_else(|| self.err(pos, format!("expected {what}")))?,
                "a name",
            )?;
            let mut params = Vec::new();
            for (tn, p) in self.typed_list(&items[1..], true)? {
                self.check_types_known(d, &tn, p)?;
                params.push(tn);
            }
            if out.iter().any(|s| s.name == name) {
                return Err(self.err(pos, format!("`{name}` is declared twice")));
            }
            out.push(Signature {
                name: name.to_string(),
                params,
            });
            i += 1;
            // Functions may be typed `- number`; other result types are object fluents.
            if functions && tail.get(i).and_then(SExpr::atom) == Some("-") {
                let (ty, tpos) = match tail.get(i + 1) {
                    Some(t) => self.atom(t, "`number`")?,
                    None => return Err(self.err(pos, "expected `number` after `-`")),
                };
                if ty != "number" {
                    return Err(self.needs_unsupported(":object-fluents", tpos));
                }
                i += 2;
            }
        }
        Ok(out)
    }

    fn action(&self, d: &Domain, tail: &[SExpr], pos: Pos) -> Result<Action, PlanError> {
        let (name, _) = self.atom(
            tail.first()
                .ok_or_else(|| self.err(pos, "expected an action name"))?,
            "an action name",
        )?;
        let mut params = Vec::new();
        let mut precondition = Cond::True;
        let mut effect = Effect::And(Vec::new());
        let mut i = 1;
        while i < tail.len() {
            let (key, kpos) = self.atom(&tail[i], "`:parameters`, `:precondition` or `:effect`")?;
            let value = tail
                .get(i + 1)
                .ok_or_else(|| self.err(kpos, format!("expected a value after `{key}`")))?;
            match key {
                ":parameters" => {
                    let (items, _) = self.list(value, "a parameter list `(?x - type ...)`")?;
                    for (tn, p) in self.typed_list(items, true)? {
                        self.check_types_known(d, &tn, p)?;
                        if params.iter().any(|q: &TypedName| q.name == tn.name) {
                            return Err(
                                self.err(p, format!("parameter `{}` is declared twice", tn.name))
                            );
                        }
                        params.push(tn);
                    }
                }
                ":precondition" => {
                    let mut scope = Scope {
                        domain: d,
                        vars: params.clone(),
                        objects: &d.constants,
                    };
                    precondition = self.cond(value, &mut scope)?;
                }
                ":effect" => {
                    let mut scope = Scope {
                        domain: d,
                        vars: params.clone(),
                        objects: &d.constants,
                    };
                    effect = self.effect(value, &mut scope)?;
                }
                other => {
                    return Err(self.err(
                        kpos,
                        format!(
                            "expected `:parameters`, `:precondition` or `:effect`, found `{other}`"
                        ),
                    ));
                }
            }
            i += 2;
        }
        Ok(Action {
            name: name.to_string(),
            params,
            precondition,
            effect,
            pos,
        })
    }

    fn term(&self, e: &SExpr, scope: &Scope) -> Result<Term, PlanError> {
        let (s, pos) = self.atom(e, "a variable or object name")?;
        let t = if s.starts_with('?') {
            Term::Var(s.to_string())
        } else {
            Term::Const(s.to_string())
        };
        if scope.term_types(&t).is_none() {
            let what = if s.starts_with('?') {
                "variable"
            } else {
                "object or constant"
            };
            return Err(self.err(pos, format!("unknown {what} `{s}`")));
        }
        Ok(t)
    }

    fn check_args(
        &self,
        sig: &Signature,
        args: &[Term],
        arg_pos: &[Pos],
        pos: Pos,
        scope: &Scope,
    ) -> Result<(), PlanError> {
        if sig.params.len() != args.len() {
            return Err(self.err(
                pos,
                format!(
                    "`{}` takes {} argument(s), found {}",
                    sig.name,
                    sig.params.len(),
                    args.len()
                ),
            ));
        }
        for ((param, arg), apos) in sig.params.iter().zip(args).zip(arg_pos) {
            let Some(types) = scope.term_types(arg) else {
                continue;
            };
            let compatible = types.iter().any(|t| {
                param
                    .types
                    .iter()
                    .any(|p| scope.domain.is_subtype(t, p) || scope.domain.is_subtype(p, t))
            });
            if !compatible {
                let name = match arg {
                    Term::Var(n) | Term::Const(n) => n,
                };
                return Err(self.err(
                    *apos,
                    format!(
                        "`{name}` of type {} cannot be argument {} of `{}`, which expects {}",
                        types.join("|"),
                        param.name,
                        sig.name,
                        param.types.join("|")
                    ),
                ));
            }
        }
        Ok(())
    }

    fn pred_atom(&self, items: &[SExpr], pos: Pos, scope: &Scope) -> Result<Atom, PlanError> {
        let (pred, ppos) = self.atom(&items[0], "a predicate name")?;
        let sig = scope
            .domain
            .predicate(pred)
            .ok_or_else(|| self.err(ppos, format!("unknown predicate `{pred}`")))?;
        let args = items[1..]
            .iter()
            .map(|e| self.term(e, scope))
            .collect::<Result<Vec<_>, _>>()?;
        let arg_pos: Vec<Pos> = items[1..].iter().map(SExpr::pos).collect();
        self.check_args(sig, &args, &arg_pos, pos, scope)?;
        Ok(Atom {
            pred: pred.to_string(),
            args,
            pos,
        })
    }

    fn with_vars<T>(
        &self,
        items: &[SExpr],
        pos: Pos,
        scope: &mut Scope,
        body: impl FnOnce(&Self, &SExpr, &mut Scope) -> Result<T, PlanError>,
    ) -> Result<(Vec<TypedName>, T), PlanError> {
        if items.len() != 3 {
            return Err(self.err(
                pos,
                format!("expected `({} (?x - type) BODY)`", items[0].describe()),
            ));
        }
        let (vars, _) = self.list(&items[1], "a variable list `(?x - type ...)`")?;
        let mut names = Vec::new();
        for (tn, p) in self.typed_list(vars, true)? {
            self.check_types_known(scope.domain, &tn, p)?;
            names.push(tn);
        }
        let before = scope.vars.len();
        scope.vars.extend(names.iter().cloned());
        let result = body(self, &items[2], scope);
        scope.vars.truncate(before);
        Ok((names, result?))
    }

    fn cond(&self, e: &SExpr, scope: &mut Scope) -> Result<Cond, PlanError> {
        let (items, pos) = self.list(e, "a condition `(...)`")?;
        let Some(head) = items.first() else {
            return Ok(Cond::True);
        };
        let (h, hpos) = self.atom(head, "a predicate or connective")?;
        let arity = |n: usize| -> Result<(), PlanError> {
            if items.len() - 1 == n {
                Ok(())
            } else {
                Err(self.err(
                    pos,
                    format!("`{h}` takes {n} argument(s), found {}", items.len() - 1),
                ))
            }
        };
        Ok(match h {
            "and" => Cond::And(
                items[1..]
                    .iter()
                    .map(|c| self.cond(c, scope))
                    .collect::<Result<_, _>>()?,
            ),
            "or" => Cond::Or(
                items[1..]
                    .iter()
                    .map(|c| self.cond(c, scope))
                    .collect::<Result<_, _>>()?,
            ),
            "not" => {
                arity(1)?;
                Cond::Not(Box::new(self.cond(&items[1], scope)?))
            }
            "imply" => {
                arity(2)?;
                Cond::Imply(
                    Box::new(self.cond(&items[1], scope)?),
                    Box::new(self.cond(&items[2], scope)?),
                )
            }
            "exists" => {
                let (vars, body) = self.with_vars(items, pos, scope, |p, b, s| p.cond(b, s))?;
                Cond::Exists(vars, Box::new(body))
            }
            "forall" => {
                let (vars, body) = self.with_vars(items, pos, scope, |p, b, s| p.cond(b, s))?;
                Cond::Forall(vars, Box::new(body))
            }
            "preference" => return Err(self.needs_unsupported(":preferences", hpos)),
            "=" if items.len() == 3
                && items[1..]
                    .iter()
                    .all(|a| a.atom().is_some_and(|s| !is_number(s))) =>
            {
                Cond::Equal(self.term(&items[1], scope)?, self.term(&items[2], scope)?)
            }
            "<" | "<=" | "=" | ">=" | ">" => {
                arity(2)?;
                let op = match h {
                    "<" => CmpOp::Lt,
                    "<=" => CmpOp::Le,
                    "=" => CmpOp::Eq,
                    ">=" => CmpOp::Ge,
                    _ => CmpOp::Gt,
                };
                Cond::Compare(
                    op,
                    self.expr(&items[1], scope)?,
                    self.expr(&items[2], scope)?,
                )
            }
            _ => Cond::Atom(self.pred_atom(items, pos, scope)?),
        })
    }

    fn expr(&self, e: &SExpr, scope: &Scope) -> Result<Expr, PlanError> {
        Ok(self.leveled_expr(e, scope)?.0)
    }

    /// An expression and how deep it nests: `(+ a b c ...)` folds into one level per
    /// operand, so a flat list can build a deep tree that the list limit alone does not stop.
    fn leveled_expr(&self, e: &SExpr, scope: &Scope) -> Result<(Expr, usize), PlanError> {
        match e {
            SExpr::Atom(s, pos) => s.parse::<f64>().map(|n| (Expr::Num(n), 1)).map_err(|_| {
                self.err(
                    *pos,
                    format!("expected a number or `(function ...)`, found `{s}`"),
                )
            }),
            SExpr::List(items, pos) => {
                let Some(head) = items.first() else {
                    return Err(self.err(*pos, "expected a numeric expression, found `()`"));
                };
                let (h, hpos) = self.atom(head, "an operator or function name")?;
                let op = match h {
                    "+" => Some(BinOp::Add),
                    "-" => Some(BinOp::Sub),
                    "*" => Some(BinOp::Mul),
                    "/" => Some(BinOp::Div),
                    _ => None,
                };
                if let Some(op) = op {
                    let args = items[1..]
                        .iter()
                        .map(|a| self.leveled_expr(a, scope))
                        .collect::<Result<Vec<_>, _>>()?;
                    return self.arithmetic(op, h, args, *pos);
                }
                let sig = scope.domain.function(h).ok_or_else(|| {
                    self.err(
                        hpos,
                        format!("unknown function `{h}`; declare it in `:functions`"),
                    )
                })?;
                let args = items[1..]
                    .iter()
                    .map(|a| self.term(a, scope))
                    .collect::<Result<Vec<_>, _>>()?;
                let arg_pos: Vec<Pos> = items[1..].iter().map(SExpr::pos).collect();
                self.check_args(sig, &args, &arg_pos, *pos, scope)?;
                Ok((Expr::Fluent(h.to_string(), args), 1))
            }
        }
    }

    /// Unary minus, or a left fold of two or more operands, at most [`MAX_DEPTH`] deep.
    fn arithmetic(
        &self,
        op: BinOp,
        h: &str,
        args: Vec<(Expr, usize)>,
        pos: Pos,
    ) -> Result<(Expr, usize), PlanError> {
        let level = |depth: usize| {
            (depth <= MAX_DEPTH).then_some(depth).ok_or_else(|| {
                PlanError::too_deep(self.label, pos, "arithmetic operations", MAX_DEPTH)
            })
        };
        let mut it = args.into_iter();
        match (op, it.len(), it.next()) {
            (BinOp::Sub, 1, Some((x, d))) => Ok((Expr::Neg(Box::new(x)), level(d + 1)?)),
            (_, n, Some(first)) if n >= 2 => it.try_fold(first, |(acc, da), (x, dx)| {
                let depth = level(da.max(dx) + 1)?;
                Ok((Expr::Bin(op, Box::new(acc), Box::new(x)), depth))
            }),
            _ => Err(self.err(pos, format!("`{h}` needs two operands"))),
        }
    }

    fn effect(&self, e: &SExpr, scope: &mut Scope) -> Result<Effect, PlanError> {
        let (items, pos) = self.list(e, "an effect `(...)`")?;
        let Some(head) = items.first() else {
            return Ok(Effect::And(Vec::new()));
        };
        let (h, _) = self.atom(head, "a predicate or effect keyword")?;
        Ok(match h {
            "and" => Effect::And(
                items[1..]
                    .iter()
                    .map(|c| self.effect(c, scope))
                    .collect::<Result<_, _>>()?,
            ),
            "not" => {
                let inner = items
                    .get(1)
                    .filter(|_| items.len() == 2)
                    .ok_or_else(|| self.err(pos, "expected `(not ATOM)`"))?;
                let (inner_items, ipos) = self.list(inner, "an atom `(pred ...)`")?;
                if inner_items.is_empty() {
                    return Err(self.err(ipos, "expected an atom `(pred ...)`, found `()`"));
                }
                Effect::Del(self.pred_atom(inner_items, ipos, scope)?)
            }
            "forall" => {
                let (vars, body) = self.with_vars(items, pos, scope, |p, b, s| p.effect(b, s))?;
                Effect::Forall(vars, Box::new(body))
            }
            "when" => {
                if items.len() != 3 {
                    return Err(self.err(pos, "expected `(when CONDITION EFFECT)`"));
                }
                Effect::When(
                    self.cond(&items[1], scope)?,
                    Box::new(self.effect(&items[2], scope)?),
                )
            }
            "assign" | "increase" | "decrease" | "scale-up" | "scale-down" => {
                if items.len() != 3 {
                    return Err(
                        self.err(pos, format!("expected `({h} (function ...) EXPRESSION)`"))
                    );
                }
                let op = match h {
                    "assign" => AssignOp::Assign,
                    "increase" => AssignOp::Increase,
                    "decrease" => AssignOp::Decrease,
                    "scale-up" => AssignOp::ScaleUp,
                    _ => AssignOp::ScaleDown,
                };
                let Expr::Fluent(f, args) = self.expr(&items[1], scope)? else {
                    return Err(self.err(
                        items[1].pos(),
                        format!("expected `(function ...)` as the target of `{h}`"),
                    ));
                };
                Effect::Numeric(op, f, args, self.expr(&items[2], scope)?)
            }
            _ => Effect::Add(self.pred_atom(items, pos, scope)?),
        })
    }

    fn problem(&mut self, top: &SExpr, d: &Domain) -> Result<Problem, PlanError> {
        let (name, sections) = self.define(top, "problem")?;
        let mut pb = Problem {
            label: self.label.to_string(),
            name,
            domain_name: String::new(),
            objects: Vec::new(),
            init: Vec::new(),
            init_values: Vec::new(),
            goal: Cond::True,
            metric: None,
        };
        let mut all_objects: Vec<TypedName> = d.constants.clone();
        let mut init_section = None;
        let mut goal_section = None;
        let mut metric_section = None;
        for s in sections {
            let (key, tail, pos) = self.section_key(s)?;
            match key {
                ":domain" => {
                    pb.domain_name = self.name_after(tail, pos, "domain name")?;
                    if pb.domain_name != d.name {
                        return Err(self.err(
                            pos,
                            format!(
                                "problem is for domain `{}`, but the domain is `{}`",
                                pb.domain_name, d.name
                            ),
                        ));
                    }
                }
                ":requirements" => {
                    self.requirements(tail)?;
                }
                ":objects" => {
                    for (tn, p) in self.typed_list(tail, false)? {
                        self.check_types_known(d, &tn, p)?;
                        if tn.types.len() != 1 {
                            return Err(self.err(
                                p,
                                format!("object `{}` needs one type, not `either`", tn.name),
                            ));
                        }
                        if let Some(prev) = all_objects.iter().find(|o| o.name == tn.name) {
                            if prev.types != tn.types {
                                return Err(self.err(
                                    p,
                                    format!("object `{}` is declared with two types", tn.name),
                                ));
                            }
                            continue;
                        }
                        all_objects.push(tn.clone());
                        pb.objects.push(tn);
                    }
                }
                ":init" => init_section = Some(tail),
                ":goal" => goal_section = Some((tail, pos)),
                ":metric" => metric_section = Some((tail, pos)),
                ":constraints" => return Err(self.needs_unsupported(":constraints", pos)),
                other => {
                    return Err(self.err(
                        pos,
                        format!("unknown problem section `{other}`; expected :domain, :objects, :init, :goal or :metric"),
                    ));
                }
            }
        }
        let scope = Scope {
            domain: d,
            vars: Vec::new(),
            objects: &all_objects,
        };
        if let Some(tail) = init_section {
            self.init(tail, &scope, &mut pb)?;
        }
        let Some((goal, gpos)) = goal_section else {
            return Err(self.err(top.pos(), "expected a `(:goal ...)` section"));
        };
        if goal.len() != 1 {
            return Err(self.err(gpos, "expected exactly one condition in `(:goal ...)`"));
        }
        let mut scope = scope;
        pb.goal = self.cond(&goal[0], &mut scope)?;
        if let Some((tail, mpos)) = metric_section {
            let (dir, dpos) = self.atom(
                tail.first()
                    .ok_or_else(|| self.err(mpos, "expected `minimize` or `maximize`"))?,
                "`minimize` or `maximize`",
            )?;
            let minimize = match dir {
                "minimize" => true,
                "maximize" => false,
                _ => {
                    return Err(self.err(
                        dpos,
                        format!("expected `minimize` or `maximize`, found `{dir}`"),
                    ));
                }
            };
            let e = tail
                .get(1)
                .ok_or_else(|| self.err(mpos, "expected a metric expression"))?;
            // `total-time` is the makespan of temporal planning: a sequential plan's length.
            let expr = match e {
                SExpr::List(items, _)
                    if items.len() == 1 && items[0].atom() == Some("total-time") =>
                {
                    Expr::Fluent("total-time".into(), Vec::new())
                }
                SExpr::Atom(s, _) if d.function(s).is_some() => Expr::Fluent(s.clone(), Vec::new()),
                _ => self.expr(e, &scope)?,
            };
            pb.metric = Some(Metric { minimize, expr });
        }
        Ok(pb)
    }

    fn ground_args(&self, items: &[SExpr], scope: &Scope) -> Result<Vec<String>, PlanError> {
        items
            .iter()
            .map(|e| {
                let (s, pos) = self.atom(e, "an object name")?;
                if scope.objects.iter().any(|o| o.name == s) {
                    Ok(s.to_string())
                } else {
                    Err(self.err(
                        pos,
                        format!("unknown object `{s}`; declare it in `:objects`"),
                    ))
                }
            })
            .collect()
    }

    fn init(&self, tail: &[SExpr], scope: &Scope, pb: &mut Problem) -> Result<(), PlanError> {
        for e in tail {
            let (items, pos) = self.list(e, "an initial atom `(pred obj ...)`")?;
            let Some(head) = items.first() else {
                return Err(self.err(pos, "expected an initial atom, found `()`"));
            };
            let (h, hpos) = self.atom(head, "a predicate name, `=` or `not`")?;
            match h {
                "=" => {
                    if items.len() != 3 {
                        return Err(self.err(pos, "expected `(= (function obj ...) NUMBER)`"));
                    }
                    let (fitems, fpos) = self.list(&items[1], "`(function obj ...)`")?;
                    let fname = fitems
                        .first()
                        .and_then(SExpr::atom)
                        .ok_or_else(|| self.err(fpos, "expected a function name"))?;
                    let sig = scope
                        .domain
                        .function(fname)
                        .ok_or_else(|| self.err(fpos, format!("unknown function `{fname}`")))?;
                    let args = self.ground_args(&fitems[1..], scope)?;
                    self.check_ground(sig, &args, &fitems[1..], fpos, scope)?;
                    let (v, vpos) = self.atom(&items[2], "a number")?;
                    let value = v
                        .parse::<f64>()
                        .map_err(|_| self.err(vpos, format!("expected a number, found `{v}`")))?;
                    pb.init_values.push((
                        GroundAtom {
                            pred: fname.to_string(),
                            args,
                        },
                        value,
                    ));
                }
                // Closed world: a negated initial atom is false anyway.
                "not" => {}
                "at" if items.len() == 3 && items[1].atom().is_some_and(is_number) => {
                    return Err(self.needs_unsupported(":timed-initial-literals", hpos));
                }
                _ => {
                    let sig = scope
                        .domain
                        .predicate(h)
                        .ok_or_else(|| self.err(hpos, format!("unknown predicate `{h}`")))?;
                    let args = self.ground_args(&items[1..], scope)?;
                    self.check_ground(sig, &args, &items[1..], pos, scope)?;
                    pb.init.push(GroundAtom {
                        pred: h.to_string(),
                        args,
                    });
                }
            }
        }
        Ok(())
    }

    fn check_ground(
        &self,
        sig: &Signature,
        args: &[String],
        items: &[SExpr],
        pos: Pos,
        scope: &Scope,
    ) -> Result<(), PlanError> {
        let terms: Vec<Term> = args.iter().map(|a| Term::Const(a.clone())).collect();
        let arg_pos: Vec<Pos> = items.iter().map(SExpr::pos).collect();
        self.check_args(sig, &terms, &arg_pos, pos, scope)?;
        // Initial atoms must be exactly typed: an object outside the declared type is an error.
        for ((param, arg), apos) in sig.params.iter().zip(args).zip(&arg_pos) {
            let Some(obj) = scope.objects.iter().find(|o| &o.name == arg) else {
                continue;
            };
            let ok = obj
                .types
                .iter()
                .any(|t| param.types.iter().any(|p| scope.domain.is_subtype(t, p)));
            if !ok {
                return Err(self.err(
                    *apos,
                    format!(
                        "object `{arg}` is a {}, but `{}` expects {}",
                        obj.types.join("|"),
                        sig.name,
                        param.types.join("|")
                    ),
                ));
            }
        }
        Ok(())
    }
}
