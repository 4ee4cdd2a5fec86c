//! `kitfleet bench orchestrate`: assignment speed and makespan in simulated time, against a
//! round-robin baseline on the same fleet and orders.
//!
//! The fleet is synthetic but shaped like NIST's workstations: four kit designs (gear kits, a
//! planetary set, and one whose plan inspects each part), cells of speed 0.6–1.6 with different
//! tool racks (a universal gripper, or a vacuum cup for trays and a parallel gripper for gears),
//! some without the ring-gear effector, some without the `inspect-part` skill, some out of one SKU.
//! Durations come from each design's plan through the duration model of [`orchestrator::cost`]; nothing
//! moves.
//!
//! Orders are submitted one by one, as they would arrive (no batch reordering), all at time 0,
//! then [`Schedule::rebalance`] levels the queues; the assignment time covers both.
//! The quickest-finish run is then executed in simulated time through [`Schedule::next_kit`], so
//! the makespan is what the cells would take, not only the queue estimate.
//!
//! The lower bound is the larger of the fluid (LP) bound and the longest kit on its fastest
//! eligible cell. The fluid bound is at least `Σ_k min_c w(k, c) / Σ_c speed(c)`, where
//! `w(k, c) = d(k, c) · speed(c)` is the kit's work in nominal seconds on that cell; cells differ
//! in tool changes as well as speed, so the fluid bound is the tighter one (see `lower_bound`).

use orchestrator::cost;
use orchestrator::{
    CellId, CellReport, EndEffector, Kit, KitDesign, KitId, KitState, Order, OrderId, PlanStep,
    PolicyName, Priority, Schedule,
};
use std::cmp::{Ordering, Reverse};
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};
use std::time::Instant;

/// One policy's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Simulated seconds until the last kit is done.
    pub makespan_secs: f64,
    /// Makespan over the lower bound.
    pub ratio: f64,
}

/// The benchmark's figures for one fleet size and order count.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Cells in the fleet.
    pub cells: usize,
    /// Orders submitted (one kit each).
    pub orders: usize,
    /// Wall seconds to check and assign every order with quickest finish.
    pub assign_secs: f64,
    /// Kits that no cell could take.
    pub blocked: usize,
    /// The makespan lower bound, simulated seconds.
    pub lower_bound_secs: f64,
    /// Quickest finish, executed in simulated time.
    pub quickest: Outcome,
    /// Round-robin over eligible cells.
    pub round_robin: Outcome,
    /// Mean simulated finish time of high-priority kits under quickest finish.
    pub high_mean_finish_secs: f64,
    /// Mean simulated finish time of normal kits under quickest finish.
    pub normal_mean_finish_secs: f64,
}

/// A small deterministic generator (SplitMix64), so every run benchmarks the same fleet.
struct Dice(u64);

