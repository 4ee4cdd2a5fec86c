//! Hostile sizes at kb-store's doors, on real Zenoh and SQLite: an oversized plan request and
//! skill push get a clear refusal naming the limit, and kb-store answers a normal request
//! after; past its planner slots and queue, a plan asker is told "busy" at once; past a
//! queryable's queries in flight or an asker's rate, a query is refused at once and other
//! askers are still served.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use common::*;
use kb_client::{KbClient, PlanClient};
use kb_store::plan_jobs::SolveHook;
use kb_store::{KbServer, ServeOptions, Store};
use wire::admission::GateLimits;
use wire::limits::{MAX_WORKSTATION_BYTES, MessageKind};
use wire::msg;

const DESIGN: &str = "kit_design_a2b1c1";

fn init1() -> String {
    std::fs::read_to_string(nist_ws("kittingInstancesInit1.xml")).unwrap()
}

/// A plan of the normal request, proving kb-store still serves.
async fn still_plans(plans: &PlanClient) {
    let plan = within(
        "a normal plan",
        plans.plan_for_workstation("c1", DESIGN, &init1(), ""),
    )
    .await
    .unwrap();
    assert!(!plan.steps.is_empty());
}

async fn refusal(plans: &PlanClient, xml: &str) -> String {
    let got = within(
        "a refusal",
        plans.plan_for_workstation("c1", DESIGN, xml, ""),
    )
    .await;
    match got {
        Err(kb_client::ClientError::Refused { reason, .. }) => reason,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn oversized_plan_requests_and_pushes_are_refused_and_kb_store_keeps_serving() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("limits");
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, &sqlite_url(dir.path())).await;
    let cell = connector(&endpoint).await;
    let plans = PlanClient::new(cell.clone(), keys.clone()).with_timeout(WAIT);

    // 700 KB of nested elements: under the size limit, so the parser's depth limit refuses it.
    let nested = format!("{}{}", "<a>".repeat(120_000), "</a>".repeat(120_000));
    assert!(nested.len() > 700_000);
    let why = refusal(&plans, &nested).await;
    assert!(why.contains("workstation"), "{why}");
    still_plans(&plans).await;

    // 5 MiB is over the request's limit: refused before decoding, naming kind and limit.
    let big = "x".repeat(5 * 1024 * 1024);
    let why = refusal(&plans, &big).await;
    assert!(why.contains("PlanRequest"), "{why}");
    let limit = MessageKind::PlanRequest.max_bytes().to_string();
    assert!(why.contains(&limit), "{why}");
    // Just over the field's cap, under the message's: the field is named.
    let why = refusal(&plans, &"x".repeat(MAX_WORKSTATION_BYTES + 1)).await;
    assert!(why.contains("workstation_xml"), "{why}");
    still_plans(&plans).await;

    // 20 MiB of empty sources: refused before decoding, with the limit named.
    let push = msg::SkillPush {
        sources: vec![msg::SkillSource::default(); 10 * 1024 * 1024],
        origin: "flood".into(),
        ..Default::default()
    };
    assert!(msg::encode(&push).len() >= 20 * 1024 * 1024);
    let client = KbClient::new(cell.clone(), keys.clone()).with_timeout(WAIT);
    let reply = within("the push refusal", client.push(&push))
        .await
        .unwrap();
    let errors = rejected(&reply);
    let text = &errors[0].message;
    assert!(text.contains("SkillPush"), "{text}");
    assert!(
        text.contains(&MessageKind::SkillPush.max_bytes().to_string()),
        "{text}"
    );
    // Few bytes, too many files: the count cap refuses it.
    let many = msg::SkillPush {
        sources: vec![msg::SkillSource::default(); 1000],
        origin: "flood".into(),
        ..Default::default()
    };
    let reply = within("the count refusal", client.push(&many))
        .await
        .unwrap();
    assert!(rejected(&reply)[0].message.contains("sources"), "{reply:?}");
    let list = within("a skill list", client.list()).await.unwrap();
    assert!(!list.is_empty());
    still_plans(&plans).await;

    kb.stop().await;
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}

/// A kb-store with one planner slot and one place in the queue, whose plan jobs wait for
/// `release`.
async fn held_kb(
    session: &zenoh::Session,
    keys: &wire::FleetKeys,
    url: &str,
    admission: GateLimits,
) -> (KbServer, Arc<AtomicBool>) {
    let store = Store::open(url).await.unwrap();
    kb_store::server::register_dir(&store, &workstations_dir())
        .await
        .unwrap();
    let release = Arc::new(AtomicBool::new(false));
    let held = Arc::clone(&release);
    let options = ServeOptions {
        plan_slots: 1,
        plan_queue: 1,
        solve_hook: Some(SolveHook(Arc::new(move || {
            while !held.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(10));
            }
        }))),
        admission,
        ..ServeOptions::default()
    };
    let kb = KbServer::start(session.clone(), keys.clone(), store, options)
        .await
        .unwrap();
    (kb, release)
}

/// Ask for two plans of a held kb-store with one slot and one place in its queue, and wait
/// until one runs and the other waits.
async fn two_held_plans(
    kb: &KbServer,
    plans: &PlanClient,
) -> [tokio::task::JoinHandle<Result<msg::PlanReply, kb_client::ClientError>>; 2] {
    let ask = || {
        let plans = plans.clone();
        tokio::spawn(async move { plans.plan_for_workstation("c1", DESIGN, &init1(), "").await })
    };
    let first = ask();
    until_load(kb, (1, 0)).await;
    let second = ask();
    until_load(kb, (1, 1)).await;
    [first, second]
}

