//! `kitfleet cell run`: a cell agent running BuildKit against a CRCL cell, with vision over
//! the fleet's Zenoh queryable, showing each action as it is verified and a verification
//! report at the end.
//!
//! The cell joins the fleet while it runs (`cell_agent::fleet::FleetLink`): its liveliness
//! token `alive/cell/<cell>`, `CellStatus` on `cells/<cell>/status`, every BuildKit event on
//! `cells/<cell>/events`. With a kb-store on the fleet, kb-store's current skill set replaces
//! the local one as soon as it arrives, and every later accepted push too, between actions,
//! each acknowledged on `cells/<cell>/acks`; `--kb-wait` waits for that set before building.
//!
//! The cell's model and kit designs come from kb-store's ontology when no file is given: the
//! workstation bound to `--cell` (`kitfleet ontology push FILE --cell ID`) and every goal
//! workstation, waited for up to `--ontology-wait`. A serving cell follows the ontology: a
//! kit design pushed later is built without a restart. `--workstation` and `--goal` override.
//!
//! `kitfleet cell reset` is an operator's reset of the cell's circuit breaker on the
//! orchestrator ([`super::cell_reset`]).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, bail};
use cell_agent::buildkit::{BuildKitConfig, CellAgent, KitFailure, KitJob, KitOutcome};
use cell_agent::events::ChannelSink;
use cell_agent::fleet::FleetLink;
use cell_agent::join::{CellSpec, join_fleet};
use cell_agent::service::{CellService, ServiceConfig};
use clap::{Args, Subcommand};
use wire::msg::{BuildKitEvent, CellState, CellStatus, CrclCommandState, EventPhase};

use ontology::workstation::Workstation;

use kb_client::{Catalog, OntologyFeed};

use super::fleet_args::{FleetArgs, runtime, shutdown};

/// Cell agent commands.
#[derive(Subcommand)]
pub enum CellCommand {
    /// Run a cell agent: with `--kit`, build that one kit and print a verification report;
    /// without, serve the orchestrator's kit assignments until Ctrl-C or SIGTERM.
    Run(RunArgs),
    /// Close a cell's circuit breaker on the orchestrator: a cell quarantined because its kits
    /// kept failing takes kits again at once.
    Reset(super::cell_reset::ResetArgs),
}

/// `kitfleet cell run`.
#[derive(Args)]
pub struct RunArgs {
    /// The cell's workstation file (its initial state); default: the workstation kb-store's
    /// ontology binds to `--cell`.
    #[arg(long, value_name = "FILE")]
    workstation: Option<PathBuf>,
    /// The cell's CRCL server.
    #[arg(long, value_name = "HOST:PORT")]
    crcl: String,
    /// Build only this kit design (one of the goals' designs), then exit.
    #[arg(long, value_name = "DESIGN")]
    kit: Option<String>,
    /// A goal workstation file: the cell with a kit built (repeatable); the cell can build
    /// every kit design these files hold, besides those of kb-store's ontology (a file's
    /// design overrides kb-store's of the same name).
    #[arg(long, value_name = "FILE")]
    goal: Vec<PathBuf>,
    /// The speed factor the cell reports to the orchestrator (2.0: twice nominal).
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// The world model database (default: `cells/<cell>.sqlite` in the data directory; never
    /// beside an input file, whose folder may be read-only or shared).
    #[arg(long, value_name = "URL")]
    db: Option<String>,
    /// The data directory for files no flag names (default: $KITFLEET_DATA, else
    /// $XDG_DATA_HOME/kitfleet, else ~/.local/share/kitfleet).
    #[arg(long, value_name = "DIR")]
    data: Option<PathBuf>,
    /// Skill documents (default: the shipped set); every `*.xml` directly in DIR.
    #[arg(long, value_name = "DIR")]
    skills: Option<PathBuf>,
    /// The cell's id on the fleet: its vision queryable (`cells/<cell>/vision`), status,
    /// events, skill acks and liveliness token are under it.
    #[arg(long, default_value = "cell-1")]
    cell: String,
    /// Wait up to SECS for kb-store's current skill set before building (0: start with the
    /// local set at once; kb-store's still replaces it between actions when it arrives).
    #[arg(long, value_name = "SECS", default_value_t = 0)]
    kb_wait: u64,
    /// Wait up to SECS for kb-store's ontology when the cell's workstation or kit designs
    /// come from it.
    #[arg(long, value_name = "SECS", default_value_t = 30)]
    ontology_wait: u64,
    /// How many times the kit may recover before it is reported failed.
    #[arg(long, default_value_t = 3)]
    max_recoveries: u32,
    /// Zenoh flags for reaching the vision queryable.
    #[command(flatten)]
    fleet: FleetArgs,
}

