//! The flags every command that talks to the fleet takes, mapped onto `wire::ZenohArgs`.
//!
//! Flatten [`FleetArgs`] into a command's arguments (`#[command(flatten)]`), then
//! [`FleetArgs::open`] gives the fleet's keys and an open session.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use wire::{FleetKeys, Mode, ZenohArgs};

/// Which fleet, and how to reach it over Zenoh.
#[derive(Args, Debug, Clone)]
pub struct FleetArgs {
    /// The fleet's name: every key is under `kitfleet/<fleet>/`.
    #[arg(long, default_value = "default")]
    pub fleet: String,
    /// Listen on this Zenoh endpoint (repeatable), e.g. `tcp/127.0.0.1:7447`.
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Connect to this Zenoh endpoint (repeatable), e.g. `tcp/10.0.0.1:7447`.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A Zenoh config file (JSON5); the flags above override it.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// Zenoh mode: peer (default), client or router.
    #[arg(long, value_name = "MODE")]
    pub mode: Option<Mode>,
}

impl FleetArgs {
    /// The Zenoh settings these flags describe.
    pub fn zenoh_args(&self) -> ZenohArgs {
        ZenohArgs {
            mode: self.mode,
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            config_file: self.zenoh_config.clone(),
            multicast: false,
        }
    }

    /// The fleet's keys.
    pub fn keys(&self) -> anyhow::Result<FleetKeys> {
        FleetKeys::new(&self.fleet).context("--fleet")
    }

    /// The fleet's keys and an open Zenoh session.
    pub async fn open(&self) -> anyhow::Result<(FleetKeys, zenoh::Session)> {
        let keys = self.keys()?;
        let config = self.zenoh_args().to_config()?;
        let session = wire::session::open(config).await?;
        Ok((keys, session))
    }
}

/// A multi-threaded Tokio runtime for a command's `run`.
pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
}

/// Ctrl-C or SIGTERM, whichever comes first: how every service is told to stop.
pub async fn shutdown() -> anyhow::Result<()> {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .context("listening for SIGTERM")?;
    tokio::select! {
        r = tokio::signal::ctrl_c() => r.context("waiting for Ctrl-C"),
        _ = term.recv() => Ok(()),
    }
}
