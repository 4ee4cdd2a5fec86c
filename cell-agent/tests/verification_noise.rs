//! Verification under vision noise (issue 13, item 1): with σ = 2 mm and 5 mrad, the sim's
//! `vision_noise` model, a correct world is judged correct in all but at most 1 of 1,000
//! checks, and real faults (a part dropped on the table, a tray not in the gripper, an end
//! effector lifted from or lying beside its holder) fail every time. The worlds are NIST's Init1 and Goal1 in the configurations take-part,
//! place-part, take-kitTray and place-kitTray verify; the checks are their spatial
//! predicates as the shipped skills define them (In-Contact-With, Contained-In,
//! Contained-Or-Partially-In, On-Top-Of-With-Contact, RelationMatchSKU), decided within the
//! shipped sensing tolerance.

mod common;

use std::collections::BTreeMap;

use cell_agent::evaluate::PredicateEvaluation;
use cell_agent::state::{RobotReport, WorldState};
use common::*;
use nalgebra::{Isometry3, Translation3, Vector3};
use ontology::skill::SkillSet;
use rand::SeedableRng;
use rand::rngs::StdRng;
use sim_cell::faults::VisionNoise;

/// The noise the issue requires verification to tolerate.
const NOISE: VisionNoise = VisionNoise {
    position_sigma: 0.002,
    angle_sigma: 0.005,
};

/// Noisy worlds sensed per configuration.
const TRIALS: usize = 10_000;

/// How high a held object is carried above where it was taken from.
const LIFT: f64 = 0.3;

/// A predicate applied to objects, with the truth the world gives it.
type Check = (&'static str, Vec<&'static str>, bool);

/// A world as vision would see it without noise, and the checks to make of it.
struct Scene {
    name: &'static str,
    state: WorldState,
    checks: Vec<Check>,
}

/// The state of workstation `ws` with every posed object detected and every SKU seen.
fn sensed(ws: &str, skills: &SkillSet) -> WorldState {
    let ws = workstation(ws);
    let init = workstation("kittingInstancesInit1.xml");
    let goal = workstation("kittingInstancesGoal1.xml");
    let problem = cell_agent::plan::problem(skills, &init, &goal).expect("problem");
    let bookkeeping = |p: &str| cell_agent::plan::is_bookkeeping(skills, p);
    let mut state = WorldState::new(ws.clone(), Some(&goal), &problem, &bookkeeping);
    state.detected = state.poses.keys().cloned().collect();
    for (n, o) in &ws.objects {
        if let Some(s) = &o.sku {
            state.seen_skus.insert(n.clone(), s.clone());
        }
    }
    state
}

/// A tool pointing down at `at`, holding `effector`.
fn robot(at: Vector3<f64>, effector: &str, holding: bool) -> RobotReport {
    RobotReport {
        tool: Isometry3::new(at, Vector3::x() * std::f64::consts::PI),
        effector: Some(effector.into()),
        vacuum: true,
        holding,
    }
}

/// The top centre of an object, where a tool takes it (as the cell's execution aims).
fn top_of(state: &WorldState, object: &str) -> Vector3<f64> {
    let shape = state.workstation.shape_of(object).expect("shaped");
    let body =
        cell_agent::spatial::Body::from_shape(object, state.poses[object], shape).expect("body");
    let e = body.extents();
    Vector3::new(
        (e[0][0] + e[0][1]) / 2.0,
        (e[1][0] + e[1][1]) / 2.0,
        e[2][1],
    )
}

/// Move objects by `by`.
fn shift(state: &mut WorldState, objects: &[&str], by: Vector3<f64>) {
    for o in objects {
        let p = state.poses.get_mut(*o).expect("posed");
        *p = Translation3::from(by) * *p;
    }
}

/// Init1 as take-part and take-kitTray find it: parts in their trays, the kit tray in its
/// box, the part gripper in its holder, the tray gripper on the robot.
fn init1(skills: &SkillSet) -> Scene {
    let mut state = sensed("kittingInstancesInit1.xml", skills);
    state.robot = Some(robot(Vector3::new(0.25, 0.0, 2.0), "tray_gripper", false));
    let mut checks: Vec<Check> = Vec::new();
    for (part, tray) in [
        ("part_a_1", "part_a_tray"),
        ("part_a_2", "part_a_tray"),
        ("part_b_1", "part_b_tray"),
        ("part_c_1", "part_c_tray"),
    ] {
        checks.push((
            "part-has-physicalLocation-refObject-partsTray",
            vec![part, tray],
            true,
        ));
        checks.push(("partsVessel-has-part", vec![tray, part], true));
    }
    checks.extend([
        (
            "kitTray-has-physicalLocation-refObject-lbwekt",
            vec!["kit_tray_1", "empty_kit_tray_supply"],
            true,
        ),
        (
            "endEffectorChangingStation-has-endEffectorHolder",
            vec!["changing_station_1", "part_gripper_holder"],
            true,
        ),
        ("endEffector-has-no-heldObject", vec!["tray_gripper"], true),
    ]);
    Scene {
        name: "Init1",
        state,
        checks,
    }
}

