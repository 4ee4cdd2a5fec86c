//! `kitfleet plan` and `kitfleet validate-plan`.
//!
//! Exit codes of `plan`: 0 a plan was found, 10 proven unsolvable, 11 time-out, 1 error.

use anyhow::Context;
use clap::Args;
use planner::external::ExternalPlanner;
use planner::{Outcome, SearchOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

/// Exit code for a proven-unsolvable problem.
pub const EXIT_UNSOLVABLE: u8 = 10;
/// Exit code for a time-out.
pub const EXIT_TIMEOUT: u8 = 11;

/// Arguments of `kitfleet plan`.
#[derive(Args)]
pub struct PlanArgs {
    /// PDDL domain file.
    pub domain: PathBuf,
    /// PDDL problem file.
    pub problem: PathBuf,
    /// Optimal plans (A* with an admissible heuristic); for small problems.
    #[arg(long)]
    pub optimal: bool,
    /// `builtin`, or `external:'CMD'` where CMD may use {domain}, {problem} and {plan}.
    #[arg(long, default_value = "builtin")]
    pub planner: String,
    /// Write the plan to this file instead of standard output.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Give up after this many seconds.
    #[arg(long)]
    pub timeout: Option<f64>,
    /// Greedy search also applies relaxed plans ahead: fewer states on some domains, but
    /// longer plans on others (planner/README.md measures it); off by default.
    #[arg(long)]
    pub lookahead: bool,
}

/// Arguments of `kitfleet validate-plan`.
#[derive(Args)]
pub struct ValidatePlanArgs {
    /// PDDL domain file.
    pub domain: PathBuf,
    /// PDDL problem file.
    pub problem: PathBuf,
    /// Plan file in IPC format.
    pub plan: PathBuf,
}

fn read(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

fn load(domain: &Path, problem: &Path) -> anyhow::Result<(planner::Domain, planner::Problem)> {
    let d = planner::parse_domain(&domain.display().to_string(), &read(domain)?)?;
    let p = planner::parse_problem(&problem.display().to_string(), &read(problem)?, &d)?;
    Ok((d, p))
}

/// Run `kitfleet plan`.
pub fn run_plan(args: PlanArgs) -> anyhow::Result<ExitCode> {
    let (domain, problem) = load(&args.domain, &args.problem)?;
    let timeout = args.timeout.map(Duration::from_secs_f64);
    let outcome = if let Some(cmd) = args.planner.strip_prefix("external:") {
        let (outcome, stats) =
            ExternalPlanner::new(cmd).solve(&args.domain, &args.problem, timeout)?;
        eprintln!(
            "external planner: {:.3} s, peak {} KiB",
            stats.wall.as_secs_f64(),
            stats.max_rss_kib
        );
        if let Outcome::Plan(plan) = &outcome {
            let report = planner::validate(&domain, &problem, plan);
            if let Some(f) = &report.failure {
                eprintln!("warning: the external plan is not valid: {f}");
            }
        }
        outcome
    } else if args.planner == "builtin" {
        let opts = SearchOptions {
            optimal: args.optimal,
            timeout,
            lookahead: args.lookahead,
            ..Default::default()
        };
        let (outcome, stats) = planner::solve_with_stats(&domain, &problem, &opts)?;
        eprintln!(
            "{} facts, {} actions; grounding {:.3} s, search {:.3} s, {} states expanded",
            stats.facts,
            stats.actions,
            stats.ground_time.as_secs_f64(),
            stats.search_time.as_secs_f64(),
            stats.search.expanded
        );
        outcome
    } else {
        anyhow::bail!(
            "--planner must be `builtin` or `external:'CMD'`, not `{}`",
            args.planner
        );
    };
    match outcome {
        Outcome::Plan(plan) => {
            let text = plan.to_ipc();
            match &args.output {
                Some(path) => std::fs::write(path, &text)
                    .with_context(|| format!("cannot write {}", path.display()))?,
                None => print!("{text}"),
            }
            eprintln!("plan: {} steps", plan.len());
            Ok(ExitCode::SUCCESS)
        }
        Outcome::Unsolvable(why) => {
            eprintln!("unsolvable: {why}");
            Ok(ExitCode::from(EXIT_UNSOLVABLE))
        }
        Outcome::Timeout(why) => {
            eprintln!("timeout: {why}");
            Ok(ExitCode::from(EXIT_TIMEOUT))
        }
    }
}

/// Run `kitfleet validate-plan`.
pub fn run_validate(args: ValidatePlanArgs) -> anyhow::Result<ExitCode> {
    let (domain, problem) = load(&args.domain, &args.problem)?;
    let plan = planner::Plan::parse_ipc(&args.plan.display().to_string(), &read(&args.plan)?)?;
    let report = planner::validate(&domain, &problem, &plan);
    match &report.failure {
        None => {
            let metric = report
                .metric
                .map_or_else(String::new, |m| format!(", metric {m}"));
            println!("valid: {} steps{metric}", plan.len());
            Ok(ExitCode::SUCCESS)
        }
        Some(f) => {
            println!("invalid: {f}");
            Ok(ExitCode::FAILURE)
        }
    }
}
