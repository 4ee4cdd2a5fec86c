//! A real agent on the fleet: kb-store (SQLite tempfile) on the rig's loopback Zenoh pair
//! serves the shipped set with a new version of the cell-geometry document pushed, the FleetLink swaps it into
//! the agent's handle, and the agent builds NIST's a2b1c1 kit with it.

mod common;

use cell_agent::buildkit::BuildKitConfig;
use cell_agent::fleet::FleetLink;
use common::*;
use kb_store::{KbServer, ServeOptions, Store};
use ontology::skill::SkillSet;
use sim_cell::FaultPlan;
use wire::{FleetKeys, msg};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_agent_builds_a_kit_with_the_set_kb_store_served() {
    // The agent starts with an empty set: everything it knows comes from kb-store.
    let mut rig = rig(
        "kittingInstancesInit1.xml",
        FaultPlan::default(),
        SkillSet::default(),
        BuildKitConfig::default(),
    )
    .await;
    let keys = FleetKeys::new("fleet-agent").unwrap();
    let (kb_session, cell_session) = (rig._sessions.0.clone(), rig._sessions.1.clone());
    let url = format!("sqlite://{}", rig._dir.path().join("kb.db").display());
    let kb = KbServer::start(
        kb_session.clone(),
        keys.clone(),
        Store::open(&url).await.unwrap(),
        ServeOptions::default(),
    )
    .await
    .unwrap();
    let reply = kb
        .push(&msg::SkillPush {
            sources: vec![msg::SkillSource {
                file: "cell-geometry.xml".into(),
                // A new version: the seeded store already holds the shipped text.
                xml: cell_geometry()
                    .replace("<SkillDocument", "<!-- version 2 -->\n<SkillDocument"),
            }],
            origin: "fleet-agent-test".into(),
            ..Default::default()
        })
        .await;
    assert!(
        matches!(
            reply.outcome,
            Some(msg::skill_push_reply::Outcome::Accepted(_))
        ),
        "{reply:?}"
    );
    let served = kb.current().await;

    let link = FleetLink::start(&cell_session, &keys, "cell-1", rig.agent.skill_handle())
        .await
        .unwrap();
    let mut applied = link.watch_applied();
    tokio::time::timeout(TIMEOUT, applied.wait_for(|s| s.is_some()))
        .await
        .expect("kb-store's set reaches the cell")
        .unwrap();
    assert_eq!(link.applied().unwrap().hash, served.hash);
    let in_agent = rig.agent.skills();
    assert_eq!(
        in_agent.hashes().len(),
        served.documents.len(),
        "the agent holds kb-store's documents"
    );

    let outcome = rig.agent.build_kit(&job("kittingInstancesGoal1.xml")).await;
    built(outcome, &rig.events);
    link.close().await.unwrap();
    kb.stop().await;
}
