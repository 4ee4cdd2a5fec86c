//! h^FF along a given plan, to compare our heuristic with another planner's on the same states:
//! `cargo run --release --example hpath D P PLAN [DIR]`. Prints, per state of the plan, h^FF,
//! whether the plan's next action is preferred and how many are. With `DIR`, each state is also
//! written as a problem (`DIR/p<k>.pddl`, the state before step k, and `DIR/final.pddl`), whose
//! initial heuristic value Fast Downward prints
//! (`--evaluator "hff=ff()" --search "lazy_greedy([hff],preferred=[hff],bound=0)"`).

use planner::heuristic::{Heuristic, Kind};
use planner::state::State;
use planner::task::Task;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// The problem text with its initial state replaced by `s`.
fn as_problem(text: &str, task: &Task, s: &State) -> Res<String> {
    let init_at = text.find("(:init").ok_or("no (:init")?;
    let goal_at = text.find("(:goal").ok_or("no (:goal")?;
    let facts: Vec<&str> = s
        .true_facts()
        .map(|f| task.facts[f as usize].as_str())
        .collect();
    Ok(format!(
        "{}(:init {})\n{}",
        &text[..init_at],
        facts.join(" "),
        &text[goal_at..]
    ))
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, d, p, pl, rest @ ..] = &args[..] else {
        return Err("usage: hpath DOMAIN PROBLEM PLAN [DIR]".into());
    };
    let out = rest.first();
    let domain = planner::parse_domain(d, &std::fs::read_to_string(d)?)?;
    let text = std::fs::read_to_string(p)?;
    let problem = planner::parse_problem(p, &text, &domain)?;
    let task = planner::ground::ground(&domain, &problem)?;
    let plan = planner::Plan::parse_ipc(pl, &std::fs::read_to_string(pl)?)?;
    let mut h = Heuristic::new(&task, Kind::Ff, true);
    let mut s = task.init.clone();
    for (k, step) in plan.steps.iter().enumerate() {
        let e = h.eval(&s).ok_or("a relaxed dead end")?;
        let name = step.display();
        let a = task
            .actions
            .iter()
            .position(|a| a.display() == name)
            .ok_or_else(|| format!("no action {name}"))?;
        let pref = e.preferred.contains(&(a as u32));
        println!(
            "{k} h={} preferred={pref} of {} {name}",
            e.h,
            e.preferred.len()
        );
        if let Some(dir) = out {
            std::fs::write(format!("{dir}/p{k}.pddl"), as_problem(&text, &task, &s)?)?;
        }
        s = task.apply(&task.actions[a], &s);
    }
    let h_end = h.eval(&s).map(|e| e.h);
    println!("end h={h_end:?} goal={}", task.is_goal(&s));
    if let Some(dir) = out {
        std::fs::write(format!("{dir}/final.pddl"), as_problem(&text, &task, &s)?)?;
    }
    Ok(())
}
