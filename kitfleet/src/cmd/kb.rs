//! `kitfleet kb serve`: the knowledge-base store on the fleet.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Subcommand};
use kb_store::{KbServer, ServeOptions, Store};

use super::admission_args::AdmissionArgs;
use super::fleet_args::{FleetArgs, runtime, shutdown};

/// Knowledge-base commands.
#[derive(Subcommand)]
pub enum KbCommand {
    /// Serve skills, ontology and plans to the fleet until interrupted.
    Serve(ServeArgs),
}

/// Arguments of `kitfleet kb serve`.
#[derive(Args)]
pub struct ServeArgs {
    /// The store: a SQLite file path or `sqlite:` URL, or a `postgres://` URL.
    #[arg(long, value_name = "URL", default_value = "kitfleet-kb.db")]
    pub db: String,
    /// A folder of workstation files pushed to the ontology at start (as `ontology push` would,
    /// origin `kb serve --ontology`): goals for plan requests, models for cells.
    #[arg(long, value_name = "DIR")]
    pub ontology: Option<PathBuf>,
    /// How long the planner may search for one plan, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = 120)]
    pub plan_timeout: u64,
    /// Plan jobs run at once (default: one per core).
    #[arg(long, value_name = "N")]
    pub plan_slots: Option<usize>,
    /// Plan requests that may wait for a slot; past them the asker is told "busy".
    #[arg(long, value_name = "N", default_value_t = kb_store::plan_jobs::DEFAULT_QUEUE)]
    pub plan_queue: usize,
    /// Bounds on the queries kb-store takes.
    #[command(flatten)]
    pub admission: AdmissionArgs,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Run a `kb` subcommand.
pub fn run(cmd: KbCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        KbCommand::Serve(args) => runtime()?.block_on(serve(args)),
    }
}

async fn serve(args: ServeArgs) -> anyhow::Result<ExitCode> {
    let store = Store::open(&args.db).await?;
    if let Some(dir) = &args.ontology {
        let names = kb_store::server::register_dir(&store, dir).await?;
        eprintln!(
            "pushed {} workstation file(s) of {} to the ontology: {}",
            names.len(),
            dir.display(),
            names.join(", ")
        );
    }
    let security = args.fleet.security(trust::Identity::KbStore)?;
    let (keys, session) = args
        .fleet
        .open_service(wire::HostRole::Router, &security)
        .await?;
    let trust = match security.credentials() {
        Some(c) => Some(std::sync::Arc::new(kb_store::server::KbTrust {
            seal: trust::Seal::load(&c.dir, &c.identity)?,
            operators: trust::Verifier::live(&c.dir)?,
        })),
        None => None,
    };
    let options = ServeOptions {
        plan_timeout: Duration::from_secs(args.plan_timeout),
        plan_slots: args
            .plan_slots
            .unwrap_or_else(kb_store::plan_jobs::default_slots),
        plan_queue: args.plan_queue,
        admission: args.admission.limits(),
        trust,
        ..ServeOptions::default()
    };
    let server = KbServer::start(session.clone(), keys.clone(), store, options).await?;
    let current = server.current().await;
    eprintln!(
        "kb-store serving fleet {} from {}: {} skill document(s), set {}",
        keys.fleet(),
        args.db,
        current.documents.len(),
        &current.hash[..12]
    );
    shutdown().await?;
    server.stop().await;
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
    Ok(ExitCode::SUCCESS)
}