/// Run a `cell` subcommand.
pub fn run(cmd: CellCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        CellCommand::Run(args) => runtime()?.block_on(run_cell(args)),
        CellCommand::Reset(args) => runtime()?.block_on(super::cell_reset::reset(args)),
    }
}

fn load_skills(dir: Option<&PathBuf>) -> anyhow::Result<ontology::skill::SkillSet> {
    let shown = |errors: Vec<ontology::skill::SkillError>| {
        errors
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("\n")
    };
    match dir {
        None => ontology::skill::shipped().map_err(|e| anyhow::anyhow!(shown(e))),
        Some(d) => {
            let docs = ontology::skill::parse_dir(d).map_err(|e| anyhow::anyhow!(shown(e)))?;
            ontology::skill::SkillSet::from_documents(docs).map_err(|e| anyhow::anyhow!(shown(e)))
        }
    }
}

/// Every kit design of the goal files, with the goal that holds it.
fn load_goals(files: &[PathBuf]) -> anyhow::Result<BTreeMap<String, Workstation>> {
    let mut goals = BTreeMap::new();
    for path in files {
        let goal = ontology::workstation::load_file(path)
            .with_context(|| format!("loading {}", path.display()))?;
        if goal.kit_designs.is_empty() {
            bail!("{} has no kit design", path.display());
        }
        for design in goal.kit_designs.keys() {
            goals.insert(design.clone(), goal.clone());
        }
    }
    Ok(goals)
}

/// `sqlite://<data>/cells/<cell>.sqlite`, said on stderr so the user knows where it is.
fn default_world_model(args: &RunArgs) -> anyhow::Result<String> {
    let data = match &args.data {
        Some(dir) => dir.clone(),
        None => crate::data_home::dir()?,
    };
    let dir = data.join("cells");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let file = dir.join(format!("{}.sqlite", args.cell));
    eprintln!("cell {}: world model in {}", args.cell, file.display());
    Ok(format!("sqlite://{}", file.display()))
}

/// The agent on its cell, joined to the fleet, with its events printed.
struct Joined {
    agent: CellAgent,
    link: FleetLink,
    session: zenoh::Session,
    keys: wire::FleetKeys,
    printer: tokio::task::JoinHandle<()>,
}

/// The cell's start state: its workstation and the file's text (for plan requests).
struct Model {
    init: Workstation,
    xml: String,
}

/// The cell's model from `--workstation`, or else from kb-store's catalog.
fn model(args: &RunArgs, catalog: Option<&Catalog>) -> anyhow::Result<Model> {
    if let Some(path) = &args.workstation {
        let init = ontology::workstation::load_file(path)
            .with_context(|| format!("loading {}", path.display()))?;
        let xml =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        return Ok(Model { init, xml });
    }
    let found = catalog.and_then(|c| c.cell_model(&args.cell));
    let Some(found) = found else {
        bail!("{}", no_workstation(&args.cell));
    };
    Ok(Model {
        init: (*found.workstation).clone(),
        xml: found.document.xml.clone(),
    })
}

fn no_workstation(cell: &str) -> String {
    format!(
        "kb-store has no workstation for cell {cell}: push one with          `kitfleet ontology push FILE --cell {cell}`"
    )
}

/// kb-store's kit designs (their goals at `station`) with the local goal files' over them.
fn merged_goals(
    catalog: Option<&Catalog>,
    station: &str,
    local: &BTreeMap<String, Workstation>,
) -> BTreeMap<String, Workstation> {
    let mut goals = catalog.map(|c| c.goals_at(station)).unwrap_or_default();
    goals.extend(local.iter().map(|(d, w)| (d.clone(), w.clone())));
    goals
}

