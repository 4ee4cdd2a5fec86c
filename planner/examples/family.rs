//! Write a benchmark-family domain and problem: `cargo run --example family strips|numeric N DIR`.

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let v = if args[1] == "numeric" {
        planner::bench_family::Variant::Numeric
    } else {
        planner::bench_family::Variant::Strips
    };
    let n: usize = args[2].parse().unwrap_or(4);
    let (d, p) = planner::bench_family::generate(v, n);
    std::fs::write(format!("{}/domain.pddl", args[3]), d)?;
    std::fs::write(format!("{}/problem.pddl", args[3]), p)
}
