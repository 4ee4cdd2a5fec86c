//! `kitfleet bench faults`: BuildKit under ARIAC's faults and vision noise, seeded, beside the
//! blind baseline (the same cell with verification off) in one run.
//!
//! Each kit is built by a fresh sim-cell of NIST's Init1 over real CRCL on loopback, from the
//! plan kb-store would send (planned from the files, before anything is sensed). A kit that
//! ends unbuilt is tried again after the cell is cleared and restocked, as the orchestrator
//! places it again, up to [`ATTEMPTS`] times; start faults are not re-applied to a restocked
//! cell, as with a real cell's next batch of parts.

use std::path::{Path, PathBuf};
use std::pin::Pin;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use anyhow::Context;
use cell_agent::buildkit::{BuildKitConfig, CellAgent, KitFailure, KitJob, Workcell};
use cell_agent::events::EventSink;
use cell_agent::plan::{self, PlanStep};
use cell_agent::robot::Robot;
use cell_agent::vision::{VisionError, VisionSource};
use cell_agent::world_model::WorldModel;
use clap::Args;
use ontology::skill::SkillSet;
use ontology::workstation::Workstation;
use sim_cell::faults::{Blackout, DropFault, PartChoice, VisionNoise};
use sim_cell::{FaultPlan, SimCell, SimConfig, TimeScale};
use wire::msg::{BuildKitEvent, EventPhase, RecoveryCause, VisionQuery, VisionReply};

/// How many times a kit is tried (the orchestrator's default `--max-attempts`).
const ATTEMPTS: u32 = 3;

/// The parts of Init1 a flip or a fault can hit.
const PARTS: [&str; 4] = ["part_a_1", "part_a_2", "part_b_1", "part_c_1"];

/// Angle noise per millimetre of position noise: a camera of 2 mm has 5 mrad.
const MRAD_PER_MM: f64 = 2.5;

/// Arguments of `kitfleet bench faults`.
#[derive(Args)]
pub struct FaultsBenchArgs {
    /// Kits per fault kind and noise level.
    #[arg(long, default_value_t = 10)]
    kits: u32,
    /// Vision noise levels, σ per axis in millimetres, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 1.0, 2.0, 5.0])]
    noise: Vec<f64>,
    /// Seed of every fault choice.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Only these fault kinds (default: all), comma separated.
    #[arg(long, value_delimiter = ',', value_enum)]
    only: Vec<Fault>,
}

/// The faults the benchmark injects, one kind per row.
#[derive(Debug, Clone, Copy, PartialEq, clap::ValueEnum)]
enum Fault {
    None,
    Dropped,
    Flipped,
    Faulty,
    Blackout,
}

impl Fault {
    const ALL: [Fault; 5] = [
        Fault::None,
        Fault::Dropped,
        Fault::Flipped,
        Fault::Faulty,
        Fault::Blackout,
    ];

    fn name(self) -> &'static str {
        match self {
            Fault::None => "none",
            Fault::Dropped => "dropped part",
            Fault::Flipped => "flipped part",
            Fault::Faulty => "faulty part",
            Fault::Blackout => "vision blackout",
        }
    }

    /// The fault plan of kit `k` under `seed`, with `noise_mm` of vision noise.
    fn plan(self, k: u32, seed: u64, noise_mm: f64) -> FaultPlan {
        let part = |offset: u32| PARTS[((k + offset) as usize) % PARTS.len()].to_string();
        let mut plan = FaultPlan {
            seed: seed.wrapping_mul(1_000).wrapping_add(u64::from(k)),
            vision_noise: VisionNoise {
                position_sigma: noise_mm / 1_000.0,
                angle_sigma: noise_mm * MRAD_PER_MM / 1_000.0,
            },
            ..FaultPlan::default()
        };
        match self {
            Fault::None => {}
            // Carrying moves 1-3 carry the kit tray; 4 to 11 carry the four parts.
            Fault::Dropped => {
                plan.drop = DropFault {
                    at_move: Some(4 + (k % 8)),
                    probability: 0.0,
                }
            }
            Fault::Flipped => plan.flipped_parts = choice(part(0)),
            Fault::Faulty => plan.faulty_parts = choice(part(1)),
            Fault::Blackout => {
                plan.vision_blackouts = vec![Blackout {
                    from: 0.0,
                    until: 5.0 + f64::from(k % 4) * 5.0,
                }]
            }
        }
        plan
    }
}

fn choice(name: String) -> PartChoice {
    PartChoice {
        names: vec![name],
        probability: 0.0,
    }
}

/// How one kit went.
#[derive(Debug, Clone, Copy, Default)]
struct KitRun {
    built: bool,
    first_pass: bool,
    attempts: u32,
    recoveries: u32,
    sim_seconds: f64,
}

/// One row: a fault kind at a noise level.
#[derive(Debug, Default)]
struct Row {
    kits: Vec<KitRun>,
    checks: u64,
    alarms: u64,
    blind_bad: u32,
}

