//! `kitfleet orchestrator serve`: the orchestrator service on the fleet.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Subcommand};
use orchestrator::KitDesign;
use orchestrator::service::{Orchestrator, OrchestratorConfig};
use orchestrator::store::Store;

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
    /// kittingInstancesGoal1.xml (kit_design_a2b1c1).
    #[arg(long, value_name = "FILE", num_args = 1.., required = true)]
    pub designs: Vec<PathBuf>,
    /// Milliseconds between re-puts of an assignment a cell has not yet started.
    #[arg(long, value_name = "MS", default_value_t = 500)]
    pub redispatch_ms: u64,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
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
    let (keys, session) = args.fleet.open().await?;
    let config = OrchestratorConfig {
        redispatch: std::time::Duration::from_millis(args.redispatch_ms.max(1)),
        ..OrchestratorConfig::default()
    };
    let names: Vec<String> = designs.iter().map(|d| d.name.clone()).collect();
    let orchestrator = Orchestrator::start(&session, &keys, store, designs, config).await?;
    let kits = orchestrator.snapshot().await;
    let open = kits.iter().filter(|k| !k.state.is_final()).count();
    println!(
        "orchestrator serving fleet {} from {}: design(s) {}; {} kit(s) restored, {} unfinished",
        keys.fleet(),
        args.db,
        names.join(", "),
        kits.len(),
        open
    );
    shutdown().await?;
    orchestrator.stop().await;
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
    Ok(ExitCode::SUCCESS)
}
