//! The PDDL domain a skill set stands for: the planner sees predicates, functions and actions;
//! the decompositions stay with the executor.

use super::basis::FunctionalPredicate;
use super::model::*;
use super::set::SkillSet;
use crate::pddl::ast::{
    Action, AssignOp, Atom, CompareOp, Condition, Domain, Effect, NumExpr, Signature, TypedParam,
};

/// The name of domains generated from skill sets.
pub const DOMAIN_NAME: &str = "kitfleet-kitting";

fn typed(params: &[Parameter]) -> Vec<TypedParam> {
    params
        .iter()
        .map(|p| TypedParam {
            name: p.name.clone(),
            ty: p.ty.clone(),
        })
        .collect()
}

/// An argument as PDDL writes it; validation admits only parameters in actions.
fn term(a: &Arg) -> String {
    match &a.value {
        ArgValue::Param(p) => format!("?{p}"),
        ArgValue::Constant(s) | ArgValue::Literal(s) | ArgValue::Any(s) => s.clone(),
    }
}

fn atom(name: &str, args: &[Arg]) -> Atom {
    Atom {
        name: name.to_string(),
        args: args.iter().map(term).collect(),
    }
}

fn num(o: &Operand) -> NumExpr {
    match o {
        Operand::Function { name, args, .. } => NumExpr::Fluent(atom(name, args)),
        Operand::Number(n) => NumExpr::Number(*n),
    }
}

fn condition(s: &Statement) -> Option<Condition> {
    Some(match s {
        Statement::Predicate {
            name, args, assert, ..
        } => {
            let a = atom(name, args);
            if *assert {
                Condition::Atom(a)
            } else {
                Condition::Not(a)
            }
        }
        Statement::Functional { op, lhs, rhs, .. } => Condition::Compare {
            op: match op {
                FunctionalPredicate::EqualTo => CompareOp::Eq,
                FunctionalPredicate::GreaterThan => CompareOp::Gt,
                FunctionalPredicate::LessThan => CompareOp::Lt,
                _ => return None,
            },
            lhs: num(lhs),
            rhs: num(rhs),
        },
    })
}

fn effect(s: &Statement) -> Option<Effect> {
    Some(match s {
        Statement::Predicate {
            name, args, assert, ..
        } => {
            let a = atom(name, args);
            if *assert {
                Effect::Add(a)
            } else {
                Effect::Delete(a)
            }
        }
        Statement::Functional { op, lhs, rhs, .. } => {
            let Operand::Function { name, args, .. } = lhs else {
                return None;
            };
            Effect::Numeric {
                op: match op {
                    FunctionalPredicate::SetValue => AssignOp::Assign,
                    FunctionalPredicate::Increase => AssignOp::Increase,
                    FunctionalPredicate::Decrease => AssignOp::Decrease,
                    _ => return None,
                },
                fluent: atom(name, args),
                value: num(rhs),
            }
        }
    })
}

fn action(a: &ActionSignature) -> Action {
    Action {
        name: a.name.clone(),
        params: typed(&a.params),
        precondition: a.preconditions.iter().filter_map(condition).collect(),
        effect: a.effects.iter().filter_map(effect).collect(),
    }
}

impl SkillSet {
    /// The PDDL domain of this skill set: every active predicate, function, robot action and
    /// vision action, with the types they use and those types' ancestors.
    pub fn pddl_domain(&self) -> Domain {
        let actions: Vec<&ActionSignature> = self
            .robot_actions()
            .map(|a| &a.action)
            .chain(self.vision_actions().map(|a| &a.action))
            .collect();
        let negative = actions
            .iter()
            .flat_map(|a| &a.preconditions)
            .any(|s| matches!(s, Statement::Predicate { assert: false, .. }));
        let mut requirements = vec!["strips".to_string(), "typing".into()];
        if negative {
            requirements.push("negative-preconditions".into());
        }
        requirements.push("numeric-fluents".into());
        Domain {
            name: DOMAIN_NAME.into(),
            requirements,
            types: self.pddl_types(&actions),
            predicates: self
                .predicates()
                .map(|p| Signature {
                    name: p.name.clone(),
                    params: typed(&p.params),
                    comment: p.description.clone(),
                })
                .collect(),
            functions: self
                .functions()
                .map(|f| Signature {
                    name: f.name.clone(),
                    params: typed(&f.params),
                    comment: f.description.clone(),
                })
                .collect(),
            actions: actions.into_iter().map(action).collect(),
        }
    }

    /// Initial values of the fluents that are skill state (e.g. `slot-found-flag`), which a
    /// problem generated from workstation files cannot know.
    pub fn initial_fluents(&self) -> Vec<(Atom, f64)> {
        self.functions()
            .filter(|f| f.params.is_empty())
            .filter_map(|f| {
                f.initial.map(|v| {
                    (
                        Atom {
                            name: f.name.clone(),
                            args: Vec::new(),
                        },
                        v,
                    )
                })
            })
            .collect()
    }

    /// The types that parameters use, each under its nearest used ancestor. Ancestors no
    /// parameter names are left out: ENHSP's grounding slows down by orders of magnitude with
    /// NIST's full class tree above the kitting types, and the planner needs only the
    /// subtyping that parameters rely on.
    fn pddl_types(&self, actions: &[&ActionSignature]) -> Vec<(String, Option<String>)> {
        let mut used: Vec<&str> = Vec::new();
        let params = self
            .predicates()
            .flat_map(|p| &p.params)
            .chain(self.functions().flat_map(|f| &f.params))
            .chain(actions.iter().flat_map(|a| &a.params));
        for p in params {
            if !used.contains(&p.ty.as_str()) {
                used.push(&p.ty);
            }
        }
        let parent_of = |t: &str| -> Option<String> {
            let chain = self.types().ancestry(t)?;
            chain[1..]
                .iter()
                .find(|a| used.contains(a))
                .map(|a| a.to_string())
        };
        let mut out: Vec<(String, Option<String>)> = Vec::new();
        // Parents before children: repeat until every used type is placed.
        while out.len() < used.len() {
            let before = out.len();
            for t in &used {
                let parent = parent_of(t);
                let placed = |n: &str| out.iter().any(|(o, _)| o == n);
                if !placed(t) && parent.as_deref().is_none_or(placed) {
                    out.push((t.to_string(), parent));
                }
            }
            if out.len() == before {
                break; // unreachable for a validated set: ancestry has no loops
            }
        }
        out
    }
}