impl Row {
    fn built(&self) -> usize {
        self.kits.iter().filter(|k| k.built).count()
    }

    fn first_pass(&self) -> f64 {
        percent(
            self.kits.iter().filter(|k| k.first_pass).count(),
            self.kits.len(),
        )
    }

    fn recoveries(&self) -> u32 {
        self.kits.iter().map(|k| k.recoveries).sum()
    }

    fn attempts(&self) -> u32 {
        self.kits.iter().map(|k| k.attempts).sum()
    }

    fn mean_seconds(&self) -> f64 {
        let n = self.kits.len().max(1) as f64;
        self.kits.iter().map(|k| k.sim_seconds).sum::<f64>() / n
    }
}

fn percent(part: usize, whole: usize) -> f64 {
    100.0 * part as f64 / whole.max(1) as f64
}

/// Run the benchmark and print one line per fault kind and noise level.
pub fn run(args: FaultsBenchArgs, nist: super::NistWorkstations) -> anyhow::Result<ExitCode> {
    if cfg!(debug_assertions) {
        eprintln!("note: a debug build; run `cargo run --release` for figures worth quoting");
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the runtime")?;
    runtime.block_on(bench(args, nist))
}

async fn bench(args: FaultsBenchArgs, nist: super::NistWorkstations) -> anyhow::Result<ExitCode> {
    let dir = std::env::temp_dir().join(format!("kitfleet-bench-faults-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let (init_path, goal_path) = nist(&dir.join("nist"))?;
    let init = ontology::workstation::load_file(&init_path)?;
    let goal = ontology::workstation::load_file(&goal_path)?;
    let skills = Arc::new(bench_skills()?);
    let problem = plan::problem(&skills, &init, &goal)?;
    let steps = plan::solve(&skills, &problem, Duration::from_secs(60))?;
    let bench = Bench {
        dir: dir.clone(),
        init_path,
        init,
        goal,
        skills,
        steps,
    };
    println!(
        "{:<16} {:>5} {:>5} {:>6} {:>11} {:>10} {:>9} {:>12} {:>13} {:>10}",
        "fault",
        "noise",
        "kits",
        "built",
        "first pass",
        "recoveries",
        "attempts",
        "+s per fault",
        "false alarms",
        "blind bad"
    );
    let mut met = true;
    for &noise in &args.noise {
        let mut baseline = None;
        // The fault-free row always runs first: the others' added time is against it.
        let kinds = std::iter::once(Fault::None).chain(
            Fault::ALL
                .into_iter()
                .filter(|f| *f != Fault::None && (args.only.is_empty() || args.only.contains(f))),
        );
        for fault in kinds {
            let row = bench.row(fault, noise, &args).await?;
            let clean = *baseline.get_or_insert(row.mean_seconds());
            met &= report(fault, noise, &row, clean);
        }
    }
    println!(
        "targets: every kit built up to 2 mm of noise; false alarms ≤ 0.1 % of checks; the \
         blind baseline's bad kits all caught by the kit check (its column counts them)"
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(if met {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// Print one row; whether it meets the targets.
fn report(fault: Fault, noise: f64, row: &Row, clean_seconds: f64) -> bool {
    let added = if fault == Fault::None {
        "-".to_string()
    } else {
        format!("{:.1}", (row.mean_seconds() - clean_seconds).max(0.0))
    };
    let alarms = if fault == Fault::None {
        format!(
            "{:.3} %",
            100.0 * row.alarms as f64 / row.checks.max(1) as f64
        )
    } else {
        "-".to_string()
    };
    println!(
        "{:<16} {:>3} mm {:>5} {:>6} {:>9.0} % {:>10} {:>9} {:>12} {:>13} {:>7}/{}",
        fault.name(),
        noise,
        row.kits.len(),
        row.built(),
        row.first_pass(),
        row.recoveries(),
        row.attempts(),
        added,
        alarms,
        row.blind_bad,
        row.kits.len()
    );
    let all_built = noise > 2.0 || row.built() == row.kits.len();
    let quiet = fault != Fault::None || noise > 2.0 || row.alarms * 1_000 <= row.checks.max(1);
    all_built && quiet
}

/// The shipped skills with inspect-part pushed, as the demo's fleet runs them.
fn bench_skills() -> anyhow::Result<SkillSet> {
    let listed = |what: &str, errors: Vec<ontology::skill::SkillError>| {
        let lines: Vec<String> = errors.iter().map(ToString::to_string).collect();
        anyhow::anyhow!("{what}: {}", lines.join("; "))
    };
    let set = ontology::skill::shipped().map_err(|e| listed("the shipped skills", e))?;
    let doc = ontology::skill::parse_str("inspect-part.xml", crate::INSPECT_PART)?;
    set.with(doc).map_err(|e| listed("inspect-part", e))
}

/// What every kit of the benchmark shares.
struct Bench {
    dir: PathBuf,
    init_path: PathBuf,
    init: Workstation,
    goal: Workstation,
    skills: Arc<SkillSet>,
    steps: Vec<PlanStep>,
}

impl Bench {
    async fn row(&self, fault: Fault, noise: f64, args: &FaultsBenchArgs) -> anyhow::Result<Row> {
        let mut row = Row::default();
        for k in 0..args.kits {
            let plan = fault.plan(k, args.seed, noise);
            let counts = Arc::new(CheckCount::default());
            row.kits
                .push(self.kit(k, plan.clone(), true, &counts).await?);
            row.checks += counts.checks.load(Ordering::Relaxed);
            row.alarms += counts.recoveries.load(Ordering::Relaxed);
            let blind = self.kit(k, plan, false, &Arc::default()).await?;
            row.blind_bad += u32::from(!blind.built);
        }
        Ok(row)
    }

    /// Build kit `k` on a fresh cell with `faults`; `verify` off is the blind baseline (one
    /// attempt, nothing recovered).
    async fn kit(
        &self,
        k: u32,
        faults: FaultPlan,
        verify: bool,
        counts: &Arc<CheckCount>,
    ) -> anyhow::Result<KitRun> {
        let sim = SimCell::load(
            &self.init_path,
            SimConfig {
                time_scale: TimeScale::Instant,
                faults,
                ..SimConfig::default()
            },
        )?;
        let listener = tokio::net::TcpListener::bind(("127.0.0.1", 0)).await?;
        let addr = listener.local_addr()?;
        let server = tokio::spawn(sim_cell::net::crcl::serve(listener, sim.clone()));
        let mut agent = self.agent(&sim, addr, k, verify, counts).await?;
        let job = KitJob {
            order_id: "bench".into(),
            kit_index: k,
            goal: self.goal.clone(),
            plan: Some(self.steps.clone()),
        };
        let attempts = if verify { ATTEMPTS } else { 1 };
        let mut run = KitRun::default();
        while run.attempts < attempts {
            run.attempts += 1;
            let outcome = agent.build_kit(&job).await;
            tracing::info!(kit = k, attempt = run.attempts, verify, "{outcome:?}");
            if let Ok(built) = &outcome {
                run.recoveries += built.recoveries();
                run.built = true;
                run.first_pass = run.attempts == 1 && built.recoveries() == 0;
                break;
            }
            if matches!(outcome, Err(KitFailure::Faulted { .. })) || sim.ship_and_restock().is_err()
            {
                break;
            }
            agent = self.agent(&sim, addr, k, verify, counts).await?;
        }
        run.sim_seconds = sim.clock().now();
        server.abort();
        Ok(run)
    }

    async fn agent(
        &self,
        sim: &SimCell,
        addr: std::net::SocketAddr,
        k: u32,
        verify: bool,
        counts: &Arc<CheckCount>,
    ) -> anyhow::Result<CellAgent> {
        let db = self
            .dir
            .join(format!("cell-{k}-{verify}-{}.sqlite", next_id()));
        let model = WorldModel::open(&sqlite_url(&db)).await?;
        model.create_schema().await?;
        model.load(&self.init).await?;
        let robot = Robot::connect(&addr.to_string(), Duration::from_secs(30)).await?;
        let workcell = Workcell {
            robot,
            vision: Box::new(InProcessVision(sim.vision())),
            model,
            init: self.init.clone(),
        };
        let config = BuildKitConfig {
            verify,
            ..BuildKitConfig::default()
        };
        let sink: Arc<dyn EventSink> = counts.clone();
        Ok(CellAgent::new(
            "bench",
            Arc::clone(&self.skills),
            workcell,
            sink,
            config,
        ))
    }
}

fn sqlite_url(path: &Path) -> String {
    format!("sqlite://{}", path.display())
}

fn next_id() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// The sim's vision answered in process, through the same messages as its queryable: the
/// benchmark measures BuildKit, not Zenoh.
struct InProcessVision(sim_cell::Vision);

impl VisionSource for InProcessVision {
    fn query(
        &self,
        q: VisionQuery,
    ) -> Pin<Box<dyn Future<Output = Result<VisionReply, VisionError>> + Send + '_>> {
        let reply = sim_cell::net::vision::answer(&self.0, &q);
        Box::pin(async move { Ok(reply) })
    }
}

/// Predicate checks made, and recoveries other than late binding, from the events: in a run
/// without faults each such recovery is a false alarm.
#[derive(Default)]
struct CheckCount {
    checks: AtomicU64,
    recoveries: AtomicU64,
}

impl EventSink for CheckCount {
    fn emit(&self, event: BuildKitEvent) {
        let phase = EventPhase::try_from(event.phase).unwrap_or(EventPhase::Unspecified);
        if matches!(phase, EventPhase::Precondition | EventPhase::Effect) {
            let n = event.predicates.len() as u64;
            self.checks.fetch_add(n, Ordering::Relaxed);
        }
        let alarm = event
            .recovery
            .as_ref()
            .is_some_and(|r| r.cause() != RecoveryCause::LateBinding);
        if alarm && phase == EventPhase::Failed {
            self.recoveries.fetch_add(1, Ordering::Relaxed);
        }
    }
}
