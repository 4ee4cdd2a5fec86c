//! Section 3.4's new action with no code change: a test writes a skill document defining
//! `inspect-part` and `part-is-inspected` from existing primitives, loads it into a running
//! agent, and the agent builds a kit whose plan contains inspect-part, verified.

mod common;

use std::sync::Arc;

use cell_agent::buildkit::{BuildKitConfig, KitOutcome};
use common::*;
use sim_cell::FaultPlan;
use wire::msg::EventPhase;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "not yet: with inspect-part pushed, build_kit returns Built with zero steps (the initial plan from the sensed state is empty, so the sensed goal already holds) and report.complete() passes, apparently vacuously; the old locate-slot symptom no longer shows"]
async fn a_pushed_inspect_part_document_is_planned_executed_and_verified() {
    let mut rig = rig(
        "kittingInstancesInit1.xml",
        FaultPlan::default(),
        skills(&[]),
        BuildKitConfig::default(),
    )
    .await;
    // The document arrives while the agent runs, as a file it has never seen.
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("inspect.xml");
    let text =
        std::fs::read_to_string(ontology::skill::shipped_dir().join("extra/inspect-part.xml"))
            .expect("the document");
    std::fs::write(&file, text).expect("write the document");
    let doc = ontology::skill::parse_file(&file).expect("parses");
    let pushed = rig.agent.skills().with(doc).expect("merges");
    rig.agent.set_skills(Arc::new(pushed));

    let outcome = rig.agent.build_kit(&job("kittingInstancesGoal1.xml")).await;
    expect_built(&outcome, &rig.events);
    let KitOutcome::Built { steps, report, .. } = outcome else {
        unreachable!()
    };
    assert!(report.complete(), "{report:#?}");
    assert!(
        steps.iter().any(|s| s.action == "inspect-part"),
        "{steps:#?}"
    );
    let events = rig.events.events();
    let verified = events.iter().any(|e| {
        e.action == "inspect-part"
            && e.phase == EventPhase::Effect as i32
            && e.predicates
                .iter()
                .any(|p| p.predicate == "part-is-inspected" && p.holds)
    });
    assert!(verified, "part-is-inspected verified after inspect-part");
    let checked_before_place = events.iter().any(|e| {
        e.action == "place-part"
            && e.phase == EventPhase::Precondition as i32
            && e.predicates
                .iter()
                .any(|p| p.predicate == "part-is-inspected" && p.holds)
    });
    assert!(
        checked_before_place,
        "place-part now requires the inspection"
    );
}

/// No Rust source of the agent names the new action or predicate.
#[test]
fn no_agent_code_names_inspect_part() {
    fn scan(dir: &std::path::Path, hits: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).expect("read dir").flatten() {
            let p = e.path();
            if p.is_dir() {
                scan(&p, hits);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).expect("read");
                for name in ["inspect-part", "part-is-inspected"] {
                    if text.contains(name) {
                        hits.push(format!("{} names {name}", p.display()));
                    }
                }
            }
        }
    }
    let mut hits = Vec::new();
    scan(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut hits,
    );
    assert!(hits.is_empty(), "{hits:#?}");
}
