//! `kitfleet ontology check` and `kitfleet pddl`, run as a user would run them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn kitfleet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kitfleet"))
        .args(args)
        .output()
        .expect("the kitfleet binary runs")
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn xml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .collect();
    files.sort();
    files
}

/// Every NIST file the ontology loads, and every shipped skill document.
fn loadable_files() -> Vec<PathBuf> {
    let mut files = xml_files(&test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles"));
    files.push(test_peers::aprs("FanucWorkstationInstance.xml"));
    files.push(test_peers::aprs("MotomanWorkstationInstance.xml"));
    files.push(test_peers::nist(
        "xml/soap/xmlInstanceFiles/soapInstances.xml",
    ));
    let skills = test_peers::repo_root().join("ontology/skills");
    files.extend(xml_files(&skills));
    files.extend(xml_files(&skills.join("extra")));
    files
}

#[test]
fn check_accepts_every_file_the_ontology_loads() {
    let files = loadable_files();
    let args: Vec<&str> = std::iter::once("ontology")
        .chain(std::iter::once("check"))
        .chain(files.iter().map(|p| p.to_str().unwrap()))
        .collect();
    let out = kitfleet(&args);
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(
        text(&out).matches("ok  ").count(),
        files.len(),
        "{}",
        text(&out)
    );
}

#[test]
fn check_rejects_bad_documents_with_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let undefined = dir.path().join("undefined.xml");
    std::fs::write(
        &undefined,
        "<SkillDocument xmlns=\"urn:kitfleet:skills\" name=\"bad\">\n  <Predicate name=\"p\">\n    <Definition><Relation name=\"Nope\"/></Definition>\n  </Predicate>\n</SkillDocument>\n",
    )
    .unwrap();
    let cut = dir.path().join("cut.xml");
    std::fs::write(&cut, "<KittingWorkstation>\n  <Name>w</Name>\n  <Robot>").unwrap();
    let out = kitfleet(&[
        "ontology",
        "check",
        undefined.to_str().unwrap(),
        cut.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let said = text(&out);
    assert!(
        said.contains(&format!(
            "{}:3:17: undefined ISR `Nope`",
            undefined.display()
        )),
        "{said}"
    );
    assert!(
        said.contains(&format!("{}:3:", cut.display())) && said.contains("malformed XML"),
        "{said}"
    );
}

#[test]
fn generated_domain_and_problem_accept_nists_plan_in_val() {
    let dir = tempfile::tempdir().unwrap();
    let domain = dir.path().join("domain.pddl");
    let problem = dir.path().join("problem.pddl");
    let out = kitfleet(&["pddl", "domain", "-o", domain.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out));
    let out = kitfleet(&["pddl", "problem", "-o", problem.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out));
    let nist_plan = test_peers::nist("PDDLplans/a2b1c1/pddlplan_a2b1c1.txt");
    if let Err(val) = test_peers::val_accepts(&domain, &problem, &nist_plan) {
        panic!("VAL rejects NIST's plan on the generated files:\n{val}");
    }
    // kitfleet's own planner and validator, through the CLI.
    let plan = dir.path().join("plan.txt");
    let out = kitfleet(&[
        "plan",
        domain.to_str().unwrap(),
        problem.to_str().unwrap(),
        "-o",
        plan.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let out = kitfleet(&[
        "validate-plan",
        domain.to_str().unwrap(),
        problem.to_str().unwrap(),
        plan.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(test_peers::val_accepts(&domain, &problem, &plan).is_ok());
}

#[test]
fn check_and_plan_refuse_input_nested_100_000_deep_with_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let skill = dir.path().join("deep.xml");
    std::fs::write(
        &skill,
        format!(
            "<SkillDocument xmlns=\"urn:kitfleet:skills\" name=\"deep\">\n\
             <MeasurableRelation name=\"r\">\n{}<RCC8 relation=\"EC\" plane=\"xy\"/>{}\n\
             </MeasurableRelation>\n</SkillDocument>\n",
            "<And>".repeat(100_000),
            "</And>".repeat(100_000)
        ),
    )
    .unwrap();
    let out = kitfleet(&["ontology", "check", skill.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    // Levels 1 and 2 are the document and the relation: the 255th <And> is level 257.
    let col = 254 * "<And>".len() + 1;
    assert!(
        text(&out).contains(&format!(
            "{}:3:{col}: elements nest deeper than 256 levels",
            skill.display()
        )),
        "{}",
        text(&out)
    );

    let domain = dir.path().join("domain.pddl");
    let problem = dir.path().join("problem.pddl");
    std::fs::write(
        &domain,
        "(define (domain d) (:requirements :strips :negative-preconditions)\n\
         (:predicates (clear ?a)) (:action wipe :parameters (?a) :effect (clear ?a)))",
    )
    .unwrap();
    std::fs::write(
        &problem,
        format!(
            "(define (problem p) (:domain d) (:objects a) (:init)\n(:goal {}(clear a){}))",
            "(not ".repeat(100_000),
            ")".repeat(100_000)
        ),
    )
    .unwrap();
    let out = kitfleet(&["plan", domain.to_str().unwrap(), problem.to_str().unwrap()]);
    assert!(!out.status.success(), "{}", text(&out));
    assert!(out.status.code().is_some(), "killed by a signal: {out:?}");
    // `(define` and `(:goal` are levels 1 and 2: the 511th `(not ` is level 513.
    let col = "(:goal ".len() + 510 * "(not ".len() + 1;
    assert!(
        text(&out).contains(&format!(
            "{}:2:{col}: lists nest deeper than 512 levels",
            problem.display()
        )),
        "{}",
        text(&out)
    );
}
