//! A spatial index over every body of a cell, answering ISR queries such as
//! `In-Contact-With(endeffector)` with a broad phase so that they are sub-linear.
//!
//! The broad phase is parry3d's BVH over the bodies' world AABBs: a query gathers the bodies
//! whose AABB meets the region the ISR could hold in, and only those are related exactly.
//! `BroadPhase::AllPairs` relates the query body to every other body instead; it is the
//! baseline the benchmark compares against, and a cross-check in tests.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3};
use parry3d::bounding_volume::Aabb;
use parry3d::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};

use ontology::skill::SpatialExpr;

use super::band::Bands;
use super::body::Body;
use super::error::SpatialError;
use super::expr::{self, Reach};
use super::isr::{self, Isr};
use super::relation::{Projection, Relation, relate, relate_projections};

/// How far a BVH leaf is grown beyond its body, so that small moves (vision noise) change
/// nothing in the tree.
const LEAF_MARGIN: f32 = 0.005;

/// Added to every query box: f32 rounding of workstation coordinates is well below this.
const ROUNDING: f64 = 1e-4;

/// Stands in for an unbounded side of a query box.
const FAR: f64 = 1e9;

/// Which broad phase a `SpatialIndex` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BroadPhase {
    /// parry3d's BVH of world AABBs.
    Bvh,
    /// No broad phase: every other body is related exactly.
    AllPairs,
}

/// Every body of a cell by name, with a broad phase for ISR queries.
pub struct SpatialIndex {
    bodies: Vec<Body>,
    by_name: HashMap<String, u32>,
    broad_phase: BroadPhase,
    bvh: Bvh,
    workspace: BvhWorkspace,
    moves_since_refit: usize,
}

impl SpatialIndex {
    /// An index over these bodies with the BVH broad phase.
    pub fn build(bodies: Vec<Body>) -> Result<SpatialIndex, SpatialError> {
        SpatialIndex::build_with(bodies, BroadPhase::Bvh)
    }

    /// An index over these bodies with the given broad phase.
    pub fn build_with(
        bodies: Vec<Body>,
        broad_phase: BroadPhase,
    ) -> Result<SpatialIndex, SpatialError> {
        let mut by_name = HashMap::with_capacity(bodies.len());
        for (i, body) in bodies.iter().enumerate() {
            if by_name.insert(body.name.clone(), i as u32).is_some() {
                return Err(SpatialError::DuplicateBody(body.name.clone()));
            }
        }
        let leaves: Vec<Aabb> = match broad_phase {
            BroadPhase::Bvh => bodies.iter().map(leaf_aabb).collect(),
            BroadPhase::AllPairs => Vec::new(),
        };
        Ok(SpatialIndex {
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves),
            bodies,
            by_name,
            broad_phase,
            workspace: BvhWorkspace::default(),
            moves_since_refit: 0,
        })
    }

    /// The broad phase in use.
    pub fn broad_phase(&self) -> BroadPhase {
        self.broad_phase
    }

    /// How many bodies the index holds.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// Whether the index holds no bodies.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// Every body, in the order given to `build`.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// The body of this name.
    pub fn body(&self, name: &str) -> Result<&Body, SpatialError> {
        self.id(name).map(|i| &self.bodies[i as usize])
    }

    /// Moves a body to a newly sensed pose (bottom centre): O(log n) in the BVH, and free
    /// while the body stays within its leaf's margin.
    pub fn update(&mut self, name: &str, pose: Isometry3<f64>) -> Result<(), SpatialError> {
        let id = self.id(name)?;
        let body = &mut self.bodies[id as usize];
        body.set_pose(pose)?;
        if self.broad_phase == BroadPhase::Bvh {
            self.bvh
                .insert_with_change_detection(leaf_aabb(body), id, LEAF_MARGIN);
            self.moves_since_refit += 1;
            // Moves only ever grow the ancestors' boxes; tighten them once per n moves so the
            // cost stays amortised O(1) and queries stay selective.
            if self.moves_since_refit >= self.bodies.len().max(64) {
                self.bvh.refit(&mut self.workspace);
                self.moves_since_refit = 0;
            }
        }
        Ok(())
    }

    /// Relates two bodies by name.
    pub fn relate(
        &self,
        a: &str,
        b: &str,
        bands: impl Into<Bands>,
    ) -> Result<Relation, SpatialError> {
        Ok(relate(self.body(a)?, self.body(b)?, bands))
    }

    /// Every body in contact with `name` (the paper's one-argument `In-Contact-With`), by name.
    pub fn in_contact_with(
        &self,
        name: &str,
        bands: impl Into<Bands>,
    ) -> Result<Vec<&str>, SpatialError> {
        self.related(name, Isr::InContactWith, bands)
    }

    /// Every body `c` for which `isr(c, name)` holds, sorted by name: e.g. with
    /// `Isr::OnTopOf`, everything on top of `name`.
    pub fn related(
        &self,
        name: &str,
        isr: Isr,
        bands: impl Into<Bands>,
    ) -> Result<Vec<&str>, SpatialError> {
        self.matching(name, isr, bands.into(), |r| isr.holds(r))
    }

    /// Every body above `name` whose footprint lies within `name`'s: what rests in or on a
    /// tray, seen from above.
    pub fn above_within_footprint(
        &self,
        name: &str,
        bands: impl Into<Bands>,
    ) -> Result<Vec<&str>, SpatialError> {
        self.matching(name, Isr::OnTopOf, bands.into(), |r| {
            isr::wholly_above(r) && isr::within_footprint(r)
        })
    }

    /// Every target `t` other than `reference` of which a skill's spatial expression holds,
    /// `expr(reference, t)`, sorted by name: the one-argument form of a measurable ISR, such
    /// as `In-Contact-With(endeffector)` with JoinType PARAMETER (Figure 10).
    pub fn targets_of(
        &self,
        reference: &str,
        expr: &SpatialExpr,
        bands: impl Into<Bands>,
    ) -> Result<Vec<&str>, SpatialError> {
        let bands = bands.into();
        let id = self.id(reference)?;
        let body = &self.bodies[id as usize];
        let reach = expr::reach(expr, &body.extents(), bands);
        let region = reach.is_bounded().then(|| reach_box(&reach));
        let seen = Projection::of(body);
        Ok(self.select(id, region, |t| {
            expr::holds(expr, &relate_projections(&seen, &Projection::of(t), bands))
        }))
    }

    /// The bodies `c` other than `name` whose relation to `name` satisfies `keep`; `isr`
    /// bounds where such bodies can be.
    fn matching(
        &self,
        name: &str,
        isr: Isr,
        bands: Bands,
        keep: impl Fn(&Relation) -> bool,
    ) -> Result<Vec<&str>, SpatialError> {
        let id = self.id(name)?;
        let target = &self.bodies[id as usize];
        let region = search_region(target, isr, bands.boundary);
        let seen = Projection::of(target);
        Ok(self.select(id, region, |c| {
            keep(&relate_projections(&Projection::of(c), &seen, bands))
        }))
    }

    /// The names of the bodies other than `id` that the broad phase finds in `region`
    /// (everywhere if `None`) and that `keep` accepts, sorted.
    fn select(&self, id: u32, region: Option<Aabb>, keep: impl Fn(&Body) -> bool) -> Vec<&str> {
        let candidates: Vec<u32> = match (self.broad_phase, region) {
            (BroadPhase::Bvh, Some(region)) => self.bvh.intersect_aabb(&region).collect(),
            _ => (0..self.bodies.len() as u32).collect(),
        };
        let mut found: Vec<&str> = candidates
            .into_iter()
            .filter(|&c| c != id)
            .map(|c| &self.bodies[c as usize])
            .filter(|c| keep(c))
            .map(|c| c.name.as_str())
            .collect();
        found.sort_unstable();
        found
    }

    /// The index of a body by name.
    fn id(&self, name: &str) -> Result<u32, SpatialError> {
        self.by_name
            .get(name)
            .copied()
            .ok_or_else(|| SpatialError::UnknownBody(name.to_string()))
    }
}

