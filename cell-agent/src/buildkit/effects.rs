//! The bookkeeping an action's effects record in the execution state before they are
//! verified, and the SystemConstants' initial values.

use super::*;

/// What an action's bookkeeping effects change, kept to be undone when its effects fail.
pub(super) struct Bookkeeping {
    facts: BTreeSet<Ground>,
    fluents: BTreeMap<Ground, f64>,
    constants: BTreeMap<String, ConstantValue>,
}

impl Bookkeeping {
    pub(super) fn of(state: &WorldState) -> Bookkeeping {
        Bookkeeping {
            facts: state.facts.clone(),
            fluents: state.fluents.clone(),
            constants: state.constants.clone(),
        }
    }

    pub(super) fn restore(self, state: &mut WorldState) {
        state.facts = self.facts;
        state.fluents = self.fluents;
        state.constants = self.constants;
    }
}

/// The bookkeeping effects, recorded before effects are verified: WorldModel facts added or
/// removed, Bound SystemConstants consumed, fluents updated.
pub(super) fn apply_effects(
    skills: &SkillSet,
    state: &mut WorldState,
    sig: &ActionSignature,
    binding: &Binding,
) {
    for e in &sig.effects {
        match e {
            Statement::Predicate {
                name, args, assert, ..
            } => {
                let args = crate::evaluate::resolve_all(args, binding);
                match skills.predicate(name).map(|p| &p.definition) {
                    _ if plan::is_bookkeeping(skills, name) => {
                        let fact = (name.clone(), args);
                        if *assert {
                            state.facts.insert(fact);
                        } else {
                            state.facts.remove(&fact);
                        }
                    }
                    Some(Definition::Bound { constant, .. }) if !assert => {
                        if let Some(ConstantValue::Pose { located_for, .. }) =
                            state.constants.get_mut(constant)
                        {
                            *located_for = None;
                        }
                    }
                    _ => {}
                }
            }
            Statement::Functional { op, lhs, rhs, .. } if !op.is_test() => {
                let Operand::Function { name, args, .. } = lhs else {
                    continue;
                };
                let atom = (name.clone(), crate::evaluate::resolve_all(args, binding));
                let constant = skills.function(name).and_then(|f| f.constant.clone());
                let old = state.fluent(&atom, constant.as_deref()).unwrap_or(0.0);
                let by = match rhs {
                    Operand::Number(n) => *n,
                    Operand::Function { name, args, .. } => {
                        let a = (name.clone(), crate::evaluate::resolve_all(args, binding));
                        let c = skills.function(name).and_then(|f| f.constant.clone());
                        state.fluent(&a, c.as_deref()).unwrap_or(0.0)
                    }
                };
                let new = match op {
                    FunctionalPredicate::SetValue => by,
                    FunctionalPredicate::Increase => old + by,
                    _ => old - by,
                };
                state.set_fluent(atom, constant.as_deref(), new);
            }
            Statement::Functional { .. } => {}
        }
    }
}

/// Every SystemConstant at its initial value, and every fluent held in one at the function's
/// initial value.
pub(super) fn reset_constants(skills: &SkillSet, state: &mut WorldState) {
    for c in skills.constants() {
        state.constants.insert(c.name.clone(), initial_value(c));
    }
    for f in skills.functions() {
        if let (Some(c), Some(v)) = (&f.constant, f.initial) {
            state.constants.insert(c.clone(), ConstantValue::Number(v));
        }
    }
}

/// A SystemConstant's value before anything sets it.
pub(super) fn initial_value(c: &ontology::skill::SystemConstant) -> ConstantValue {
    use ontology::skill::basis::ValueType as V;
    match (&c.value_type, c.value.as_deref()) {
        (V::Integer | V::Real, Some(v)) => v
            .trim()
            .parse()
            .map_or(ConstantValue::Unset, ConstantValue::Number),
        (V::Boolean, Some(v)) => ConstantValue::Boolean(v.trim() == "true"),
        (V::String, Some(v)) => ConstantValue::Text(v.to_string()),
        _ => ConstantValue::Unset,
    }
}
