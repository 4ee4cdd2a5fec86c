//! Parser, requirement and plan-format behaviour on hand-written inputs.

use planner::{Plan, PlanError};

const DOMAIN: &str = "(define (domain d)
  (:requirements :strips :typing)
  (:types block - object)
  (:predicates (on ?a - block ?b - block) (clear ?a - block))
  (:action move :parameters (?a - block ?b - block)
    :precondition (and (clear ?a) (clear ?b))
    :effect (and (on ?a ?b) (not (clear ?b)))))";

fn syntax(e: PlanError) -> (String, u32, u32, String) {
    match e {
        PlanError::Syntax {
            file,
            line,
            col,
            message,
        } => (file, line, col, message),
        other => panic!("expected a syntax error, got {other}"),
    }
}

#[test]
fn unknown_predicate_names_file_line_column() {
    let bad = DOMAIN.replace(
        "(and (clear ?a) (clear ?b))",
        "(and (clear ?a)\n (clearx ?b))",
    );
    let (file, line, col, msg) = syntax(planner::parse_domain("bad.pddl", &bad).unwrap_err());
    assert_eq!((file.as_str(), line, col), ("bad.pddl", 7, 3));
    assert!(msg.contains("unknown predicate `clearx`"), "{msg}");
}

#[test]
fn wrong_arity_and_unbound_variable_are_reported() {
    let bad = DOMAIN.replace("(on ?a ?b)", "(on ?a)");
    assert!(
        syntax(planner::parse_domain("d", &bad).unwrap_err())
            .3
            .contains("takes 2 argument(s), found 1")
    );
    let bad = DOMAIN.replace("(not (clear ?b))", "(not (clear ?c))");
    assert!(
        syntax(planner::parse_domain("d", &bad).unwrap_err())
            .3
            .contains("unknown variable `?c`")
    );
}

#[test]
fn unclosed_list_points_at_its_opening() {
    let (_, line, col, msg) =
        syntax(planner::parse_domain("d", "(define (domain d)\n  (:predicates (p)").unwrap_err());
    assert_eq!((line, col), (2, 3));
    assert!(msg.contains("expected `)`"), "{msg}");
}

#[test]
fn unsupported_requirement_used_is_rejected_by_name() {
    let bad = DOMAIN.replace(":strips :typing", ":strips :typing :durative-actions").replace(
        "(:action move",
        "(:durative-action slow :parameters () :duration (= ?duration 1) :condition (and) :effect (and))\n  (:action move",
    );
    match planner::parse_domain("d", &bad).unwrap_err() {
        PlanError::Unsupported { name, line, .. } => {
            assert_eq!((name.as_str(), line), (":durative-actions", 5))
        }
        other => panic!("{other}"),
    }
}

#[test]
fn declared_but_unused_unsupported_requirement_is_accepted() {
    let ok = DOMAIN.replace(":strips :typing", ":strips :typing :derived-predicates");
    planner::parse_domain("d", &ok).unwrap();
    let used = ok.replace(
        "(:action move",
        "(:derived (clear ?a - block) (on ?a ?a))\n  (:action move",
    );
    match planner::parse_domain("d", &used).unwrap_err() {
        PlanError::Unsupported { name, .. } => assert_eq!(name, ":derived-predicates"),
        other => panic!("{other}"),
    }
}

#[test]
fn unknown_requirement_is_an_error() {
    let bad = DOMAIN.replace(":typing", ":typo");
    assert!(
        syntax(planner::parse_domain("d", &bad).unwrap_err())
            .3
            .contains("unknown requirement `:typo`")
    );
}

#[test]
fn problem_type_errors_name_the_object() {
    let d = planner::parse_domain("d", DOMAIN).unwrap();
    let p = "(define (problem p) (:domain d) (:objects a b - block x)\n (:init (clear a) (on a x)) (:goal (on a b)))";
    let (_, line, _, msg) = syntax(planner::parse_problem("p.pddl", p, &d).unwrap_err());
    assert_eq!(line, 2);
    assert!(msg.contains("`x`") && msg.contains("block"), "{msg}");
}

