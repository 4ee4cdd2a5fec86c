//! The flags every command that talks to the fleet takes, mapped onto `wire::ZenohArgs`.
//!
//! Flatten [`FleetArgs`] into a command's arguments (`#[command(flatten)]`), then
//! [`FleetArgs::open`] gives the fleet's keys and an open session. With no endpoint flag, a
//! command is a client of the host's router on `tcp/localhost:7447` (`$KITFLEET_ROUTER`
//! moves it), and `kb serve` and `router` are that router ([`FleetArgs::open_as`]). With
//! `--keys DIR` every link is mutual TLS as the command's identity, and a router enforces the
//! fleet's access-control policy ([`Security`]).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use trust::Identity;
use wire::{FleetKeys, HostRole, Mode, ZenohArgs};

use super::security::Security;

/// How often a service that reaches no router tries again ([`FleetArgs::open_service`]).
pub const SERVICE_RETRY: std::time::Duration = std::time::Duration::from_secs(1);

/// Which fleet, and how to reach it over Zenoh.
#[derive(Args, Debug, Clone)]
pub struct FleetArgs {
    /// The fleet's name: every key is under `kitfleet/<fleet>/`.
    #[arg(long, default_value = "default")]
    pub fleet: String,
    /// Listen on this Zenoh endpoint (repeatable), e.g. `tcp/0.0.0.0:7447`. With no endpoint
    /// flag every command connects to the host's router, tcp/localhost:7447 ($KITFLEET_ROUTER).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Connect to this Zenoh endpoint (repeatable), e.g. `tcp/10.0.0.1:7447`.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A Zenoh config file (JSON5); the flags above override it.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// Zenoh mode: peer, client or router (default: client of the host's router; router for
    /// `kb serve` and `router`).
    #[arg(long, value_name = "MODE")]
    pub mode: Option<Mode>,
    /// The fleet's keys directory (`kitfleet keys init`, or a host's copy): every link is
    /// mutual TLS as --identity, pushes are signed, documents checked.
    #[arg(long, value_name = "DIR", env = "KITFLEET_KEYS")]
    pub keys: Option<PathBuf>,
    /// Who this process is in the keys directory, e.g. `operator/alice` (default: the
    /// command's own: `kb-store`, `cell/ID`, `operator/admin`, `monitor/watch`, ...).
    #[arg(long, value_name = "IDENTITY")]
    pub identity: Option<String>,
    /// Plain TCP with no authentication or access control, even with --keys: a closed test
    /// network only. Without --keys a command runs so too, with the same warning.
    #[arg(long)]
    pub insecure: bool,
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

    /// This command's standing: `who` unless `--identity` names another.
    pub fn security(&self, who: Identity) -> anyhow::Result<Security> {
        Security::from_flags(
            self.keys.as_ref(),
            self.identity.as_deref(),
            self.insecure,
            who,
        )
    }

    /// The fleet's keys and a Zenoh session as `who`, a client of the host's router by
    /// default.
    pub async fn open(&self, who: Identity) -> anyhow::Result<(FleetKeys, zenoh::Session)> {
        self.open_as(HostRole::Client, &self.security(who)?).await
    }

    /// As [`FleetArgs::open_as`], for a long-running service: one that connects to a router
    /// and reaches none (the router restarting, the network cut) says so once and tries again
    /// every [`SERVICE_RETRY`] until one answers, instead of exiting, so that a service
    /// (re)started during an outage joins once it ends. One that listens fails at once.
    pub async fn open_service(
        &self,
        role: HostRole,
        security: &Security,
    ) -> anyhow::Result<(FleetKeys, zenoh::Session)> {
        let mut said = false;
        loop {
            match self.open_as(role, security).await {
                Ok(opened) => return Ok(opened),
                Err(e) if !self.zenoh_args().connect_endpoints(role).is_empty() => {
                    if !said {
                        eprintln!("{e:#}; retrying every {} s", SERVICE_RETRY.as_secs());
                        said = true;
                    }
                    tokio::time::sleep(SERVICE_RETRY).await;
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The fleet's keys and a Zenoh session, taking `role` on this host when no flag is given.
    /// A client that reaches no router says so in one line, with the fix.
    pub async fn open_as(
        &self,
        role: HostRole,
        security: &Security,
    ) -> anyhow::Result<(FleetKeys, zenoh::Session)> {
        let keys = self.keys()?;
        let args = self.zenoh_args();
        let mut config = args.to_config_as(role)?;
        security.apply(&mut config)?;
        let session = wire::session::open(config).await.map_err(|e| {
            let connect = args.connect_endpoints(role);
            match (role, args.is_unset()) {
                (HostRole::Client, true) => anyhow::anyhow!(
                    "no Zenoh router at {}: start `kitfleet kb serve` (or `kitfleet router`), \
                     or pass --connect ENDPOINT",
                    connect.join(", ")
                ),
                (HostRole::Router, true) => anyhow::anyhow!(
                    "cannot be the host's Zenoh router on {} ({e}): is another kitfleet router \
                     running? Join it with --connect {0}, or pass --listen ENDPOINT",
                    wire::config::host_router()
                ),
                _ if !connect.is_empty() => anyhow::anyhow!(
                    "opening the Zenoh session (connecting to {}): {e}",
                    connect.join(", ")
                ),
                _ => anyhow::Error::new(e).context("opening the Zenoh session"),
            }
        })?;
        announce_listening(&session, &args, role).await;
        Ok((keys, session))
    }
}

/// One line naming the endpoints a listening session got, so that `--listen tcp/HOST:0` (a
/// port the system picks, as tests start fleets) can be read back by whoever started it.
async fn announce_listening(session: &zenoh::Session, args: &wire::ZenohArgs, role: HostRole) {
    let listens = if args.is_unset() {
        role == HostRole::Router
    } else {
        !args.listen.is_empty()
    };
    if !listens {
        return;
    }
    eprintln!(
        "kitfleet: {}{}",
        wire::session::LISTENING_LINE,
        wire::session::listening(session).await.join(", ")
    );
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