impl Dice {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

fn plan_for(parts: &[&str], inspect: bool) -> Vec<PlanStep> {
    let mut plan = vec![
        PlanStep::of("look-for-kit-tray"),
        PlanStep::of("take-kit-tray"),
        PlanStep::of("put-kit-tray"),
    ];
    for _ in parts {
        plan.push(PlanStep::of("look-for-part"));
        plan.push(PlanStep::of("take-part"));
        if inspect {
            plan.push(PlanStep::of("inspect-part"));
        }
        plan.push(PlanStep::of("look-for-slot"));
        plan.push(PlanStep::of("put-part"));
    }
    plan.push(PlanStep::of("create-kit"));
    plan
}

fn design(name: &str, tray: &str, parts: &[&str], inspect: bool) -> KitDesign {
    let mut skills: BTreeSet<String> = ["take-kit-tray", "put-kit-tray", "take-part", "put-part"]
        .into_iter()
        .map(String::from)
        .collect();
    if inspect {
        skills.insert("inspect-part".into());
    }
    KitDesign {
        name: name.to_string(),
        tray_sku: tray.to_string(),
        parts: parts.iter().map(|s| s.to_string()).collect(),
        skills,
        plan: plan_for(parts, inspect),
    }
}

/// The benchmark's kit designs and the share of orders each gets.
pub fn designs() -> Vec<(KitDesign, f64)> {
    let gears = ["sku_part_large_gear", "sku_part_medium_gear"];
    vec![
        (
            design(
                "kit-m2l1",
                "sku_kit_m2l1_vessel",
                &[gears[1], gears[1], gears[0]],
                false,
            ),
            0.4,
        ),
        (
            design(
                "kit-s2l2",
                "sku_kit_s2l2_vessel",
                &[
                    "sku_part_small_gear",
                    "sku_part_small_gear",
                    gears[0],
                    gears[0],
                ],
                false,
            ),
            0.25,
        ),
        (
            design(
                "kit-planetary",
                "sku_kit_planetary_tray",
                &[
                    "sku_part_sun_gear",
                    "sku_part_planet_gear",
                    "sku_part_planet_gear",
                    "sku_part_planet_gear",
                    "sku_part_ring_gear",
                ],
                false,
            ),
            0.2,
        ),
        (
            design(
                "kit-m2l1-inspected",
                "sku_kit_m2l1_vessel",
                &[gears[1], gears[1], gears[0]],
                true,
            ),
            0.15,
        ),
    ]
}

/// `count` synthetic cells with stock for about `kits_per_cell` kits each, and then some.
fn fleet(count: usize, kits_per_cell: usize, dice: &mut Dice) -> Vec<CellReport> {
    let designs = designs();
    let all_skus: BTreeSet<String> = designs
        .iter()
        .flat_map(|(d, _)| d.handling_order().map(String::from).collect::<Vec<_>>())
        .collect();
    let trays: BTreeSet<String> = designs.iter().map(|(d, _)| d.tray_sku.clone()).collect();
    (0..count)
        .map(|i| {
            let mut effectors = if dice.chance(0.3) {
                vec![EndEffector {
                    name: "universal_gripper".into(),
                    skus: all_skus.clone(),
                }]
            } else {
                vec![
                    EndEffector {
                        name: "vacuum_cup".into(),
                        skus: trays.clone(),
                    },
                    EndEffector {
                        name: "parallel_gripper".into(),
                        skus: all_skus.difference(&trays).cloned().collect(),
                    },
                ]
            };
            if dice.chance(0.15) {
                for e in &mut effectors {
                    e.skus.remove("sku_part_ring_gear");
                }
            }
            let mut skills: BTreeSet<String> =
                ["take-kit-tray", "put-kit-tray", "take-part", "put-part"]
                    .into_iter()
                    .map(String::from)
                    .collect();
            if dice.chance(0.5) {
                skills.insert("inspect-part".into());
            }
            let missing = dice.chance(0.1).then(|| "sku_part_small_gear".to_string());
            let stock = all_skus
                .iter()
                .filter(|s| Some(*s) != missing.as_ref())
                .map(|s| (s.clone(), (kits_per_cell * 5 + 10) as u32))
                .collect();
            CellReport {
                cell: CellId(format!("cell-{i:03}")),
                stock,
                effectors,
                skills,
                speed: 0.6 + dice.unit(),
                tool_change_secs: 4.0 + 4.0 * dice.unit(),
                fault: None,
            }
        })
        .collect()
}

/// `count` one-kit orders, designs drawn by their shares, one in ten high priority.
fn orders(count: usize, dice: &mut Dice) -> Vec<Order> {
    let designs = designs();
    (0..count)
        .map(|i| {
            let mut roll = dice.unit();
            let mut pick = &designs[0].0;
            for (d, share) in &designs {
                pick = d;
                if roll < *share {
                    break;
                }
                roll -= share;
            }
            Order {
                id: OrderId(i as i64 + 1),
                request_id: format!("bench-{i}"),
                design: pick.name.clone(),
                quantity: 1,
                priority: if dice.chance(0.1) {
                    Priority::High
                } else {
                    Priority::Normal
                },
                due_ms: None,
                submitted_ms: 0,
            }
        })
        .collect()
}

/// Run the benchmark for one fleet size and order count.
pub fn run(cells: usize, order_count: usize) -> Report {
    let mut dice = Dice(0x6B69_7466_6C65_6574 ^ (cells as u64) << 32 ^ order_count as u64);
    let fleet = fleet(cells, order_count / cells.max(1) + 1, &mut dice);
    let orders = orders(order_count, &mut dice);
    let designs: BTreeMap<String, KitDesign> = designs()
        .into_iter()
        .map(|(d, _)| (d.name.clone(), d))
        .collect();

    let started = Instant::now();
    let mut schedule = placed(&fleet, &orders, &designs, PolicyName::QuickestFinish);
    let assign_secs = started.elapsed().as_secs_f64();
    let blocked = schedule
        .kits()
        .filter(|k| matches!(k.state, KitState::Blocked { .. } | KitState::Queued))
        .count();

    let lower_bound_secs = lower_bound(&fleet, &orders, &designs);
    let (makespan, high, normal) = execute(&mut schedule, &fleet);
    let mut baseline = placed(&fleet, &orders, &designs, PolicyName::RoundRobin);
    let (round_robin, _, _) = execute(&mut baseline, &fleet);
    let outcome = |makespan_secs: f64| Outcome {
        makespan_secs,
        ratio: makespan_secs / lower_bound_secs.max(f64::MIN_POSITIVE),
    };
    Report {
        cells,
        orders: order_count,
        assign_secs,
        blocked,
        lower_bound_secs,
        quickest: outcome(makespan),
        round_robin: outcome(round_robin),
        high_mean_finish_secs: high,
        normal_mean_finish_secs: normal,
    }
}

/// A schedule of `fleet` under `policy` with every order placed, as the service places a burst:
/// each order submitted, then the finish times levelled once the burst is over (a policy that
/// does not place by finish time skips that).
fn placed(
    fleet: &[CellReport],
    orders: &[Order],
    designs: &BTreeMap<String, KitDesign>,
    policy: PolicyName,
) -> Schedule {
    let mut schedule = Schedule::new(designs.values().cloned());
    schedule.set_assign_policy(policy.build());
    for report in fleet {
        schedule.report_cell(report.clone());
    }
    for order in orders {
        if schedule.check(&order.design, order.quantity).is_ok() {
            // Designs are known, so submit cannot refuse.
            let _ = schedule.submit(Kit::of_order(order));
        }
    }
    schedule.rebalance();
    schedule
}

/// Seconds of simulated time, ordered for the event queue.
#[derive(Clone, Copy, PartialEq)]
struct At(f64);

impl Eq for At {}

impl PartialOrd for At {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for At {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Run every cell's queue in simulated time; returns the makespan and the mean finish times of
/// high and normal kits.
fn execute(schedule: &mut Schedule, fleet: &[CellReport]) -> (f64, f64, f64) {
    let mut events: BinaryHeap<Reverse<(At, usize, KitId, u32)>> = BinaryHeap::new();
    let start = |schedule: &mut Schedule, ci: usize, now: f64, events: &mut BinaryHeap<_>| {
        let cell = &fleet[ci].cell;
        if let Some(next) = schedule.next_kit(cell) {
            let secs = schedule.kit_secs(next.kit);
            if schedule
                .kit_started(next.kit, cell, next.epoch, "take-kit-tray")
                .is_ok()
            {
                events.push(Reverse((At(now + secs), ci, next.kit, next.epoch)));
            }
        }
    };
    for ci in 0..fleet.len() {
        start(schedule, ci, 0.0, &mut events);
    }
    let mut makespan: f64 = 0.0;
    let mut finish = [(0.0, 0usize); 2];
    while let Some(Reverse((At(now), ci, kit, epoch))) = events.pop() {
        let priority = schedule.kit(kit).map(|k| k.priority);
        // Simulated seconds as milliseconds: attempts need a time, the bench reads none.
        schedule.kit_done(kit, &fleet[ci].cell, epoch, true, (now * 1000.0) as i64);
        let class = usize::from(priority == Some(Priority::Normal));
        finish[class].0 += now;
        finish[class].1 += 1;
        makespan = makespan.max(now);
        start(schedule, ci, now, &mut events);
    }
    let mean = |(sum, n): (f64, usize)| if n == 0 { 0.0 } else { sum / n as f64 };
    (makespan, mean(finish[0]), mean(finish[1]))
}

/// The makespan lower bound: the best of the fluid (LP) bound and the longest kit.
///
/// Fluid bound: let kits of design `j` number `n_j` and take `d(j, c)` on eligible cell `c`.
/// Relaxing integrality, the makespan is at least the LP's `min T` with `Σ_c x_jc = n_j` and
/// `Σ_j d(j, c) x_jc ≤ T`. By LP duality every `u ≥ 0` gives the bound
/// `Σ_j n_j u_j / Σ_c max_j (u_j / d(j, c))`; `u_j = min_c w(j, c)` gives
/// `Σ_k min_c w(k, c) / Σ_c speed(c)`, the total-work-over-total-speed bound, and a coordinate
/// search over `u` tightens it. Stock is ignored, which only loosens the bound.
fn lower_bound(
    fleet: &[CellReport],
    orders: &[Order],
    designs: &BTreeMap<String, KitDesign>,
) -> f64 {
    // d[j][c]: seconds of design j on cell c, infinite where the cell cannot build it.
    let mut count = Vec::new();
    let mut d = Vec::new();
    let mut longest: f64 = 0.0;
    for design in designs.values() {
        let n: f64 = orders
            .iter()
            .filter(|o| o.design == design.name)
            .map(|o| f64::from(o.quantity))
            .sum();
        let secs: Vec<f64> = fleet
            .iter()
            .map(|c| {
                match cost::capable(design, c).and_then(|()| cost::stocked(design, c, |_| 0)) {
                    Ok(()) => cost::estimate_secs(design, c),
                    Err(_) => f64::INFINITY,
                }
            })
            .collect();
        let fastest = secs.iter().copied().fold(f64::INFINITY, f64::min);
        if n > 0.0 && fastest.is_finite() {
            longest = longest.max(fastest);
            count.push(n);
            d.push(secs);
        }
    }
    let bound = |u: &[f64]| {
        let work: f64 = u.iter().zip(&count).map(|(u, n)| u * n).sum();
        let weight: f64 = (0..fleet.len())
            .map(|c| u.iter().zip(&d).map(|(u, d)| u / d[c]).fold(0.0, f64::max))
            .sum();
        if weight > 0.0 { work / weight } else { 0.0 }
    };
    // Start from u_j = min_c w(j, c): the total-work bound.
    let mut u: Vec<f64> = d
        .iter()
        .map(|secs| {
            secs.iter()
                .zip(fleet)
                .map(|(s, c)| s * c.speed)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let mut best = bound(&u);
    let mut step = 0.5;
    while step > 1e-6 {
        let mut improved = false;
        for j in 0..u.len() {
            for factor in [1.0 + step, 1.0 / (1.0 + step)] {
                let mut trial = u.clone();
                trial[j] *= factor;
                let value = bound(&trial);
                if value > best {
                    best = value;
                    u = trial;
                    improved = true;
                }
            }
        }
        if !improved {
            step /= 2.0;
        }
    }
    best.max(longest)
}
