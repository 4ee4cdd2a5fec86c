//! `kitfleet bench planner`: kitting families, classic IPC domains and NIST's own problems,
//! kitfleet beside Fast Downward (STRIPS) and ENHSP (numeric), each run as a whole process,
//! every plan checked by VAL in the same run, with the issue-16 targets checked at the end.

use super::planner_runs::{Peers, Row, Who};
use crate::families::{Family, Variant};
use anyhow::Context;
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `kitfleet bench planner`.
#[derive(Args)]
pub struct PlannerBenchArgs {
    /// Families: tied, slots, many, gripper, logistics, blocksworld, depots, miconic,
    /// childsnack, nist (all of them by default).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "tied,slots,many,gripper,logistics,blocksworld,depots,miconic,childsnack,nist"
    )]
    pub family: Vec<String>,
    /// Sizes (parts, balls, packages, ...); each family's own list when not given.
    #[arg(long, value_delimiter = ',')]
    pub sizes: Vec<usize>,
    /// Seed of the random instances.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seconds after which a planner run is killed.
    #[arg(long, default_value_t = 60.0)]
    pub timeout: f64,
    /// Only run kitfleet (no Fast Downward or ENHSP).
    #[arg(long)]
    pub kitfleet_only: bool,
    /// Also run kitfleet with `--lookahead`.
    #[arg(long)]
    pub lookahead: bool,
    /// NIST's PDDLplans directory.
    #[arg(long, default_value = "data/nist/el-robotics-core/PDDLplans")]
    pub nist_dir: PathBuf,
}

/// One problem to run: a label, texts, the peers that can run it and the known optimum.
struct Case {
    family: String,
    size: String,
    variant: &'static str,
    domain: String,
    problem: String,
    peers: Vec<Who>,
    optimal: Option<usize>,
    kitting: bool,
}

/// How the targets fared over the run.
#[derive(Default)]
struct Tally {
    speed: (usize, usize),
    length: (usize, usize),
    optimal: (usize, usize),
    invalid: usize,
}

fn family_cases(args: &PlannerBenchArgs, family: Family) -> Vec<Case> {
    let sizes: Vec<usize> = if args.sizes.is_empty() {
        family.default_sizes().to_vec()
    } else {
        args.sizes.clone()
    };
    let mut out = Vec::new();
    for &n in &sizes {
        for &variant in family.variants() {
            let inst = family.generate(variant, n, args.seed);
            let numeric = variant == Variant::Numeric;
            out.push(Case {
                family: family.name().into(),
                size: n.to_string(),
                variant: if numeric { "numeric" } else { "strips" },
                domain: inst.domain,
                problem: inst.problem,
                peers: vec![if numeric {
                    Who::Enhsp
                } else {
                    Who::FastDownward
                }],
                optimal: inst.optimal_length,
                kitting: family.is_kitting(),
            });
        }
    }
    out
}

/// NIST's a2b1c1 (STRIPS) and every problem-fluents problem (numeric).
fn nist_cases(dir: &Path) -> anyhow::Result<Vec<Case>> {
    let read = |p: PathBuf| {
        std::fs::read_to_string(&p)
            .with_context(|| format!("cannot read {} (see --nist-dir)", p.display()))
    };
    let mut out = vec![Case {
        family: "nist".into(),
        size: "a2b1c1".into(),
        variant: "strips",
        domain: read(dir.join("domain-kitting.pddl"))?,
        problem: read(dir.join("a2b1c1/problem-a2b1c1.pddl"))?,
        peers: vec![Who::FastDownward, Who::Enhsp],
        optimal: None,
        kitting: false,
    }];
    let fluents = read(dir.join("domain-fluents.pddl"))?;
    for name in [
        "a2b1c1",
        "a2b2c1",
        "a2b3c3d1e1",
        "a2b3c5",
        "a4b3c2d1",
        "a4b3c3",
        "a4b4c2",
    ] {
        out.push(Case {
            family: "nist".into(),
            size: format!("fluents-{name}"),
            variant: "numeric",
            domain: fluents.clone(),
            problem: read(dir.join(format!("{name}/problem-fluents-{name}.pddl")))?,
            peers: vec![Who::Enhsp],
            optimal: None,
            kitting: false,
        });
    }
    Ok(out)
}