/// Init1 with `object` taken by `effector` and carried up: what take-part and take-kitTray
/// make true, and what place-part and place-kitTray require.
fn held(skills: &SkillSet, object: &'static str, effector: &'static str) -> WorldState {
    let mut state = sensed("kittingInstancesInit1.xml", skills);
    let tip = top_of(&state, object) + Vector3::new(0.0, 0.0, LIFT);
    shift(&mut state, &[object], Vector3::new(0.0, 0.0, LIFT));
    state.robot = Some(robot(tip, effector, true));
    state
}

/// A part held by the part gripper.
fn part_held(skills: &SkillSet) -> Scene {
    Scene {
        name: "part held",
        state: held(skills, "part_b_1", "part_gripper"),
        checks: vec![
            (
                "part-has-physicalLocation-refObject-endEffector",
                vec!["part_b_1", "part_gripper"],
                true,
            ),
            (
                "endEffector-has-heldObject",
                vec!["part_gripper", "stock_keeping_unit_part_b"],
                true,
            ),
            (
                "part-has-physicalLocation-refObject-partsTray",
                vec!["part_b_1", "part_b_tray"],
                false,
            ),
        ],
    }
}

/// The kit tray held by the tray gripper.
fn tray_held(skills: &SkillSet) -> Scene {
    Scene {
        name: "tray held",
        state: held(skills, "kit_tray_1", "tray_gripper"),
        checks: vec![
            (
                "kitTray-has-physicalLocation-refObject-endEffector",
                vec!["kit_tray_1", "tray_gripper"],
                true,
            ),
            (
                "endEffector-has-heldObject-kitTray",
                vec!["tray_gripper", "kit_tray_1"],
                true,
            ),
        ],
    }
}

/// The parts of Goal1's kit.
const KIT_PARTS: [&str; 4] = ["part_a_1", "part_a_2", "part_b_1", "part_c_1"];

/// Goal1's kit, parts in their slots, on the work table where place-part leaves it (Goal1
/// files it in the finished kit box; it is built on the table, whose top is at 0.5 m).
fn kit_on_table_state(skills: &SkillSet) -> WorldState {
    let mut state = sensed("kittingInstancesGoal1.xml", skills);
    let mut kit = vec!["kit_tray_1"];
    kit.extend(KIT_PARTS);
    shift(&mut state, &kit, Vector3::new(1.5, 0.0, 0.5));
    state.robot = Some(robot(Vector3::new(0.0, 0.0, 0.5), "part_gripper", false));
    state
}

/// place-part's and place-kitTray's effects on the finished kit.
fn kit_on_table(skills: &SkillSet) -> Scene {
    let mut checks: Vec<Check> = KIT_PARTS
        .iter()
        .map(|p| {
            (
                "part-has-physicalLocation-refObject-kit",
                vec![*p, "kit_1"],
                true,
            )
        })
        .collect();
    checks.extend([
        (
            "workTable-has-objectOnTable-kit",
            vec!["work_table_1", "kit_1"],
            true,
        ),
        (
            "kit-has-physicalLocation-refObject-workTable",
            vec!["kit_1", "work_table_1"],
            true,
        ),
        ("endEffector-has-no-heldObject", vec!["part_gripper"], true),
    ]);
    Scene {
        name: "kit on table",
        state: kit_on_table_state(skills),
        checks,
    }
}

/// `state` as vision sees it through `noise`: every sensed pose perturbed, the robot's
/// (from its controller, not the camera) exact.
fn perturbed(state: &WorldState, noise: &VisionNoise, rng: &mut StdRng) -> WorldState {
    let mut seen = state.clone();
    for pose in seen.poses.values_mut() {
        *pose = sim_cell::vision::noisy(*pose, noise, rng);
    }
    seen
}

