//! Skill documents as data: what the XML says, with where each element stood.

use super::basis::{
    Axis, CrclCommand, FunctionalPredicate, JoinType, Observable, Plane, Rcc8, Sign, Unit,
    ValueType, VisionPrimitive,
};
use crate::xml::SourceLoc;

/// One skill document: a named, hashed bundle of skill definitions.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillDocument {
    /// The document's name; pushing a document of the same name replaces it.
    pub name: String,
    /// SHA-256 of the document's text, hex.
    pub hash: String,
    /// Where the root element stands (its file labels every error).
    pub loc: SourceLoc,
    /// Types declared beyond the ontology classes.
    pub types: Vec<TypeDecl>,
    /// Named system memory locations.
    pub constants: Vec<SystemConstant>,
    /// Numeric fluents the functional predicates test and update.
    pub functions: Vec<Function>,
    /// Intermediate state relations.
    pub relations: Vec<IntermediateStateRelation>,
    /// PDDL predicates defined from ISRs.
    pub predicates: Vec<Predicate>,
    /// Actions executed as CRCL command sequences.
    pub robot_actions: Vec<RobotAction>,
    /// Actions executed as vision primitive sequences.
    pub vision_actions: Vec<VisionAction>,
}

/// A type derived from an ontology class or another declared type.
#[derive(Debug, Clone, PartialEq)]
pub struct TypeDecl {
    /// Type name.
    pub name: String,
    /// Parent type.
    pub parent: String,
    /// Where declared.
    pub loc: SourceLoc,
}

/// A named system memory location (section 2), e.g. `SAFE` or `FOUND_SLOT`.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemConstant {
    /// Name.
    pub name: String,
    /// What it holds.
    pub value_type: ValueType,
    /// Its value when fixed in advance (e.g. the SAFE pose), as written.
    pub value: Option<String>,
    /// The unit a numeric value is written in, if it has one.
    pub unit: Option<Unit>,
    /// What it is for.
    pub description: Option<String>,
    /// Where declared.
    pub loc: SourceLoc,
}

/// A typed parameter of a predicate, function, ISR or action.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name, without `?`.
    pub name: String,
    /// Type name.
    pub ty: String,
    /// Where declared.
    pub loc: SourceLoc,
}

/// A numeric fluent (a PDDL function).
#[derive(Debug, Clone, PartialEq)]
pub struct Function {
    /// Name.
    pub name: String,
    /// Parameters.
    pub params: Vec<Parameter>,
    /// The SystemConstant that holds this fluent's value in the cell, if one does.
    pub constant: Option<String>,
    /// Value at the start of every problem, for fluents that are skill state, not world state.
    pub initial: Option<f64>,
    /// What it measures.
    pub description: Option<String>,
    /// Replaces a same-named function of another document.
    pub overrides: bool,
    /// Where declared.
    pub loc: SourceLoc,
}

/// An argument in a call: a parameter, a SystemConstant, a literal or "any object of a type".
#[derive(Debug, Clone, PartialEq)]
pub enum ArgValue {
    /// A parameter of the enclosing definition, by name.
    Param(String),
    /// A SystemConstant, by name.
    Constant(String),
    /// A literal, as written.
    Literal(String),
    /// Some object of this type (predicate definitions only).
    Any(String),
}

/// An argument with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct Arg {
    /// The argument.
    pub value: ArgValue,
    /// Where written.
    pub loc: SourceLoc,
}

/// An Intermediate State Relation: relates system state to something measurable or observable.
#[derive(Debug, Clone, PartialEq)]
pub struct IntermediateStateRelation {
    /// Name.
    pub name: String,
    /// The reference parameter, then the target parameter if any (Figure 10).
    pub params: Vec<Parameter>,
    /// How it is evaluated.
    pub kind: IsrKind,
    /// Replaces a same-named ISR of another document.
    pub overrides: bool,
    /// Where declared.
    pub loc: SourceLoc,
}

/// The three kinds of ISR.
#[derive(Debug, Clone, PartialEq)]
pub enum IsrKind {
    /// Computed from 6-DOF poses by RCC-8 and cardinal direction relations.
    Measurable(SpatialExpr),
    /// Answered by vision; the ISR's parameters are the observable's arguments in order.
    Observable(Observable),
    /// Other ISRs joined by a JoinType.
    Recursive {
        /// How the operands combine.
        join: JoinType,
        /// The operands, in document order.
        operands: Vec<RelationCall>,
    },
}

