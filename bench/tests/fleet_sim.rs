//! The orchestrate bench's simulated fleet at small sizes: every kit is placed, the bound holds,
//! quickest finish beats round-robin. Figures at full size are `kitfleet bench orchestrate`'s.

use kitfleet_bench::fleet_sim as bench;

#[test]
fn small_fleets_place_every_kit_and_beat_round_robin() {
    for (cells, orders) in [(3, 60), (10, 400)] {
        let r = bench::run(cells, orders);
        assert_eq!(r.blocked, 0, "{r:?}");
        assert!(
            r.quickest.ratio >= 1.0 - 1e-9,
            "makespan below the bound: {r:?}"
        );
        assert!(r.round_robin.ratio >= 1.0 - 1e-9, "{r:?}");
        assert!(
            r.quickest.makespan_secs < r.round_robin.makespan_secs,
            "{r:?}"
        );
        assert!(r.high_mean_finish_secs < r.normal_mean_finish_secs, "{r:?}");
    }
}

#[test]
fn the_same_sizes_give_the_same_fleet_and_figures() {
    let (a, b) = (bench::run(5, 100), bench::run(5, 100));
    assert_eq!(a.lower_bound_secs, b.lower_bound_secs);
    assert_eq!(a.quickest, b.quickest);
}
