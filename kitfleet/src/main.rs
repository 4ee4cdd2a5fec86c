//! `kitfleet`: every service and every operator command as a subcommand.

mod cmd;
mod data_home;
mod nist;

use clap::{Parser, Subcommand};

/// jemalloc, not glibc's malloc: a skill apply is thousands of small allocations and frees,
/// and with a hundred cells' threads glibc spent about a third of the rollout bench's CPU in
/// malloc, free and `malloc_consolidate`; jemalloc halves an apply and keeps an agent's
/// resident memory under 20 MiB (mimalloc, tried first, took 32).
#[global_allocator]
static GLOBAL: tikv_jemallocator::Jemalloc = tikv_jemallocator::Jemalloc;

/// kitfleet: robotic kitting cells whose skills live in a knowledge base, not in code.
#[derive(Parser)]
#[command(name = "kitfleet", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a whole fleet in one process: kb-store, orchestrator and simulated cells.
    Demo(cmd::demo::DemoArgs),
    /// Generate PDDL domains and problems from the ontology.
    #[command(subcommand)]
    Pddl(cmd::pddl::PddlCommand),
    /// Check ontology, workstation and skill documents.
    #[command(subcommand)]
    Ontology(cmd::ontology::OntologyCommand),
    /// Plan: solve a PDDL domain and problem with the built-in or an external planner.
    Plan(cmd::plan::PlanArgs),
    /// Validate a plan against a domain and problem; report the first failing step.
    ValidatePlan(cmd::plan::ValidatePlanArgs),
    /// Run the simulated kitting workcell.
    #[command(subcommand)]
    Sim(cmd::sim::SimCommand),
    /// Run a cell agent: BuildKit against a CRCL cell, verifying every step.
    #[command(subcommand)]
    Cell(cmd::cell::CellCommand),
    /// Run a bare Zenoh router: the host's meeting point when it runs no kb-store.
    Router(cmd::router::RouterArgs),
    /// Run the knowledge-base store (by default also the host's Zenoh router).
    #[command(subcommand)]
    Kb(cmd::kb::KbCommand),
    /// Push, list and show skill documents in the fleet's knowledge base.
    #[command(subcommand)]
    Skill(cmd::skill::SkillCommand),
    /// Run the orchestrator service.
    #[command(subcommand)]
    Orchestrator(cmd::orchestrator::OrchestratorCommand),
    /// Submit kit orders and follow them.
    #[command(subcommand)]
    Order(cmd::order::OrderCommand),
    /// A live table of every cell: state, kit, action, last verification, skills, alive/lost.
    Watch(cmd::watch::WatchArgs),
    /// The fleet's web console (read-only): cells, a drawing of each, orders, skills, events.
    Console(cmd::console::ConsoleArgs),
    /// The fleet's keys: CA, certificates, signing keys, roster and access-control policy.
    #[command(subcommand)]
    Keys(cmd::keys::KeysCommand),
    /// Benchmarks that print their figures beside a baseline (the kitfleet-bench crate).
    #[command(subcommand)]
    Bench(kitfleet_bench::BenchCommand),
}

fn main() -> std::process::ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("KITFLEET_LOG")
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn,zenoh=error")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Orchestrator(c) => cmd::orchestrator::run(c),
        Command::Order(c) => cmd::order::run(c),
        Command::Pddl(c) => cmd::pddl::run(c),
        Command::Ontology(c) => cmd::ontology::run(c),
        Command::Plan(a) => cmd::plan::run_plan(a),
        Command::ValidatePlan(a) => cmd::plan::run_validate(a),
        Command::Sim(c) => cmd::sim::run(c),
        Command::Cell(c) => cmd::cell::run(c),
        Command::Kb(c) => cmd::kb::run(c),
        Command::Router(a) => cmd::router::run(a),
        Command::Skill(c) => cmd::skill::run(c),
        Command::Watch(a) => cmd::watch::run(a),
        Command::Console(a) => cmd::console::run(a),
        Command::Bench(c) => kitfleet_bench::run(c, nist::workstations),
        Command::Keys(c) => cmd::keys::run(c),
    };
    match result {
        Ok(code) => code,
        Err(e) => cmd::security::fail(&format!("{e:#}")),
    }
}
