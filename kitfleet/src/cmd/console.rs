//! `kitfleet console`: the fleet's web console (the `console` crate), fed only by Zenoh
//! subscriptions, queries and liveliness, as `kitfleet watch` is. Read-only, unless it runs
//! as an operator on a secured fleet: then its pages also submit orders and push skills,
//! through the same code as `order submit` and `skill push` ([`FleetWriter`]).

use std::net::SocketAddr;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use clap::Args;
use kitfleet_console::write::{self, BoxFuture, OrderForm, Pushed, SkillForm, WriteError};
use orchestrator::client::ClientError;
use trust::Identity;
use wire::{FleetKeys, HostRole, msg};

use super::fleet_args::{FleetArgs, runtime, shutdown};
use super::security::{self, Security};

/// How long the console waits for the orchestrator to answer an order (as `order submit`).
const ORDER_TIMEOUT: Duration = Duration::from_secs(5);

/// Where the console serves unless told.
pub const DEFAULT_HTTP: &str = "127.0.0.1:8080";

/// Arguments of `kitfleet console`.
#[derive(Args)]
pub struct ConsoleArgs {
    /// The HTTP address to serve on (port 0: any free port; the URL is printed).
    #[arg(long, value_name = "ADDR", default_value = DEFAULT_HTTP)]
    pub http: SocketAddr,
    /// Which fleet and how to reach it (a monitor's identity by default: it only reads; with
    /// `--identity operator/NAME` on a secured fleet it also submits orders and pushes skills).
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Run `kitfleet console` until Ctrl-C or SIGTERM.
pub fn run(args: ConsoleArgs) -> anyhow::Result<ExitCode> {
    runtime()?.block_on(async {
        let security = args.fleet.security(security::monitor())?;
        let (keys, session) = args.fleet.open_as(HostRole::Client, &security).await?;
        let writer = FleetWriter::for_operator(&security, &session, &keys)?;
        let operator = writer.as_ref().map(|w| w.identity.to_string());
        let writer = writer.map(|w| Arc::new(w) as Arc<dyn write::Writer>);
        let console =
            kitfleet_console::Console::start_with(&session, &keys, args.http, writer).await?;
        println!(
            "kitfleet console: fleet `{}` at {}",
            keys.fleet(),
            console.url
        );
        match operator {
            Some(who) => println!("  as {who}: its pages submit orders and push skills"),
            None => println!("  read-only (an operator's --identity on a secured fleet writes)"),
        }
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

/// An operator's hands on the fleet for the console's pages: its session, and its key to seal
/// skill pushes with.
pub struct FleetWriter {
    session: zenoh::Session,
    keys: FleetKeys,
    identity: Identity,
    seal: trust::Seal,
}

impl FleetWriter {
    /// A writer when `security` is an operator's on a secured fleet; `None` otherwise (a
    /// monitor, or insecure: nobody is accountable for a write, so there is none).
    pub fn for_operator(
        security: &Security,
        session: &zenoh::Session,
        keys: &FleetKeys,
    ) -> anyhow::Result<Option<FleetWriter>> {
        let Some(credentials) = security.credentials() else {
            return Ok(None);
        };
        if !matches!(credentials.identity, Identity::Operator(_)) {
            return Ok(None);
        }
        let Some(seal) = security.seal()? else {
            return Ok(None);
        };
        Ok(Some(FleetWriter {
            session: session.clone(),
            keys: keys.clone(),
            identity: credentials.identity.clone(),
            seal,
        }))
    }
}

impl write::Writer for FleetWriter {
    fn operator(&self) -> String {
        self.identity.to_string()
    }

    fn submit_order(&self, order: OrderForm) -> BoxFuture<'_, Result<String, WriteError>> {
        Box::pin(async move {
            let priority = match order.priority {
                write::Priority::Normal => msg::Priority::Normal,
                write::Priority::High => msg::Priority::High,
            };
            let order = super::order::kit_order(&order.design, order.quantity, priority, 0);
            orchestrator::client::submit(&self.session, &self.keys, order, ORDER_TIMEOUT)
                .await
                .map_err(|e| match e {
                    ClientError::Refused { reason } => WriteError::Refused(reason),
                    other => WriteError::Failed(other.to_string()),
                })
        })
    }

    fn push_skill(&self, skill: SkillForm) -> BoxFuture<'_, Result<Pushed, WriteError>> {
        Box::pin(async move {
            let client = kb_client::KbClient::new(self.session.clone(), self.keys.clone());
            let sources = vec![msg::SkillSource {
                file: skill.name,
                xml: skill.xml,
            }];
            // Recorded with the version: who, and that it came from the console.
            let origin = format!(
                "{} (console, {})",
                self.identity,
                super::skill::default_origin()
            );
            let reply = super::skill::push_sources(&client, sources, origin, Some(&self.seal))
                .await
                .map_err(|e| WriteError::Failed(e.to_string()))?;
            match reply.outcome {
                Some(msg::skill_push_reply::Outcome::Accepted(a)) => Ok(Pushed::Accepted(
                    a.skills
                        .into_iter()
                        .map(|s| write::Accepted {
                            name: s.name,
                            version: s.version,
                            content_hash: s.content_hash,
                        })
                        .collect(),
                )),
                Some(msg::skill_push_reply::Outcome::Rejected(r)) => Ok(Pushed::Rejected(
                    r.errors
                        .into_iter()
                        .map(|e| write::Invalid {
                            file: e.file,
                            line: e.line,
                            column: e.column,
                            message: e.message,
                        })
                        .collect(),
                )),
                None => Err(WriteError::Failed(
                    "kb-store sent an empty push reply".into(),
                )),
            }
        })
    }
}
