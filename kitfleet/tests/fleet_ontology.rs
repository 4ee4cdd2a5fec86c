//! The ontology on the bus, with real processes: cells given only `--cell` and `--crcl` take
//! their workstation and kit designs from kb-store, a kit design pushed to a running fleet is
//! ordered and built with no restart, and an invalid push is refused and stores nothing.

mod common;

use std::time::Duration;

use common::{DESIGN, Fleet, nist_file, path, text};

/// Init1 cut short: malformed XML, with a position.
fn broken_file(fleet: &Fleet) -> String {
    let init = std::fs::read_to_string(nist_file("kittingInstancesInit1.xml")).unwrap();
    let bad = fleet.dir.path().join("bad.xml");
    std::fs::write(&bad, &init[..init.len() / 2]).unwrap();
    path(&bad)
}

/// `ontology push FILES... [--cell ID]`, which must succeed.
async fn push(fleet: &Fleet, files: &[&str], cell: Option<&str>) -> String {
    let mut args = vec!["ontology", "push"];
    args.extend(files);
    if let Some(c) = cell {
        args.extend(["--cell", c]);
    }
    let out = fleet.run(&args).await;
    assert!(out.status.success(), "{}", text(&out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `ontology list`'s rows (without the header).
async fn listed(fleet: &Fleet) -> Vec<String> {
    let out = fleet.run(&["ontology", "list"]).await;
    assert!(out.status.success(), "{}", text(&out));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cell_with_only_its_id_builds_from_kb_stores_ontology_and_a_bad_push_stores_nothing() {
    let mut fleet = Fleet::start_kb_router().await;
    let (init, goal) = (
        path(&nist_file("kittingInstancesInit1.xml")),
        path(&nist_file("kittingInstancesGoal1.xml")),
    );
    let pushed = push(&fleet, &[&init], Some("cell-1")).await;
    assert!(pushed.contains("kittingInstancesInit1 v1"), "{pushed}");
    assert!(pushed.contains("cells cell-1"), "{pushed}");

    // (c) One good file and one bad one: refused at the bad file's position, nothing stored.
    let bad = broken_file(&fleet);
    let before = listed(&fleet).await;
    let out = fleet.run(&["ontology", "push", &goal, &bad]).await;
    assert!(!out.status.success(), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let located = stderr.lines().any(|l| {
        let rest = l.strip_prefix(&format!("{bad}:")).unwrap_or("");
        let mut parts = rest.splitn(3, ':');
        let line = parts.next().and_then(|p| p.parse::<u32>().ok());
        let col = parts.next().and_then(|p| p.parse::<u32>().ok());
        line.is_some_and(|l| l > 0) && col.is_some_and(|c| c > 0)
    });
    assert!(located, "no {bad}:line:col: error in\n{stderr}");
    assert_eq!(
        listed(&fleet).await,
        before,
        "the refused push changed the stored set"
    );

    // (a) Goal1 pushed, then a cell given only --cell and --crcl builds a kit from them.
    let pushed = push(&fleet, &[&goal], None).await;
    assert!(pushed.contains(&format!("designs {DESIGN}")), "{pushed}");
    fleet.start_orchestrator_without_designs("orchestrator");
    fleet.start_cell_from_ontology(1, "100").await;
    fleet.submit_accepted(1).await;
    fleet.all_built(1).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_kit_design_pushed_to_a_running_fleet_is_ordered_and_built() {
    let mut fleet = Fleet::start_kb_router().await;
    let init = path(&nist_file("kittingInstancesInit1.xml"));
    push(&fleet, &[&init], Some("cell-1")).await;
    fleet.start_orchestrator_without_designs("orchestrator");
    fleet.start_cell_from_ontology(1, "100").await;
    // The cell is up (and knows no design) before the design exists.
    let alive = fleet.keys.alive_cell("cell-1").unwrap();
    fleet
        .wait_until("cell-1's token", Duration::from_secs(60), async || {
            let replies = fleet.session.liveliness().get(&alive).await.ok()?;
            replies.recv_async().await.ok().map(drop)
        })
        .await;
    let out = fleet.run(&["order", "submit", "--design", DESIGN]).await;
    assert!(!out.status.success(), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("knows no design"),
        "{}",
        text(&out)
    );

    let goal = path(&nist_file("kittingInstancesGoal1.xml"));
    push(&fleet, &[&goal], None).await;
    let designs = fleet.run(&["order", "designs"]).await;
    assert!(
        String::from_utf8_lossy(&designs.stdout).contains(DESIGN),
        "{}",
        text(&designs)
    );
    fleet.submit_accepted(1).await;
    fleet.all_built(1).await;
}
