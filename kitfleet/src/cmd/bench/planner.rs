//! `kitfleet bench planner`: the kitting family at several sizes, kitfleet beside Fast Downward
//! (STRIPS variant) and ENHSP (numeric variant), each run as a whole process.

use anyhow::Context;
use clap::Args;
use planner::bench_family::{self, Variant};
use planner::external::{RunStats, run_command};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Duration;

/// Arguments of `kitfleet bench planner`.
#[derive(Args)]
pub struct PlannerBenchArgs {
    /// Numbers of parts to generate problems for.
    #[arg(long, value_delimiter = ',', default_value = "4,16,64,256,1024")]
    pub sizes: Vec<usize>,
    /// Seconds after which a planner run is killed.
    #[arg(long, default_value_t = 300.0)]
    pub timeout: f64,
    /// Only run kitfleet (no Fast Downward or ENHSP).
    #[arg(long)]
    pub kitfleet_only: bool,
    /// Also run kitfleet with `--lookahead`.
    #[arg(long)]
    pub lookahead: bool,
}

struct Row {
    wall: f64,
    length: Option<usize>,
    rss_mib: f64,
    status: String,
}

fn site_packages() -> anyhow::Result<PathBuf> {
    let out = Command::new("python3")
        .args([
            "-c",
            "import sysconfig; print(sysconfig.get_paths()['purelib'])",
        ])
        .output()
        .context("cannot run python3 to find Fast Downward and ENHSP")?;
    Ok(PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
}

fn row(stats: RunStats, plan: &Path, domain: &planner::Domain, problem: &planner::Problem) -> Row {
    let rss_mib = stats.max_rss_kib as f64 / 1024.0;
    let wall = stats.wall.as_secs_f64();
    if stats.timed_out {
        return Row {
            wall,
            length: None,
            rss_mib,
            status: "timeout".into(),
        };
    }
    let parsed = std::fs::read_to_string(plan)
        .ok()
        .and_then(|t| planner::Plan::parse_ipc("plan", &t).ok());
    match parsed {
        Some(p) => {
            let report = planner::validate(domain, problem, &p);
            let status = if report.is_valid() {
                "valid".to_string()
            } else {
                "INVALID".to_string()
            };
            Row {
                wall,
                length: Some(p.len()),
                rss_mib,
                status,
            }
        }
        None => Row {
            wall,
            length: None,
            rss_mib,
            status: format!("no plan (exit {:?})", stats.exit_code),
        },
    }
}

/// Run the planner benchmark.
pub fn run(args: PlannerBenchArgs) -> anyhow::Result<ExitCode> {
    let timeout = Some(Duration::from_secs_f64(args.timeout));
    let me = std::env::current_exe().context("cannot find the kitfleet binary")?;
    let sp = site_packages()?;
    let fd = sp.join("up_fast_downward/downward/fast-downward.py");
    let enhsp = sp.join("up_enhsp/ENHSP/enhsp.jar");
    println!(
        "{:>6} {:>8} {:>14} {:>9} {:>7} {:>9}  status",
        "parts", "variant", "planner", "wall s", "length", "peak MiB"
    );
    for &n in &args.sizes {
        let mut best_peer = f64::INFINITY;
        let mut ours_worst: f64 = 0.0;
        for variant in [Variant::Strips, Variant::Numeric] {
            // kitfleet does not depend on tempfile; a per-process directory, removed at the end.
            let dir = WorkDir::new(&format!(
                "kitfleet-bench-{}-{n}-{variant:?}",
                std::process::id()
            ))?;
            let (dt, pt) = bench_family::generate(variant, n);
            let (dp, pp) = (
                dir.path().join("domain.pddl"),
                dir.path().join("problem.pddl"),
            );
            std::fs::write(&dp, &dt)?;
            std::fs::write(&pp, &pt)?;
            let domain = planner::parse_domain("domain.pddl", &dt)?;
            let problem = planner::parse_problem("problem.pddl", &pt, &domain)?;
            let name = if variant == Variant::Strips {
                "strips"
            } else {
                "numeric"
            };
            let mut runs: Vec<(&str, Command, PathBuf)> = Vec::new();
            let ours_plan = dir.path().join("kitfleet.plan");
            let mut ours = Command::new(&me);
            ours.arg("plan")
                .arg(&dp)
                .arg(&pp)
                .arg("-o")
                .arg(&ours_plan)
                .arg("--timeout")
                .arg(args.timeout.to_string());
            runs.push(("kitfleet", ours, ours_plan));
            if args.lookahead {
                let la_plan = dir.path().join("kitfleet-lookahead.plan");
                let mut la = Command::new(&me);
                la.arg("plan")
                    .arg(&dp)
                    .arg(&pp)
                    .arg("-o")
                    .arg(&la_plan)
                    .arg("--lookahead");
                la.arg("--timeout").arg(args.timeout.to_string());
                runs.push(("kitfleet-la", la, la_plan));
            }
            if !args.kitfleet_only {
                let peer_plan = dir.path().join("peer.plan");
                if variant == Variant::Strips {
                    let mut c = Command::new("python3");
                    c.arg(&fd)
                        .args(["--alias", "lama-first", "--plan-file"])
                        .arg(&peer_plan)
                        .arg(&dp)
                        .arg(&pp);
                    runs.push(("fast-downward", c, peer_plan));
                } else {
                    let mut c = Command::new("java");
                    c.arg("-jar")
                        .arg(&enhsp)
                        .arg("-o")
                        .arg(&dp)
                        .arg("-f")
                        .arg(&pp)
                        .arg("-sp")
                        .arg(&peer_plan);
                    c.args(["-planner", "sat-hmrphj"]);
                    runs.push(("enhsp", c, peer_plan));
                }
            }
            for (who, mut cmd, plan) in runs {
                cmd.current_dir(dir.path());
                let stats = run_command(&mut cmd, timeout)?;
                let r = row(stats, &plan, &domain, &problem);
                let len = r.length.map_or("-".to_string(), |l| l.to_string());
                println!(
                    "{n:>6} {name:>8} {who:>14} {:>9.3} {len:>7} {:>9.1}  {}",
                    r.wall, r.rss_mib, r.status
                );
                match who {
                    "kitfleet" => ours_worst = ours_worst.max(r.wall),
                    "kitfleet-la" => {}
                    _ if r.length.is_some() => best_peer = best_peer.min(r.wall),
                    _ => {}
                }
            }
        }
        if best_peer.is_finite() {
            println!(
                "{n:>6} kitfleet's slower variant is {:.1}x faster than the faster peer run",
                best_peer / ours_worst
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A scratch directory removed on drop.
struct WorkDir(PathBuf);

impl WorkDir {
    fn new(name: &str) -> anyhow::Result<Self> {
        let p = std::env::temp_dir().join(name);
        std::fs::create_dir_all(&p).with_context(|| format!("cannot create {}", p.display()))?;
        Ok(WorkDir(p))
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for WorkDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
