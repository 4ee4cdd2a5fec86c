//! The verify bench's workload at small sizes: it runs and reports every size; timings are not
//! asserted (`kitfleet bench verify` and `cargo bench -p kitfleet-bench` give them).

use std::time::Duration;

use kitfleet_bench::verify_cell;

#[test]
fn the_workload_runs_at_small_sizes() {
    for n in [10, 120] {
        let row = verify_cell::run_size(n, Duration::ZERO).expect("the workload runs");
        assert!(row.objects >= n.min(15) && row.objects <= n + 12, "{row:?}");
        assert!(row.checks >= 3);
        assert!(row.bvh_us > 0.0 && row.naive_us > 0.0);
    }
}