/// Whether the cell must wait for kb-store's ontology before it starts: for its model, or
/// for the one kit it is to build.
fn must_wait(args: &RunArgs, local: &BTreeMap<String, Workstation>) -> bool {
    args.workstation.is_none() || args.kit.as_ref().is_some_and(|k| !local.contains_key(k))
}

/// Wait for a catalog holding what the cell needs; the one-line reason when none came.
async fn wait_catalog(
    feed: &OntologyFeed,
    args: &RunArgs,
    local: &BTreeMap<String, Workstation>,
) -> anyhow::Result<Arc<Catalog>> {
    let cell = args.cell.as_str();
    let has_kit = |c: &Catalog| {
        args.kit
            .as_ref()
            .is_none_or(|k| local.contains_key(k) || c.designs.contains_key(k))
    };
    let ready =
        |c: &Catalog| (args.workstation.is_some() || c.cell_model(cell).is_some()) && has_kit(c);
    let wait = Duration::from_secs(args.ontology_wait);
    match feed.wait_for(wait, ready).await {
        Ok(c) => Ok(c),
        Err(None) => bail!(
            "cell {cell}: no answer from kb-store's ontology within {}s (is `kitfleet kb              serve` running and reachable?)",
            args.ontology_wait
        ),
        Err(Some(c)) if args.workstation.is_none() && c.cell_model(cell).is_none() => {
            bail!("{}", no_workstation(cell))
        }
        Err(Some(c)) => {
            let known: Vec<&str> = c.designs.keys().map(String::as_str).collect();
            bail!(
                "kb-store has no kit design {} for cell {cell} (it has: {}): push its goal                  with `kitfleet ontology push GOAL.xml`",
                args.kit.as_deref().unwrap_or("?"),
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            )
        }
    }
}

async fn join(
    args: &RunArgs,
    model: &Model,
    keys: wire::FleetKeys,
    session: zenoh::Session,
    verifier: Option<trust::Verifier>,
) -> anyhow::Result<Joined> {
    let init = model.init.clone();
    let skills = load_skills(args.skills.as_ref())?;
    let url = match &args.db {
        Some(url) => url.clone(),
        None => default_world_model(args)?,
    };
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let spec = CellSpec {
        cell: &args.cell,
        init,
        skills,
        world_model: &url,
        crcl: &args.crcl,
        crcl_timeout: Duration::from_secs(120),
        config: BuildKitConfig {
            max_recoveries: args.max_recoveries,
            ..BuildKitConfig::default()
        },
        local_events: Arc::new(ChannelSink(tx)),
        verifier,
    };
    let (agent, link) = join_fleet(&session, &keys, spec)
        .await
        .context("starting the cell agent")?;
    if args.kb_wait > 0 {
        let mut applied = link.watch_applied();
        let wait = Duration::from_secs(args.kb_wait);
        match tokio::time::timeout(wait, applied.wait_for(|s| s.is_some())).await {
            Ok(Ok(set)) => {
                if let Some(set) = set.as_ref() {
                    println!("skills from kb-store: set {}", set.hash);
                }
            }
            _ => println!(
                "no skill set from kb-store within {}s; building with the local set",
                args.kb_wait
            ),
        }
    }
    let printer = tokio::spawn(async move {
        while let Some(e) = rx.recv().await {
            print_event(&e);
        }
    });
    Ok(Joined {
        agent,
        link,
        session,
        keys,
        printer,
    })
}