fn cases(args: &PlannerBenchArgs) -> anyhow::Result<Vec<Case>> {
    let mut out = Vec::new();
    for name in &args.family {
        if name == "nist" {
            out.extend(nist_cases(&args.nist_dir)?);
            continue;
        }
        let family = Family::from_name(name)
            .with_context(|| format!("unknown family `{name}`; see --help"))?;
        out.extend(family_cases(args, family));
    }
    Ok(out)
}

/// Run the planner benchmark.
pub fn run(args: PlannerBenchArgs) -> anyhow::Result<ExitCode> {
    let peers = Peers::find()?;
    let mut tally = Tally::default();
    println!(
        "{:>12} {:>18} {:>8} {:>14} {:>9} {:>7} {:>9}  status",
        "family", "size", "variant", "planner", "wall s", "length", "peak MiB"
    );
    for case in cases(&args)? {
        let dir = WorkDir::new(&format!(
            "kitfleet-bench-{}-{}-{}-{}",
            std::process::id(),
            case.family,
            case.size,
            case.variant
        ))?;
        let (dp, pp) = (
            dir.path().join("domain.pddl"),
            dir.path().join("problem.pddl"),
        );
        std::fs::write(&dp, &case.domain)?;
        std::fs::write(&pp, &case.problem)?;
        let mut who = vec![Who::Kitfleet];
        if args.lookahead {
            who.push(Who::KitfleetLookahead);
        }
        if !args.kitfleet_only {
            who.extend(&case.peers);
        }
        let mut rows = Vec::new();
        for w in who {
            let r = peers.run(w, dir.path(), &dp, &pp, args.timeout)?;
            let len = r.length.map_or("-".to_string(), |l| l.to_string());
            println!(
                "{:>12} {:>18} {:>8} {:>14} {:>9.3} {len:>7} {:>9.1}  {}",
                case.family,
                case.size,
                case.variant,
                w.label(),
                r.wall,
                r.rss_mib,
                r.status
            );
            rows.push((w, r));
        }
        compare(&case, &rows, &mut tally);
    }
    print_tally(&tally);
    Ok(ExitCode::SUCCESS)
}

/// Print the case's comparison line and count it against the targets.
fn compare(case: &Case, rows: &[(Who, Row)], tally: &mut Tally) {
    let Some((_, ours)) = rows.iter().find(|(w, _)| *w == Who::Kitfleet) else {
        return;
    };
    tally.invalid += rows
        .iter()
        .filter(|(_, r)| r.length.is_some() && !r.valid)
        .count();
    let peer = rows
        .iter()
        .filter(|(w, r)| !w.is_ours() && (r.valid || r.unsolvable))
        .min_by(|a, b| a.1.wall.total_cmp(&b.1.wall));
    let mut notes = Vec::new();
    if let Some((w, p)) = peer {
        let speedup = p.wall / ours.wall.max(1e-9);
        let need = if case.kitting { 5.0 } else { 1.0 };
        let solved = ours.valid || ours.unsolvable;
        notes.push(format!(
            "{speedup:.1}x faster than {} (target {need}x)",
            w.label()
        ));
        tally.speed.1 += 1;
        tally.speed.0 += usize::from(solved && speedup >= need);
        if let (Some(a), Some(b)) = (ours.length, p.length) {
            let ratio = a as f64 / b as f64;
            notes.push(format!(
                "length {ratio:.2}x {}'s (target <= 1.1x)",
                w.label()
            ));
            tally.length.1 += 1;
            tally.length.0 += usize::from(ratio <= 1.1);
        }
    }
    if let Some(opt) = case.optimal {
        tally.optimal.1 += 1;
        tally.optimal.0 += usize::from(ours.length == Some(opt));
        notes.push(format!("optimum {opt}"));
    }
    if !notes.is_empty() {
        println!(
            "{:>12} {:>18} {:>8}   kitfleet: {}",
            case.family,
            case.size,
            case.variant,
            notes.join("; ")
        );
    }
}

fn print_tally(t: &Tally) {
    println!("targets over this run:");
    println!(
        "  speed (5x the faster peer on kitting, 1x elsewhere): met on {} of {} problems",
        t.speed.0, t.speed.1
    );
    println!(
        "  plan length <= 1.1x the peer's: met on {} of {}",
        t.length.0, t.length.1
    );
    println!(
        "  optimal where the family knows its optimum: {} of {}",
        t.optimal.0, t.optimal.1
    );
    println!("  plans VAL rejected (any planner): {}", t.invalid);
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
