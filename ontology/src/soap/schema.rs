//! What the loader needs from `soap.xsd`: which comparison each per-action element is.
//!
//! SOAP gives every precondition element its own type (`F2FPlacePartType`, ...); only the
//! schema's derivation chain says that `F2FPlacePart` is a `FunctionToFunctionLessType`.

use std::collections::BTreeMap;
use std::path::Path;

use super::error::SoapError;
use crate::pddl::ast::CompareOp;
use crate::xml::{self, Element};

/// Element types and type derivations read from an XML Schema.
#[derive(Debug, Clone, Default)]
pub struct SoapSchema {
    element_types: BTreeMap<String, Vec<String>>,
    bases: BTreeMap<String, String>,
}

impl SoapSchema {
    /// Read a schema file.
    pub fn load(path: &Path) -> Result<SoapSchema, SoapError> {
        let doc = xml::parse_file(path)?;
        let mut schema = SoapSchema::default();
        schema.index(&doc.root, None);
        Ok(schema)
    }

    fn index(&mut self, el: &Element, complex_type: Option<&str>) {
        let here = match el.name.as_str() {
            "complexType" => el.attr("name"),
            _ => complex_type,
        };
        match (
            el.name.as_str(),
            el.attr("name"),
            el.attr("type"),
            el.attr("base"),
        ) {
            ("element", Some(n), Some(t), _) => {
                let t = local(t);
                let types = self.element_types.entry(n.to_string()).or_default();
                if !types.iter().any(|x| x == t) {
                    types.push(t.to_string());
                }
            }
            ("extension" | "restriction", _, _, Some(b)) => {
                if let Some(ct) = here {
                    self.bases.insert(ct.to_string(), local(b).to_string());
                }
            }
            _ => {}
        }
        for c in &el.children {
            self.index(c, here);
        }
    }

    /// The comparison an element stands for, found through its type's derivation chain.
    pub fn comparison(&self, element: &str) -> Option<CompareOp> {
        let types = self.element_types.get(element)?;
        types.iter().find_map(|t| {
            let mut at = Some(t.as_str());
            let mut steps = 0;
            while let Some(ty) = at {
                if let Some(op) = comparison_type(ty) {
                    return Some(op);
                }
                at = self.bases.get(ty).map(String::as_str);
                steps += 1;
                if steps > 64 {
                    break;
                }
            }
            None
        })
    }
}

fn local(qname: &str) -> &str {
    qname.rsplit(':').next().unwrap_or(qname)
}

/// `FunctionToFunctionLessType`, `FunctionToDecimalGreaterOrEqualType`, ... as an operator.
fn comparison_type(ty: &str) -> Option<CompareOp> {
    let rest = ty
        .strip_prefix("FunctionToFunction")
        .or_else(|| ty.strip_prefix("FunctionToDecimal"))?;
    op_word(rest.strip_suffix("Type")?)
}

/// The operator a word names: `Less`, `GreaterOrEqual`, `Equal`, ...
pub fn op_word(word: &str) -> Option<CompareOp> {
    Some(match word {
        "Less" => CompareOp::Lt,
        "LessOrEqual" => CompareOp::Le,
        "Equal" => CompareOp::Eq,
        "GreaterOrEqual" => CompareOp::Ge,
        "Greater" => CompareOp::Gt,
        _ => return None,
    })
}

/// Without a schema: the operator an element name spells (`F2DGreaterTakeKitTray`).
pub fn comparison_from_name(element: &str) -> Option<CompareOp> {
    let rest = element
        .strip_prefix("F2F")
        .or_else(|| element.strip_prefix("F2D"))?;
    ["GreaterOrEqual", "LessOrEqual", "Greater", "Less", "Equal"]
        .iter()
        .find(|w| rest.starts_with(*w))
        .and_then(|w| op_word(w))
}