#[test]
fn names_are_case_insensitive() {
    let d = planner::parse_domain(
        "d",
        &DOMAIN
            .replace("(clear ?a)", "(CLEAR ?A)")
            .replace("?a - block ?b", "?A - block ?b"),
    )
    .unwrap();
    let p = planner::parse_problem("p", "(define (problem p) (:domain D) (:objects A B - Block) (:init (Clear a) (clear b)) (:goal (on a b)))", &d).unwrap();
    let plan = Plan::parse_ipc("plan", "(MOVE A b)\n").unwrap();
    assert!(planner::validate(&d, &p, &plan).is_valid());
}

#[test]
fn ipc_plans_round_trip_and_temporal_lines_are_read() {
    let text = "; a comment\n0.000: (move a b) [1.000]\n\n1.000: (move b a)  [1.000]\n; cost = 2 (unit cost)\n";
    let plan = Plan::parse_ipc("p", text).unwrap();
    assert_eq!(plan.len(), 2);
    assert_eq!(plan.steps[1].args, ["b", "a"]);
    assert_eq!(plan.cost, Some(2.0));
    let again = Plan::parse_ipc("p", &plan.to_ipc()).unwrap();
    let names = |p: &Plan| p.steps.iter().map(|s| s.display()).collect::<Vec<_>>();
    assert_eq!(names(&again), names(&plan));
    let (_, line, col, _) = syntax(Plan::parse_ipc("p", "(move a b)\n  oops\n").unwrap_err());
    assert_eq!((line, col), (2, 3));
}

#[test]
fn validator_reports_first_failing_step_and_precondition() {
    let d = planner::parse_domain("d", DOMAIN).unwrap();
    let p = planner::parse_problem("p", "(define (problem p) (:domain d) (:objects a b c - block) (:init (clear a) (clear b) (clear c)) (:goal (and (on a b) (on b c))))", &d).unwrap();
    let plan = Plan::parse_ipc("plan", "(move b c)\n(move a b)\n(move c a)\n").unwrap();
    let r = planner::validate(&d, &p, &plan);
    let f = r.failure.unwrap();
    assert_eq!(r.steps_applied, 2);
    assert_eq!(
        f.to_string(),
        "step 3 (move c a): precondition (clear c) does not hold"
    );
}

#[test]
fn adl_features_solve_and_validate() {
    let d = "(define (domain adl) (:requirements :adl :numeric-fluents)
      (:types room ball)
      (:predicates (at ?b - ball ?r - room) (robot ?r - room) (lit ?r - room))
      (:functions (moves))
      (:action go :parameters (?from ?to - room)
        :precondition (and (robot ?from) (not (= ?from ?to)) (or (lit ?to) (exists (?b - ball) (at ?b ?to))))
        :effect (and (robot ?to) (not (robot ?from)) (increase (moves) 1)
                     (forall (?b - ball) (when (at ?b ?from) (and (at ?b ?to) (not (at ?b ?from)))))))
      (:action light :parameters (?r - room) :precondition (forall (?b - ball) (not (at ?b ?r)))
        :effect (lit ?r)))";
    let p = "(define (problem q) (:domain adl) (:objects r1 r2 r3 - room b1 - ball)
      (:init (robot r1) (at b1 r1) (= (moves) 0))
      (:goal (and (at b1 r3) (<= (moves) 4))))";
    let d = planner::parse_domain("adl.pddl", d).unwrap();
    let p = planner::parse_problem("q.pddl", p, &d).unwrap();
    for optimal in [false, true] {
        let out = planner::solve(
            &d,
            &p,
            &planner::SearchOptions {
                optimal,
                ..Default::default()
            },
        )
        .unwrap();
        let planner::Outcome::Plan(plan) = out else {
            panic!("{out:?}")
        };
        let r = planner::validate(&d, &p, &plan);
        assert!(r.is_valid(), "{:?}\n{}", r.failure, plan.to_ipc());
    }
}

