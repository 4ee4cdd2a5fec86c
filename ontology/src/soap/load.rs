//! Reading `soapInstances.xml` (schema `soap.xsd`) into a [`SoapDomain`].
//!
//! SOAP names each predicate, function and action by its own element (`EEffHasKitTray`,
//! `TakeKitTray`, ...) and links them by `Name`. The loader reads them by structure, not by
//! element name: a child of `Domain` with an `ActionParameterSet` is an action, any other is a
//! function; inside a precondition or effect a text element names a predicate, an element with
//! `F1Name` is a comparison (its operator from `soap.xsd`) and one with `Expression` an update.

use std::path::{Path, PathBuf};

use super::error::SoapError;
use super::model::*;
use super::rcc8;
use super::schema::{self, SoapSchema};
use crate::pddl::ast::AssignOp;
use crate::xml::{self, Document, Element};

/// Load a SOAP file; its schema is found through `xsi:schemaLocation`.
pub fn load_file(path: &Path) -> Result<SoapDomain, SoapError> {
    let doc = xml::parse_file(path)?;
    let schema = match schema_path(&doc, path) {
        Some(p) if p.is_file() => Some(SoapSchema::load(&p)?),
        _ => None,
    };
    load_document(&doc, schema.as_ref())
}

/// Load SOAP text; without a schema, comparison operators are read from element names.
pub fn load_str(
    label: &str,
    text: &str,
    schema: Option<&SoapSchema>,
) -> Result<SoapDomain, SoapError> {
    load_document(&xml::parse(label, text)?, schema)
}

/// The schema file an instance names (`xsi:schemaLocation="urn:kitting ../x/soap.xsd"`).
fn schema_path(doc: &Document, path: &Path) -> Option<PathBuf> {
    let loc = doc
        .root
        .attr("xsi:schemaLocation")
        .or_else(|| doc.root.attr("xsi:noNamespaceSchemaLocation"))?;
    let file = loc.split_whitespace().last()?;
    Some(path.parent().unwrap_or(Path::new(".")).join(file))
}

/// Load a parsed SOAP document.
pub fn load_document(doc: &Document, schema: Option<&SoapSchema>) -> Result<SoapDomain, SoapError> {
    let l = Loader { doc, schema };
    let domain_el = l.child(&doc.root, "Domain")?;
    let mut d = SoapDomain {
        name: l.text(domain_el, "Name")?.to_string(),
        source: doc.file.clone(),
        requirements: texts(domain_el, "Requirement"),
        types: texts(domain_el, "Variable"),
        predicates: Vec::new(),
        negative_predicates: Vec::new(),
        functions: Vec::new(),
        state_relations: Vec::new(),
        actions: Vec::new(),
    };
    for c in &doc.root.children {
        if !matches!(c.name.as_str(), "Name" | "KittingWorkstation" | "Domain") {
            d.state_relations.push(l.state_relation(c)?);
        }
    }
    l.declarations(domain_el, &mut d)?;
    for c in domain_el
        .children
        .iter()
        .filter(|c| c.child("ActionParameterSet").is_some())
    {
        let action = l.action(c, &d)?;
        d.actions.push(action);
    }
    l.check_groups(&d)?;
    Ok(d)
}

fn texts(el: &Element, name: &str) -> Vec<String> {
    el.children_named(name)
        .map(|c| c.text.trim().to_string())
        .collect()
}

struct Loader<'a> {
    doc: &'a Document,
    schema: Option<&'a SoapSchema>,
}

