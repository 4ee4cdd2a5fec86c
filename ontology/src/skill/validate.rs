//! Checks across a whole skill set: every reference resolves, every call has its arity, every
//! parameter type derives from SolidObject or SystemConstant, recursive ISRs do not loop.

use super::NameMap;
use super::basis::{ArgKind, Arity, JoinType, ValueType};
use super::error::{SkillError, SkillProblem};
use super::model::*;
use super::set::SkillSet;
use super::types::SOLID_OBJECT;
use crate::xml::SourceLoc;

/// Every problem in the set, in document order.
pub(super) fn check(set: &SkillSet) -> Vec<SkillError> {
    let mut c = Checker {
        set,
        errors: Vec::new(),
    };
    for doc in set.documents() {
        c.document(doc);
    }
    c.errors.extend(super::cycles::problems(set));
    c.errors.extend(super::tolerance::problems(set));
    c.errors
}

/// The parameters in scope: name to type.
type Scope<'a> = NameMap<&'a str, &'a str>;

struct Checker<'a> {
    set: &'a SkillSet,
    errors: Vec<SkillError>,
}

impl<'a> Checker<'a> {
    fn report(&mut self, loc: &SourceLoc, problem: SkillProblem) {
        self.errors.push(SkillError::new(loc, problem));
    }

    fn document(&mut self, doc: &'a SkillDocument) {
        for t in &doc.types {
            if !self.set.types().is_parameter_type(&t.name) {
                self.report(
                    &t.loc,
                    SkillProblem::Mismatch(format!(
                        "type `{}` has parent `{}`, which does not lead to SolidObject or SystemConstant",
                        t.name, t.parent
                    )),
                );
            }
        }
        for f in &doc.functions {
            self.params(&f.params);
            if let Some(k) = &f.constant {
                self.constant(k, &f.loc);
            }
        }
        for r in &doc.relations {
            self.relation(r);
        }
        for p in &doc.predicates {
            let scope = self.params(&p.params);
            self.definition(&p.definition, &scope);
        }
        for a in &doc.robot_actions {
            let scope = self.action(&a.action);
            for cmd in &a.commands {
                let name = cmd.command.as_str();
                if let Some(why) = cmd.command.refusal() {
                    self.errors.push(SkillError::new(
                        &cmd.loc,
                        SkillProblem::NotExecutable {
                            command: name.to_string(),
                            why,
                        },
                    ));
                }
                self.primitive(
                    "CRCL command",
                    name,
                    cmd.command.arity(),
                    &cmd.args,
                    &cmd.loc,
                    &scope,
                );
            }
        }
        for a in &doc.vision_actions {
            let scope = self.action(&a.action);
            for step in &a.steps {
                let name = step.primitive.as_str();
                self.primitive(
                    "vision primitive",
                    name,
                    step.primitive.arity(),
                    &step.args,
                    &step.loc,
                    &scope,
                );
                if let Some(k) = &step.bind {
                    self.bind(k, step, &step.loc);
                }
            }
        }
    }

    /// Check declared parameters and return them as a scope.
    fn params(&mut self, params: &'a [Parameter]) -> Scope<'a> {
        let mut scope = Scope::default();
        for p in params {
            let types = self.set.types();
            if !types.contains(&p.ty) {
                self.report(
                    &p.loc,
                    SkillProblem::Undefined {
                        kind: "type",
                        name: p.ty.clone(),
                    },
                );
            } else if !types.is_parameter_type(&p.ty) {
                self.report(
                    &p.loc,
                    SkillProblem::NotAParameterType {
                        param: p.name.clone(),
                        ty: p.ty.clone(),
                    },
                );
            }
            if scope.insert(&p.name, &p.ty).is_some() {
                self.report(
                    &p.loc,
                    SkillProblem::Structure(format!("parameter `{}` is declared twice", p.name)),
                );
            }
        }
        scope
    }

    fn constant(&mut self, name: &str, loc: &SourceLoc) -> Option<&'a SystemConstant> {
        let found = self.set.constant(name);
        if found.is_none() {
            self.report(loc, SkillProblem::UnknownConstant(name.to_string()));
        }
        found
    }

    fn arity(
        &mut self,
        kind: &'static str,
        name: &str,
        expected: usize,
        args: &[Arg],
        loc: &SourceLoc,
    ) -> bool {
        if args.len() == expected {
            return true;
        }
        self.report(
            loc,
            SkillProblem::Arity {
                kind,
                name: name.to_string(),
                expected: expected.to_string(),
                found: args.len(),
            },
        );
        false
    }