#[test]
fn a_goal_needing_a_fact_nothing_restores_is_reported_unsolvable_at_once() {
    // `a` can be moved onto `b` only while `b` is clear, and nothing makes `b` clear again: each
    // move onto `b` must come after the other's goal, which the relaxation sees without search
    // (the exhausted search is tested in tests/symmetry.rs).
    let d = planner::parse_domain("d", DOMAIN).unwrap();
    let p = planner::parse_problem("p", "(define (problem p) (:domain d) (:objects a b c - block) (:init (clear a) (clear b) (clear c)) (:goal (and (on a b) (on c b))))", &d).unwrap();
    match planner::solve(&d, &p, &planner::SearchOptions::default()).unwrap() {
        planner::Outcome::Unsolvable(why) => assert!(why.contains("unreachable"), "{why}"),
        other => panic!("{other:?}"),
    }
    let optimal = planner::SearchOptions {
        optimal: true,
        ..Default::default()
    };
    match planner::solve(&d, &p, &optimal).unwrap() {
        planner::Outcome::Unsolvable(why) => assert!(why.contains("explored all"), "{why}"),
        other => panic!("{other:?}"),
    }
}

/// A blocks problem whose goal is `(clear a)` under `nots` negations, on line 2.
fn negated_goal(nots: usize) -> String {
    format!(
        "(define (problem p) (:domain d) (:objects a b - block) (:init (clear a) (clear b))\n\
         (:goal {}(clear a){}))",
        "(not ".repeat(nots),
        ")".repeat(nots)
    )
}

#[test]
fn a_goal_with_not_nested_100_000_deep_is_too_deep_at_the_first_list_past_the_limit() {
    let d = planner::parse_domain("d", DOMAIN).unwrap();
    let text = negated_goal(100_000);
    let e = planner::parse_problem("deep.pddl", &text, &d).unwrap_err();
    // `(define` and `(:goal` are levels 1 and 2, so the first `(not ` past the limit is the
    // (MAX_DEPTH - 1)th, after `(:goal ` (7 columns), each `(not ` five wide.
    let col = 7 + (planner::lexer::MAX_DEPTH - 2) * 5 + 1;
    match &e {
        PlanError::TooDeep {
            file, line, limit, ..
        } => assert_eq!(
            (file.as_str(), *line, *limit),
            ("deep.pddl", 2, planner::lexer::MAX_DEPTH)
        ),
        other => panic!("expected too deep, got {other}"),
    }
    assert!(
        e.to_string().starts_with(&format!(
            "deep.pddl:2:{col}: lists nest deeper than 512 levels"
        )),
        "{e}"
    );
}

#[test]
fn a_goal_nested_to_the_limit_parses_solves_and_validates() {
    // Every walk of the formula (grounding, search, validation) recurses once per level.
    let d = planner::parse_domain("d", DOMAIN).unwrap();
    let nots = planner::lexer::MAX_DEPTH - 3;
    let nots = nots - nots % 2;
    let p = planner::parse_problem("edge.pddl", &negated_goal(nots), &d).unwrap();
    let planner::Outcome::Plan(plan) =
        planner::solve(&d, &p, &planner::SearchOptions::default()).unwrap()
    else {
        panic!("(clear a) holds at the start");
    };
    assert!(planner::validate(&d, &p, &plan).is_valid());
    let past = negated_goal(planner::lexer::MAX_DEPTH - 1);
    let e = planner::parse_problem("edge.pddl", &past, &d).unwrap_err();
    assert!(matches!(e, PlanError::TooDeep { .. }), "{e}");
}

#[test]
fn a_flat_sum_of_100_000_terms_is_too_deep_once_folded() {
    let d = planner::parse_domain("d", DOMAIN).unwrap();
    let sum = |n: usize| {
        format!(
            "(define (problem p) (:domain d) (:objects a b - block) (:init (clear a))\n\
             (:goal (clear a)) (:metric minimize (+ {})))",
            "1 ".repeat(n)
        )
    };
    let e = planner::parse_problem("sum.pddl", &sum(100_000), &d).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("sum.pddl:2:37: arithmetic operations nest deeper than 512"),
        "{e}"
    );
    // n operands fold n - 1 levels deep over leaves of depth 1.
    planner::parse_problem("sum.pddl", &sum(planner::lexer::MAX_DEPTH), &d).unwrap();
    let e = planner::parse_problem("sum.pddl", &sum(planner::lexer::MAX_DEPTH + 1), &d);
    assert!(matches!(e, Err(PlanError::TooDeep { .. })), "{e:?}");
}
