//! Helpers shared by the planner's integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use planner::{Domain, Outcome, Plan, Problem, SearchOptions};

/// Read and parse a domain and problem from files.
pub fn load(domain: &Path, problem: &Path) -> (Domain, Problem) {
    let d = planner::parse_domain(
        &domain.display().to_string(),
        &std::fs::read_to_string(domain).unwrap(),
    )
    .unwrap();
    let p = planner::parse_problem(
        &problem.display().to_string(),
        &std::fs::read_to_string(problem).unwrap(),
        &d,
    )
    .unwrap();
    (d, p)
}

/// Parse texts.
pub fn load_text(domain: &str, problem: &str) -> (Domain, Problem) {
    let d = planner::parse_domain("domain.pddl", domain).unwrap();
    let p = planner::parse_problem("problem.pddl", problem, &d).unwrap();
    (d, p)
}

/// Solve, expecting a plan.
pub fn plan_of(d: &Domain, p: &Problem, opts: &SearchOptions) -> Plan {
    match planner::solve(d, p, opts).unwrap() {
        Outcome::Plan(plan) => plan,
        other => panic!("expected a plan, got {other:?}"),
    }
}

/// Write texts into a fresh directory and return it with the file paths.
pub struct Files {
    pub dir: tempfile::TempDir,
    pub domain: PathBuf,
    pub problem: PathBuf,
}

pub fn files(domain: &str, problem: &str) -> Files {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("domain.pddl");
    let p = dir.path().join("problem.pddl");
    std::fs::write(&d, domain).unwrap();
    std::fs::write(&p, problem).unwrap();
    Files {
        dir,
        domain: d,
        problem: p,
    }
}

/// VAL's verdict on a plan given as a value.
pub fn val_verdict(domain: &Path, problem: &Path, plan: &Plan) -> Result<String, String> {
    let f = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(f.path(), plan.to_ipc()).unwrap();
    test_peers::val_accepts(domain, problem, f.path())
}

/// Broken variants of a plan: a step deleted, two adjacent steps swapped, an argument corrupted.
pub fn broken_variants(plan: &Plan, objects: &[String]) -> Vec<(String, Plan)> {
    let mut out = Vec::new();
    let n = plan.steps.len();
    for &i in &[0, n / 2, n.saturating_sub(1)] {
        if i < n {
            let mut p = plan.clone();
            p.steps.remove(i);
            out.push((format!("step {} deleted", i + 1), p));
        }
    }
    for &i in &[0, n / 3, n / 2] {
        if i + 1 < n {
            let mut p = plan.clone();
            p.steps.swap(i, i + 1);
            out.push((format!("steps {} and {} swapped", i + 1, i + 2), p));
        }
    }
    for &i in &[1, n / 2] {
        if i < n && !plan.steps[i].args.is_empty() {
            let mut p = plan.clone();
            let a = &mut p.steps[i].args[0];
            // Another object of the problem, so the step stays well-formed but usually wrong.
            if let Some(o) = objects.iter().find(|o| *o != a) {
                *a = o.clone();
            }
            out.push((format!("step {} argument 1 corrupted", i + 1), p));
        }
    }
    out
}

/// Every object name of a problem.
pub fn objects(p: &Problem) -> Vec<String> {
    p.objects.iter().map(|o| o.name.clone()).collect()
}

/// Assert that the built-in validator and VAL agree on a plan; return the verdict.
pub fn assert_agree(
    d: &Domain,
    p: &Problem,
    dpath: &Path,
    ppath: &Path,
    plan: &Plan,
    what: &str,
) -> bool {
    let ours = planner::validate(d, p, plan);
    let val = val_verdict(dpath, ppath, plan);
    assert_eq!(
        ours.is_valid(),
        val.is_ok(),
        "{what}: built-in says {:?}, VAL says {:?}",
        ours.failure,
        val
    );
    ours.is_valid()
}
