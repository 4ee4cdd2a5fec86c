//! A search whose cancel flag is set gives up with a reason that says so.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use kitfleet_bench::families::Variant;
use kitfleet_bench::families::tied::generate;
use planner::{Outcome, SearchOptions};

#[test]
fn a_cancelled_search_gives_up_and_says_why() {
    let (domain_text, problem_text) = generate(Variant::Strips, 12);
    let domain = planner::parse_domain("bench domain", &domain_text).unwrap();
    let problem = planner::parse_problem("bench problem", &problem_text, &domain).unwrap();
    for optimal in [false, true] {
        let options = SearchOptions {
            optimal,
            cancel: Some(Arc::new(AtomicBool::new(true))),
            ..Default::default()
        };
        match planner::solve(&domain, &problem, &options).unwrap() {
            Outcome::Timeout(why) => assert!(why.contains("cancelled"), "{why}"),
            other => panic!("optimal {optimal}: expected a cancelled search, got {other:?}"),
        }
    }
}
