//! Solve a domain and problem and print the IPC plan: `cargo run --example solve D P [--optimal]`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (d, p) = (&args[1], &args[2]);
    let domain = planner::parse_domain(d, &std::fs::read_to_string(d)?)?;
    let problem = planner::parse_problem(p, &std::fs::read_to_string(p)?, &domain)?;
    let opts = planner::SearchOptions {
        optimal: args.iter().any(|a| a == "--optimal"),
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
