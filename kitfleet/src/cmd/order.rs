//! `kitfleet order submit|list|status`: submit kit orders and follow them, through the
//! orchestrator's queryables.

use super::security;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Subcommand, ValueEnum};
use orchestrator::client::{self, ClientError};
use wire::msg;
use zenoh::Session;

use super::fleet_args::{FleetArgs, runtime};

/// Order commands.
#[derive(Subcommand)]
pub enum OrderCommand {
    /// Submit an order; print its id, or the reason it is refused (exit 1).
    Submit(SubmitArgs),
    /// Every order: design, priority, kits done of total, and how many kits are in each state.
    List(ListArgs),
    /// One order, one line per kit: index, state, cell, current action or reason; under a kit
    /// tried more than once, one line per attempt.
    Status(StatusArgs),
    /// The kit designs the fleet knows (the goals of kb-store's ontology), with their goal.
    Designs(DesignsArgs),
}

/// Arguments of `kitfleet order designs`.
#[derive(Args)]
pub struct DesignsArgs {
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// How urgent an order is.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum PriorityArg {
    /// In submission order.
    Normal,
    /// Ahead of every normal kit not yet started.
    High,
}

/// Arguments of `kitfleet order submit`.
#[derive(Args)]
pub struct SubmitArgs {
    /// The kit design, e.g. kit_design_a2b1c1.
    #[arg(long)]
    pub design: String,
    /// How many kits.
    #[arg(long, default_value_t = 1)]
    pub count: u32,
    /// normal or high.
    #[arg(long, value_enum, default_value = "normal")]
    pub priority: PriorityArg,
    /// When the kits are due, in seconds from now.
    #[arg(long, value_name = "SECS")]
    pub due_in: Option<u64>,
    /// When the kits are due, as Unix time in milliseconds: the same on every retry.
    #[arg(long, value_name = "MS", conflicts_with = "due_in")]
    pub due_at: Option<i64>,
    /// Names this submission so that it can be retried from any process: the same id again
    /// returns the first order's id and makes no new order, and the same id for another
    /// order is refused. Default: a new id per run. A retry must name the same due time, so
    /// it goes with `--due-at`, not `--due-in`.
    #[arg(
        long,
        value_name = "ID",
        conflicts_with = "due_in",
        value_parser = clap::builder::NonEmptyStringValueParser::new()
    )]
    pub request_id: Option<String>,
    /// Seconds to wait for the orchestrator's answer.
    #[arg(long, value_name = "SECS", default_value_t = 5)]
    pub timeout: u64,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Arguments of `kitfleet order list`.
#[derive(Args)]
pub struct ListArgs {
    /// Seconds to wait for the orchestrator's answer.
    #[arg(long, value_name = "SECS", default_value_t = 5)]
    pub timeout: u64,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Arguments of `kitfleet order status`.
#[derive(Args)]
pub struct StatusArgs {
    /// The order id `order submit` printed.
    pub id: String,
    /// Seconds to wait for the orchestrator's answer.
    #[arg(long, value_name = "SECS", default_value_t = 5)]
    pub timeout: u64,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Run an `order` subcommand.
pub fn run(cmd: OrderCommand) -> anyhow::Result<ExitCode> {
    let rt = runtime()?;
    match cmd {
        OrderCommand::Submit(a) => rt.block_on(submit(a)),
        OrderCommand::List(a) => rt.block_on(list(a)),
        OrderCommand::Status(a) => rt.block_on(status(a)),
        OrderCommand::Designs(a) => rt.block_on(designs(a)),
    }
}

async fn close(session: Session) -> anyhow::Result<()> {
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))
}

/// Print a client error the way operators read it; every one is exit 1.
fn failed(e: &ClientError) -> ExitCode {
    match e {
        ClientError::Refused { reason } => eprintln!("refused: {reason}"),
        other => return security::fail(&other.to_string()),
    }
    ExitCode::FAILURE
}

