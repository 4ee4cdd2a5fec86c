//! The PDDL that kitfleet generates, as data, and its printer.
//!
//! Both generators (SOAP and skill documents) build these values, so that PDDL text is written
//! in one place only.

use std::fmt::{self, Display, Formatter, Write as _};

/// A typed parameter `?name - Type`; `name` is stored without the `?`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypedParam {
    /// Variable name without `?`.
    pub name: String,
    /// Type name.
    pub ty: String,
}

/// A predicate or function declaration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Signature {
    /// Name.
    pub name: String,
    /// Parameters.
    pub params: Vec<TypedParam>,
    /// Comment printed above the declaration.
    pub comment: Option<String>,
}

/// A predicate or fluent applied to arguments (`?var` or object names).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Atom {
    /// Predicate or function name.
    pub name: String,
    /// Arguments as written, variables with their `?`.
    pub args: Vec<String>,
}

/// A numeric expression.
#[derive(Debug, Clone, PartialEq)]
pub enum NumExpr {
    /// A constant.
    Number(f64),
    /// A fluent.
    Fluent(Atom),
}

/// A numeric comparison operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CompareOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `=`
    Eq,
    /// `>=`
    Ge,
    /// `>`
    Gt,
}

/// A precondition or goal.
#[derive(Debug, Clone, PartialEq)]
pub enum Condition {
    /// A predicate that must hold.
    Atom(Atom),
    /// A predicate that must not hold.
    Not(Atom),
    /// A numeric comparison.
    Compare {
        /// Operator.
        op: CompareOp,
        /// Left side.
        lhs: NumExpr,
        /// Right side.
        rhs: NumExpr,
    },
}

/// A numeric update operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AssignOp {
    /// `assign`
    Assign,
    /// `increase`
    Increase,
    /// `decrease`
    Decrease,
}

/// An action effect.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Make a predicate true.
    Add(Atom),
    /// Make a predicate false.
    Delete(Atom),
    /// Update a fluent.
    Numeric {
        /// Operator.
        op: AssignOp,
        /// The fluent updated.
        fluent: Atom,
        /// By or to what.
        value: NumExpr,
    },
}

/// An action schema.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    /// Name.
    pub name: String,
    /// Parameters.
    pub params: Vec<TypedParam>,
    /// Conjunctive precondition.
    pub precondition: Vec<Condition>,
    /// Conjunctive effect.
    pub effect: Vec<Effect>,
}

/// A PDDL domain.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Domain {
    /// Domain name.
    pub name: String,
    /// Requirement flags without the leading `:`.
    pub requirements: Vec<String>,
    /// Types with their optional parent type.
    pub types: Vec<(String, Option<String>)>,
    /// Predicate declarations.
    pub predicates: Vec<Signature>,
    /// Function declarations.
    pub functions: Vec<Signature>,
    /// Actions.
    pub actions: Vec<Action>,
}

/// A PDDL problem.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Problem {
    /// Problem name.
    pub name: String,
    /// Domain name.
    pub domain: String,
    /// Objects with their types.
    pub objects: Vec<(String, String)>,
    /// Initial facts.
    pub init: Vec<Atom>,
    /// Initial fluent values.
    pub numeric_init: Vec<(Atom, f64)>,
    /// Conjunctive goal.
    pub goal: Vec<Condition>,
}

impl Display for Atom {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.name)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        f.write_char(')')
    }
}

impl Display for NumExpr {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self {
            NumExpr::Number(n) => write!(f, "{}", number(*n)),
            NumExpr::Fluent(a) => a.fmt(f),
        }
    }
}

impl Display for CompareOp {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CompareOp::Lt => "<",
            CompareOp::Le => "<=",
            CompareOp::Eq => "=",
            CompareOp::Ge => ">=",
            CompareOp::Gt => ">",
        })
    }
}

impl Display for Condition {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self {
            Condition::Atom(a) => a.fmt(f),
            Condition::Not(a) => write!(f, "(not {a})"),
            Condition::Compare { op, lhs, rhs } => write!(f, "({op} {lhs} {rhs})"),
        }
    }
}

impl Display for Effect {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self {
            Effect::Add(a) => a.fmt(f),
            Effect::Delete(a) => write!(f, "(not {a})"),
            Effect::Numeric { op, fluent, value } => {
                let op = match op {
                    AssignOp::Assign => "assign",
                    AssignOp::Increase => "increase",
                    AssignOp::Decrease => "decrease",
                };
                write!(f, "({op} {fluent} {value})")
            }
        }
    }
}

/// Integers print without a fraction, so that generated files read like NIST's.
fn number(n: f64) -> String {
    if n.fract() == 0.0 && n.abs() < 1e15 {
        format!("{}", n as i64)
    } else {
        format!("{n}")
    }
}

fn params(ps: &[TypedParam]) -> String {
    ps.iter()
        .map(|p| format!("?{} - {}", p.name, p.ty))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Always `(and ...)`, even for one item: VAL rejects a bare numeric effect.
fn conjunction<T: Display>(items: &[T], indent: &str) -> String {
    let mut s = String::from("(and");
    for i in items {
        let _ = write!(s, "\n{indent}{i}");
    }
    s.push(')');
    s
}

fn signatures(f: &mut Formatter<'_>, section: &str, sigs: &[Signature]) -> fmt::Result {
    writeln!(f, "  (:{section}")?;
    for s in sigs {
        if let Some(c) = &s.comment {
            writeln!(f, "    ;{c}")?;
        }
        if s.params.is_empty() {
            writeln!(f, "    ({})", s.name)?;
        } else {
            writeln!(f, "    ({} {})", s.name, params(&s.params))?;
        }
    }
    writeln!(f, "  )")
}

impl Display for Domain {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        writeln!(f, "(define (domain {})", self.name)?;
        let reqs: Vec<String> = self.requirements.iter().map(|r| format!(":{r}")).collect();
        writeln!(f, "  (:requirements {})", reqs.join(" "))?;
        writeln!(f, "  (:types")?;
        for (t, parent) in &self.types {
            match parent {
                Some(p) => writeln!(f, "    {t} - {p}")?,
                None => writeln!(f, "    {t}")?,
            }
        }
        writeln!(f, "  )")?;
        signatures(f, "predicates", &self.predicates)?;
        if !self.functions.is_empty() {
            signatures(f, "functions", &self.functions)?;
        }
        for a in &self.actions {
            writeln!(f, "  (:action {}", a.name)?;
            writeln!(f, "    :parameters ({})", params(&a.params))?;
            writeln!(
                f,
                "    :precondition {}",
                conjunction(&a.precondition, "      ")
            )?;
            writeln!(f, "    :effect {}", conjunction(&a.effect, "      "))?;
            writeln!(f, "  )")?;
        }
        writeln!(f, ")")
    }
}

impl Display for Problem {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        writeln!(f, "(define (problem {})", self.name)?;
        writeln!(f, "  (:domain {})", self.domain)?;
        writeln!(f, "  (:objects")?;
        for (o, t) in &self.objects {
            writeln!(f, "    {o} - {t}")?;
        }
        writeln!(f, "  )")?;
        writeln!(f, "  (:init")?;
        for a in &self.init {
            writeln!(f, "    {a}")?;
        }
        for (a, v) in &self.numeric_init {
            writeln!(f, "    (= {a} {})", number(*v))?;
        }
        writeln!(f, "  )")?;
        writeln!(f, "  (:goal {})", conjunction(&self.goal, "    "))?;
        writeln!(f, ")")
    }
}
