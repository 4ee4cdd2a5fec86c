//! `kitfleet sim ...`: the simulated kitting workcell.

use anyhow::Context;
use clap::{Args, Subcommand};
use sim_cell::net::crcl::ServeConfig;
use sim_cell::volume::VolumePolicy;
use sim_cell::{FaultPlan, SimCell, SimConfig, TimeScale};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use super::fleet_args::{FleetArgs, runtime, shutdown};

/// Simulator commands.
#[derive(Subcommand)]
pub enum SimCommand {
    /// Serve CRCL over TCP and the vision queryable over Zenoh for a cell built from a
    /// workstation file.
    Serve(ServeArgs),
}

/// `kitfleet sim serve` arguments.
#[derive(Args)]
pub struct ServeArgs {
    /// The NIST workstation instance file the cell is built from.
    #[arg(long, value_name = "FILE")]
    workstation: PathBuf,
    /// The CRCL TCP port (0: one the system picks, named in the start-up line).
    #[arg(long, default_value_t = crcl::DEFAULT_PORT)]
    port: u16,
    /// The address the CRCL server binds.
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// A fault plan (JSON; see the sim-cell `faults` module).
    #[arg(long, value_name = "FILE")]
    faults: Option<PathBuf>,
    /// Simulated seconds per wall second (1 = real time, 10 = ten times faster) or `instant`.
    #[arg(long, default_value = "1")]
    time_scale: TimeScale,
    /// The cell's id: vision answers on `kitfleet/<fleet>/cells/<cell>/vision`.
    #[arg(long, default_value = "cell-1")]
    cell: String,
    /// The stock room behind the cell, `SKU=N` (repeatable): what restocking after each
    /// shipped kit draws from; a SKU not named has none. Without the flag it never runs out.
    #[arg(long, value_name = "SKU=N", value_parser = parse_supply)]
    supply: Vec<(String, u32)>,
    /// Enforce the file's WorkVolume exactly, even when it leaves the cell's objects out.
    #[arg(long)]
    exact_work_volume: bool,
    /// CRCL connections served at once; one past them is closed on arrival.
    #[arg(long, default_value_t = sim_cell::net::crcl::DEFAULT_MAX_CLIENTS as u16,
          value_parser = clap::value_parser!(u16).range(1..))]
    max_clients: u16,
    /// Seconds a CRCL connection that is not commanding the arm may send nothing before it is
    /// closed; 0 never closes one.
    #[arg(long, value_name = "SECS",
          default_value_t = sim_cell::net::crcl::DEFAULT_IDLE_TIMEOUT.as_secs())]
    idle_timeout: u64,
    #[command(flatten)]
    fleet: FleetArgs,
}

impl ServeArgs {
    /// The CRCL server's bounds from `--max-clients` and `--idle-timeout`.
    fn limits(&self) -> ServeConfig {
        ServeConfig {
            max_clients: usize::from(self.max_clients),
            idle_timeout: (self.idle_timeout > 0).then(|| Duration::from_secs(self.idle_timeout)),
        }
    }
}

/// Run a `sim` subcommand.
pub fn run(cmd: SimCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        SimCommand::Serve(args) => runtime()?.block_on(serve(args)),
    }
}

async fn serve(args: ServeArgs) -> anyhow::Result<ExitCode> {
    let faults = match &args.faults {
        Some(path) => FaultPlan::load(path)?,
        None => FaultPlan::default(),
    };
    let config = SimConfig {
        time_scale: args.time_scale,
        faults,
        volume_policy: if args.exact_work_volume {
            VolumePolicy::Exact
        } else {
            VolumePolicy::CoverCell
        },
        supply: (!args.supply.is_empty()).then(|| args.supply.iter().cloned().collect()),
    };
    let cell = SimCell::load(&args.workstation, config)?;
    let addr = format!("{}:{}", args.host, args.port);
    let listener = tokio::net::TcpListener::bind(&addr)
        .await
        .with_context(|| format!("binding the CRCL port {addr}"))?;
    // With --port 0 the system picks the port: the line below names the one it got.
    let addr = listener
        .local_addr()
        .with_context(|| format!("reading the address bound for {addr}"))?;
    let security = args
        .fleet
        .security(trust::Identity::Sim(args.cell.clone()))?;
    let (keys, session) = args
        .fleet
        .open_service(wire::HostRole::Client, &security)
        .await?;
    let key = keys.cell_vision(&args.cell).context("--cell")?;
    let _vision = sim_cell::net::vision::serve_vision(&session, &key, cell.vision()).await?;
    let supply_key = keys.cell_supply(&args.cell).context("--cell")?;
    let _supply = sim_cell::net::supply::serve_supply(&session, &supply_key, cell.clone()).await?;
    eprintln!(
        "kitfleet sim: {} {}{addr}, vision on {key}, supply on {supply_key}",
        args.workstation.display(),
        sim_cell::net::crcl::SERVING_LINE
    );
    tokio::select! {
        never = sim_cell::net::crcl::serve_with(listener, cell, args.limits()) => match never {},
        stop = shutdown() => stop?,
    }
    Ok(ExitCode::SUCCESS)
}

/// `SKU=N`.
fn parse_supply(text: &str) -> Result<(String, u32), String> {
    let (sku, n) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not SKU=N"))?;
    let n = n
        .trim()
        .parse()
        .map_err(|e| format!("`{n}` in `{text}` is not a count: {e}"))?;
    Ok((sku.trim().to_string(), n))
}