/// Releases held plan jobs when dropped: a failed test must not leave its runtime waiting
/// for a held thread.
struct Release(Arc<AtomicBool>);

impl Drop for Release {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// Wait until kb-store has `load` (running, waiting) plan jobs.
async fn until_load(kb: &KbServer, load: (usize, usize)) {
    within("the plan load", async {
        while kb.plan_load() != load {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    })
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn past_its_planner_slots_and_queue_kb_store_answers_busy() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("limits-busy");
    let (kb_session, endpoint) = listener().await;
    let (kb, release) = held_kb(
        &kb_session,
        &keys,
        &sqlite_url(dir.path()),
        GateLimits::default(),
    )
    .await;
    let _release_on_failure = Release(Arc::clone(&release));
    let cell = connector(&endpoint).await;
    let plans = PlanClient::new(cell.clone(), keys.clone()).with_timeout(WAIT);

    let [first, second] = two_held_plans(&kb, &plans).await;
    let why = refusal(&plans, &init1()).await;
    assert_eq!(why, "busy: 1 plan jobs running, 1 waiting; try again");

    release.store(true, Ordering::Relaxed);
    for asked in [first, second] {
        let plan = within("a held plan", asked).await.unwrap().unwrap();
        assert!(!plan.steps.is_empty());
    }
    until_load(&kb, (0, 0)).await;
    kb.stop().await;
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_job_whose_asker_has_gone_is_cancelled_and_stores_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("limits-gone");
    let (kb_session, endpoint) = listener().await;
    let (kb, release) = held_kb(
        &kb_session,
        &keys,
        &sqlite_url(dir.path()),
        GateLimits::default(),
    )
    .await;
    let _release_on_failure = Release(Arc::clone(&release));
    let cell = connector(&endpoint).await;
    let impatient =
        PlanClient::new(cell.clone(), keys.clone()).with_timeout(Duration::from_millis(300));

    let got = within(
        "the impatient asker",
        impatient.plan_for_workstation("c1", DESIGN, &init1(), ""),
    )
    .await;
    // Zenoh ends the get with a "Timeout" error reply, or no reply at all.
    assert!(got.is_err(), "{got:?}");
    until_load(&kb, (1, 0)).await;
    // Past the asker's wait on kb-store's side too (it started counting on receipt), so the
    // job's cancel flag is set before the planner starts.
    tokio::time::sleep(Duration::from_secs(2)).await;
    release.store(true, Ordering::Relaxed);
    until_load(&kb, (0, 0)).await;
    assert_eq!(
        kb.store().plan_count().await.unwrap(),
        0,
        "a cancelled job stores no plan"
    );
    still_plans(&PlanClient::new(cell.clone(), keys.clone()).with_timeout(WAIT)).await;
    kb.stop().await;
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn past_a_queryables_queries_in_flight_a_query_is_busy_and_past_its_rate_an_asker_is_held_back()
 {
    let dir = tempfile::tempdir().unwrap();
    let keys = keys("limits-admission");
    let (kb_session, endpoint) = listener().await;
    let limits = GateLimits {
        in_flight: 2,
        per_second: 4.0,
        burst: 4.0,
        askers: 16,
    };
    let (kb, release) = held_kb(&kb_session, &keys, &sqlite_url(dir.path()), limits).await;
    let _release_on_failure = Release(Arc::clone(&release));
    let cell = connector(&endpoint).await;
    let plans = PlanClient::new(cell.clone(), keys.clone()).with_timeout(WAIT);

    // Two held plans fill the plan queryable's two places: a third is refused before it waits.
    let [first, second] = two_held_plans(&kb, &plans).await;
    let why = refusal(&plans, &init1()).await;
    assert_eq!(
        why,
        format!(
            "busy: 2 queries in flight on {}; try again",
            keys.plans_all()
        )
    );
    release.store(true, Ordering::Relaxed);
    for asked in [first, second] {
        within("a held plan", asked).await.unwrap().unwrap();
    }

    // One asker listing in a loop is held to its rate; another asker is served meanwhile.
    let flooder = KbClient::new(cell.clone(), keys.clone());
    let mut limited = None;
    for _ in 0..40 {
        match within("a list", flooder.list()).await {
            Ok(_) => {}
            Err(kb_client::ClientError::Refused { reason, .. }) => {
                limited = Some(reason);
                break;
            }
            Err(e) => panic!("{e}"),
        }
    }
    let reason = limited.expect("40 lists in a row from one asker were never rate limited");
    assert!(
        reason.starts_with("rate limited: asker ") && reason.contains("try again in"),
        "{reason}"
    );
    let operator = connector(&endpoint).await;
    let other = KbClient::new(operator.clone(), keys.clone());
    within("another asker's list", other.list()).await.unwrap();
    // And the flooder, once it slows down, is served again.
    tokio::time::sleep(Duration::from_millis(600)).await;
    within("the flooder's list after a pause", flooder.list())
        .await
        .unwrap();

    kb.stop().await;
    operator.close().await.unwrap();
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}
