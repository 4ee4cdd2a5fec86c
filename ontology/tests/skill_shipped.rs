//! The shipped kitting skill set: valid against the XSD, valid as a set, and its PDDL domain
//! solvable by ENHSP with a plan that VAL accepts.

use ontology::skill::{self, SkillSet, basis};
use ontology::{pddl, workstation};
use std::path::{Path, PathBuf};
use std::process::Command;

fn schema() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("schema/kitfleet-skills.xsd")
}

fn shipped_files() -> Vec<PathBuf> {
    let dir = skill::shipped_dir();
    let mut files: Vec<PathBuf> = [dir.clone(), dir.join("extra")]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).expect("ontology/skills exists"))
        .map(|e| e.expect("readable directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_shipped_document_validates_against_the_xsd() {
    let files = shipped_files();
    assert!(files.len() >= 7, "{files:?}");
    for f in files {
        test_peers::xsd_valid(&schema(), &f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    }
}

#[test]
fn the_xsd_enumerates_exactly_the_basis_set() {
    let xsd = std::fs::read_to_string(schema()).expect("schema is shipped");
    let enumerated = |name: &str| -> Vec<String> {
        let start = xsd
            .find(&format!("<xs:simpleType name=\"{name}\">"))
            .unwrap_or_else(|| panic!("{name} in the XSD"));
        let body = &xsd[start..start + xsd[start..].find("</xs:simpleType>").expect("closed")];
        body.split("<xs:enumeration value=\"")
            .skip(1)
            .map(|s| s[..s.find('"').expect("quoted")].to_string())
            .collect()
    };
    fn names<T: std::fmt::Display>(all: &[T]) -> Vec<String> {
        all.iter().map(|t| t.to_string()).collect()
    }
    assert_eq!(
        enumerated("CrclCommandEnum"),
        names(basis::CrclCommand::ALL)
    );
    assert_eq!(
        enumerated("VisionPrimitiveEnum"),
        names(basis::VisionPrimitive::ALL)
    );
    assert_eq!(enumerated("Rcc8Enum"), names(basis::Rcc8::ALL));
    assert_eq!(enumerated("ObservableEnum"), names(basis::Observable::ALL));
    assert_eq!(
        enumerated("FunctionalPredicateEnum"),
        names(basis::FunctionalPredicate::ALL)
    );
    assert_eq!(enumerated("JoinTypeEnum"), names(basis::JoinType::ALL));
    assert_eq!(enumerated("PlaneEnum"), names(basis::Plane::ALL));
    assert_eq!(enumerated("ValueTypeEnum"), names(basis::ValueType::ALL));
}

#[test]
fn the_shipped_set_holds_the_papers_examples() {
    let set = skill::shipped().unwrap_or_else(|e| panic!("{e:#?}"));
    for a in [
        "attach-endEffector",
        "detach-endEffector",
        "init-robot",
        "take-kitTray",
        "place-kitTray",
        "take-part",
        "place-part",
    ] {
        assert!(set.robot_action(a).is_some(), "robot action {a}");
    }
    for a in [
        "look-for-endEffector-holder",
        "look-for-endEffector",
        "look-for-kitTray-holder",
        "look-for-kitTray",
        "look-for-workTable",
        "look-for-part",
        "look-for-slot",
    ] {
        assert!(set.vision_action(a).is_some(), "vision action {a}");
    }
    // Figure 9: MoveTo SAFE, MoveTo FOUND_SLOT, open the gripper, MoveTo SAFE.
    let place = set.robot_action("place-part").expect("place-part");
    let cmds: Vec<String> = place
        .commands
        .iter()
        .map(|c| {
            format!(
                "{} {:?}",
                c.command,
                c.args.iter().map(|a| &a.value).collect::<Vec<_>>()
            )
        })
        .collect();
    assert_eq!(
        cmds,
        [
            "MoveTo [Constant(\"SAFE\")]",
            "MoveTo [Constant(\"FOUND_SLOT\")]",
            "SetEndEffector [Literal(\"1\")]",
            "MoveTo [Constant(\"SAFE\")]",
        ]
    );
    // Figure 10: RelationMatchSKU = MatchSKU(In-Contact-With(endeffector), sku).
    let isr = set.relation("RelationMatchSKU").expect("RelationMatchSKU");
    let skill::IsrKind::Recursive { join, operands } = &isr.kind else {
        panic!("RelationMatchSKU is recursive: {isr:?}");
    };
    assert_eq!(*join, basis::JoinType::Parameter);
    let names: Vec<&str> = operands.iter().map(|o| o.relation.as_str()).collect();
    assert_eq!(names, ["MatchSKU", "In-Contact-With"]);
    assert!(matches!(
        set.predicate("endEffector-has-heldObject").map(|p| &p.definition),
        Some(skill::Definition::Relation(c)) if c.relation == "RelationMatchSKU"
    ));
    for doc in set.documents() {
        assert_eq!(doc.hash.len(), 64, "{}", doc.name);
    }
}

#[test]
fn pushing_inspect_part_replaces_place_part_and_keeps_the_old_set() {
    let set = skill::shipped().unwrap_or_else(|e| panic!("{e:#?}"));
    let extra = skill::parse_file(&skill::shipped_dir().join("extra/inspect-part.xml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let next = set.with(extra).unwrap_or_else(|e| panic!("{e:#?}"));
    let requires = |s: &SkillSet| {
        s.robot_action("place-part").expect("place-part").action.preconditions.iter().any(
            |p| matches!(p, skill::Statement::Predicate { name, .. } if name == "part-is-inspected"),
        )
    };
    assert!(requires(&next));
    assert!(!requires(&set), "the old set is untouched");
    assert!(next.vision_action("inspect-part").is_some());
    assert!(set.vision_action("inspect-part").is_none());
    let domain = next.pddl_domain();
    assert_eq!(
        domain
            .actions
            .iter()
            .filter(|a| a.name == "place-part")
            .count(),
        1
    );
}

fn enhsp_plan(domain: &Path, problem: &Path, plan: &Path) -> String {
    let out = Command::new("java")
        .arg("-jar")
        .arg(test_peers::enhsp_jar())
        .arg("-o")
        .arg(domain)
        .arg("-f")
        .arg(problem)
        .arg("-sp")
        .arg(plan)
        .args(["-planner", "sat-hmrphj"])
        .output()
        .expect("java runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(plan.exists(), "ENHSP found no plan:\n{text}");
    text
}

#[test]
fn enhsp_solves_the_generated_domain_with_the_hand_written_a2b1c1_problem() {
    let set = skill::shipped().unwrap_or_else(|e| panic!("{e:#?}"));
    let dir = tempfile::tempdir().expect("temp dir");
    let domain = dir.path().join("domain.pddl");
    std::fs::write(&domain, set.pddl_domain().to_string()).expect("write domain");
    let problem = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/skills-a2b1c1.pddl");
    let plan = dir.path().join("plan.txt");
    let log = enhsp_plan(&domain, &problem, &plan);
    let steps = std::fs::read_to_string(&plan).expect("plan file");
    for a in [
        "init-robot",
        "look-for-slot",
        "place-part",
        "look-for-workTable",
        "place-kit",
    ] {
        assert!(steps.contains(a), "{a} in the plan:\n{steps}\n{log}");
    }
    test_peers::val_accepts(&domain, &problem, &plan)
        .unwrap_or_else(|e| panic!("VAL rejects ENHSP's plan:\n{e}\n{steps}"));
}

/// The problem of NIST's Init1/Goal1 for a skill set's domain, with the skill-state fluents
/// (slot-found-flag) that workstation files cannot know.
fn init1_goal1_problem(set: &SkillSet, domain: &pddl::ast::Domain) -> pddl::ast::Problem {
    let dir = test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles");
    let init = workstation::load_file(&dir.join("kittingInstancesInit1.xml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let goal = workstation::load_file(&dir.join("kittingInstancesGoal1.xml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut problem =
        pddl::problem_from_workstations(&init, &goal, domain).unwrap_or_else(|e| panic!("{e}"));
    problem.numeric_init.extend(set.initial_fluents());
    problem
}

fn solve_and_validate(set: &SkillSet, must_use: &[&str]) {
    let domain = set.pddl_domain();
    let problem = init1_goal1_problem(set, &domain);
    let dir = tempfile::tempdir().expect("temp dir");
    let domain_file = dir.path().join("domain.pddl");
    let problem_file = dir.path().join("problem.pddl");
    std::fs::write(&domain_file, domain.to_string()).expect("write domain");
    std::fs::write(&problem_file, problem.to_string()).expect("write problem");
    let plan = dir.path().join("plan.txt");
    let log = enhsp_plan(&domain_file, &problem_file, &plan);
    let steps = std::fs::read_to_string(&plan).expect("plan file");
    for a in must_use {
        assert!(steps.contains(a), "{a} in the plan:\n{steps}\n{log}");
    }
    test_peers::val_accepts(&domain_file, &problem_file, &plan)
        .unwrap_or_else(|e| panic!("VAL rejects ENHSP's plan:\n{e}\n{steps}\n{problem}"));
}

#[test]
fn enhsp_solves_the_generated_domain_for_init1_goal1() {
    let set = skill::shipped().unwrap_or_else(|e| panic!("{e:#?}"));
    solve_and_validate(
        &set,
        &["init-robot", "look-for-slot", "place-part", "place-kit"],
    );
}

#[test]
fn enhsp_solves_init1_goal1_with_inspect_part_pushed() {
    let set = skill::shipped().unwrap_or_else(|e| panic!("{e:#?}"));
    let extra = skill::parse_file(&skill::shipped_dir().join("extra/inspect-part.xml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let set = set.with(extra).unwrap_or_else(|e| panic!("{e:#?}"));
    solve_and_validate(&set, &["inspect-part", "place-part"]);
}
