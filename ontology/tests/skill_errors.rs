//! Every way a skill document is rejected: each error names the file, line, column and
//! problem. Documents are checked on their own (parse) and against the shipped set (merge).

use ontology::skill::{self, SkillError, SkillProblem, SkillSet};

/// Line and column (1-based, in characters) where `needle` first starts in `text`.
fn pos_of(text: &str, needle: &str) -> (u32, u32) {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` in the test document"));
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[..at].matches('\n').count() as u32 + 1;
    (line, text[line_start..at].chars().count() as u32 + 1)
}

fn assert_at(e: &SkillError, file: &str, text: &str, needle: &str) {
    let (line, col) = pos_of(text, needle);
    assert_eq!(e.loc.file, file, "{e}");
    assert_eq!((e.loc.pos.line, e.loc.pos.col), (line, col), "{e}");
    let shown = e.to_string();
    assert!(
        shown.starts_with(&format!("{file}:{line}:{col}: ")),
        "{shown}"
    );
}

fn doc(body: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<SkillDocument xmlns=\"urn:kitfleet:skills\" name=\"test\">\n{body}</SkillDocument>\n"
    )
}

fn shipped() -> SkillSet {
    skill::shipped().unwrap_or_else(|e| panic!("{e:#?}"))
}

/// Push `text` onto the shipped set and return the single error it causes.
fn push_error(file: &str, text: &str) -> SkillError {
    let set = shipped();
    let d = skill::parse_str(file, text).unwrap_or_else(|e| panic!("parses: {e}"));
    let errors = set.with(d).expect_err("the push is rejected");
    assert_eq!(errors.len(), 1, "{errors:#?}");
    // The running set is untouched by a rejected push.
    assert!(set.document("test").is_none());
    errors.into_iter().next().expect("one error")
}

#[test]
fn malformed_xml() {
    let text =
        doc("  <Predicate name=\"p\">\n    <Parameter name=\"x\" type=\"Part\"/>\n  </Predicat>\n");
    let e = skill::parse_str("bad.xml", &text).expect_err("malformed");
    assert!(matches!(e.problem, SkillProblem::Malformed(_)), "{e}");
    assert_eq!(e.loc.file, "bad.xml");
    assert_eq!(e.loc.pos.line, pos_of(&text, "</Predicat>").0, "{e}");
}

#[test]
fn unknown_primitive() {
    let text = doc(
        "  <RobotAction name=\"teleport\">\n    <Parameter name=\"robot\" type=\"Robot\"/>\n    <CrclCommand command=\"Teleport\"/>\n  </RobotAction>\n",
    );
    let e = skill::parse_str("teleport.xml", &text).expect_err("unknown command");
    assert!(
        matches!(&e.problem, SkillProblem::UnknownPrimitive { kind: "CRCL command", name, .. } if name == "Teleport"),
        "{e}"
    );
    assert_at(&e, "teleport.xml", &text, "<CrclCommand");

    let text = doc(
        "  <MeasurableRelation name=\"Near\">\n    <Parameter name=\"a\" type=\"SolidObject\"/>\n    <TargetParameter name=\"b\" type=\"SolidObject\"/>\n    <RCC8 relation=\"NEAR\" plane=\"xy\"/>\n  </MeasurableRelation>\n",
    );
    let e = skill::parse_str("near.xml", &text).expect_err("unknown RCC-8 relation");
    assert!(
        matches!(
            e.problem,
            SkillProblem::UnknownPrimitive {
                kind: "RCC-8 relation",
                ..
            }
        ),
        "{e}"
    );
    assert_at(&e, "near.xml", &text, "<RCC8");
}

#[test]
fn undefined_predicate() {
    let text = doc(
        "  <VisionAction name=\"look-around\">\n    <Parameter name=\"robot\" type=\"Robot\"/>\n    <Precondition predicate=\"robot-is-happy\"><Arg ref=\"robot\"/></Precondition>\n  </VisionAction>\n",
    );
    let e = push_error("happy.xml", &text);
    assert!(
        matches!(&e.problem, SkillProblem::Undefined { kind: "predicate", name } if name == "robot-is-happy"),
        "{e}"
    );
    assert_at(&e, "happy.xml", &text, "<Precondition");
}

#[test]
fn undefined_isr() {
    let text = doc(
        "  <Predicate name=\"part-is-near\">\n    <Parameter name=\"part\" type=\"Part\"/>\n    <Definition><Relation name=\"Is-Near\"><Arg ref=\"part\"/></Relation></Definition>\n  </Predicate>\n",
    );
    let e = push_error("near.xml", &text);
    assert!(
        matches!(&e.problem, SkillProblem::Undefined { kind: "ISR", name } if name == "Is-Near"),
        "{e}"
    );
    assert_at(&e, "near.xml", &text, "<Relation");
}

#[test]
fn parameter_type_not_derived_from_solid_object_or_system_constant() {
    let text = doc(
        "  <Predicate name=\"design-is-ready\">\n    <Parameter name=\"design\" type=\"KitDesign\"/>\n    <Definition><WorldModel/></Definition>\n  </Predicate>\n",
    );
    let e = push_error("design.xml", &text);
    assert!(
        matches!(&e.problem, SkillProblem::NotAParameterType { param, ty } if param == "design" && ty == "KitDesign"),
        "{e}"
    );
    assert_at(&e, "design.xml", &text, "<Parameter");
}

#[test]
fn wrong_arity_in_a_call() {
    let text = doc(
        "  <VisionAction name=\"look-at-robot\">\n    <Parameter name=\"robot\" type=\"Robot\"/>\n    <Precondition predicate=\"robot-has-endEffector\"><Arg ref=\"robot\"/></Precondition>\n  </VisionAction>\n",
    );
    let e = push_error("arity.xml", &text);
    assert!(
        matches!(&e.problem, SkillProblem::Arity { kind: "predicate", name, found: 1, .. } if name == "robot-has-endEffector"),
        "{e}"
    );
    assert_at(&e, "arity.xml", &text, "<Precondition");
}

#[test]
fn cycle_of_recursive_isrs() {
    let text = doc(concat!(
        "  <RecursiveRelation name=\"Ping\" join=\"AND\">\n",
        "    <Parameter name=\"a\" type=\"SolidObject\"/>\n",
        "    <TargetParameter name=\"b\" type=\"SolidObject\"/>\n",
        "    <Relation name=\"In-Contact-With\"><Arg ref=\"a\"/><Arg ref=\"b\"/></Relation>\n",
        "    <Relation name=\"Pong\"><Arg ref=\"a\"/><Arg ref=\"b\"/></Relation>\n",
        "  </RecursiveRelation>\n",
        "  <RecursiveRelation name=\"Pong\" join=\"OR\">\n",
        "    <Parameter name=\"a\" type=\"SolidObject\"/>\n",
        "    <TargetParameter name=\"b\" type=\"SolidObject\"/>\n",
        "    <Relation name=\"Contained-In\"><Arg ref=\"a\"/><Arg ref=\"b\"/></Relation>\n",
        "    <Relation name=\"Ping\"><Arg ref=\"a\"/><Arg ref=\"b\"/></Relation>\n",
        "  </RecursiveRelation>\n",
    ));
    let e = push_error("cycle.xml", &text);
    let SkillProblem::Cycle(path) = &e.problem else {
        panic!("a cycle: {e}");
    };
    assert_eq!(path, &["Ping", "Pong", "Ping"], "{e}");
    assert_at(&e, "cycle.xml", &text, "<RecursiveRelation name=\"Ping\"");
}

#[test]
fn system_constant_that_does_not_exist() {
    let text = doc(concat!(
        "  <RobotAction name=\"go-home\">\n",
        "    <Parameter name=\"robot\" type=\"Robot\"/>\n",
        "    <CrclCommand command=\"MoveTo\"><Arg constant=\"HOME\"/></CrclCommand>\n",
        "  </RobotAction>\n",
    ));
    let e = push_error("home.xml", &text);
    assert!(
        matches!(&e.problem, SkillProblem::UnknownConstant(k) if k == "HOME"),
        "{e}"
    );
    assert_at(&e, "home.xml", &text, "<Arg constant=\"HOME\"");
}

#[test]
fn validation_spans_documents() {
    let first = doc(concat!(
        "  <SystemConstant name=\"HOME\" valueType=\"Pose\"/>\n",
        "  <Predicate name=\"robot-is-home\">\n",
        "    <Parameter name=\"robot\" type=\"Robot\"/>\n",
        "    <Definition><WorldModel/></Definition>\n",
        "  </Predicate>\n",
    ));
    let second = doc(concat!(
        "  <RobotAction name=\"go-home\">\n",
        "    <Parameter name=\"robot\" type=\"Robot\"/>\n",
        "    <Effect predicate=\"robot-is-home\"><Arg ref=\"robot\"/></Effect>\n",
        "    <CrclCommand command=\"MoveTo\"><Arg constant=\"HOME\"/></CrclCommand>\n",
        "  </RobotAction>\n",
    ))
    .replace("name=\"test\"", "name=\"second\"");
    let a = skill::parse_str("first.xml", &first).expect("parses");
    let b = skill::parse_str("second.xml", &second).expect("parses");
    let set =
        SkillSet::from_documents(vec![a.clone(), b.clone()]).unwrap_or_else(|e| panic!("{e:#?}"));
    assert!(set.robot_action("go-home").is_some());
    // Alone, the second document names a predicate and a constant it does not define.
    let errors = SkillSet::from_documents(vec![b]).expect_err("incomplete alone");
    assert_eq!(errors.len(), 2, "{errors:#?}");
}

#[test]
fn a_definition_twice_without_override_is_rejected() {
    let text = doc(concat!(
        "  <Predicate name=\"kit-exists\">\n",
        "    <Parameter name=\"kit\" type=\"Kit\"/>\n",
        "    <Definition><WorldModel/></Definition>\n",
        "  </Predicate>\n",
    ));
    let e = push_error("twice.xml", &text);
    assert!(
        matches!(
            &e.problem,
            SkillProblem::Duplicate {
                kind: "predicate",
                ..
            }
        ),
        "{e}"
    );
    assert_at(&e, "twice.xml", &text, "<Predicate");
    let ok = shipped()
        .with(
            skill::parse_str(
                "once.xml",
                &text.replace(
                    "<Predicate name=\"kit-exists\"",
                    "<Predicate name=\"kit-exists\" override=\"true\"",
                ),
            )
            .expect("parses"),
        )
        .unwrap_or_else(|e| panic!("{e:#?}"));
    assert!(
        ok.predicate("kit-exists")
            .is_some_and(|p| p.loc.file == "once.xml")
    );
}

#[test]
fn a_crcl_command_no_cell_executes_is_refused_naming_it() {
    for (command, arg) in [
        ("SetLengthUnits", "<Arg value=\"millimeter\"/>"),
        ("ActuateJoints", "<Arg value=\"1=0.5\"/>"),
        ("RunProgram", "<Arg value=\"G0 X1\"/>"),
    ] {
        let text = doc(&format!(
            "  <RobotAction name=\"odd\" description=\"x\">\n    <Parameter name=\"robot\" type=\"Robot\"/>\n    <CrclCommand command=\"{command}\">{arg}</CrclCommand>\n  </RobotAction>\n"
        ));
        let e = push_error("odd.xml", &text);
        assert!(
            matches!(&e.problem, SkillProblem::NotExecutable { command: c, .. } if c == command),
            "{e}"
        );
        assert_at(&e, "odd.xml", &text, "<CrclCommand");
        assert!(
            e.to_string()
                .contains("cannot be executed by a kitfleet cell"),
            "{e}"
        );
    }
}