/// Where a body `c` with `isr(c, target)` must lie, or `None` if it may lie anywhere.
fn search_region(target: &Body, isr: Isr, tol: f64) -> Option<Aabb> {
    let e = target.extents();
    let pad = tol + ROUNDING;
    let [mut lo, mut hi] = [0, 1].map(|side| e.map(|axis| axis[side]));
    match isr {
        // Contact, containment and partial containment all need the boxes to meet.
        Isr::InContactWith
        | Isr::ContainedIn
        | Isr::PartiallyIn
        | Isr::PartiallyInAndInContactWith => {}
        // Centre above (below) the target's, over its footprint: the body must reach past
        // the target's centre.
        Isr::OnTopOf => [lo[2], hi[2]] = [(lo[2] + hi[2]) / 2.0, FAR],
        Isr::Under | Isr::UnderAndInContactWith => [lo[2], hi[2]] = [-FAR, (lo[2] + hi[2]) / 2.0],
        Isr::NotContainedIn => return None,
    }
    Some(Aabb::new(
        Point3::new(lo[0] - pad, lo[1] - pad, lo[2] - pad).cast::<f32>(),
        Point3::new(hi[0] + pad, hi[1] + pad, hi[2] + pad).cast::<f32>(),
    ))
}

/// A reach as a BVH query box, padded for f32 rounding; unbounded ends become far away.
fn reach_box(reach: &Reach) -> Aabb {
    let end = |v: f64, dir: f64| {
        if v.is_finite() {
            v + dir * ROUNDING
        } else {
            dir * FAR
        }
    };
    let [x, y, z] = reach.0;
    Aabb::new(
        Point3::new(end(x[0], -1.0), end(y[0], -1.0), end(z[0], -1.0)).cast::<f32>(),
        Point3::new(end(x[1], 1.0), end(y[1], 1.0), end(z[1], 1.0)).cast::<f32>(),
    )
}

/// The BVH leaf box of a body: its world AABB, in parry3d's f32.
fn leaf_aabb(body: &Body) -> Aabb {
    let e = body.extents();
    Aabb::new(
        Point3::new(e[0][0], e[1][0], e[2][0]).cast::<f32>(),
        Point3::new(e[0][1], e[1][1], e[2][1]).cast::<f32>(),
    )
}