    /// An argument that must be an object of type `want`; `any` allows `<Arg any>`.
    fn object_arg(&mut self, arg: &Arg, want: &str, scope: &Scope<'_>, any: bool) {
        let types = self.set.types();
        let ty: &str = match &arg.value {
            ArgValue::Param(p) => match scope.get(p.as_str()) {
                Some(t) => t,
                None => {
                    return self.report(
                        &arg.loc,
                        SkillProblem::Undefined {
                            kind: "parameter",
                            name: p.clone(),
                        },
                    );
                }
            },
            ArgValue::Any(t) if any => {
                if !types.contains(t) {
                    return self.report(
                        &arg.loc,
                        SkillProblem::Undefined {
                            kind: "type",
                            name: t.clone(),
                        },
                    );
                }
                t
            }
            other => {
                return self.report(
                    &arg.loc,
                    SkillProblem::Mismatch(format!(
                        "expected a parameter of type {want} here, found {other:?}"
                    )),
                );
            }
        };
        // Unknown types were reported where the parameter was declared.
        if types.contains(ty) && !types.is_a(ty, want) {
            self.report(
                &arg.loc,
                SkillProblem::Mismatch(format!("`{ty}` is not a {want}")),
            );
        }
    }

    fn relation(&mut self, r: &'a IntermediateStateRelation) {
        let scope = self.params(&r.params);
        match &r.kind {
            IsrKind::Measurable(_) => {
                if r.params.len() != 2 {
                    self.report(
                        &r.loc,
                        SkillProblem::Arity {
                            kind: "measurable ISR",
                            name: r.name.clone(),
                            expected: "2 (reference and target)".into(),
                            found: r.params.len(),
                        },
                    );
                }
            }
            IsrKind::Observable(obs) => {
                let want = obs.parameter_types();
                if r.params.len() != want.len() {
                    return self.report(
                        &r.loc,
                        SkillProblem::Arity {
                            kind: "observable",
                            name: obs.to_string(),
                            expected: want.len().to_string(),
                            found: r.params.len(),
                        },
                    );
                }
                for (p, w) in r.params.iter().zip(want) {
                    let types = self.set.types();
                    if types.contains(&p.ty) && !types.is_a(&p.ty, w) {
                        self.report(
                            &p.loc,
                            SkillProblem::Mismatch(format!(
                                "{obs} takes a {w} here, but `{}` is a {}",
                                p.name, p.ty
                            )),
                        );
                    }
                }
            }
            IsrKind::Recursive { join, operands } => {
                for (i, op) in operands.iter().enumerate() {
                    self.operand(*join, i + 1 == operands.len(), op, &scope);
                }
            }
        }
    }

    /// A recursive ISR's operand. In a PARAMETER join every operand gets one argument fewer
    /// than its arity: the first slot of each but the last is fed by the next operand's
    /// result list, and the last slot of the last operand is cycled over the cell's objects.
    fn operand(&mut self, join: JoinType, last: bool, op: &RelationCall, scope: &Scope<'_>) {
        let Some(target) = self.set.relation(&op.relation) else {
            return self.report(
                &op.loc,
                SkillProblem::Undefined {
                    kind: "ISR",
                    name: op.relation.clone(),
                },
            );
        };
        let params = target.params.as_slice();
        let explicit: &[Parameter] = match join {
            JoinType::Parameter if last => &params[..params.len().saturating_sub(1)],
            JoinType::Parameter => params.get(1..).unwrap_or(&[]),
            JoinType::And | JoinType::Or => params,
        };
        if self.arity("ISR", &op.relation, explicit.len(), &op.args, &op.loc) {
            for (a, p) in op.args.iter().zip(explicit) {
                self.object_arg(a, &p.ty, scope, false);
            }
        }
    }

    fn call(&mut self, call: &RelationCall, scope: &Scope<'_>) {
        let Some(target) = self.set.relation(&call.relation) else {
            return self.report(
                &call.loc,
                SkillProblem::Undefined {
                    kind: "ISR",
                    name: call.relation.clone(),
                },
            );
        };
        if self.arity(
            "ISR",
            &call.relation,
            target.params.len(),
            &call.args,
            &call.loc,
        ) {
            for (a, p) in call.args.iter().zip(&target.params) {
                self.object_arg(a, &p.ty, scope, true);
            }
        }
    }

    fn definition(&mut self, def: &Definition, scope: &Scope<'_>) {
        match def {
            Definition::Relation(call) => self.call(call, scope),
            Definition::Bound {
                constant,
                param,
                loc,
            } => {
                self.constant(constant, loc);
                if !scope.contains_key(param.as_str()) {
                    self.report(
                        loc,
                        SkillProblem::Undefined {
                            kind: "parameter",
                            name: param.clone(),
                        },
                    );
                }
            }
            Definition::WorldModel(_) => {}
            Definition::And(parts) | Definition::Or(parts) => {
                for p in parts {
                    self.definition(p, scope);
                }
            }
            Definition::Not(inner) => self.definition(inner, scope),
        }
    }