/// How often each check of `scene` disagrees with the truth over `trials` sensings through
/// `noise`.
fn disagreements(
    skills: &SkillSet,
    scene: &Scene,
    noise: &VisionNoise,
    trials: usize,
    seed: u64,
) -> BTreeMap<String, usize> {
    let vision = SimVision(
        sim_cell::SimCell::load(&nist_file("kittingInstancesInit1.xml"), Default::default())
            .expect("sim")
            .vision(),
    );
    let mut rng = StdRng::seed_from_u64(seed);
    let mut wrong: BTreeMap<String, usize> = BTreeMap::new();
    for _ in 0..trials {
        let seen = perturbed(&scene.state, noise, &mut rng);
        let eval = PredicateEvaluation::new(skills, &seen, &vision).expect("bodies");
        for (name, args, truth) in &scene.checks {
            let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
            let v = futures::executor::block_on(eval.predicate(name, &args));
            let key = format!("{name}({})", args.join(", "));
            let count = wrong.entry(key).or_default();
            if v.holds != *truth {
                *count += 1;
            }
        }
    }
    wrong
}

#[test]
fn without_noise_every_check_gives_the_truth() {
    let skills = skills(&[]);
    for scene in [
        init1(&skills),
        part_held(&skills),
        tray_held(&skills),
        kit_on_table(&skills),
    ] {
        let wrong = disagreements(&skills, &scene, &VisionNoise::default(), 1, 0);
        assert!(
            wrong.values().all(|&n| n == 0),
            "{}: {wrong:#?}",
            scene.name
        );
    }
}

#[test]
fn a_correct_world_is_judged_correct_under_2_mm_and_5_mrad() {
    let skills = skills(&[]);
    let mut checks = 0usize;
    let mut alarms = 0usize;
    for (seed, scene) in [
        init1(&skills),
        part_held(&skills),
        tray_held(&skills),
        kit_on_table(&skills),
    ]
    .into_iter()
    .enumerate()
    {
        let wrong = disagreements(&skills, &scene, &NOISE, TRIALS, seed as u64 + 1);
        for (check, n) in &wrong {
            eprintln!("{}: {check}: {n} of {TRIALS}", scene.name);
            alarms += n;
            checks += TRIALS;
        }
    }
    let rate = alarms as f64 / checks as f64;
    eprintln!(
        "false alarms: {alarms} of {checks} checks ({:.4} %)",
        rate * 100.0
    );
    assert!(checks >= 10_000, "{checks} checks");
    assert!(rate <= 0.001, "false alarm rate {rate}");
}

/// How many of `trials` noisy sensings of `state` find `check` holding.
fn holding(skills: &SkillSet, state: WorldState, check: Check, trials: usize) -> usize {
    let scene = Scene {
        name: "fault",
        state,
        checks: vec![(check.0, check.1, false)],
    };
    disagreements(skills, &scene, &NOISE, trials, 99)
        .values()
        .sum()
}

#[test]
fn a_part_dropped_on_the_table_is_never_in_the_kit() {
    let skills = skills(&[]);
    // part_a_1 fallen from the gripper onto the table, 5 cm clear of the kit tray's side.
    let mut state = kit_on_table_state(&skills);
    let tray_x = state.poses["kit_tray_1"].translation.vector.x;
    let p = state.poses["part_a_1"].translation.vector;
    shift(
        &mut state,
        &["part_a_1"],
        Vector3::new(tray_x - 0.25 - 0.05 - 0.05 - p.x, 0.0, 0.0),
    );
    let check = (
        "part-has-physicalLocation-refObject-kit",
        vec!["part_a_1", "kit_1"],
        false,
    );
    assert_eq!(holding(&skills, state, check, 1_000), 0);
}

#[test]
fn a_tray_not_in_the_gripper_is_never_held() {
    let skills = skills(&[]);
    let check = || {
        (
            "kitTray-has-physicalLocation-refObject-endEffector",
            vec!["kit_tray_1", "tray_gripper"],
            false,
        )
    };
    // The grasp missed: the gripper went up, the tray stayed in its box.
    let mut missed = held(&skills, "kit_tray_1", "tray_gripper");
    shift(&mut missed, &["kit_tray_1"], Vector3::new(0.0, 0.0, -LIFT));
    assert_eq!(holding(&skills, missed, check(), 1_000), 0);
    // The tray slipped 3 cm down the cup: no longer in contact with it.
    let mut slipped = held(&skills, "kit_tray_1", "tray_gripper");
    shift(&mut slipped, &["kit_tray_1"], Vector3::new(0.0, 0.0, -0.03));
    assert_eq!(holding(&skills, slipped, check(), 1_000), 0);
}

/// The holder check attach-endEffector and look-for-endEffector make of the part gripper.
fn in_holder_check(truth: bool) -> Check {
    (
        "endEffector-has-physicalLocation-refObject-endEffectorHolder",
        vec!["part_gripper", "part_gripper_holder"],
        truth,
    )
}