async fn run_cell(args: RunArgs) -> anyhow::Result<ExitCode> {
    let local = load_goals(&args.goal)?;
    let security = args
        .fleet
        .security(trust::Identity::Cell(args.cell.clone()))?;
    // A serving cell waits for its router (it may be restarting); one kit from the command
    // line fails at once.
    let (keys, session) = if args.kit.is_none() {
        args.fleet
            .open_service(wire::HostRole::Client, &security)
            .await?
    } else {
        args.fleet
            .open_as(wire::HostRole::Client, &security)
            .await?
    };
    // Pinned now: the kb-store keys this cell trusts are those of the roster it started with.
    let verifier = security.pinned_verifier()?;
    // A serving cell always follows the ontology; one kit from local files needs none.
    let feed = if must_wait(&args, &local) || args.kit.is_none() {
        Some(OntologyFeed::start_verified(&session, &keys, verifier.clone()).await?)
    } else {
        None
    };
    let catalog = match &feed {
        Some(f) if must_wait(&args, &local) => Some(wait_catalog(f, &args, &local).await?),
        _ => None,
    };
    let model = model(&args, catalog.as_deref())?;
    let goals = merged_goals(catalog.as_deref(), &model.init.name, &local);
    if let Some(kit) = &args.kit
        && !goals.contains_key(kit)
    {
        bail!(
            "no goal file has kit design {kit} (they have: {})",
            goals.keys().cloned().collect::<Vec<_>>().join(", ")
        );
    }
    let joined = join(&args, &model, keys, session, verifier).await?;
    match args.kit.clone() {
        Some(kit) => {
            let goal = goals[&kit].clone();
            run_one_kit(joined, kit, goal).await
        }
        None => {
            let follow = feed.map(|f| follow_goals(f, model.init.name.clone(), local));
            serve(joined, goals, follow, model.xml, &args).await
        }
    }
}

/// Every goal set the ontology gives from now on, kb-store's designs under the local files'.
fn follow_goals(
    feed: OntologyFeed,
    station: String,
    local: BTreeMap<String, Workstation>,
) -> tokio::sync::watch::Receiver<BTreeMap<String, Workstation>> {
    let mut catalogs = feed.subscribe();
    let first = merged_goals(catalogs.borrow_and_update().as_deref(), &station, &local);
    let (tx, rx) = tokio::sync::watch::channel(first);
    tokio::spawn(async move {
        // The feed lives as long as this task: dropping it stops its subscription.
        let _feed = feed;
        while catalogs.changed().await.is_ok() {
            let goals = merged_goals(catalogs.borrow_and_update().as_deref(), &station, &local);
            if tx.send(goals).is_err() {
                break;
            }
        }
    });
    rx
}

async fn serve(
    joined: Joined,
    goals: BTreeMap<String, Workstation>,
    follow: Option<tokio::sync::watch::Receiver<BTreeMap<String, Workstation>>>,
    xml: String,
    args: &RunArgs,
) -> anyhow::Result<ExitCode> {
    let Joined {
        agent,
        link,
        session,
        keys,
        printer,
    } = joined;
    let config = ServiceConfig {
        speed: args.speed,
        workstation_xml: Some(xml),
        ..ServiceConfig::default()
    };
    let designs = goals.keys().cloned().collect::<Vec<_>>().join(", ");
    let mut service = CellService::start(agent, link, session, &keys, goals, config)
        .await
        .context("serving the fleet")?;
    if let Some(follow) = follow {
        service.follow_goals(follow);
    }
    eprintln!(
        "kitfleet cell {}: serving kit assignments on {} (designs: {designs})",
        args.cell,
        keys.cell_orders(&args.cell).context("--cell")?
    );
    let (stop_tx, stop) = tokio::sync::watch::channel(false);
    let mut served = tokio::spawn(service.run(stop));
    let summary = tokio::select! {
        // The service ends by itself only on an arm fault.
        summary = &mut served => summary,
        r = shutdown() => {
            r?;
            // Finish the kit in progress, then leave.
            let _ = stop_tx.send(true);
            served.await
        }
    }
    .context("the cell service")?;
    printer.abort();
    println!(
        "cell {}: {} kits built, {} not built, {} actions verified, {} recoveries, {} plans \
         from kb-store",
        args.cell,
        summary.kits_built,
        summary.kits_not_built,
        summary.actions_verified,
        summary.recoveries,
        summary.plans_pulled
    );
    Ok(match summary.fault {
        Some(f) => {
            println!("faulted: {f}");
            ExitCode::FAILURE
        }
        None => ExitCode::SUCCESS,
    })
}