async fn submit(args: SubmitArgs) -> anyhow::Result<ExitCode> {
    let (keys, session) = args.fleet.open(security::operator()).await?;
    let priority = match args.priority {
        PriorityArg::Normal => msg::Priority::Normal,
        PriorityArg::High => msg::Priority::High,
    };
    let due_in_ms = args
        .due_in
        .map(|s| i64::try_from(s.saturating_mul(1000)).unwrap_or(i64::MAX));
    let due_at_ms = args
        .due_at
        .or(due_in_ms.map(|ms| sql_store::now_ms().saturating_add(ms)))
        .unwrap_or(0);
    let order = kit_order(&args.design, args.count, priority, due_at_ms);
    let timeout = Duration::from_secs(args.timeout);
    let request_id = args
        .request_id
        .unwrap_or_else(|| client::new_request_id(&session));
    let code = match client::submit_with_id(&session, &keys, order, &request_id, timeout).await {
        Ok(id) => {
            println!("{id}");
            ExitCode::SUCCESS
        }
        Err(e) => failed(&e),
    };
    close(session).await?;
    Ok(code)
}

/// The order `order submit` and the web console's operator send: `quantity` kits of
/// `design`, due at Unix `due_at_ms` (0: no due time).
pub fn kit_order(
    design: &str,
    quantity: u32,
    priority: msg::Priority,
    due_at_ms: i64,
) -> msg::KitOrder {
    msg::KitOrder {
        kit_design: design.to_string(),
        quantity,
        priority: priority as i32,
        due_at_ms,
        ..Default::default()
    }
}

async fn designs(args: DesignsArgs) -> anyhow::Result<ExitCode> {
    let (keys, session) = args.fleet.open(security::operator()).await?;
    let docs = kb_client::KbClient::new(session.clone(), keys)
        .ontology_list()
        .await;
    close(session).await?;
    let goals: Vec<msg::OntologyDocument> = docs?
        .into_iter()
        .filter(|d| d.kind() == msg::OntologyKind::Goal)
        .collect();
    if goals.is_empty() {
        eprintln!(
            "no kit design in kb-store's ontology: push a goal with `kitfleet ontology push GOAL.xml`"
        );
        return Ok(ExitCode::SUCCESS);
    }
    println!("{:<32} {:<32} VERSION", "DESIGN", "GOAL");
    for d in &goals {
        for design in &d.designs {
            println!("{design:<32} {:<32} {}", d.name, d.version);
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn phase(kit: &msg::KitState) -> msg::KitPhase {
    msg::KitPhase::try_from(kit.phase).unwrap_or(msg::KitPhase::Unspecified)
}

/// The state's name as the CLI shows it.
fn phase_name(p: msg::KitPhase) -> &'static str {
    match p {
        msg::KitPhase::Queued => "queued",
        msg::KitPhase::Assigned => "assigned",
        msg::KitPhase::Building => "building",
        msg::KitPhase::Built => "done",
        msg::KitPhase::Blocked => "blocked",
        msg::KitPhase::Failed => "failed",
        msg::KitPhase::Cancelled => "cancelled",
        msg::KitPhase::Unspecified => "unknown",
    }
}

fn priority_name(p: i32) -> &'static str {
    match msg::Priority::try_from(p) {
        Ok(msg::Priority::High) => "high",
        _ => "normal",
    }
}

/// The order table's rows: ORDER DESIGN PRIORITY DONE QUEUED ASSIGNED BUILDING BLOCKED FAILED.
fn table(listing: &msg::OrderListing) -> Vec<String> {
    let mut rows = vec![format!(
        "{:<8} {:<24} {:<8} {:>9} {:>6} {:>8} {:>8} {:>7} {:>6}",
        "ORDER",
        "DESIGN",
        "PRIORITY",
        "DONE",
        "QUEUED",
        "ASSIGNED",
        "BUILDING",
        "BLOCKED",
        "FAILED"
    )];
    for summary in &listing.orders {
        let order = summary.order.clone().unwrap_or_default();
        let count = |p: msg::KitPhase| summary.kits.iter().filter(|k| phase(k) == p).count();
        rows.push(format!(
            "{:<8} {:<24} {:<8} {:>9} {:>6} {:>8} {:>8} {:>7} {:>6}",
            order.order_id,
            order.kit_design,
            priority_name(order.priority),
            format!("{}/{}", count(msg::KitPhase::Built), summary.kits.len()),
            count(msg::KitPhase::Queued),
            count(msg::KitPhase::Assigned),
            count(msg::KitPhase::Building),
            count(msg::KitPhase::Blocked),
            count(msg::KitPhase::Failed),
        ));
    }
    rows
}

/// One line per kit: index, state, cell, and the current action, verification or reason.
fn kit_line(kit: &msg::KitState) -> String {
    let p = phase(kit);
    let cell = if kit.cell.is_empty() { "-" } else { &kit.cell };
    let detail = match p {
        msg::KitPhase::Building => kit.current_action.clone(),
        msg::KitPhase::Built if kit.verified => format!("verified{}", quality(kit)),
        msg::KitPhase::Built => "NOT verified".to_string(),
        _ => kit.reason.clone(),
    };
    format!(
        "{:>4}  {:<9} {:<16} {detail}",
        kit.kit_index,
        phase_name(p),
        cell
    )
    .trim_end()
    .to_string()
}

/// ARIAC's quality check in a few words: how many slots are good.
fn quality(kit: &msg::KitState) -> String {
    if kit.slots.is_empty() {
        return String::new();
    }
    format!(", {}/{} slots good", good_slots(kit), kit.slots.len())
}

/// How many slots of a kit's last check are good (ARIAC's quality check found nothing).
pub fn good_slots(kit: &msg::KitState) -> usize {
    kit.slots
        .iter()
        .filter(|s| s.issue() == msg::SlotIssue::None)
        .count()
}

/// Under a kit whose last check found a slot wrong, one line per such slot: the slot, its
/// SKU, and ARIAC's issue (missing, flipped, faulty part, wrong part type).
fn slot_lines(kit: &msg::KitState) -> Vec<String> {
    kit.slots
        .iter()
        .filter(|s| s.issue() != msg::SlotIssue::None)
        .map(|s| {
            let part = if s.part.is_empty() {
                String::new()
            } else {
                format!(" {}", s.part)
            };
            format!(
                "        slot {} ({}): {}{part}",
                s.slot,
                s.sku,
                cell_agent::buildkit::issue_name(s.issue())
            )
        })
        .collect()
}

/// Under a kit tried more than once, one line per attempt: number, outcome, cell, epoch, time,
/// reason; nothing for a kit built at its first try.
fn attempt_lines(kit: &msg::KitState) -> Vec<String> {
    if kit.attempts.len() < 2 {
        return Vec::new();
    }
    kit.attempts
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let outcome = match msg::KitPhase::try_from(a.outcome) {
                Ok(msg::KitPhase::Built) => "built",
                Ok(msg::KitPhase::Failed) => "failed",
                _ => "ended",
            };
            let reason = if a.reason.is_empty() {
                String::new()
            } else {
                format!(": {}", a.reason)
            };
            format!(
                "        attempt {}: {} on {} (epoch {}) at {}{reason}",
                i + 1,
                outcome,
                a.cell,
                a.epoch,
                orchestrator::breaker::clock(a.at_ms)
            )
        })
        .collect()
}