    fn action(&mut self, a: &'a ActionSignature) -> Scope<'a> {
        let scope = self.params(&a.params);
        for s in &a.preconditions {
            self.statement(s, true, &scope);
        }
        for s in &a.effects {
            self.statement(s, false, &scope);
        }
        scope
    }

    fn statement(&mut self, s: &Statement, precondition: bool, scope: &Scope<'_>) {
        match s {
            Statement::Predicate {
                name, args, loc, ..
            } => {
                let Some(p) = self.set.predicate(name) else {
                    return self.report(
                        loc,
                        SkillProblem::Undefined {
                            kind: "predicate",
                            name: name.clone(),
                        },
                    );
                };
                if self.arity("predicate", name, p.params.len(), args, loc) {
                    for (a, param) in args.iter().zip(&p.params) {
                        self.object_arg(a, &param.ty, scope, false);
                    }
                }
            }
            Statement::Functional { op, lhs, rhs, loc } => {
                if op.is_test() != precondition {
                    let (is, goes) = if op.is_test() {
                        ("a test", "<Precondition>")
                    } else {
                        ("an update", "<Effect>")
                    };
                    self.report(
                        loc,
                        SkillProblem::Mismatch(format!("{op} is {is}; it belongs in a {goes}")),
                    );
                }
                if !op.is_test() && !matches!(lhs, Operand::Function { .. }) {
                    self.report(
                        loc,
                        SkillProblem::Mismatch(format!(
                            "{op} must update a <Function>, not a number"
                        )),
                    );
                }
                self.numeric(lhs, scope);
                self.numeric(rhs, scope);
            }
        }
    }

    fn numeric(&mut self, o: &Operand, scope: &Scope<'_>) {
        let Operand::Function { name, args, loc } = o else {
            return;
        };
        let Some(f) = self.set.function(name) else {
            return self.report(
                loc,
                SkillProblem::Undefined {
                    kind: "function",
                    name: name.clone(),
                },
            );
        };
        if self.arity("function", name, f.params.len(), args, loc) {
            for (a, p) in args.iter().zip(&f.params) {
                self.object_arg(a, &p.ty, scope, false);
            }
        }
    }

    /// A CRCL command's or vision primitive's arguments against its arity.
    fn primitive(
        &mut self,
        kind: &'static str,
        name: &str,
        arity: Arity,
        args: &[Arg],
        loc: &SourceLoc,
        scope: &Scope<'_>,
    ) {
        if !arity.accepts(args.len()) {
            return self.report(
                loc,
                SkillProblem::Arity {
                    kind,
                    name: name.to_string(),
                    expected: arity.describe(),
                    found: args.len(),
                },
            );
        }
        for (i, a) in args.iter().enumerate() {
            if let Some(k) = arity.kind(i) {
                self.primitive_arg(a, k, scope);
            }
        }
    }

    fn primitive_arg(&mut self, arg: &Arg, kind: ArgKind, scope: &Scope<'_>) {
        let constant_types: &[ValueType] = match kind {
            ArgKind::Object(t) => return self.object_arg(arg, t, scope, false),
            ArgKind::Pose => &[ValueType::Pose, ValueType::Point],
            ArgKind::Number => &[ValueType::Real, ValueType::Integer],
            ArgKind::Text => &[ValueType::String],
        };
        match (&arg.value, kind) {
            (ArgValue::Constant(k), _) => {
                if let Some(c) = self.constant(k, &arg.loc)
                    && !constant_types.contains(&c.value_type)
                {
                    self.report(
                        &arg.loc,
                        SkillProblem::Mismatch(format!(
                            "SystemConstant `{k}` holds a {}, but a {kind:?} is needed here",
                            c.value_type
                        )),
                    );
                }
            }
            // An object parameter stands for the object's pose in the world model.
            (ArgValue::Param(_), ArgKind::Pose) => self.object_arg(arg, SOLID_OBJECT, scope, false),
            (ArgValue::Literal(v), ArgKind::Number) if v.parse::<f64>().is_err() => self.report(
                &arg.loc,
                SkillProblem::Mismatch(format!("`{v}` is not a number")),
            ),
            (ArgValue::Literal(_), ArgKind::Number | ArgKind::Text) => {}
            (other, _) => self.report(
                &arg.loc,
                SkillProblem::Mismatch(format!("a {kind:?} is needed here, found {other:?}")),
            ),
        }
    }

    fn bind(&mut self, name: &str, step: &VisionStep, loc: &SourceLoc) {
        if let Some(c) = self.constant(name, loc)
            && c.value_type != step.primitive.yields()
        {
            self.report(
                loc,
                SkillProblem::Mismatch(format!(
                    "{} yields a {}, but SystemConstant `{name}` holds a {}",
                    step.primitive,
                    step.primitive.yields(),
                    c.value_type
                )),
            );
        }
    }
}