impl Loader<'_> {
    fn text<'e>(&self, el: &'e Element, child: &str) -> Result<&'e str, SoapError> {
        match el.child_text(child).map(str::trim) {
            Some(t) if !t.is_empty() => Ok(t),
            _ => Err(SoapError::Missing {
                loc: self.doc.loc(el.pos),
                element: el.name.clone(),
                child: child.to_string(),
            }),
        }
    }

    fn child<'e>(&self, el: &'e Element, child: &str) -> Result<&'e Element, SoapError> {
        el.child(child).ok_or_else(|| SoapError::Missing {
            loc: self.doc.loc(el.pos),
            element: el.name.clone(),
            child: child.to_string(),
        })
    }

    fn bad(&self, el: &Element, problem: impl Into<String>) -> SoapError {
        SoapError::Bad {
            loc: self.doc.loc(el.pos),
            element: el.name.clone(),
            problem: problem.into(),
        }
    }

    fn undefined(&self, el: &Element, name: &str, expected: &'static str) -> SoapError {
        SoapError::Undefined {
            loc: self.doc.loc(el.pos),
            name: name.to_string(),
            expected,
        }
    }

    fn state_relation(&self, el: &Element) -> Result<StateRelation, SoapError> {
        let definition = if let Some(set) = el.child("RCC8Set") {
            let text = set.text.trim().to_string();
            let expr = rcc8::parse(&text).map_err(|m| self.bad(set, m))?;
            StateRelationDef::Rcc8 { text, expr }
        } else if el.child("StateRelationName").is_some() {
            StateRelationDef::Not(self.text(el, "StateRelationName")?.to_string())
        } else {
            return Err(self.bad(
                el,
                "is neither a state relation (RCC8Set) nor its negation (StateRelationName)",
            ));
        };
        Ok(StateRelation {
            name: self.text(el, "Name")?.to_string(),
            definition,
            loc: self.doc.loc(el.pos),
        })
    }

    /// Predicates and functions: everything in `Domain` that is not an action.
    fn declarations(&self, domain: &Element, d: &mut SoapDomain) -> Result<(), SoapError> {
        for c in &domain.children {
            match c.name.as_str() {
                "Name" | "Requirement" | "Variable" => {}
                "PositivePredicateSet" => {
                    for p in c.children.iter().filter(|p| p.name != "Name") {
                        d.predicates.push(self.predicate(p)?);
                    }
                }
                "NegativePredicateSet" => {
                    for p in c.children.iter().filter(|p| p.name != "Name") {
                        d.negative_predicates.push(NegativePredicate {
                            name: self.text(p, "Name")?.to_string(),
                            positive: self.text(p, "PositivePredicateName")?.to_string(),
                            loc: self.doc.loc(p.pos),
                        });
                    }
                }
                _ if c.child("ActionParameterSet").is_some() => {}
                _ => d.functions.push(self.function(c)?),
            }
        }
        for n in &d.negative_predicates {
            if d.predicate(&n.positive).is_none() {
                return Err(SoapError::Undefined {
                    loc: n.loc.clone(),
                    name: n.positive.clone(),
                    expected: "positive predicate",
                });
            }
        }
        Ok(())
    }

    fn params(&self, el: &Element) -> Vec<String> {
        ["ReferenceParameter", "TargetParameter"]
            .iter()
            .filter_map(|n| el.child_text(n))
            .map(|t| t.trim().to_string())
            .collect()
    }

    fn predicate(&self, el: &Element) -> Result<Predicate, SoapError> {
        let mut groups = Vec::new();
        for g in el.children.iter().filter(|g| g.name.starts_with("Group_")) {
            groups.push(self.group(g)?);
        }
        Ok(Predicate {
            name: self.text(el, "Name")?.to_string(),
            element: el.name.clone(),
            description: description(el),
            params: self.params(el),
            groups,
            loc: self.doc.loc(el.pos),
        })
    }

    fn group(&self, g: &Element) -> Result<RelationGroup, SoapError> {
        let index = g.name["Group_".len()..]
            .parse::<u32>()
            .map_err(|_| self.bad(g, "is not numbered (Group_N)"))?;
        let alternatives = if g.child("StateRelationName").is_some() {
            vec![self.relation_use(g)?]
        } else {
            let subs: Result<Vec<_>, _> = g
                .children
                .iter()
                .filter(|s| s.name.starts_with("SubGroup_"))
                .map(|s| self.relation_use(s))
                .collect();
            subs?
        };
        if alternatives.is_empty() {
            return Err(self.bad(g, "has neither a StateRelationName nor SubGroups"));
        }
        Ok(RelationGroup {
            name: self.text(g, "Name")?.to_string(),
            index,
            alternatives,
        })
    }

    fn relation_use(&self, el: &Element) -> Result<StateRelationUse, SoapError> {
        Ok(StateRelationUse {
            name: self.text(el, "Name")?.to_string(),
            reference: self.text(el, "GroupReferenceParameter")?.to_string(),
            target: self.text(el, "GroupTargetParameter")?.to_string(),
            relation: self.text(el, "StateRelationName")?.to_string(),
        })
    }

    fn function(&self, el: &Element) -> Result<Function, SoapError> {
        Ok(Function {
            name: self.text(el, "Name")?.to_string(),
            element: el.name.clone(),
            description: description(el),
            params: self.params(el),
            loc: self.doc.loc(el.pos),
        })
    }

    fn check_groups(&self, d: &SoapDomain) -> Result<(), SoapError> {
        for p in &d.predicates {
            for a in p.groups.iter().flat_map(|g| &g.alternatives) {
                if d.state_relation(&a.relation).is_none() {
                    return Err(SoapError::Undefined {
                        loc: p.loc.clone(),
                        name: a.relation.clone(),
                        expected: "state relation",
                    });
                }
            }
        }
        for s in &d.state_relations {
            if let StateRelationDef::Not(of) = &s.definition
                && d.state_relation(of).is_none()
            {
                return Err(SoapError::Undefined {
                    loc: s.loc.clone(),
                    name: of.clone(),
                    expected: "state relation",
                });
            }
        }
        Ok(())
    }
}

