//! The PDDL domain generated from the SOAP ontology, as NIST's owl2pddl generated it.

use super::ast::*;
use super::names::{arguments, typed_params};
use crate::soap::{NumericOperand, SoapAction, SoapCondition, SoapDomain, SoapEffect};

/// The PDDL domain of a SOAP ontology.
pub fn domain_from_soap(soap: &SoapDomain) -> Domain {
    let signature = |name: &str, params: &[String], description: &str| Signature {
        name: name.to_string(),
        params: typed_params(params),
        comment: comment(description),
    };
    Domain {
        name: soap.name.clone(),
        requirements: soap.requirements.clone(),
        types: soap.types.iter().map(|t| (t.clone(), None)).collect(),
        predicates: soap
            .predicates
            .iter()
            .map(|p| signature(&p.name, &p.params, &p.description))
            .collect(),
        functions: soap
            .functions
            .iter()
            .map(|f| signature(&f.name, &f.params, &f.description))
            .collect(),
        actions: soap.actions.iter().map(|a| action(soap, a)).collect(),
    }
}

/// NIST descriptions start with the `;` of a PDDL comment; the printer adds its own.
fn comment(description: &str) -> Option<String> {
    let c = description.trim().trim_start_matches(';').trim();
    (!c.is_empty()).then(|| c.to_string())
}

fn action(soap: &SoapDomain, a: &SoapAction) -> Action {
    let params = typed_params(&a.params);
    let atom = |name: &str| {
        let types = soap
            .predicate(name)
            .map(|p| &p.params)
            .or_else(|| soap.function(name).map(|f| &f.params))
            .cloned()
            .unwrap_or_default();
        Atom {
            name: name.to_string(),
            // The loader checked that every parameter type is among the action's.
            args: arguments(&params, &types).unwrap_or_default(),
        }
    };
    let precondition = a
        .preconditions
        .iter()
        .map(|c| match c {
            SoapCondition::Predicate {
                name,
                negated: false,
            } => Condition::Atom(atom(name)),
            SoapCondition::Predicate {
                name,
                negated: true,
            } => Condition::Not(atom(name)),
            SoapCondition::Compare { op, lhs, rhs } => Condition::Compare {
                op: *op,
                lhs: NumExpr::Fluent(atom(lhs)),
                rhs: match rhs {
                    NumericOperand::Function(f) => NumExpr::Fluent(atom(f)),
                    NumericOperand::Number(n) => NumExpr::Number(*n),
                },
            },
        })
        .collect();
    let effect = a
        .effects
        .iter()
        .map(|e| match e {
            SoapEffect::Predicate {
                name,
                negated: false,
            } => Effect::Add(atom(name)),
            SoapEffect::Predicate {
                name,
                negated: true,
            } => Effect::Delete(atom(name)),
            SoapEffect::Numeric {
                op,
                function,
                value,
            } => Effect::Numeric {
                op: *op,
                fluent: atom(function),
                value: NumExpr::Number(*value),
            },
        })
        .collect();
    Action {
        name: a.name.clone(),
        params,
        precondition,
        effect,
    }
}
