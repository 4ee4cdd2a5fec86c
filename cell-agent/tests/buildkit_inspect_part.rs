//! Section 3.4's new action with no code change: a test writes a skill document defining
//! `inspect-part` and `part-is-inspected` from existing primitives, loads it into a running
//! agent, and the agent builds a kit whose plan contains inspect-part, verified.

mod common;

use std::sync::Arc;

use cell_agent::buildkit::BuildKitConfig;
use common::*;
use sim_cell::FaultPlan;
use wire::msg::EventPhase;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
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
    let Built { steps, report, .. } = built(outcome, &rig.events);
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

/// The running agent's skill set is swapped through its handle between two kits, as a fleet
/// link does: the first kit is planned with the shipped set, the second (after the finished
/// kit ships and the cell is restocked) with inspect-part in it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_skill_set_swapped_between_kits_plans_the_next_kit_with_inspect_part() {
    let mut rig = rig(
        "kittingInstancesInit1.xml",
        FaultPlan::default(),
        skills(&[]),
        BuildKitConfig::default(),
    )
    .await;
    let first = rig.agent.build_kit(&job("kittingInstancesGoal1.xml")).await;
    let Built { steps, report, .. } = built(first, &rig.events);
    assert!(report.complete(), "{report:#?}");
    assert!(
        !steps.iter().any(|s| s.action == "inspect-part"),
        "the shipped set has no inspection: {steps:#?}"
    );
    let first_hash = rig.events.events()[0].skill_set_hash.clone();

    // The new set arrives through the handle, not through the agent's own API.
    let handle = rig.agent.skill_handle();
    let pushed = {
        let current = handle.read().expect("skill handle").clone();
        let doc = ontology::skill::parse_str("inspect-part.xml", &inspect_part_document())
            .expect("parses");
        current.with(doc).expect("merges")
    };
    *handle.write().expect("skill handle") = Arc::new(pushed);

    rig.sim
        .ship_and_restock()
        .expect("the kit ships and the cell is restocked");
    let seen = rig.events.events().len();
    let mut second_job = job("kittingInstancesGoal1.xml");
    second_job.kit_index = 1;
    let second = rig.agent.build_kit(&second_job).await;
    let Built { steps, report, .. } = built(second, &rig.events);
    assert!(report.complete(), "{report:#?}");
    let inspections = steps.iter().filter(|s| s.action == "inspect-part").count();
    let placements = steps.iter().filter(|s| s.action == "place-part").count();
    assert!(inspections >= 1, "{steps:#?}");
    assert!(
        inspections >= placements,
        "every placed part inspected: {steps:#?}"
    );
    let events = rig.events.events().split_off(seen);
    assert!(events.iter().all(|e| e.kit_index == 1));
    assert!(
        events.iter().all(|e| e.skill_set_hash != first_hash),
        "the second kit's events name the new set"
    );
    assert!(events.iter().any(|e| {
        e.action == "inspect-part"
            && e.phase == EventPhase::Effect as i32
            && e.predicates
                .iter()
                .any(|p| p.predicate == "part-is-inspected" && p.holds)
    }));
}

/// The shipped inspect-part document's text.
fn inspect_part_document() -> String {
    std::fs::read_to_string(ontology::skill::shipped_dir().join("extra/inspect-part.xml"))
        .expect("the document")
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
