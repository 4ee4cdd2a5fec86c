//! The sensing tolerance as data: the shipped constants give the band, a pushed constants
//! document changes it, and an unusable or missing tolerance is rejected with its position.

use ontology::skill::{self, SensingTolerance, SkillProblem, SkillSet};

fn shipped() -> SkillSet {
    skill::shipped().unwrap_or_else(|e| panic!("{e:#?}"))
}

/// The shipped constants document with its tolerance constants replaced by `tolerances`.
fn constants_with(tolerances: &str) -> String {
    let path = skill::shipped_dir().join("constants.xml");
    let text = std::fs::read_to_string(path).expect("shipped constants");
    let start = text
        .find("  <SystemConstant name=\"POSITION_TOLERANCE\"")
        .expect("P");
    let end = text.find("  <SystemConstant name=\"SAFE\"").expect("SAFE");
    format!("{}{tolerances}{}", &text[..start], &text[end..])
}

/// The errors of replacing the shipped constants with these tolerance lines.
fn problems(tolerances: &str) -> Vec<String> {
    let text = constants_with(tolerances);
    let doc = skill::parse_str("constants.xml", &text).unwrap_or_else(|e| panic!("{e}"));
    match shipped().with(doc) {
        Ok(_) => Vec::new(),
        Err(errors) => errors
            .iter()
            .inspect(|e| assert!(matches!(e.problem, SkillProblem::Tolerance(_)), "{e}"))
            .map(ToString::to_string)
            .collect(),
    }
}

/// The orientation and direction constants, valid, for tests that vary the position one.
const OTHER_TOLERANCES: &str = concat!(
    "  <SystemConstant name=\"ORIENTATION_TOLERANCE\" valueType=\"Real\" value=\"0.01\" unit=\"rad\"/>\n",
    "  <SystemConstant name=\"DIRECTION_TOLERANCE\" valueType=\"Real\" value=\"3\" unit=\"mm\"/>\n",
);

#[test]
fn the_shipped_constants_give_the_band_in_si_units() {
    let t = shipped().sensing_tolerance().expect("shipped tolerance");
    assert!((t.position - 0.0105).abs() < 1e-12, "{t:?}");
    assert!((t.orientation - 0.0185).abs() < 1e-12, "{t:?}");
    assert!((t.direction - 0.002).abs() < 1e-12, "{t:?}");
}

#[test]
fn a_pushed_constants_document_changes_the_band() {
    let text = constants_with(&format!(
        "  <SystemConstant name=\"POSITION_TOLERANCE\" valueType=\"Real\" value=\"0.004\" unit=\"m\"/>\n{OTHER_TOLERANCES}"
    ));
    let doc = skill::parse_str("constants.xml", &text).expect("parses");
    let set = shipped().with(doc).unwrap_or_else(|e| panic!("{e:#?}"));
    assert_eq!(
        set.sensing_tolerance().expect("valid"),
        SensingTolerance {
            position: 0.004,
            orientation: 0.01,
            direction: 0.003,
        }
    );
}

#[test]
fn tolerances_must_be_finite_non_negative_reals_with_units_of_their_kind() {
    let position = |attrs: &str| {
        format!("  <SystemConstant name=\"POSITION_TOLERANCE\" {attrs}/>\n{OTHER_TOLERANCES}")
    };
    for (attrs, says) in [
        (r#"valueType="Real" value="-1" unit="mm""#, "non-negative"),
        (r#"valueType="Real" value="inf" unit="mm""#, "finite"),
        (r#"valueType="Real" value="NaN" unit="mm""#, "finite"),
        (r#"valueType="Real" value="two" unit="mm""#, "not a number"),
        (r#"valueType="Real" value="2""#, "needs a unit"),
        (
            r#"valueType="Real" value="2" unit="mrad""#,
            "must be a Length",
        ),
        (
            r#"valueType="Integer" value="2" unit="mm""#,
            "must be a Real",
        ),
        (r#"valueType="Real" unit="mm""#, "needs a value"),
    ] {
        let errors = problems(&position(attrs));
        assert_eq!(errors.len(), 1, "{attrs}: {errors:#?}");
        assert!(errors[0].contains(says), "{attrs}: {}", errors[0]);
        assert!(errors[0].starts_with("constants.xml:"), "{}", errors[0]);
    }
    assert!(problems(&position(r#"valueType="Real" value="0" unit="mm""#)).is_empty());
}

#[test]
fn a_set_with_measurable_isrs_and_no_tolerance_is_rejected() {
    let errors = problems("");
    assert_eq!(errors.len(), 3, "{errors:#?}");
    assert!(errors[0].contains("POSITION_TOLERANCE"), "{}", errors[0]);
    assert!(errors[1].contains("ORIENTATION_TOLERANCE"), "{}", errors[1]);
    assert!(errors[2].contains("DIRECTION_TOLERANCE"), "{}", errors[2]);
}

#[test]
fn an_unknown_unit_is_a_parse_error() {
    let text = constants_with(&format!(
        "  <SystemConstant name=\"POSITION_TOLERANCE\" valueType=\"Real\" value=\"1\" unit=\"inch\"/>\n{OTHER_TOLERANCES}"
    ));
    let e = skill::parse_str("constants.xml", &text).expect_err("unknown unit");
    assert!(
        matches!(
            e.problem,
            SkillProblem::UnknownPrimitive { kind: "unit", .. }
        ),
        "{e}"
    );
}
