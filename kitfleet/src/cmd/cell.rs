//! `kitfleet cell ...`: a cell agent running BuildKit against a CRCL cell, with vision over
//! the fleet's Zenoh queryable, showing each action as it is verified and a verification
//! report at the end.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, bail};
use cell_agent::buildkit::{BuildKitConfig, CellAgent, KitJob, KitOutcome};
use cell_agent::events::ChannelSink;
use cell_agent::robot::Robot;
use cell_agent::vision::ZenohVision;
use cell_agent::world_model::WorldModel;
use clap::{Args, Subcommand};
use wire::msg::{BuildKitEvent, CrclCommandState, EventPhase};

use super::fleet_args::{FleetArgs, runtime};

/// Cell agent commands.
#[derive(Subcommand)]
pub enum CellCommand {
    /// Build one kit on a cell: plan it, then BuildKit with every action verified.
    Run(RunArgs),
}

/// `kitfleet cell run`.
#[derive(Args)]
pub struct RunArgs {
    /// The cell's workstation file (its initial state).
    #[arg(long, value_name = "FILE")]
    workstation: PathBuf,
    /// The cell's CRCL server.
    #[arg(long, value_name = "HOST:PORT")]
    crcl: String,
    /// The kit design to build (must be one of the goal's designs).
    #[arg(long, value_name = "DESIGN")]
    kit: String,
    /// The goal workstation file: the cell with the kit built.
    #[arg(long, value_name = "FILE")]
    goal: Option<PathBuf>,
    /// The world model database (default: a SQLite file beside the workstation file).
    #[arg(long, value_name = "URL")]
    db: Option<String>,
    /// Skill documents (default: the shipped set); every `*.xml` directly in DIR.
    #[arg(long, value_name = "DIR")]
    skills: Option<PathBuf>,
    /// The cell whose vision queryable to ask (`kitfleet/<fleet>/cells/<cell>/vision`).
    #[arg(long, default_value = "cell-1")]
    cell: String,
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
        CellCommand::Run(args) => runtime()?.block_on(run_kit(args)),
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

async fn run_kit(args: RunArgs) -> anyhow::Result<ExitCode> {
    let Some(goal_path) = &args.goal else {
        bail!("--goal is required: planning a kit from its design alone needs a goal workstation");
    };
    let init = ontology::workstation::load_file(&args.workstation)
        .with_context(|| format!("loading {}", args.workstation.display()))?;
    let goal = ontology::workstation::load_file(goal_path)
        .with_context(|| format!("loading {}", goal_path.display()))?;
    if !goal.kit_designs.contains_key(&args.kit) {
        bail!(
            "{} has no kit design {} (it has: {})",
            goal_path.display(),
            args.kit,
            goal.kit_designs
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let skills = load_skills(args.skills.as_ref())?;
    let url = args.db.clone().unwrap_or_else(|| {
        format!(
            "sqlite://{}",
            args.workstation.with_extension("sqlite").display()
        )
    });
    let model = WorldModel::open(&url).await?;
    model.create_schema().await?;
    model.load(&init).await?;
    let (keys, session) = args.fleet.open().await?;
    let key = keys.cell_vision(&args.cell).context("--cell")?;
    let vision = ZenohVision::new(session, key, Duration::from_secs(5));
    let robot = Robot::connect(&args.crcl, Duration::from_secs(120))
        .await
        .with_context(|| format!("connecting to CRCL at {}", args.crcl))?;
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let config = BuildKitConfig {
        max_recoveries: args.max_recoveries,
        ..BuildKitConfig::default()
    };
    let mut agent = CellAgent::new(
        args.cell.clone(),
        Arc::new(skills),
        robot,
        Box::new(vision),
        model,
        init,
        Arc::new(ChannelSink(tx)),
        config,
    );
    let printer = tokio::spawn(async move {
        while let Some(e) = rx.recv().await {
            print_event(&e);
        }
    });
    let job = KitJob {
        order_id: "cli".into(),
        kit_index: 0,
        goal,
        plan: None,
    };
    let outcome = agent.build_kit(&job).await;
    drop(agent);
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
                    r.strategy, r.attempt, r.detail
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
        KitOutcome::Built {
            steps,
            report,
            recoveries,
        } => {
            println!(
                "built {} in {} ({} actions verified, {recoveries} recoveries)",
                report.design,
                report.tray,
                steps.len()
            );
            for s in &report.slots {
                let part = s.part.as_deref().unwrap_or("EMPTY");
                println!(
                    "  slot {:<40} {:<32} {part:<12} {:.4} m",
                    s.slot, s.sku, s.offset
                );
            }
            if report.complete() {
                println!("verification: every slot holds a part of its SKU");
                ExitCode::SUCCESS
            } else {
                println!("verification: FAILED, some slots are empty");
                ExitCode::FAILURE
            }
        }
        KitOutcome::Blocked { missing, reason } => {
            println!("blocked: {reason}");
            for (sku, n) in missing {
                println!("  short {n} of {sku}");
            }
            ExitCode::FAILURE
        }
        KitOutcome::Faulted { state_description } => {
            println!("faulted: {state_description}");
            ExitCode::FAILURE
        }
        KitOutcome::Failed {
            action,
            predicate,
            reason,
        } => {
            println!("failed at {action}: {predicate}: {reason}");
            ExitCode::FAILURE
        }
    }
}
