//! `kitfleet bench verify`: the spatial cost of checking one action's preconditions and
//! effects, with the BVH broad phase and the naive all-pairs baseline, in one run.

use clap::Args;
use std::process::ExitCode;

use crate::verify_cell as bench;

/// Microseconds a check may take at 1,000 objects.
const TARGET_US: f64 = 50.0;

/// Speed-up over all-pairs wanted at 1,000 objects.
const TARGET_SPEEDUP: f64 = 10.0;

/// Arguments of `kitfleet bench verify`.
#[derive(Args)]
pub struct VerifyBenchArgs {
    /// Object counts in the cell, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = bench::DEFAULT_SIZES)]
    objects: Vec<usize>,
}

/// Run the verification benchmark and print one line per size.
pub fn run(args: VerifyBenchArgs) -> anyhow::Result<ExitCode> {
    if cfg!(debug_assertions) {
        eprintln!("note: a debug build; run `cargo run --release` for figures worth quoting");
    }
    println!(
        "{:>8}  {:>8}  {:>12}  {:>14}  {:>8}  {:>10}",
        "objects", "checks", "bvh µs/check", "naive µs/check", "speed-up", "update µs"
    );
    let mut met = true;
    for &n in &args.objects {
        let rows = bench::run(&[n])?;
        let Some(row) = rows.first() else {
            anyhow::bail!("benchmark returned no row for {n} objects");
        };
        println!(
            "{:>8}  {:>8}  {:>12.2}  {:>14.2}  {:>7.1}×  {:>10.3}",
            row.objects,
            row.checks,
            row.bvh_us,
            row.naive_us,
            row.speedup(),
            row.update_us
        );
        if n == 1_000 {
            met = row.bvh_us < TARGET_US && row.speedup() >= TARGET_SPEEDUP;
        }
    }
    println!(
        "one check = 10 ISR queries of a take-part/place-part step; target at 1,000 objects: \
         < {TARGET_US} µs and ≥ {TARGET_SPEEDUP}× all-pairs"
    );
    Ok(if met {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
