//! The `kitfleet bench verify` workload: the spatial cost of checking one action's
//! preconditions and effects with N objects in the cell, with the BVH broad phase and with the
//! naive all-pairs baseline.
//!
//! The cell is a work table carrying a kit tray, a part held under the part gripper, and N
//! parts laid out in parts trays on the floor around it (one tray per ten parts). One check
//! is the ten ISR queries a `take-part` / `place-part` step costs BuildKit:
//! `In-Contact-With(endeffector)` and its single held part, the per-plane relation of that
//! pair, `On-Top-Of(kit tray, table)`, `Under(table, kit tray)`, what rests on the kit tray
//! within its footprint, what touches the kit tray, `Contained-In(part, parts tray)` for one
//! floor part and its tray, what touches that tray, and what is under the held part.

use std::hint::black_box;
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Vector3};

use cell_agent::spatial::isr::{self, Isr};
use cell_agent::spatial::{
    Body, BroadPhase, DEFAULT_TOLERANCE, Plane, Rcc8, Solid, SpatialError, SpatialIndex,
};

/// The object counts the benchmark runs unless told otherwise.
pub const DEFAULT_SIZES: [usize; 4] = [10, 100, 1_000, 10_000];

/// Parts per parts tray in the generated cell.
const PARTS_PER_TRAY: usize = 10;

/// One line of the benchmark's report.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    /// Bodies in the cell.
    pub objects: usize,
    /// Checks timed with each broad phase.
    pub checks: usize,
    /// Time per check with the BVH broad phase, in microseconds (fastest batch's mean).
    pub bvh_us: f64,
    /// Time per check relating every pair, in microseconds (fastest batch's mean).
    pub naive_us: f64,
    /// Mean time per vision pose update in the BVH index, in microseconds.
    pub update_us: f64,
}

impl BenchRow {
    /// How many times faster the broad phase is than the naive baseline.
    pub fn speedup(&self) -> f64 {
        self.naive_us / self.bvh_us
    }
}

/// Names of the bodies the check queries.
const TABLE: &str = "work_table_1";
const KIT_TRAY: &str = "kit_tray_1";
const GRIPPER: &str = "part_gripper";
/// The part held under the gripper: the body a vision fix moves.
pub const HELD: &str = "held_part";
const FLOOR_TRAY: &str = "parts_tray_0";
const FLOOR_PART: &str = "part_0";

/// Runs the benchmark at each size; each size is timed for about a fifth of a second per
/// broad phase, in ten batches of at least three checks, after one untimed check that also
/// verifies the two broad phases agree.
pub fn run(sizes: &[usize]) -> Result<Vec<BenchRow>, SpatialError> {
    sizes
        .iter()
        .map(|&n| run_size(n, Duration::from_millis(200)))
        .collect()
}

/// Runs one size for about `budget` per broad phase.
pub fn run_size(objects: usize, budget: Duration) -> Result<BenchRow, SpatialError> {
    let bvh = SpatialIndex::build_with(cell(objects)?, BroadPhase::Bvh)?;
    let naive = SpatialIndex::build_with(cell(objects)?, BroadPhase::AllPairs)?;
    let expected = check(&bvh)?;
    if check(&naive)? != expected {
        return Err(SpatialError::BroadPhasesDisagree { objects: bvh.len() });
    }
    let (bvh_us, checks) = time_checks(&bvh, budget)?;
    let (naive_us, _) = time_checks(&naive, budget)?;
    let mut moving = bvh;
    Ok(BenchRow {
        objects: moving.len(),
        checks,
        bvh_us,
        naive_us,
        update_us: time_updates(&mut moving)?,
    })
}

/// One check, the ten ISR queries of a `take-part` / `place-part` step (see the module doc);
/// how many ISRs held, so both broad phases can be compared.
pub fn check(index: &SpatialIndex) -> Result<usize, SpatialError> {
    let tol = DEFAULT_TOLERANCE;
    let mut held = 0;
    // Precondition: the gripper holds exactly one part (Figure 10's MatchSKU input).
    let touching = index.in_contact_with(GRIPPER, tol)?;
    held += usize::from(touching.len() == 1);
    for part in &touching {
        let r = index.relate(part, GRIPPER, tol)?;
        held += usize::from(r.plane(Plane::Xy).is_part_of() && r.plane(Plane::Xz) == Rcc8::Ec);
    }
    held += usize::from(isr::on_top_of(&index.relate(KIT_TRAY, TABLE, tol)?));
    held += usize::from(isr::under(&index.relate(TABLE, KIT_TRAY, tol)?));
    held += index.above_within_footprint(KIT_TRAY, tol)?.len();
    held += index.in_contact_with(KIT_TRAY, tol)?.len();
    held += usize::from(isr::contained_in(
        &index.relate(FLOOR_PART, FLOOR_TRAY, tol)?,
    ));
    held += index.in_contact_with(FLOOR_TRAY, tol)?.len();
    held += index.related(HELD, Isr::Under, tol)?.len();
    held += usize::from(index.relate(HELD, KIT_TRAY, tol)?.cardinal.is_empty());
    Ok(black_box(held))
}

