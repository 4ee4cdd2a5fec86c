//! `kitfleet bench orchestrate`: assignment speed and makespan in simulated time, quickest finish
//! against round-robin, in one run.

use crate::fleet_sim as bench;
use clap::Args;
use std::process::ExitCode;

/// Seconds allowed to assign 10,000 orders over 100 cells.
const TARGET_ASSIGN_SECS: f64 = 1.0;

/// Makespan allowed over the lower bound.
const TARGET_RATIO: f64 = 1.05;

/// Arguments of `kitfleet bench orchestrate`.
#[derive(Args)]
pub struct OrchestrateBenchArgs {
    /// Fleet sizes, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [10, 100])]
    cells: Vec<usize>,
    /// Order counts (one kit each), comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1000, 10000])]
    orders: Vec<usize>,
}

/// Run the orchestration benchmark and print one line per fleet size and order count.
pub fn run(args: OrchestrateBenchArgs) -> anyhow::Result<ExitCode> {
    if cfg!(debug_assertions) {
        eprintln!("note: a debug build; run `cargo run --release` for figures worth quoting");
    }
    println!(
        "{:>5}  {:>6}  {:>9}  {:>9}  {:>17}  {:>17}  {:>13}  {:>7}",
        "cells",
        "orders",
        "assign ms",
        "bound s",
        "quickest s (×lb)",
        "round-robin s (×lb)",
        "high/normal s",
        "blocked"
    );
    let mut met = true;
    for &cells in &args.cells {
        for &orders in &args.orders {
            let r = bench::run(cells, orders);
            println!(
                "{:>5}  {:>6}  {:>9.1}  {:>9.0}  {:>9.0} ({:>5.3})  {:>11.0} ({:>5.3})  {:>6.0}/{:<6.0}  {:>7}",
                r.cells,
                r.orders,
                r.assign_secs * 1e3,
                r.lower_bound_secs,
                r.quickest.makespan_secs,
                r.quickest.ratio,
                r.round_robin.makespan_secs,
                r.round_robin.ratio,
                r.high_mean_finish_secs,
                r.normal_mean_finish_secs,
                r.blocked
            );
            met &= r.quickest.ratio <= TARGET_RATIO
                && r.quickest.makespan_secs < r.round_robin.makespan_secs
                && r.blocked == 0;
            if cells == 100 && orders == 10_000 {
                met &= r.assign_secs < TARGET_ASSIGN_SECS;
            }
        }
    }
    println!(
        "simulated time, durations from each design's plan per cell; lower bound = max(fluid LP \
         bound, longest kit); targets: 10,000 orders over 100 cells assigned in < \
         {TARGET_ASSIGN_SECS} s, makespan ≤ {TARGET_RATIO}× bound, better than round-robin"
    );
    Ok(if met {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
