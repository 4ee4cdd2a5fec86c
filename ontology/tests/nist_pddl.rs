//! The PDDL generated from NIST's SOAP ontology and workstation files has the structure of the
//! PDDL NIST generated from them, and NIST's plan is valid for it.

#[path = "nist_common/sexpr.rs"]
mod sexpr;

use ontology::pddl::{self, ast};
use ontology::{soap, workstation};
use std::path::PathBuf;

fn soap_file() -> PathBuf {
    test_peers::nist("xml/soap/xmlInstanceFiles/soapInstances.xml")
}

fn generated_domain() -> ast::Domain {
    let soap = soap::load_file(&soap_file()).unwrap_or_else(|e| panic!("{e}"));
    pddl::domain_from_soap(&soap)
}

fn generated_problem(domain: &ast::Domain) -> ast::Problem {
    let dir = test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles");
    let init = workstation::load_file(&dir.join("kittingInstancesInit1.xml")).unwrap();
    let goal = workstation::load_file(&dir.join("kittingInstancesGoal1.xml")).unwrap();
    pddl::problem_from_workstations(&init, &goal, domain).unwrap_or_else(|e| panic!("{e}"))
}

fn nist_text(rel: &str) -> String {
    std::fs::read_to_string(test_peers::nist(rel)).unwrap()
}

#[test]
fn soap_domain_loads_with_groups_and_numeric_parts() {
    let d = soap::load_file(&soap_file()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(d.name, "kitting-domain");
    assert_eq!(d.requirements.len(), 6);
    assert_eq!(d.types.len(), 12);
    assert_eq!(d.predicates.len(), 33);
    assert_eq!(d.functions.len(), 9);
    assert_eq!(d.actions.len(), 10);
    let held = d.predicate("endEffector-has-heldObject-kitTray").unwrap();
    assert_eq!(held.params, ["EndEffector", "KitTray"]);
    assert_eq!(held.groups.len(), 2);
    let alts: Vec<&str> = held.groups[0]
        .alternatives
        .iter()
        .map(|a| a.relation.as_str())
        .collect();
    assert_eq!(alts, ["PartiallyIn", "ContainedIn"]);
    assert_eq!(
        held.groups[1].alternatives[0].relation,
        "NotUnderWithContact"
    );
    let contact = d.state_relation("InContactWith").unwrap();
    let soap::StateRelationDef::Rcc8 {
        expr: soap::Rcc8Expr::Or(terms),
        ..
    } = &contact.definition
    else {
        panic!("{contact:?}")
    };
    assert_eq!(terms.len(), 3);
    assert!(
        matches!(&d.state_relation("NotInContactWith").unwrap().definition, soap::StateRelationDef::Not(s) if s == "InContactWith")
    );
    // F2FPlacePart is `<` only by its schema type (FunctionToFunctionLessType).
    let place = d.actions.iter().find(|a| a.name == "place-part").unwrap();
    assert!(place.preconditions.iter().any(|c| matches!(
        c,
        soap::SoapCondition::Compare {
            op: ast::CompareOp::Lt,
            ..
        }
    )));
    assert!(place.effects.iter().any(|e| matches!(
        e,
        soap::SoapEffect::Numeric {
            op: ast::AssignOp::Increase,
            ..
        }
    )));
}

#[test]
fn generated_domain_has_nist_structure() {
    let ours = sexpr::domain(&generated_domain().to_string());
    let nist = sexpr::domain(&nist_text("PDDLplans/domain-kitting.pddl"));
    assert_eq!(ours.requirements, nist.requirements);
    assert_eq!(ours.types, nist.types);
    assert_eq!(ours.predicates, nist.predicates);
    assert_eq!(ours.functions, nist.functions);
    assert_eq!(
        ours.actions.keys().collect::<Vec<_>>(),
        nist.actions.keys().collect::<Vec<_>>()
    );
    for (name, a) in &nist.actions {
        assert_eq!(&ours.actions[name], a, "action {name}");
    }
}

#[test]
fn generated_problem_has_nist_structure() {
    let domain = generated_domain();
    let ours = sexpr::problem(&generated_problem(&domain).to_string());
    let nist = sexpr::problem(&nist_text("PDDLplans/a2b1c1/problem-a2b1c1.pddl"));
    assert_eq!(ours.objects, nist.objects);
    // NIST's owl2pddl also emitted `endEffector-has-no-heldObject` only for the effector on
    // the robot; the set comparison needs nothing dropped or added.
    assert_eq!(
        ours.init,
        nist.init,
        "\nextra: {:?}\nmissing: {:?}",
        ours.init.difference(&nist.init),
        nist.init.difference(&ours.init)
    );
    assert_eq!(ours.numeric, nist.numeric);
    assert_eq!(ours.goal, nist.goal);
}

#[test]
fn val_accepts_nist_plan_on_generated_pddl() {
    let domain = generated_domain();
    let problem = generated_problem(&domain);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("domain.pddl");
    let p = dir.path().join("problem.pddl");
    std::fs::write(&d, domain.to_string()).unwrap();
    std::fs::write(&p, problem.to_string()).unwrap();
    let plan = test_peers::nist("PDDLplans/a2b1c1/pddlplan_a2b1c1.txt");
    if let Err(e) = test_peers::val_accepts(&d, &p, &plan) {
        panic!("VAL rejected NIST's plan:\n{e}");
    }
}

#[test]
fn problem_emits_only_what_the_domain_declares() {
    let mut domain = generated_domain();
    domain
        .predicates
        .retain(|p| p.name == "kit-exists" || p.name == "partsVessel-has-part");
    domain.functions.retain(|f| f.name == "part-found-flag");
    domain.functions.push(ast::Signature {
        name: "slot-found-flag".into(),
        params: vec![],
        comment: None,
    });
    let problem = generated_problem(&domain);
    assert!(
        problem
            .init
            .iter()
            .all(|a| a.name == "partsVessel-has-part")
    );
    assert_eq!(problem.init.len(), 4);
    let values: Vec<(&str, f64)> = problem
        .numeric_init
        .iter()
        .map(|(a, v)| (a.name.as_str(), *v))
        .collect();
    assert_eq!(values, [("part-found-flag", 1.0), ("slot-found-flag", 0.0)]);
}

#[test]
fn undefined_predicate_in_soap_is_an_error_with_place() {
    let text = std::fs::read_to_string(soap_file()).unwrap();
    let bad = text.replacen(
        "<RobotHasEEffName>robot-has-endEffector</RobotHasEEffName>",
        "<RobotHasEEffName>robot-has-no-such-thing</RobotHasEEffName>",
        1,
    );
    let err = soap::load_str("bad-soap.xml", &bad, None).unwrap_err();
    assert!(matches!(err, soap::SoapError::Undefined { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.starts_with("bad-soap.xml:") && msg.contains("robot-has-no-such-thing"),
        "{msg}"
    );
}
