//! Solve a domain and problem and print the IPC plan:
//! `cargo run --example solve D P [--optimal] [--lookahead] [--landmarks] [--no-join] [--no-preferred] [--no-symmetry]`
//! (each flag turns one search feature from its default, to measure what it buys).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (d, p) = (&args[1], &args[2]);
    let flag = |f: &str| args.iter().any(|a| a == f);
    let domain = planner::parse_domain(d, &std::fs::read_to_string(d)?)?;
    let problem = planner::parse_problem(p, &std::fs::read_to_string(p)?, &domain)?;
    let opts = planner::SearchOptions {
        optimal: flag("--optimal"),
        lookahead: flag("--lookahead"),
        landmarks: flag("--landmarks"),
        join_landmark_searches: !flag("--no-join"),
        preferred_operators: !flag("--no-preferred"),
        symmetry: !flag("--no-symmetry"),
        ..Default::default()
    };
    let (out, stats) = planner::solve_with_stats(&domain, &problem, &opts)?;
    eprintln!("{stats:?}");
    match out {
        planner::Outcome::Plan(plan) => print!("{}", plan.to_ipc()),
        other => println!("{other:?}"),
    }
    Ok(())
}
