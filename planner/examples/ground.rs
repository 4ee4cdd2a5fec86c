//! Print the ground actions of a domain and problem: `cargo run --example ground D P`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let domain = planner::parse_domain(&args[1], &std::fs::read_to_string(&args[1])?)?;
    let problem = planner::parse_problem(&args[2], &std::fs::read_to_string(&args[2])?, &domain)?;
    let task = planner::ground::ground(&domain, &problem)?;
    for a in &task.actions {
        let pre: Vec<&str> = a
            .pre
            .num
            .iter()
            .map(|&c| task.num_conds[c as usize].text.as_str())
            .collect();
        println!("{} num-pre {:?} num-eff {:?}", a.display(), pre, a.eff.num);
    }
    println!(
        "goal num {:?}",
        task.goal
            .num
            .iter()
            .map(|&c| &task.num_conds[c as usize].text)
            .collect::<Vec<_>>()
    );
    println!("vars {:?} init {:?}", task.vars, task.init.vals);
    Ok(())
}