async fn list(args: ListArgs) -> anyhow::Result<ExitCode> {
    let (keys, session) = args.fleet.open(security::operator()).await?;
    let timeout = Duration::from_secs(args.timeout);
    let code = match client::list(&session, &keys, None, timeout).await {
        Ok(listing) => {
            if listing.orders.is_empty() {
                eprintln!("no orders yet");
            } else {
                for row in table(&listing) {
                    println!("{row}");
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => failed(&e),
    };
    close(session).await?;
    Ok(code)
}

async fn status(args: StatusArgs) -> anyhow::Result<ExitCode> {
    let (keys, session) = args.fleet.open(security::operator()).await?;
    let timeout = Duration::from_secs(args.timeout);
    let code = match client::list(&session, &keys, Some(&args.id), timeout).await {
        Ok(listing) => {
            for summary in &listing.orders {
                let order = summary.order.clone().unwrap_or_default();
                let done = summary
                    .kits
                    .iter()
                    .filter(|k| phase(k) == msg::KitPhase::Built)
                    .count();
                println!(
                    "order {}: {} x{} ({}), {done}/{} done",
                    order.order_id,
                    order.kit_design,
                    order.quantity,
                    priority_name(order.priority),
                    summary.kits.len()
                );
                for kit in &summary.kits {
                    println!("{}", kit_line(kit));
                    for line in slot_lines(kit).into_iter().chain(attempt_lines(kit)) {
                        println!("{line}");
                    }
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => failed(&e),
    };
    close(session).await?;
    Ok(code)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kit(index: u32, phase: msg::KitPhase, cell: &str) -> msg::KitState {
        msg::KitState {
            kit_index: index,
            phase: phase as i32,
            cell: cell.into(),
            ..Default::default()
        }
    }

    #[test]
    fn the_table_counts_kits_per_state() {
        let listing = msg::OrderListing {
            orders: vec![msg::OrderSummary {
                order: Some(msg::KitOrder {
                    order_id: "7".into(),
                    kit_design: "kit_design_a2b1c1".into(),
                    quantity: 3,
                    priority: msg::Priority::High as i32,
                    ..Default::default()
                }),
                kits: vec![
                    kit(0, msg::KitPhase::Built, "c1"),
                    kit(1, msg::KitPhase::Building, "c2"),
                    kit(2, msg::KitPhase::Queued, ""),
                ],
            }],
            error: String::new(),
        };
        let rows = table(&listing);
        assert_eq!(rows.len(), 2);
        let cols: Vec<&str> = rows[1].split_whitespace().collect();
        assert_eq!(
            cols,
            [
                "7",
                "kit_design_a2b1c1",
                "high",
                "1/3",
                "1",
                "0",
                "1",
                "0",
                "0"
            ]
        );
    }

    #[test]
    fn a_kit_line_says_where_and_why() {
        let mut k = kit(2, msg::KitPhase::Building, "c2");
        k.current_action = "take-part".into();
        assert_eq!(kit_line(&k), "   2  building  c2               take-part");
        let mut k = kit(3, msg::KitPhase::Blocked, "");
        k.reason = "no cell can build it now".into();
        assert!(kit_line(&k).contains("blocked   -"), "{}", kit_line(&k));
        assert!(kit_line(&k).ends_with("no cell can build it now"));
        let mut k = kit(0, msg::KitPhase::Built, "c1");
        k.verified = true;
        assert!(kit_line(&k).ends_with("c1               verified"));
    }

    fn attempt(cell: &str, epoch: u64, outcome: msg::KitPhase, reason: &str) -> msg::KitAttempt {
        msg::KitAttempt {
            cell: cell.into(),
            epoch,
            outcome: outcome as i32,
            reason: reason.into(),
            at_ms: ((20 * 60 + 31) * 60 + 5) * 1000,
        }
    }

    #[test]
    fn attempts_are_listed_only_for_a_kit_tried_more_than_once() {
        let mut k = kit(0, msg::KitPhase::Built, "c2");
        k.attempts = vec![attempt("c2", 1, msg::KitPhase::Built, "")];
        assert!(attempt_lines(&k).is_empty());
        k.attempts.insert(
            0,
            attempt("c1", 1, msg::KitPhase::Failed, "dropped part_a_1"),
        );
        k.attempts[1].epoch = 2;
        assert_eq!(
            attempt_lines(&k),
            [
                "        attempt 1: failed on c1 (epoch 1) at 20:31:05 UTC: dropped part_a_1",
                "        attempt 2: built on c2 (epoch 2) at 20:31:05 UTC",
            ]
        );
    }

    #[test]
    fn a_kit_lists_its_bad_slots_and_counts_its_good_ones() {
        let slot = |name: &str, issue: msg::SlotIssue| msg::SlotQuality {
            slot: name.into(),
            sku: "sku_c".into(),
            part: "part_c_1".into(),
            issue: issue as i32,
            offset_m: 0.0,
        };
        let k = msg::KitState {
            phase: msg::KitPhase::Built as i32,
            verified: true,
            slots: vec![
                slot("a_1", msg::SlotIssue::None),
                slot("c_1", msg::SlotIssue::FlippedPart),
            ],
            ..Default::default()
        };
        assert!(
            kit_line(&k).ends_with("verified, 1/2 slots good"),
            "{}",
            kit_line(&k)
        );
        assert_eq!(
            slot_lines(&k),
            vec!["        slot c_1 (sku_c): flipped part part_c_1".to_string()]
        );
    }
}
