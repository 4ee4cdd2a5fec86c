//! The PDDL that the ontology generates is solved by kitfleet's own planner, and both VAL and
//! the built-in validator accept the plan: for NIST's SOAP domain, for the shipped skill set,
//! and for the skill set with the paper's `inspect-part` pushed.

use ontology::pddl::{ast, domain_from_soap, problem_from_workstations};
use ontology::workstation::{Workstation, load_file};
use planner::{Outcome, SearchOptions};
use std::path::Path;

fn workstation(file: &str) -> Workstation {
    load_file(&test_peers::nist(&format!(
        "xml/kittingWorkstation/xmlInstanceFiles/{file}"
    )))
    .expect("NIST workstation loads")
}

/// Plan with the built-in planner, then check the plan with VAL and with our validator.
fn solve_and_validate(domain: &ast::Domain, problem: &ast::Problem) -> planner::Plan {
    let dir = tempfile::tempdir().unwrap();
    let (dtext, ptext) = (domain.to_string(), problem.to_string());
    let d = planner::parse_domain("generated-domain.pddl", &dtext).expect("domain parses");
    let p = planner::parse_problem("generated-problem.pddl", &ptext, &d).expect("problem parses");
    let plan = match planner::solve(&d, &p, &SearchOptions::default()).expect("planner runs") {
        Outcome::Plan(plan) => plan,
        other => panic!("no plan for the generated problem: {other:?}"),
    };
    let report = planner::validate(&d, &p, &plan);
    assert!(
        report.is_valid(),
        "built-in validator: {:?}",
        report.failure
    );
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let (dp, pp, plp) = (
        write("d.pddl", &dtext),
        write("p.pddl", &ptext),
        write("plan.txt", &plan.to_ipc()),
    );
    if let Err(out) = test_peers::val_accepts(&dp, &pp, &plp) {
        panic!("VAL rejects kitfleet's plan:\n{out}");
    }
    plan
}

fn skill_problem(set: &ontology::skill::SkillSet) -> (ast::Domain, ast::Problem) {
    let domain = set.pddl_domain();
    let mut problem = problem_from_workstations(
        &workstation("kittingInstancesInit1.xml"),
        &workstation("kittingInstancesGoal1.xml"),
        &domain,
    )
    .expect("problem generated");
    problem.numeric_init.extend(set.initial_fluents());
    (domain, problem)
}

#[test]
fn soap_domain_and_a2b1c1_problem_are_solved() {
    let soap = ontology::soap::load_file(&test_peers::nist(
        "xml/soap/xmlInstanceFiles/soapInstances.xml",
    ))
    .expect("SOAP loads");
    let domain = domain_from_soap(&soap);
    let problem = problem_from_workstations(
        &workstation("kittingInstancesInit1.xml"),
        &workstation("kittingInstancesGoal1.xml"),
        &domain,
    )
    .expect("problem generated");
    let plan = solve_and_validate(&domain, &problem);
    // NIST's own plan for this problem has 21 steps; ours must not be longer.
    assert!(plan.steps.len() <= 21, "{} steps", plan.steps.len());
}

#[test]
fn shipped_skill_domain_is_solved() {
    let set = ontology::skill::shipped().expect("shipped skills validate");
    let (domain, problem) = skill_problem(&set);
    let plan = solve_and_validate(&domain, &problem);
    assert!(
        plan.steps
            .iter()
            .any(|s| s.name.eq_ignore_ascii_case("place-part"))
    );
}

#[test]
fn skill_domain_with_inspect_part_pushed_is_solved_and_inspects() {
    let shipped = ontology::skill::shipped().expect("shipped skills validate");
    let extra =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../ontology/skills/extra/inspect-part.xml");
    let doc = ontology::skill::parse_file(&extra).expect("inspect-part parses");
    let set = shipped
        .with(doc)
        .expect("inspect-part validates on the shipped set");
    let (domain, problem) = skill_problem(&set);
    let plan = solve_and_validate(&domain, &problem);
    let inspections = plan
        .steps
        .iter()
        .filter(|s| s.name.eq_ignore_ascii_case("inspect-part"))
        .count();
    let placements = plan
        .steps
        .iter()
        .filter(|s| s.name.eq_ignore_ascii_case("place-part"))
        .count();
    assert_eq!(
        inspections, placements,
        "every placed part is inspected first"
    );
}
