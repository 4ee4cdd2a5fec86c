//! The verify bench's spatial queries as criterion micro-benchmarks: one step's check with the
//! BVH broad phase and with all-pairs, and one vision pose update, at 100 and 1,000 objects.
//! `cargo bench -p kitfleet-bench --bench spatial`

use cell_agent::spatial::{BroadPhase, SpatialIndex};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use kitfleet_bench::verify_cell::{self, HELD};
use nalgebra::Isometry3;

/// Object counts: BuildKit's cells are near the first; the second is the verify target's.
const SIZES: [usize; 2] = [100, 1_000];

fn index(objects: usize, phase: BroadPhase) -> SpatialIndex {
    let bodies = verify_cell::cell(objects).expect("the generated cell is well formed");
    SpatialIndex::build_with(bodies, phase).expect("the generated cell has unique names")
}

fn check(c: &mut Criterion) {
    let mut group = c.benchmark_group("check");
    for objects in SIZES {
        for (name, phase) in [
            ("bvh", BroadPhase::Bvh),
            ("all-pairs", BroadPhase::AllPairs),
        ] {
            let index = index(objects, phase);
            group.bench_with_input(BenchmarkId::new(name, objects), &index, |b, index| {
                b.iter(|| verify_cell::check(index).expect("the cell's bodies exist"))
            });
        }
    }
    group.finish();
}

fn update(c: &mut Criterion) {
    let mut group = c.benchmark_group("update");
    for objects in SIZES {
        let mut index = index(objects, BroadPhase::Bvh);
        let home = *index.body(HELD).expect("the held part exists").pose();
        let mut i = 0u32;
        group.bench_function(BenchmarkId::new("bvh", objects), |b| {
            // A few millimetres of jitter, as successive vision fixes give, and every tenth
            // fix a tray length away.
            b.iter(|| {
                i = i.wrapping_add(1);
                let jitter = f64::from(i % 7) * 0.0005;
                let hop = if i % 10 == 9 { 0.5 } else { 0.0 };
                let pose = Isometry3::translation(jitter + hop, jitter, 0.0) * home;
                index.update(HELD, pose).expect("the held part exists")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, check, update);
criterion_main!(benches);