/// A spatial expression between the reference and the target of a measurable ISR.
#[derive(Debug, Clone, PartialEq)]
pub enum SpatialExpr {
    /// An RCC-8 relation on a plane.
    Rcc8 {
        /// Relation.
        relation: Rcc8,
        /// Plane.
        plane: Plane,
        /// Where written.
        loc: SourceLoc,
    },
    /// The reference lies on the + or - side of the target along an axis.
    Direction {
        /// Axis.
        axis: Axis,
        /// Side.
        sign: Sign,
        /// Where written.
        loc: SourceLoc,
    },
    /// All hold.
    And(Vec<SpatialExpr>),
    /// Some holds.
    Or(Vec<SpatialExpr>),
    /// Does not hold.
    Not(Box<SpatialExpr>),
}

/// A reference to an ISR with arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct RelationCall {
    /// The ISR's name.
    pub relation: String,
    /// Arguments.
    pub args: Vec<Arg>,
    /// Where written.
    pub loc: SourceLoc,
}

/// A PDDL predicate with its definition as a composition of ISRs.
#[derive(Debug, Clone, PartialEq)]
pub struct Predicate {
    /// Name.
    pub name: String,
    /// Parameters.
    pub params: Vec<Parameter>,
    /// What it means, printed as a comment in the domain.
    pub description: Option<String>,
    /// How the executor evaluates it.
    pub definition: Definition,
    /// Replaces a same-named predicate of another document.
    pub overrides: bool,
    /// Where declared.
    pub loc: SourceLoc,
}

/// How a predicate is evaluated against the sensed world.
#[derive(Debug, Clone, PartialEq)]
pub enum Definition {
    /// An ISR holds for these arguments.
    Relation(RelationCall),
    /// A SystemConstant holds a value a vision action located for this parameter.
    Bound {
        /// The SystemConstant.
        constant: String,
        /// The parameter it was located for.
        param: String,
        /// Where written.
        loc: SourceLoc,
    },
    /// The execution world model records the fact (static ontology facts and bookkeeping).
    WorldModel(SourceLoc),
    /// All hold.
    And(Vec<Definition>),
    /// Some holds.
    Or(Vec<Definition>),
    /// Does not hold.
    Not(Box<Definition>),
}

/// A numeric operand of a functional predicate.
#[derive(Debug, Clone, PartialEq)]
pub enum Operand {
    /// A fluent applied to arguments.
    Function {
        /// Function name.
        name: String,
        /// Arguments.
        args: Vec<Arg>,
        /// Where written.
        loc: SourceLoc,
    },
    /// A number.
    Number(f64),
}

/// A precondition or effect (Figure 5's PreconditionType / EffectType).
#[derive(Debug, Clone, PartialEq)]
pub enum Statement {
    /// A predicate asserted true or false.
    Predicate {
        /// Predicate name.
        name: String,
        /// Arguments.
        args: Vec<Arg>,
        /// `false` for a negated precondition or a delete effect.
        assert: bool,
        /// Where written.
        loc: SourceLoc,
    },
    /// A functional predicate over fluents.
    Functional {
        /// Operator.
        op: FunctionalPredicate,
        /// The fluent tested or updated.
        lhs: Operand,
        /// The value compared or applied.
        rhs: Operand,
        /// Where written.
        loc: SourceLoc,
    },
}

/// What every action has (Figure 5's ActionType).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionSignature {
    /// Name.
    pub name: String,
    /// Parameters, in order.
    pub params: Vec<Parameter>,
    /// Preconditions.
    pub preconditions: Vec<Statement>,
    /// Effects.
    pub effects: Vec<Statement>,
    /// What it does.
    pub description: Option<String>,
    /// Replaces a same-named action of another document.
    pub overrides: bool,
    /// Where declared.
    pub loc: SourceLoc,
}

/// One CRCL command of a robot action (Figure 9).
#[derive(Debug, Clone, PartialEq)]
pub struct CrclCommandTemplate {
    /// The command.
    pub command: CrclCommand,
    /// Its arguments: action parameters, SystemConstants or literals.
    pub args: Vec<Arg>,
    /// Where written.
    pub loc: SourceLoc,
}

/// A PDDL action the robot executes as a CRCL command sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotAction {
    /// Name, parameters, preconditions, effects.
    pub action: ActionSignature,
    /// The CRCL commands, in execution order.
    pub commands: Vec<CrclCommandTemplate>,
}

/// One vision primitive of a vision action, optionally binding its result to a SystemConstant.
#[derive(Debug, Clone, PartialEq)]
pub struct VisionStep {
    /// The primitive.
    pub primitive: VisionPrimitive,
    /// Its arguments.
    pub args: Vec<Arg>,
    /// The SystemConstant that receives the result.
    pub bind: Option<String>,
    /// Where written.
    pub loc: SourceLoc,
}

/// A PDDL action the vision system executes as a primitive sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct VisionAction {
    /// Name, parameters, preconditions, effects.
    pub action: ActionSignature,
    /// The vision primitives, in execution order.
    pub steps: Vec<VisionStep>,
}