fn description(el: &Element) -> String {
    el.child_text("Description")
        .unwrap_or("")
        .trim()
        .to_string()
}

impl Loader<'_> {
    fn action(&self, el: &Element, d: &SoapDomain) -> Result<SoapAction, SoapError> {
        let name = self.text(el, "Name")?.to_string();
        let mut action = SoapAction {
            params: self.action_params(el)?,
            name,
            element: el.name.clone(),
            description: description(el),
            preconditions: Vec::new(),
            effects: Vec::new(),
            loc: self.doc.loc(el.pos),
        };
        for c in el.children_named("Precondition").flat_map(|p| &p.children) {
            if c.name != "Name" {
                let cond = self.condition(c, d)?;
                self.check_arguments(c, &cond_uses(&cond), &action, d)?;
                action.preconditions.push(cond);
            }
        }
        for c in el.children_named("Effect").flat_map(|p| &p.children) {
            if c.name != "Name" {
                let eff = self.effect(c, d)?;
                self.check_arguments(c, &effect_uses(&eff), &action, d)?;
                action.effects.push(eff);
            }
        }
        Ok(action)
    }

    fn action_params(&self, el: &Element) -> Result<Vec<String>, SoapError> {
        let mut sets = Vec::new();
        for s in el.children_named("ActionParameterSet") {
            let pos_text = self.text(s, "ActionParameterPosition")?;
            let pos: u32 = pos_text
                .parse()
                .map_err(|_| self.bad(s, format!("position `{pos_text}` is not a number")))?;
            sets.push((pos, self.text(s, "ActionParameter")?.to_string(), s));
        }
        sets.sort_by_key(|(p, _, _)| *p);
        for (i, (p, _, s)) in sets.iter().enumerate() {
            if *p as usize != i + 1 {
                return Err(self.bad(
                    s,
                    format!("position {p} leaves a gap or repeats (expected {})", i + 1),
                ));
            }
        }
        Ok(sets.into_iter().map(|(_, t, _)| t).collect())
    }

    /// A predicate reference: the name of a positive or negative predicate.
    fn predicate_ref(&self, el: &Element, d: &SoapDomain) -> Result<(String, bool), SoapError> {
        let name = el.text.trim();
        if d.predicate(name).is_some() {
            return Ok((name.to_string(), false));
        }
        match d.negative_predicates.iter().find(|n| n.name == name) {
            Some(n) => Ok((n.positive.clone(), true)),
            None => Err(self.undefined(el, name, "predicate")),
        }
    }

    fn condition(&self, el: &Element, d: &SoapDomain) -> Result<SoapCondition, SoapError> {
        if el.children.is_empty() {
            let (name, negated) = self.predicate_ref(el, d)?;
            return Ok(SoapCondition::Predicate { name, negated });
        }
        let lhs = self.function_ref(el, "F1Name", d)?;
        let op = self
            .schema
            .and_then(|s| s.comparison(&el.name))
            .or_else(|| schema::comparison_from_name(&el.name))
            .ok_or_else(|| {
                self.bad(
                    el,
                    "is not a comparison that soap.xsd (or its name) defines",
                )
            })?;
        let rhs = if el.child("F2Name").is_some() {
            NumericOperand::Function(self.function_ref(el, "F2Name", d)?)
        } else {
            NumericOperand::Number(self.number(el, "DecimalNumber")?)
        };
        Ok(SoapCondition::Compare { op, lhs, rhs })
    }

    fn effect(&self, el: &Element, d: &SoapDomain) -> Result<SoapEffect, SoapError> {
        if el.children.is_empty() {
            let (name, negated) = self.predicate_ref(el, d)?;
            return Ok(SoapEffect::Predicate { name, negated });
        }
        let expression = self.text(el, "Expression")?;
        let op = match expression {
            "increase" => AssignOp::Increase,
            "decrease" => AssignOp::Decrease,
            "assign" => AssignOp::Assign,
            other => return Err(self.bad(el, format!("has unknown Expression `{other}`"))),
        };
        Ok(SoapEffect::Numeric {
            op,
            function: self.function_ref(el, "FunctionName", d)?,
            value: self.number(el, "Value")?,
        })
    }

    fn function_ref(&self, el: &Element, child: &str, d: &SoapDomain) -> Result<String, SoapError> {
        let name = self.text(el, child)?;
        match d.function(name) {
            Some(f) => Ok(f.name.clone()),
            None => Err(self.undefined(el.child(child).unwrap_or(el), name, "function")),
        }
    }

    fn number(&self, el: &Element, child: &str) -> Result<f64, SoapError> {
        let t = self.text(el, child)?;
        t.parse().map_err(|_| {
            self.bad(
                el.child(child).unwrap_or(el),
                format!("`{t}` is not a number"),
            )
        })
    }

    /// Every parameter type of a used predicate or function must be a parameter type of the action.
    fn check_arguments(
        &self,
        el: &Element,
        uses: &[&str],
        a: &SoapAction,
        d: &SoapDomain,
    ) -> Result<(), SoapError> {
        for used in uses {
            let params = d
                .predicate(used)
                .map(|p| &p.params)
                .or_else(|| d.function(used).map(|f| &f.params));
            for ty in params.into_iter().flatten() {
                if !a.params.contains(ty) {
                    return Err(SoapError::MissingParameter {
                        loc: self.doc.loc(el.pos),
                        action: a.name.clone(),
                        used: used.to_string(),
                        ty: ty.clone(),
                    });
                }
            }
        }
        Ok(())
    }
}

fn cond_uses(c: &SoapCondition) -> Vec<&str> {
    match c {
        SoapCondition::Predicate { name, .. } => vec![name],
        SoapCondition::Compare { lhs, rhs, .. } => match rhs {
            NumericOperand::Function(f) => vec![lhs, f],
            NumericOperand::Number(_) => vec![lhs],
        },
    }
}

fn effect_uses(e: &SoapEffect) -> Vec<&str> {
    match e {
        SoapEffect::Predicate { name, .. } => vec![name],
        SoapEffect::Numeric { function, .. } => vec![function],
    }
}
