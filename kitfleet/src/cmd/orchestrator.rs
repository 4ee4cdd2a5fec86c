//! `kitfleet orchestrator serve`: the orchestrator service on the fleet.
//!
//! Besides the designs of `--designs` files, it takes orders for every kit design of
//! kb-store's ontology, learning each one pushed while it runs (an [`OntologyFeed`] feeding
//! [`Orchestrator::add_designs`]); a `--designs` file's design wins over kb-store's.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Subcommand};
use kb_client::{Catalog, OntologyFeed};
use orchestrator::service::{Orchestrator, OrchestratorConfig};
use orchestrator::store::Store;
use orchestrator::{KitDesign, PolicyName};

use super::admission_args::AdmissionArgs;
use super::failure_args::FailureArgs;
use super::fleet_args::{FleetArgs, runtime, shutdown};

/// Orchestrator commands.
#[derive(Subcommand)]
pub enum OrchestratorCommand {
    /// Serve the orders queryable and assign kits across the fleet's cells until interrupted.
    Serve(ServeArgs),
}

/// `kitfleet orchestrator serve`.
#[derive(Args)]
pub struct ServeArgs {
    /// The order store: a SQLite file path or `sqlite:` URL (created if missing), or a
    /// `postgres://` URL.
    #[arg(long, value_name = "URL", default_value = "kitfleet-orders.sqlite")]
    pub db: String,
    /// NIST goal workstation files whose kit designs the orchestrator takes orders for, e.g.
    /// kittingInstancesGoal1.xml (kit_design_a2b1c1); besides these, every kit design of
    /// kb-store's ontology, as it is pushed.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    pub designs: Vec<PathBuf>,
    /// Milliseconds between re-puts of an assignment a cell has not yet started.
    #[arg(long, value_name = "MS", default_value_t = 500)]
    pub redispatch_ms: u64,
    /// The most kits one order may ask for; a larger order is refused and nothing written.
    #[arg(long, value_name = "N", default_value_t = orchestrator::service::MAX_ORDER_QUANTITY)]
    pub max_order_quantity: u32,
    /// Which eligible cell takes a kit: `quickest-finish` (the paper's cost function) or
    /// `round-robin` (each kit to the next cell that can take it).
    #[arg(long, value_name = "POLICY", default_value = "quickest-finish", value_parser = policy)]
    pub policy: PolicyName,
    /// Bounds on the queries the orchestrator takes.
    #[command(flatten)]
    pub admission: AdmissionArgs,
    /// Attempts per kit and the cells' circuit breaker.
    #[command(flatten)]
    pub failures: FailureArgs,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// The kit designs of `catalog`, but those `local` (the `--designs` files) names.
fn designs_of(catalog: &Catalog, local: &[String]) -> Vec<KitDesign> {
    catalog
        .designs
        .keys()
        .filter(|d| !local.contains(d))
        .filter_map(|d| {
            let goal = catalog.goal(d)?;
            KitDesign::from_workstation(goal, d)
                .inspect_err(|e| tracing::warn!("kit design {d} of kb-store: {e}"))
                .ok()
        })
        .collect()
}

/// Add every kit design of each catalog the feed yields, until the feed stops.
async fn learn_designs(feed: OntologyFeed, orchestrator: &Orchestrator, local: Vec<String>) {
    let mut catalogs = feed.subscribe();
    while catalogs.changed().await.is_ok() {
        let Some(catalog) = catalogs.borrow_and_update().clone() else {
            continue;
        };
        let learned = orchestrator.add_designs(designs_of(&catalog, &local)).await;
        if !learned.is_empty() {
            println!(
                "orchestrator: kit design(s) from kb-store: {}",
                learned.join(", ")
            );
        }
    }
    // The feed ended (its session closed): keep serving what is known.
    std::future::pending::<()>().await;
}

/// Run an `orchestrator` subcommand.
pub fn run(cmd: OrchestratorCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        OrchestratorCommand::Serve(args) => runtime()?.block_on(serve(args)),
    }
}

async fn serve(args: ServeArgs) -> anyhow::Result<ExitCode> {
    let designs = KitDesign::from_files(&args.designs)?;
    let store = Store::open(&args.db)
        .await
        .with_context(|| format!("opening the order store {}", args.db))?;
    let security = args.fleet.security(trust::Identity::Orchestrator)?;
    let (keys, session) = args
        .fleet
        .open_service(wire::HostRole::Client, &security)
        .await?;
    let config = OrchestratorConfig {
        redispatch: std::time::Duration::from_millis(args.redispatch_ms.max(1)),
        failures: args.failures.policy(),
        max_order_quantity: args.max_order_quantity,
        admission: args.admission.limits(),
        assign: args.policy,
        ..OrchestratorConfig::default()
    };
    let names: Vec<String> = designs.iter().map(|d| d.name.clone()).collect();
    let orchestrator = Orchestrator::start(&session, &keys, store, designs, config).await?;
    let feed = OntologyFeed::start_verified(&session, &keys, security.pinned_verifier()?).await?;
    let learning = learn_designs(feed, &orchestrator, names.clone());
    let kits = orchestrator.snapshot().await;
    let open = kits.iter().filter(|k| !k.state.is_final()).count();
    println!(
        "orchestrator serving fleet {} from {}: design(s) {}; {} kit(s) restored, {} unfinished",
        keys.fleet(),
        args.db,
        if names.is_empty() {
            "none yet (kb-store's ontology gives them)".to_string()
        } else {
            names.join(", ")
        },
        kits.len(),
        open
    );
    tokio::select! {
        r = shutdown() => r?,
        () = learning => {}
    }
    orchestrator.stop().await;
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
    Ok(ExitCode::SUCCESS)
}

/// An assignment policy by its name.
fn policy(name: &str) -> Result<PolicyName, String> {
    PolicyName::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = PolicyName::ALL.iter().map(|p| p.as_str()).collect();
        format!("no assignment policy {name:?}; one of {}", names.join(", "))
    })
}
