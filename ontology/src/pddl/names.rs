//! How generated PDDL names variables: NIST's owl2pddl wrote `?kittray - KitTray`.

use super::ast::TypedParam;

/// Typed parameters for a list of types: the lower-cased type, numbered from the second use.
pub fn typed_params(types: &[String]) -> Vec<TypedParam> {
    let mut out: Vec<TypedParam> = Vec::new();
    for ty in types {
        let base = ty.to_lowercase();
        let used = out.iter().filter(|p| p.ty == *ty).count();
        let name = if used == 0 {
            base
        } else {
            format!("{base}{}", used + 1)
        };
        out.push(TypedParam {
            name,
            ty: ty.clone(),
        });
    }
    out
}

/// The argument list of a use of a predicate or function inside an action: for each parameter
/// type the action's first parameter of that type (SOAP links arguments by type only).
pub fn arguments(action: &[TypedParam], types: &[String]) -> Option<Vec<String>> {
    types
        .iter()
        .map(|ty| {
            action
                .iter()
                .find(|p| p.ty == *ty)
                .map(|p| format!("?{}", p.name))
        })
        .collect()
}
