//! `kitfleet cell reset ID`: an operator's reset of a cell's circuit breaker on the orchestrator
//! (`orchestrator/cells/<cell>/reset`): a quarantined cell takes kits again at once.

use super::security;
use std::process::ExitCode;
use std::time::Duration;

use clap::Args;
use orchestrator::client::{self, ClientError};

use super::fleet_args::FleetArgs;

/// `kitfleet cell reset`.
#[derive(Args)]
pub struct ResetArgs {
    /// The cell's id on the fleet, as `cell run --cell` named it.
    pub id: String,
    /// Seconds to wait for the orchestrator's answer.
    #[arg(long, value_name = "SECS", default_value_t = 5)]
    pub timeout: u64,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Ask the orchestrator to close the cell's breaker; exit 1 for an unknown cell or no answer.
pub async fn reset(args: ResetArgs) -> anyhow::Result<ExitCode> {
    let (keys, session) = args.fleet.open(security::operator()).await?;
    let timeout = Duration::from_secs(args.timeout);
    let code = match client::reset_cell(&session, &keys, &args.id, timeout).await {
        Ok(()) => {
            println!("{}: circuit breaker closed, it takes kits again", args.id);
            ExitCode::SUCCESS
        }
        Err(ClientError::Refused { reason }) => {
            eprintln!("refused: {reason}");
            ExitCode::FAILURE
        }
        Err(e) => super::security::fail(&e.to_string()),
    };
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
    Ok(code)
}