async fn run_one_kit(joined: Joined, kit: String, goal: Workstation) -> anyhow::Result<ExitCode> {
    let Joined {
        mut agent,
        link,
        printer,
        ..
    } = joined;
    let building = CellStatus {
        state: CellState::Building as i32,
        order_id: "cli".into(),
        kit_design: kit,
        ..Default::default()
    };
    if let Err(e) = link.publish_status(building).await {
        tracing::warn!("publishing the cell's status: {e}");
    }
    let job = KitJob {
        order_id: "cli".into(),
        kit_index: 0,
        goal,
        plan: None,
    };
    let outcome = agent.build_kit(&job).await;
    drop(agent);
    let done = match &outcome {
        Ok(_) => CellStatus {
            state: CellState::Idle as i32,
            kits_built: 1,
            ..Default::default()
        },
        Err(KitFailure::Blocked { .. }) => CellStatus {
            state: CellState::Blocked as i32,
            ..Default::default()
        },
        Err(KitFailure::Faulted { .. } | KitFailure::Failed { .. }) => CellStatus {
            state: CellState::Faulted as i32,
            ..Default::default()
        },
    };
    if let Err(e) = link.publish_status(done).await {
        tracing::warn!("publishing the cell's status: {e}");
    }
    // Closing puts the events still queued first; the printer ended with the agent's sender.
    if let Err(e) = link.close().await {
        tracing::warn!("leaving the fleet: {e}");
    }
    let _ = printer.await;
    Ok(print_outcome(&outcome))
}

/// One line per finished or failed action.
fn print_event(e: &BuildKitEvent) {
    let phase = EventPhase::try_from(e.phase).unwrap_or(EventPhase::Unspecified);
    match phase {
        EventPhase::Done => {
            let ms = e.timings.as_ref().map_or(0, |t| t.total_us / 1000);
            println!(
                "  ok    {:>3} ({} {})  [{ms} ms]",
                e.step_index,
                e.action,
                e.args.join(" ")
            );
        }
        EventPhase::Rebind => {
            let detail = e.recovery.as_ref().map_or("", |r| r.detail.as_str());
            println!(
                "  rebind {:>3} ({} {}): {detail}",
                e.step_index,
                e.action,
                e.args.join(" ")
            );
        }
        EventPhase::Failed => {
            println!(
                "  FAIL  {:>3} ({} {}): {}",
                e.step_index,
                e.action,
                e.args.join(" "),
                e.failure_reason
            );
            if let Some(r) = &e.recovery {
                println!(
                    "        recovery {} #{}: {}",
                    r.strategy_kind().label(),
                    r.attempt,
                    r.detail
                );
            }
        }
        EventPhase::Execute => {
            for c in &e.crcl_commands {
                if c.final_state != CrclCommandState::Done as i32 {
                    println!(
                        "        CRCL {} #{}: {}",
                        c.command, c.command_id, c.state_description
                    );
                }
            }
        }
        _ => {}
    }
}

/// The verification report; the exit code says whether the kit was built.
fn print_outcome(outcome: &KitOutcome) -> ExitCode {
    match outcome {
        Ok(built) => {
            let report = built.report();
            println!(
                "built {} in {} ({} actions verified, {} recoveries)",
                report.design,
                report.tray,
                built.steps().len(),
                built.recoveries()
            );
            for s in &report.slots {
                let part = s.part.as_deref().unwrap_or("EMPTY");
                println!(
                    "  slot {:<40} {:<32} {part:<12} {:.4} m",
                    s.slot, s.sku, s.offset
                );
            }
            println!("verification: every slot holds a part of its SKU");
            ExitCode::SUCCESS
        }
        Err(KitFailure::Blocked {
            missing, reason, ..
        }) => {
            println!("blocked: {reason}");
            for (sku, n) in missing {
                println!("  short {n} of {sku}");
            }
            ExitCode::FAILURE
        }
        Err(KitFailure::Faulted { state_description }) => {
            println!("faulted: {state_description}");
            ExitCode::FAILURE
        }
        Err(KitFailure::Failed {
            stage,
            predicate,
            reason,
        }) => {
            println!("failed at {stage}: {predicate}: {reason}");
            ExitCode::FAILURE
        }
    }
}
