//! Lifted PDDL: the domain and problem as written, names lower-cased.

use crate::lexer::Pos;

/// A variable or constant with its type; `either` types list several.
#[derive(Debug, Clone, PartialEq)]
pub struct TypedName {
    /// Name (variables keep their `?`).
    pub name: String,
    /// Allowed types; `["object"]` when untyped.
    pub types: Vec<String>,
}

/// An argument of an atom or fluent.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Term {
    /// `?x`, stored with the `?`.
    Var(String),
    /// An object or constant name.
    Const(String),
}

/// A predicate applied to terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    /// Predicate name.
    pub pred: String,
    /// Arguments.
    pub args: Vec<Term>,
    /// Where it was written.
    pub pos: Pos,
}

/// Arithmetic operators in numeric expressions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

/// A numeric expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A literal number.
    Num(f64),
    /// A function (fluent) applied to terms.
    Fluent(String, Vec<Term>),
    /// A binary operation.
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// Unary minus.
    Neg(Box<Expr>),
}

/// Numeric comparison operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CmpOp {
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

impl CmpOp {
    /// Apply the comparison; NaN (an undefined fluent) makes every comparison false.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Eq => a == b,
            CmpOp::Ge => a >= b,
            CmpOp::Gt => a > b,
        }
    }

    /// The PDDL spelling.
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Eq => "=",
            CmpOp::Ge => ">=",
            CmpOp::Gt => ">",
        }
    }
}

/// A goal description (precondition, goal or effect condition).
#[derive(Debug, Clone, PartialEq)]
pub enum Cond {
    /// The empty conjunction.
    True,
    /// A predicate atom.
    Atom(Atom),
    /// Object equality `(= t1 t2)`.
    Equal(Term, Term),
    /// Negation.
    Not(Box<Cond>),
    /// Conjunction.
    And(Vec<Cond>),
    /// Disjunction.
    Or(Vec<Cond>),
    /// Implication.
    Imply(Box<Cond>, Box<Cond>),
    /// Existential quantification.
    Exists(Vec<TypedName>, Box<Cond>),
    /// Universal quantification.
    Forall(Vec<TypedName>, Box<Cond>),
    /// Numeric comparison.
    Compare(CmpOp, Expr, Expr),
}

/// Numeric effect operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AssignOp {
    /// `assign`
    Assign,
    /// `increase`
    Increase,
    /// `decrease`
    Decrease,
    /// `scale-up`
    ScaleUp,
    /// `scale-down`
    ScaleDown,
}

impl AssignOp {
    /// The new value of a fluent whose old value is `old` and operand `v`.
    pub fn apply(self, old: f64, v: f64) -> f64 {
        match self {
            AssignOp::Assign => v,
            AssignOp::Increase => old + v,
            AssignOp::Decrease => old - v,
            AssignOp::ScaleUp => old * v,
            AssignOp::ScaleDown => old / v,
        }
    }
}

/// An effect.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Several effects at once.
    And(Vec<Effect>),
    /// Make an atom true.
    Add(Atom),
    /// Make an atom false.
    Del(Atom),
    /// The effect for every binding of the variables.
    Forall(Vec<TypedName>, Box<Effect>),
    /// The effect only when the condition holds before the action.
    When(Cond, Box<Effect>),
    /// Change a fluent.
    Numeric(AssignOp, String, Vec<Term>, Expr),
}

/// A predicate or function declaration.
#[derive(Debug, Clone, PartialEq)]
pub struct Signature {
    /// Name.
    pub name: String,
    /// Typed parameters.
    pub params: Vec<TypedName>,
}

/// An action schema.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    /// Name.
    pub name: String,
    /// Typed parameters.
    pub params: Vec<TypedName>,
    /// Precondition (`Cond::True` when absent).
    pub precondition: Cond,
    /// Effect.
    pub effect: Effect,
    /// Where `(:action` was written.
    pub pos: Pos,
}

/// A parsed and checked PDDL domain.
#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    /// The label the text was read under (usually its path).
    pub label: String,
    /// Domain name.
    pub name: String,
    /// Requirement flags as written, with the colon.
    pub requirements: Vec<String>,
    /// Each declared type and its parent (`object` for the roots).
    pub types: Vec<(String, String)>,
    /// Domain constants.
    pub constants: Vec<TypedName>,
    /// Predicates.
    pub predicates: Vec<Signature>,
    /// Functions (numeric fluents).
    pub functions: Vec<Signature>,
    /// Action schemas.
    pub actions: Vec<Action>,
}

/// `minimize` or `maximize` an expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// True for `minimize`.
    pub minimize: bool,
    /// The expression.
    pub expr: Expr,
}

/// A ground atom of the initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundAtom {
    /// Predicate.
    pub pred: String,
    /// Object names.
    pub args: Vec<String>,
}

/// A parsed and checked PDDL problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The label the text was read under.
    pub label: String,
    /// Problem name.
    pub name: String,
    /// The domain it names.
    pub domain_name: String,
    /// Objects (not including the domain's constants).
    pub objects: Vec<TypedName>,
    /// True atoms of the initial state.
    pub init: Vec<GroundAtom>,
    /// Initial fluent values.
    pub init_values: Vec<(GroundAtom, f64)>,
    /// Goal.
    pub goal: Cond,
    /// Metric, if given.
    pub metric: Option<Metric>,
}

impl Domain {
    /// The declaration of a predicate.
    pub fn predicate(&self, name: &str) -> Option<&Signature> {
        self.predicates.iter().find(|p| p.name == name)
    }

    /// The declaration of a function.
    pub fn function(&self, name: &str) -> Option<&Signature> {
        self.functions.iter().find(|p| p.name == name)
    }

    /// The schema of an action.
    pub fn action(&self, name: &str) -> Option<&Action> {
        self.actions.iter().find(|a| a.name == name)
    }

    /// Whether `sub` is `sup` or one of its descendants.
    pub fn is_subtype(&self, sub: &str, sup: &str) -> bool {
        let mut t = sub;
        // The type graph is checked acyclic at parse time; the bound guards against surprises.
        for _ in 0..=self.types.len() + 1 {
            if t == sup {
                return true;
            }
            match self.types.iter().find(|(n, _)| n == t) {
                Some((_, parent)) if parent != t => t = parent,
                _ => return sup == "object",
            }
        }
        false
    }
}