#[test]
fn an_effector_in_its_holder_is_judged_in_it_under_2_mm_and_5_mrad() {
    let skills = skills(&[]);
    let mut scene = init1(&skills);
    scene.checks = vec![in_holder_check(true)];
    let wrong: usize = disagreements(&skills, &scene, &NOISE, TRIALS, 5)
        .values()
        .sum();
    eprintln!(
        "effector in its holder judged out: {wrong} of {TRIALS} ({:.3} %)",
        wrong as f64 * 100.0 / TRIALS as f64
    );
    assert!(wrong * 1000 <= TRIALS, "{wrong} of {TRIALS}");
}

#[test]
fn an_effector_lifted_5_cm_from_its_holder_is_never_in_it() {
    let skills = skills(&[]);
    let mut state = init1(&skills).state;
    shift(&mut state, &["part_gripper"], Vector3::new(0.0, 0.0, 0.05));
    assert_eq!(holding(&skills, state, in_holder_check(false), 1_000), 0);
}

#[test]
fn an_effector_lying_beside_its_holder_is_never_in_it() {
    let skills = skills(&[]);
    let mut state = init1(&skills).state;
    // Fallen on its side onto the station top, its cup 5 cm clear of the 80 mm plate: its
    // centre is still 20 mm above the plate's, so only the footprint tells it is out.
    let plate = state.poses["part_gripper_holder"].translation.vector;
    let tip = plate + Vector3::new(-0.04 - 0.05, 0.0, 0.02);
    let cup_along_x = Vector3::y() * std::f64::consts::FRAC_PI_2;
    *state.poses.get_mut("part_gripper").expect("posed") = Isometry3::new(tip, cup_along_x);
    assert_eq!(holding(&skills, state, in_holder_check(false), 1_000), 0);
}

/// `state` as the final kit check sees it: each position the mean of `n` noisy sightings, each
/// orientation the first sighting's (as `CellAgent`'s check averages).
fn averaged(state: &WorldState, n: u32, rng: &mut StdRng) -> WorldState {
    let mut seen = perturbed(state, &NOISE, rng);
    for (name, pose) in seen.poses.iter_mut() {
        let mut sum = pose.translation.vector;
        for _ in 1..n {
            sum += sim_cell::vision::noisy(state.poses[name], &NOISE, rng)
                .translation
                .vector;
        }
        pose.translation.vector = sum / f64::from(n);
    }
    seen
}

/// The final kit check under 2 mm / 5 mrad with the shipped SLOT_TOLERANCE and
/// KIT_CHECK_SIGHTINGS: a good kit passes, and a part 1 cm off its slot fails, each in all
/// but at most 1 of 1,000 checks.
#[test]
fn the_kit_check_passes_a_good_kit_and_fails_a_part_1_cm_off_its_slot() {
    let skills = skills(&[]);
    let check = skills
        .kit_check()
        .expect("valid constants")
        .expect("the shipped set declares its kit check");
    let goal = workstation("kittingInstancesGoal1.xml");
    let good = kit_on_table_state(&skills);
    let mut off = good.clone();
    shift(&mut off, &["part_a_1"], Vector3::new(0.01, 0.0, 0.0));
    let mut rng = StdRng::seed_from_u64(13);
    let trials = 2_000;
    let (mut false_alarms, mut missed) = (0, 0);
    for _ in 0..trials {
        let seen = averaged(&good, check.sightings, &mut rng);
        let report = cell_agent::buildkit::kit_report(&seen, &goal, check.slot_tolerance);
        false_alarms += usize::from(!report.complete());
        let seen = averaged(&off, check.sightings, &mut rng);
        let report = cell_agent::buildkit::kit_report(&seen, &goal, check.slot_tolerance);
        missed += usize::from(report.complete());
    }
    eprintln!(
        "kit check over {} sightings within {} m: {false_alarms} false alarms and {missed} \
         misses of a part 1 cm off, in {trials} checks each",
        check.sightings, check.slot_tolerance
    );
    assert!(
        false_alarms * 1_000 <= trials,
        "{false_alarms} false alarms"
    );
    assert!(missed * 1_000 <= trials, "{missed} misses");
    // For the record, beside it: one sighting within the single-sighting band (10.5 mm, what
    // passes good kits under this noise) and how often it lets the part 1 cm off through.
    let single = (0..trials)
        .filter(|_| {
            let seen = perturbed(&off, &NOISE, &mut rng);
            cell_agent::buildkit::kit_report(&seen, &goal, 0.0105).complete()
        })
        .count();
    eprintln!("one sighting within 10.5 mm misses the part 1 cm off {single} times in {trials}");
}
