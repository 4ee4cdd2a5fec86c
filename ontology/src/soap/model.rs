//! The SOAP PDDL ontology as data: what `soapInstances.xml` says, names resolved.

use super::rcc8::Rcc8Expr;
use crate::pddl::ast::{AssignOp, CompareOp};
use crate::xml::SourceLoc;

/// A whole SOAP domain.
#[derive(Debug, Clone, PartialEq)]
pub struct SoapDomain {
    /// The domain name (`kitting-domain`).
    pub name: String,
    /// The file it came from.
    pub source: String,
    /// PDDL requirement flags, without `:`.
    pub requirements: Vec<String>,
    /// PDDL types (SOAP `Variable`s), as written.
    pub types: Vec<String>,
    /// Positive predicates with their state-relation groups.
    pub predicates: Vec<Predicate>,
    /// Negative predicates: names for the negation of a positive one.
    pub negative_predicates: Vec<NegativePredicate>,
    /// Numeric functions.
    pub functions: Vec<Function>,
    /// The named state relations (`InContactWith`, `NotUnderWithContact`, ...).
    pub state_relations: Vec<StateRelation>,
    /// Actions.
    pub actions: Vec<SoapAction>,
}

/// A positive predicate: its parameter types and the state relations that define it.
#[derive(Debug, Clone, PartialEq)]
pub struct Predicate {
    /// PDDL name, e.g. `endEffector-has-heldObject-kitTray`.
    pub name: String,
    /// The SOAP element it was written as, e.g. `EEffHasKitTray`.
    pub element: String,
    /// Description (NIST writes it as a PDDL comment, `;?endeffector is holding ?kittray`).
    pub description: String,
    /// Parameter types: ReferenceParameter, then TargetParameter if any.
    pub params: Vec<String>,
    /// `Group_N`, all of which must hold.
    pub groups: Vec<RelationGroup>,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// One `Group_N` of a predicate.
#[derive(Debug, Clone, PartialEq)]
pub struct RelationGroup {
    /// The group's name.
    pub name: String,
    /// Its position N.
    pub index: u32,
    /// A single relation, or the `SubGroup_N` alternatives of which one must hold.
    pub alternatives: Vec<StateRelationUse>,
}

/// A state relation applied to two of the predicate's parameter types.
#[derive(Debug, Clone, PartialEq)]
pub struct StateRelationUse {
    /// The group or subgroup name.
    pub name: String,
    /// `GroupReferenceParameter`.
    pub reference: String,
    /// `GroupTargetParameter`.
    pub target: String,
    /// `StateRelationName`.
    pub relation: String,
}

/// A negative predicate: the negation of a positive one.
#[derive(Debug, Clone, PartialEq)]
pub struct NegativePredicate {
    /// Its own name, e.g. `not-kit-exists`.
    pub name: String,
    /// The positive predicate it negates.
    pub positive: String,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// A numeric function.
#[derive(Debug, Clone, PartialEq)]
pub struct Function {
    /// PDDL name.
    pub name: String,
    /// The SOAP element it was written as.
    pub element: String,
    /// Description.
    pub description: String,
    /// Parameter types.
    pub params: Vec<String>,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// A named state relation.
#[derive(Debug, Clone, PartialEq)]
pub struct StateRelation {
    /// Name, e.g. `PartiallyIn`.
    pub name: String,
    /// What it is.
    pub definition: StateRelationDef,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// A state relation's definition.
#[derive(Debug, Clone, PartialEq)]
pub enum StateRelationDef {
    /// A positive relation: an RCC-8 set.
    Rcc8 {
        /// The set as written.
        text: String,
        /// The set parsed.
        expr: Rcc8Expr,
    },
    /// A negative relation: the negation of another.
    Not(String),
}

/// An action.
#[derive(Debug, Clone, PartialEq)]
pub struct SoapAction {
    /// PDDL name.
    pub name: String,
    /// The SOAP element it was written as.
    pub element: String,
    /// Description.
    pub description: String,
    /// Parameter types in `ActionParameterPosition` order.
    pub params: Vec<String>,
    /// Preconditions, conjunctive.
    pub preconditions: Vec<SoapCondition>,
    /// Effects.
    pub effects: Vec<SoapEffect>,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// A precondition of an action.
#[derive(Debug, Clone, PartialEq)]
pub enum SoapCondition {
    /// A (positive) predicate holds, or (`negated`) does not.
    Predicate {
        /// The positive predicate.
        name: String,
        /// Written as a negative predicate.
        negated: bool,
    },
    /// A numeric comparison of a function with a function or a number.
    Compare {
        /// Operator.
        op: CompareOp,
        /// The left function.
        lhs: String,
        /// The right side.
        rhs: NumericOperand,
    },
}

/// The right side of a comparison.
#[derive(Debug, Clone, PartialEq)]
pub enum NumericOperand {
    /// A function (`F2Name`).
    Function(String),
    /// A number (`DecimalNumber`).
    Number(f64),
}

/// An effect of an action.
#[derive(Debug, Clone, PartialEq)]
pub enum SoapEffect {
    /// A predicate becomes true, or (`negated`) false.
    Predicate {
        /// The positive predicate.
        name: String,
        /// Written as a negative predicate.
        negated: bool,
    },
    /// A function is increased, decreased or assigned.
    Numeric {
        /// Operator.
        op: AssignOp,
        /// The function.
        function: String,
        /// By or to what.
        value: f64,
    },
}

impl SoapDomain {
    /// A positive predicate by name.
    pub fn predicate(&self, name: &str) -> Option<&Predicate> {
        self.predicates.iter().find(|p| p.name == name)
    }

    /// A function by name.
    pub fn function(&self, name: &str) -> Option<&Function> {
        self.functions.iter().find(|f| f.name == name)
    }

    /// A state relation by name.
    pub fn state_relation(&self, name: &str) -> Option<&StateRelation> {
        self.state_relations.iter().find(|s| s.name == name)
    }
}