/// Microseconds per check, and how many checks were timed: the mean of the fastest of
/// several batches, since on a shared machine the slower batches measure other processes.
fn time_checks(index: &SpatialIndex, budget: Duration) -> Result<(f64, usize), SpatialError> {
    const BATCHES: u32 = 10;
    let mut best = f64::INFINITY;
    let mut checks = 0;
    for _ in 0..BATCHES {
        let batch = Instant::now();
        let mut n = 0;
        while n < 3 || batch.elapsed() < budget / BATCHES {
            check(index)?;
            n += 1;
        }
        best = best.min(batch.elapsed().as_secs_f64() * 1e6 / n as f64);
        checks += n;
    }
    Ok((best, checks))
}

/// Mean microseconds per pose update: the held part jitters by a few millimetres, as
/// successive vision fixes do, and every tenth update carries it a tray length away.
fn time_updates(index: &mut SpatialIndex) -> Result<f64, SpatialError> {
    let home = *index.body(HELD)?.pose();
    let rounds = 10_000;
    let start = Instant::now();
    for i in 0..rounds {
        let jitter = (i % 7) as f64 * 0.0005;
        let hop = if i % 10 == 9 { 0.5 } else { 0.0 };
        let pose = Isometry3::translation(jitter + hop, jitter, 0.0) * home;
        index.update(HELD, pose)?;
    }
    index.update(HELD, home)?;
    Ok(start.elapsed().as_secs_f64() * 1e6 / rounds as f64)
}

/// The generated cell: about `objects` bodies (at least the fixed ones and one parts tray).
pub fn cell(objects: usize) -> Result<Vec<Body>, SpatialError> {
    let cuboid = |l: f64, w: f64, h: f64| Solid::Cuboid {
        half_extents: Vector3::new(l / 2.0, w / 2.0, h / 2.0),
    };
    let at = |x: f64, y: f64, z: f64| Isometry3::translation(x, y, z);
    // The NIST kittingInstancesInit1 dimensions: table 1.6 x 0.8 x 0.5, kit tray 0.5 x 0.3 x
    // 0.15, parts 0.1 x 0.08 x 0.15, parts trays 0.6 x 0.3 x 0.2.
    let mut bodies = vec![
        Body::new(TABLE, at(0.0, 0.0, 0.0), cuboid(1.6, 0.8, 0.5))?,
        Body::new(KIT_TRAY, at(0.0, 0.0, 0.5), cuboid(0.5, 0.3, 0.15))?,
        Body::new(HELD, at(0.3, 0.9, 1.0), cuboid(0.1, 0.08, 0.15))?,
        Body::new(
            GRIPPER,
            at(0.3, 0.9, 1.15),
            Solid::Cylinder {
                radius: 0.02,
                half_height: 0.0125,
            },
        )?,
    ];
    let fixed = bodies.len();
    let parts = objects.saturating_sub(fixed) * PARTS_PER_TRAY / (PARTS_PER_TRAY + 1);
    let trays = parts.div_ceil(PARTS_PER_TRAY).max(1);
    // Trays on a floor grid 1 m apart, clear of the table; parts two rows of five per tray.
    let columns = (trays as f64).sqrt().ceil() as usize;
    for t in 0..trays {
        let (tx, ty) = (2.0 + (t % columns) as f64, 2.0 + (t / columns) as f64);
        bodies.push(Body::new(
            format!("parts_tray_{t}"),
            at(tx, ty, 0.0),
            cuboid(0.6, 0.3, 0.2),
        )?);
        for k in 0..PARTS_PER_TRAY.min(parts.saturating_sub(t * PARTS_PER_TRAY)) {
            let (px, py) = (
                -0.24 + 0.12 * (k % 5) as f64,
                if k < 5 { -0.07 } else { 0.07 },
            );
            bodies.push(Body::new(
                format!("part_{}", t * PARTS_PER_TRAY + k),
                at(tx + px, ty + py, 0.0001),
                cuboid(0.1, 0.08, 0.15),
            )?);
        }
    }
    Ok(bodies)
}
