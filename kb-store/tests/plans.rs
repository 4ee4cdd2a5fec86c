//! The plan queryable on NIST's a2b1c1 (kittingInstancesInit1.xml to Goal1) with the shipped
//! skills: planned on demand, then served from the library, then re-planned after a push.

mod common;

use common::*;
use kb_client::PlanClient;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a2b1c1_is_planned_then_served_from_the_library_then_replanned_after_a_skill_change() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("plans");
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, &sqlite_url(dir.path())).await;
    let cell = connector(&endpoint).await;
    let plans = PlanClient::new(cell.clone(), keys.clone());
    let init = std::fs::read_to_string(nist_ws("kittingInstancesInit1.xml")).unwrap();
    let design = "kit_design_a2b1c1";
    let ask = |hash: String| {
        let plans = plans.clone();
        let init = init.clone();
        async move { plans.plan_for_workstation("c1", design, &init, &hash).await }
    };

    let first = within("a planned plan", ask(String::new())).await.unwrap();
    assert!(!first.from_library);
    let actions: Vec<&str> = first.steps.iter().map(|s| s.action.as_str()).collect();
    assert_eq!(
        actions.iter().filter(|a| **a == "place-part").count(),
        4,
        "{actions:?}"
    );
    assert!(actions.contains(&"place-kit"), "{actions:?}");
    assert_eq!(first.skill_set_hash, kb.current().await.hash);

    let second = within("a library plan", ask(String::new())).await.unwrap();
    assert!(second.from_library);
    assert_eq!(second.steps, first.steps);

    let reply = kb
        .push(&push_of(&[(
            "inspect-part.xml",
            shipped("extra/inspect-part.xml"),
        )]))
        .await;
    accepted(&reply);
    let third = within("a re-planned plan", ask(String::new()))
        .await
        .unwrap();
    assert!(
        !third.from_library,
        "the skill change invalidates the library's plan"
    );
    assert_ne!(third.skill_set_hash, first.skill_set_hash);
    let actions: Vec<&str> = third.steps.iter().map(|s| s.action.as_str()).collect();
    assert!(actions.contains(&"inspect-part"), "{actions:?}");

    // A cell still on the old set gets the old set's plan, never one using skills it lacks.
    let old = within("the old set's plan", ask(first.skill_set_hash.clone()))
        .await
        .unwrap();
    assert!(old.from_library);
    assert_eq!(old.steps, first.steps);
    assert_eq!(kb.store().plan_count().await.unwrap(), 2);

    // An unknown design and an unknown skill set are refused with a reason.
    let err = plans
        .plan_for_workstation("c1", "kit_design_none", &init, "")
        .await
        .unwrap_err();
    assert!(err.to_string().contains("kit_design_none"), "{err}");
    let err = within("refusal", ask("0".repeat(64))).await.unwrap_err();
    assert!(err.to_string().contains("unknown skill set"), "{err}");
    kb.stop().await;
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}
