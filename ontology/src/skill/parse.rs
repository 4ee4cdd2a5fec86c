//! From the XML element tree to a `SkillDocument`: structure and basis-set names are checked
//! here; references between definitions are checked when documents join a `SkillSet`.

use super::basis::{
    Axis, CrclCommand, FunctionalPredicate, JoinType, Observable, Plane, Rcc8, Sign, Unit,
    ValueType, VisionPrimitive,
};
use super::error::{SkillError, SkillProblem};
use super::model::*;
use crate::xml::{self, Element, SourceLoc};
use sha2::{Digest, Sha256};

/// The namespace of kitfleet skill documents.
pub const NAMESPACE: &str = "urn:kitfleet:skills";

type Result<T> = std::result::Result<T, SkillError>;

/// Reads one document; `file` labels every error.
struct Reader<'a> {
    file: &'a str,
}

impl Reader<'_> {
    fn loc(&self, el: &Element) -> SourceLoc {
        SourceLoc {
            file: self.file.to_string(),
            pos: el.pos,
        }
    }

    fn fail<T>(&self, el: &Element, problem: SkillProblem) -> Result<T> {
        Err(SkillError::new(&self.loc(el), problem))
    }

    fn structure<T>(&self, el: &Element, message: String) -> Result<T> {
        self.fail(el, SkillProblem::Structure(message))
    }

    fn attr<'e>(&self, el: &'e Element, name: &str) -> Result<&'e str> {
        match el.attr(name) {
            Some(v) if !v.trim().is_empty() => Ok(v.trim()),
            _ => self.structure(el, format!("<{}> needs attribute `{name}`", el.name)),
        }
    }

    fn flag(&self, el: &Element, name: &str, default: bool) -> Result<bool> {
        match el.attr(name).map(str::trim) {
            None => Ok(default),
            Some("true") | Some("1") => Ok(true),
            Some("false") | Some("0") => Ok(false),
            Some(other) => self.structure(
                el,
                format!(
                    "attribute `{name}` of <{}> is `{other}`, not true or false",
                    el.name
                ),
            ),
        }
    }

    /// A basis-set term named by an attribute.
    fn term<T: Copy>(
        &self,
        el: &Element,
        attr: &str,
        kind: &'static str,
        from: fn(&str) -> Option<T>,
        all: &[T],
        show: fn(&T) -> &'static str,
    ) -> Result<T> {
        let name = self.attr(el, attr)?;
        from(name).map_or_else(
            || {
                self.fail(
                    el,
                    SkillProblem::UnknownPrimitive {
                        kind,
                        name: name.to_string(),
                        known: all.iter().map(show).collect::<Vec<_>>().join(", "),
                    },
                )
            },
            Ok,
        )
    }

    fn unexpected<T>(&self, child: &Element, parent: &Element) -> Result<T> {
        self.structure(
            child,
            format!("unexpected element <{}> in <{}>", child.name, parent.name),
        )
    }

    fn number(&self, el: &Element, text: &str) -> Result<f64> {
        text.trim().parse().or_else(|_| {
            self.fail(
                el,
                SkillProblem::Mismatch(format!("`{text}` is not a number")),
            )
        })
    }

    fn document(&self, root: &Element, text: &str) -> Result<SkillDocument> {
        if root.name != "SkillDocument" {
            return self.structure(
                root,
                format!("the root element is <{}>, not <SkillDocument>", root.name),
            );
        }
        if root.attr("xmlns") != Some(NAMESPACE) {
            return self.structure(
                root,
                format!("<SkillDocument> must be in the namespace {NAMESPACE}"),
            );
        }
        let mut doc = SkillDocument {
            name: self.attr(root, "name")?.to_string(),
            hash: hex::encode(Sha256::digest(text.as_bytes())),
            loc: self.loc(root),
            types: Vec::new(),
            constants: Vec::new(),
            functions: Vec::new(),
            relations: Vec::new(),
            predicates: Vec::new(),
            robot_actions: Vec::new(),
            vision_actions: Vec::new(),
        };
        for el in &root.children {
            match el.name.as_str() {
                "Type" => doc.types.push(TypeDecl {
                    name: self.attr(el, "name")?.into(),
                    parent: self.attr(el, "parent")?.into(),
                    loc: self.loc(el),
                }),
                "SystemConstant" => doc.constants.push(self.constant(el)?),
                "Function" => doc.functions.push(self.function(el)?),
                "MeasurableRelation" | "ObservableRelation" | "RecursiveRelation" => {
                    doc.relations.push(self.relation(el)?)
                }
                "Predicate" => doc.predicates.push(self.predicate(el)?),
                "RobotAction" => doc.robot_actions.push(self.robot_action(el)?),
                "VisionAction" => doc.vision_actions.push(self.vision_action(el)?),
                _ => return self.unexpected(el, root),
            }
        }
        Ok(doc)
    }

    fn constant(&self, el: &Element) -> Result<SystemConstant> {
        Ok(SystemConstant {
            name: self.attr(el, "name")?.into(),
            value_type: self.term(
                el,
                "valueType",
                "value type",
                ValueType::from_name,
                ValueType::ALL,
                |t| t.as_str(),
            )?,
            value: el.attr("value").map(str::to_string),
            unit: match el.attr("unit") {
                Some(_) => {
                    Some(
                        self.term(el, "unit", "unit", Unit::from_name, Unit::ALL, |u| {
                            u.as_str()
                        })?,
                    )
                }
                None => None,
            },
            description: el.attr("description").map(str::to_string),
            loc: self.loc(el),
        })
    }

    fn parameter(&self, el: &Element) -> Result<Parameter> {
        Ok(Parameter {
            name: self.attr(el, "name")?.into(),
            ty: self.attr(el, "type")?.into(),
            loc: self.loc(el),
        })
    }

    fn function(&self, el: &Element) -> Result<Function> {
        let mut params = Vec::new();
        for c in &el.children {
            match c.name.as_str() {
                "Parameter" => params.push(self.parameter(c)?),
                _ => return self.unexpected(c, el),
            }
        }
        let initial = match el.attr("initial") {
            Some(v) => Some(self.number(el, v)?),
            None => None,
        };
        Ok(Function {
            name: self.attr(el, "name")?.into(),
            params,
            constant: el.attr("constant").map(str::to_string),
            initial,
            description: el.attr("description").map(str::to_string),
            overrides: self.flag(el, "override", false)?,
            loc: self.loc(el),
        })
    }

    fn arg(&self, el: &Element) -> Result<Arg> {
        let given: Vec<(&str, &str)> = ["ref", "constant", "value", "any"]
            .into_iter()
            .filter_map(|k| el.attr(k).map(|v| (k, v.trim())))
            .collect();
        let value = match given.as_slice() {
            [("ref", v)] => ArgValue::Param(v.to_string()),
            [("constant", v)] => ArgValue::Constant(v.to_string()),
            [("value", v)] => ArgValue::Literal(v.to_string()),
            [("any", v)] => ArgValue::Any(v.to_string()),
            _ => {
                return self.structure(
                    el,
                    "<Arg> needs exactly one of the attributes ref, constant, value, any".into(),
                );
            }
        };
        Ok(Arg {
            value,
            loc: self.loc(el),
        })
    }

    fn args(&self, el: &Element) -> Result<Vec<Arg>> {
        el.children
            .iter()
            .map(|c| match c.name.as_str() {
                "Arg" => self.arg(c),
                _ => self.unexpected(c, el),
            })
            .collect()
    }

    fn call(&self, el: &Element) -> Result<RelationCall> {
        Ok(RelationCall {
            relation: self.attr(el, "name")?.into(),
            args: self.args(el)?,
            loc: self.loc(el),
        })
    }

    fn relation(&self, el: &Element) -> Result<IntermediateStateRelation> {
        let mut params = Vec::new();
        let mut body = Vec::new();
        for c in &el.children {
            match c.name.as_str() {
                "Parameter" | "TargetParameter" => params.push(self.parameter(c)?),
                _ => body.push(c),
            }
        }
        let kind = match el.name.as_str() {
            "MeasurableRelation" => match body.as_slice() {
                [one] => IsrKind::Measurable(self.spatial(one)?),
                _ => {
                    return self.structure(
                        el,
                        "<MeasurableRelation> needs exactly one RCC8, Direction, And, Or or Not"
                            .into(),
                    );
                }
            },
            "ObservableRelation" => {
                if let Some(c) = body.first() {
                    return self.unexpected(c, el);
                }
                IsrKind::Observable(self.term(
                    el,
                    "observable",
                    "observable",
                    Observable::from_name,
                    Observable::ALL,
                    |t| t.as_str(),
                )?)
            }
            _ => {
                let join = self.term(
                    el,
                    "join",
                    "JoinType",
                    JoinType::from_name,
                    JoinType::ALL,
                    |t| t.as_str(),
                )?;
                let operands = body
                    .iter()
                    .map(|c| match c.name.as_str() {
                        "Relation" => self.call(c),
                        _ => self.unexpected(c, el),
                    })
                    .collect::<Result<Vec<_>>>()?;
                if operands.len() < 2 {
                    return self.structure(
                        el,
                        format!("a {join} join needs at least two <Relation> operands"),
                    );
                }
                IsrKind::Recursive { join, operands }
            }
        };
        Ok(IntermediateStateRelation {
            name: self.attr(el, "name")?.into(),
            params,
            kind,
            overrides: self.flag(el, "override", false)?,
            loc: self.loc(el),
        })
    }

    fn spatial(&self, el: &Element) -> Result<SpatialExpr> {
        match el.name.as_str() {
            "RCC8" => Ok(SpatialExpr::Rcc8 {
                relation: self.term(
                    el,
                    "relation",
                    "RCC-8 relation",
                    Rcc8::from_name,
                    Rcc8::ALL,
                    |t| t.as_str(),
                )?,
                plane: self.term(el, "plane", "plane", Plane::from_name, Plane::ALL, |t| {
                    t.as_str()
                })?,
                loc: self.loc(el),
            }),
            "Direction" => Ok(SpatialExpr::Direction {
                axis: self.term(el, "axis", "axis", Axis::from_name, Axis::ALL, |t| {
                    t.as_str()
                })?,
                sign: self.term(
                    el,
                    "sign",
                    "direction sign",
                    Sign::from_name,
                    Sign::ALL,
                    |t| t.as_str(),
                )?,
                loc: self.loc(el),
            }),
            "And" | "Or" => {
                let parts = el
                    .children
                    .iter()
                    .map(|c| self.spatial(c))
                    .collect::<Result<Vec<_>>>()?;
                Ok(if el.name == "And" {
                    SpatialExpr::And(parts)
                } else {
                    SpatialExpr::Or(parts)
                })
            }
            "Not" => match el.children.as_slice() {
                [one] => Ok(SpatialExpr::Not(Box::new(self.spatial(one)?))),
                _ => self.structure(el, "<Not> needs exactly one child".into()),
            },
            _ => self.structure(
                el,
                format!(
                    "<{}> is not a spatial expression (RCC8, Direction, And, Or, Not)",
                    el.name
                ),
            ),
        }
    }

    fn predicate(&self, el: &Element) -> Result<Predicate> {
        let mut params = Vec::new();
        let mut definition = None;
        for c in &el.children {
            match c.name.as_str() {
                "Parameter" => params.push(self.parameter(c)?),
                "Definition" if definition.is_none() => match c.children.as_slice() {
                    [one] => definition = Some(self.definition(one)?),
                    _ => return self.structure(c, "<Definition> needs exactly one child".into()),
                },
                _ => return self.unexpected(c, el),
            }
        }
        let Some(definition) = definition else {
            return self.structure(el, "<Predicate> needs a <Definition>".into());
        };
        Ok(Predicate {
            name: self.attr(el, "name")?.into(),
            params,
            description: el.attr("description").map(str::to_string),
            definition,
            overrides: self.flag(el, "override", false)?,
            loc: self.loc(el),
        })
    }

    fn definition(&self, el: &Element) -> Result<Definition> {
        match el.name.as_str() {
            "Relation" => Ok(Definition::Relation(self.call(el)?)),
            "Bound" => Ok(Definition::Bound {
                constant: self.attr(el, "constant")?.into(),
                param: self.attr(el, "ref")?.into(),
                loc: self.loc(el),
            }),
            "WorldModel" => Ok(Definition::WorldModel(self.loc(el))),
            "And" | "Or" => {
                let parts = el
                    .children
                    .iter()
                    .map(|c| self.definition(c))
                    .collect::<Result<Vec<_>>>()?;
                Ok(if el.name == "And" {
                    Definition::And(parts)
                } else {
                    Definition::Or(parts)
                })
            }
            "Not" => match el.children.as_slice() {
                [one] => Ok(Definition::Not(Box::new(self.definition(one)?))),
                _ => self.structure(el, "<Not> needs exactly one child".into()),
            },
            _ => self.structure(
                el,
                format!(
                    "<{}> is not a predicate definition (Relation, Bound, WorldModel, And, Or, Not)",
                    el.name
                ),
            ),
        }
    }

    fn operand(&self, el: &Element) -> Result<Operand> {
        match el.name.as_str() {
            "Function" => Ok(Operand::Function {
                name: self.attr(el, "name")?.into(),
                args: self.args(el)?,
                loc: self.loc(el),
            }),
            "Value" => Ok(Operand::Number(self.number(el, &el.text)?)),
            _ => self.structure(
                el,
                format!("<{}> is not a numeric operand (Function, Value)", el.name),
            ),
        }
    }

    fn statement(&self, el: &Element) -> Result<Statement> {
        let loc = self.loc(el);
        if el.attr("functional").is_some() {
            let op = self.term(
                el,
                "functional",
                "functional predicate",
                FunctionalPredicate::from_name,
                FunctionalPredicate::ALL,
                |t| t.as_str(),
            )?;
            return match el.children.as_slice() {
                [lhs, rhs] => Ok(Statement::Functional {
                    op,
                    lhs: self.operand(lhs)?,
                    rhs: self.operand(rhs)?,
                    loc,
                }),
                _ => self.fail(
                    el,
                    SkillProblem::Arity {
                        kind: "functional predicate",
                        name: op.to_string(),
                        expected: "2".into(),
                        found: el.children.len(),
                    },
                ),
            };
        }
        Ok(Statement::Predicate {
            name: self.attr(el, "predicate")?.into(),
            args: self.args(el)?,
            assert: self.flag(el, "assert", true)?,
            loc,
        })
    }

    /// The parts every action has; `step` reads the action's own command elements.
    fn action<T>(
        &self,
        el: &Element,
        step_name: &str,
        mut step: impl FnMut(&Element) -> Result<T>,
    ) -> Result<(ActionSignature, Vec<T>)> {
        let mut sig = ActionSignature {
            name: self.attr(el, "name")?.into(),
            params: Vec::new(),
            preconditions: Vec::new(),
            effects: Vec::new(),
            description: el.attr("description").map(str::to_string),
            overrides: self.flag(el, "override", false)?,
            loc: self.loc(el),
        };
        let mut steps = Vec::new();
        for c in &el.children {
            match c.name.as_str() {
                "Parameter" => sig.params.push(self.parameter(c)?),
                "Precondition" => sig.preconditions.push(self.statement(c)?),
                "Effect" => sig.effects.push(self.statement(c)?),
                n if n == step_name => steps.push(step(c)?),
                _ => return self.unexpected(c, el),
            }
        }
        Ok((sig, steps))
    }

    fn robot_action(&self, el: &Element) -> Result<RobotAction> {
        let (action, commands) = self.action(el, "CrclCommand", |c| {
            Ok(CrclCommandTemplate {
                command: self.term(
                    c,
                    "command",
                    "CRCL command",
                    CrclCommand::from_name,
                    CrclCommand::ALL,
                    |t| t.as_str(),
                )?,
                args: self.args(c)?,
                loc: self.loc(c),
            })
        })?;
        Ok(RobotAction { action, commands })
    }

    fn vision_action(&self, el: &Element) -> Result<VisionAction> {
        let (action, steps) = self.action(el, "VisionCommand", |c| {
            Ok(VisionStep {
                primitive: self.term(
                    c,
                    "primitive",
                    "vision primitive",
                    VisionPrimitive::from_name,
                    VisionPrimitive::ALL,
                    |t| t.as_str(),
                )?,
                args: self.args(c)?,
                bind: c.attr("bind").map(str::to_string),
                loc: self.loc(c),
            })
        })?;
        Ok(VisionAction { action, steps })
    }
}

/// Parse one skill document; `label` (a file name, or e.g. `zenoh:kb/skills/x`) names it in
/// every error. Only the document's own structure is checked; see `SkillSet` for the rest.
pub fn parse_str(label: &str, text: &str) -> Result<SkillDocument> {
    let doc = xml::parse(label, text)?;
    Reader { file: label }.document(&doc.root, text)
}

/// Read and parse one skill document file.
pub fn parse_file(path: &std::path::Path) -> Result<SkillDocument> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        SkillError::new(
            &SourceLoc {
                file: label.clone(),
                pos: xml::Pos::default(),
            },
            SkillProblem::Structure(format!("cannot read file: {e}")),
        )
    })?;
    parse_str(&label, &text)
}
