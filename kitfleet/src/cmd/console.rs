//! `kitfleet console`: the fleet's web console (the `console` crate), read-only, fed only by
//! Zenoh subscriptions, queries and liveliness, as `kitfleet watch` is.

use std::net::SocketAddr;
use std::process::ExitCode;

use clap::Args;

use super::fleet_args::{FleetArgs, runtime, shutdown};
use super::security;

/// Where the console serves unless told.
pub const DEFAULT_HTTP: &str = "127.0.0.1:8080";

/// Arguments of `kitfleet console`.
#[derive(Args)]
pub struct ConsoleArgs {
    /// The HTTP address to serve on (port 0: any free port; the URL is printed).
    #[arg(long, value_name = "ADDR", default_value = DEFAULT_HTTP)]
    pub http: SocketAddr,
    /// Which fleet and how to reach it (a monitor's identity by default: it only reads).
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Run `kitfleet console` until Ctrl-C or SIGTERM.
pub fn run(args: ConsoleArgs) -> anyhow::Result<ExitCode> {
    runtime()?.block_on(async {
        let (keys, session) = args.fleet.open(security::monitor()).await?;
        let console = kitfleet_console::Console::start(&session, &keys, args.http).await?;
        println!(
            "kitfleet console: fleet `{}` at {}",
            keys.fleet(),
            console.url
        );
        shutdown().await?;
        console.stop().await;
        session
            .close()
            .await
            .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
        Ok(ExitCode::SUCCESS)
    })
}

/// The console of `kitfleet demo --http`, on a session of its own.
pub struct DemoConsole {
    console: kitfleet_console::Console,
    session: zenoh::Session,
}

/// Start the demo's console as a monitor client of its router (`config`) and print its URL.
pub async fn serve_demo(
    keys: &wire::FleetKeys,
    config: zenoh::Config,
    addr: SocketAddr,
) -> anyhow::Result<DemoConsole> {
    let session = wire::session::open(config).await?;
    let console = kitfleet_console::Console::start(&session, keys, addr).await?;
    println!("  console: {}", console.url);
    Ok(DemoConsole { console, session })
}

impl DemoConsole {
    /// Once the demo's kits have ended: keep the fleet up for the console until Ctrl-C or
    /// SIGTERM, then stop the console.
    pub async fn linger(self) -> anyhow::Result<()> {
        println!(
            "every kit has ended; the fleet stays up for its console at {} (Ctrl-C ends the demo)",
            self.console.url
        );
        shutdown().await?;
        self.console.stop().await;
        self.session
            .close()
            .await
            .map_err(|e| anyhow::anyhow!("closing the console's Zenoh session: {e}"))
    }
}
