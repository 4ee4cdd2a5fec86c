//! Hostile skill documents (issue 15): nesting far past the depth limit and a very long
//! line each end in a clean error naming file:line:col, never in a crash or a stall.

use ontology::skill::{self, SkillProblem};
use ontology::xml::MAX_DEPTH;

/// A skill document whose one measurable relation nests `depth` `<And>` elements on line 3.
fn nested_ands(depth: usize) -> String {
    format!(
        "<SkillDocument xmlns=\"urn:kitfleet:skills\" name=\"deep\">\n\
         <MeasurableRelation name=\"r\">\n\
         {}<RCC8 relation=\"EC\" plane=\"xy\"/>{}\n\
         </MeasurableRelation>\n</SkillDocument>\n",
        "<And>".repeat(depth),
        "</And>".repeat(depth)
    )
}

#[test]
fn and_nested_100_000_deep_is_rejected_at_the_first_element_past_the_limit() {
    let text = nested_ands(100_000);
    let e = skill::parse_str("deep.xml", &text).expect_err("too deep");
    // <SkillDocument> and <MeasurableRelation> are levels 1 and 2, so the And at level
    // MAX_DEPTH + 1 is the (MAX_DEPTH - 1)th; each `<And>` is five columns wide.
    let col = (MAX_DEPTH - 2) * 5 + 1;
    assert_eq!(e.problem, SkillProblem::TooDeep { limit: MAX_DEPTH }, "{e}");
    assert_eq!((e.loc.pos.line, e.loc.pos.col), (3, col as u32), "{e}");
    assert!(
        e.to_string().starts_with(&format!("deep.xml:3:{col}: ")),
        "{e}"
    );
}

#[test]
fn nesting_at_the_limit_parses_and_one_more_level_does_not() {
    // Levels 1 and 2, then the Ands, then the RCC8 leaf as the deepest element.
    let at_limit = nested_ands(MAX_DEPTH - 3);
    skill::parse_str("edge.xml", &at_limit).unwrap_or_else(|e| panic!("{e}"));
    let past = nested_ands(MAX_DEPTH - 2);
    let e = skill::parse_str("edge.xml", &past).expect_err("one level too deep");
    assert_eq!(e.problem, SkillProblem::TooDeep { limit: MAX_DEPTH });
    let col = (MAX_DEPTH - 2) * 5 + 1;
    assert_eq!((e.loc.pos.line, e.loc.pos.col), (3, col as u32), "{e}");
}

#[test]
fn a_one_line_800_kb_document_reports_its_error_at_the_end_quickly() {
    // 200,000 tiny elements on one line: each one's position used to be counted from the
    // start of the line, 7 s of CPU for this document.
    let mut text = String::from("<SkillDocument xmlns=\"urn:kitfleet:skills\" name=\"long\">");
    while text.len() < 800_000 {
        text.push_str("<a/>");
    }
    // A multi-byte character before the error: the column counts characters, not bytes.
    text.push_str("<!-- é --></SkillDocumen>");
    let col = text[..text.find("</SkillDocumen>").expect("the bad end tag")]
        .chars()
        .count()
        + 1;
    let started = std::time::Instant::now();
    let e = skill::parse_str("long.xml", &text).expect_err("the end tag does not match");
    eprintln!(
        "one-line {} KB document: {:?} to the error",
        text.len() / 1000,
        started.elapsed()
    );
    assert!(matches!(e.problem, SkillProblem::Malformed(_)), "{e}");
    assert_eq!((e.loc.pos.line, e.loc.pos.col), (1, col as u32), "{e}");
    assert!(
        e.to_string().starts_with(&format!("long.xml:1:{col}: ")),
        "{e}"
    );
}

#[test]
fn a_chain_of_50_000_recursive_isrs_closing_a_cycle_is_reported_without_recursion() {
    let n = 50_000;
    let mut text = String::from("<SkillDocument xmlns=\"urn:kitfleet:skills\" name=\"chain\">\n");
    for i in 0..n {
        let next = (i + 1) % n;
        text.push_str(&format!(
            "<RecursiveRelation name=\"R{i}\" join=\"AND\">\
             <Parameter name=\"a\" type=\"SolidObject\"/>\
             <TargetParameter name=\"b\" type=\"SolidObject\"/>\
             <Relation name=\"In-Contact-With\"><Arg ref=\"a\"/><Arg ref=\"b\"/></Relation>\
             <Relation name=\"R{next}\"><Arg ref=\"a\"/><Arg ref=\"b\"/></Relation>\
             </RecursiveRelation>\n"
        ));
    }
    text.push_str("</SkillDocument>\n");
    let doc = skill::parse_str("chain.xml", &text).unwrap_or_else(|e| panic!("{e}"));
    let shipped = skill::shipped().unwrap_or_else(|e| panic!("{e:#?}"));
    let errors = shipped.with(doc).expect_err("the chain is a cycle");
    let [e] = errors.as_slice() else {
        panic!("one error: {errors:#?}");
    };
    let SkillProblem::Cycle(path) = &e.problem else {
        panic!("a cycle: {e}");
    };
    assert_eq!(path.len(), n + 1);
    assert_eq!((path[0].as_str(), path[n].as_str()), ("R0", "R0"));
    assert_eq!(
        (e.loc.file.as_str(), e.loc.pos.line),
        ("chain.xml", 2),
        "{e}"
    );
}
