//! Pruning of interchangeable objects: when swapping two objects maps the task onto itself
//! (every action, fact and the goal), and the state too, only the lower-numbered object is
//! used in successors.
//!
//! Two objects `o`, `o'` of one class are swappable when the transposition σ = (o o') is an
//! automorphism of the ground task: σ maps facts to facts and each action to an action with
//! σ-mapped precondition and effects, and fixes the goal. No fact or action may mention two
//! objects of one class, so σ fixes a state exactly when `o` and `o'` occur in the same
//! templates of its true facts (their *profiles*). In a state, an action mentioning a member
//! that is not the lowest of its profile group is pruned: the permutation sending each member to
//! its group's lowest one fixes the state and the goal and maps the action to a kept one whose
//! successor is symmetric, so completeness and plan lengths are kept. Classes whose members
//! occur in numeric variables are not used.

use std::collections::HashMap;

use crate::state::State;
use crate::task::{CondEffect, Conj, GAction, Task};

/// Interchangeable-object classes of a task and what a state needs to find its representatives.
pub struct Symmetry {
    /// Per member: its class.
    class_of: Vec<u32>,
    /// Per member: its object's token.
    member_token: Vec<u32>,
    /// Per fact: the members it mentions with the fact's template (member replaced by `*`).
    fact_entries: Vec<Box<[(u32, u32)]>>,
    /// Per action: the members it mentions.
    action_members: Vec<Box<[u32]>>,
    /// Per action: its schema and argument tokens.
    action_tokens: Vec<Box<[u32]>>,
    /// Actions by schema and argument tokens.
    action_by_tokens: HashMap<Box<[u32]>, u32>,
}

/// Token 0 stands for the member itself in templates.
const STAR: u32 = 0;

#[derive(Default)]
struct Interner(HashMap<String, u32>);

impl Interner {
    fn id(&mut self, s: &str) -> u32 {
        let n = self.0.len() as u32 + 1;
        *self.0.entry(s.to_string()).or_insert(n)
    }
}

/// `(pred a b)` as tokens `[pred, a, b]`.
fn tokens(name: &str, int: &mut Interner) -> Box<[u32]> {
    name.trim_matches(|c| c == '(' || c == ')')
        .split_whitespace()
        .map(|t| int.id(t))
        .collect()
}

/// The lookup tables over ground facts and actions that class discovery needs.
struct Ground {
    fact_tokens: Vec<Box<[u32]>>,
    fact_by_tokens: HashMap<Box<[u32]>, u32>,
    action_tokens: Vec<Box<[u32]>>,
    action_by_tokens: HashMap<Box<[u32]>, u32>,
    /// Per object token: facts and actions mentioning it.
    facts_of: HashMap<u32, Vec<u32>>,
    actions_of: HashMap<u32, Vec<u32>>,
    /// Object tokens that occur in a numeric variable.
    in_vars: Vec<u32>,
    /// The goal's facts, each with whether it is negated.
    goal_facts: Vec<(bool, u32)>,
}

impl Ground {
    fn new(task: &Task) -> Ground {
        let mut int = Interner::default();
        let fact_tokens: Vec<Box<[u32]>> = task.facts.iter().map(|f| tokens(f, &mut int)).collect();
        let action_tokens: Vec<Box<[u32]>> = task
            .actions
            .iter()
            .map(|a| {
                std::iter::once(int.id(&a.schema))
                    .chain(a.args.iter().map(|o| int.id(o)))
                    .collect()
            })
            .collect();
        let mut in_vars: Vec<u32> = task
            .vars
            .iter()
            .flat_map(|v| tokens(v, &mut int).into_vec().into_iter().skip(1))
            .collect();
        in_vars.sort_unstable();
        in_vars.dedup();
        let index = |list: &[Box<[u32]>]| {
            let mut of: HashMap<u32, Vec<u32>> = HashMap::new();
            for (i, t) in list.iter().enumerate() {
                let mut objs: Vec<u32> = t[1..].to_vec();
                objs.sort_unstable();
                objs.dedup();
                for o in objs {
                    of.entry(o).or_default().push(i as u32);
                }
            }
            of
        };
        Ground {
            facts_of: index(&fact_tokens),
            actions_of: index(&action_tokens),
            fact_by_tokens: fact_tokens
                .iter()
                .enumerate()
                .map(|(i, t)| (t.clone(), i as u32))
                .collect(),
            action_by_tokens: action_tokens
                .iter()
                .enumerate()
                .map(|(i, t)| (t.clone(), i as u32))
                .collect(),
            fact_tokens,
            action_tokens,
            in_vars,
            goal_facts: (task.goal.pos.iter().map(|&f| (false, f)))
                .chain(task.goal.neg.iter().map(|&f| (true, f)))
                .collect(),
        }
    }

    /// A cheap necessary condition for being swappable: the templates of everything the object
    /// occurs in, and of the goal's facts it occurs in (a swap must fix the goal). Without the
    /// goal's, Logistics' packages, alike but for where they must go, were one candidate
    /// group whose every pair was tested against every action of both (9 % of the search on
    /// Logistics-20).
    fn signature(&self, o: u32) -> Vec<Box<[u32]>> {
        let star = |t: &[u32]| -> Box<[u32]> { template(t, o) };
        let mut sig: Vec<Box<[u32]>> = Vec::new();
        for &f in self.facts_of.get(&o).into_iter().flatten() {
            sig.push(star(&self.fact_tokens[f as usize]));
        }
        sig.push(Box::new([u32::MAX]));
        for &a in self.actions_of.get(&o).into_iter().flatten() {
            sig.push(star(&self.action_tokens[a as usize]));
        }
        for &(negated, f) in &self.goal_facts {
            let t = &self.fact_tokens[f as usize];
            if t[1..].contains(&o) {
                let mut goal = vec![u32::MAX - 1 - u32::from(negated)];
                goal.extend_from_slice(&template(t, o));
                sig.push(goal.into());
            }
        }
        sig.sort_unstable();
        sig
    }

    fn swap_fact(&self, f: u32, a: u32, b: u32) -> Option<u32> {
        let t = &self.fact_tokens[f as usize];
        if !t[1..].iter().any(|&x| x == a || x == b) {
            return Some(f);
        }
        self.fact_by_tokens.get(&swapped(t, a, b)).copied()
    }

    fn swap_facts(&self, fs: &[u32], a: u32, b: u32) -> Option<Vec<u32>> {
        let mut out = fs
            .iter()
            .map(|&f| self.swap_fact(f, a, b))
            .collect::<Option<Vec<u32>>>()?;
        out.sort_unstable();
        Some(out)
    }

    fn conj_maps(&self, x: &Conj, y: &Conj, a: u32, b: u32) -> bool {
        x.num == y.num
            && self.swap_facts(&x.pos, a, b) == Some(sorted(&y.pos))
            && self.swap_facts(&x.neg, a, b) == Some(sorted(&y.neg))
    }

    fn effect_maps(&self, x: &CondEffect, y: &CondEffect, a: u32, b: u32) -> bool {
        x.num == y.num
            && x.when.len() == y.when.len()
            && x.when
                .iter()
                .zip(&y.when)
                .all(|(p, q)| self.conj_maps(p, q, a, b))
            && self.swap_facts(&x.add, a, b) == Some(sorted(&y.add))
            && self.swap_facts(&x.del, a, b) == Some(sorted(&y.del))
    }

    fn action_maps(&self, x: &GAction, y: &GAction, a: u32, b: u32) -> bool {
        x.cost.to_bits() == y.cost.to_bits()
            && x.synthetic == y.synthetic
            && x.cond_effs.len() == y.cond_effs.len()
            && self.conj_maps(&x.pre, &y.pre, a, b)
            && self.effect_maps(&x.eff, &y.eff, a, b)
            && x.cond_effs
                .iter()
                .zip(&y.cond_effs)
                .all(|(p, q)| self.effect_maps(p, q, a, b))
    }

    /// Whether swapping objects `a` and `b` maps the task onto itself.
    fn swappable(&self, task: &Task, a: u32, b: u32) -> bool {
        let mut touched: Vec<u32> = Vec::new();
        for o in [a, b] {
            touched.extend(self.actions_of.get(&o).into_iter().flatten());
        }
        // The goal first: it is small, and where it fails the actions need no test.
        if !self.conj_maps(&task.goal, &task.goal, a, b) {
            return false;
        }
        touched.iter().all(|&i| {
            let t = &self.action_tokens[i as usize];
            self.action_by_tokens
                .get(&swapped(t, a, b))
                .is_some_and(|&j| {
                    self.action_maps(&task.actions[i as usize], &task.actions[j as usize], a, b)
                })
        })
    }

    /// Whether some fact or action mentions two objects of `class`.
    fn co_occurs(&self, class: &[u32]) -> bool {
        let mut seen: HashMap<(bool, u32), u32> = HashMap::new();
        for &o in class {
            let items = [(false, &self.facts_of), (true, &self.actions_of)];
            for (is_action, of) in items {
                for &i in of.get(&o).into_iter().flatten() {
                    if seen.insert((is_action, i), o).is_some_and(|prev| prev != o) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// Tokens with object `o` replaced by [`STAR`] (the head, a predicate or schema, is kept even
/// when an object shares its name).
fn template(t: &[u32], o: u32) -> Box<[u32]> {
    std::iter::once(t[0])
        .chain(t[1..].iter().map(|&x| if x == o { STAR } else { x }))
        .collect()
}

fn sorted(v: &[u32]) -> Vec<u32> {
    let mut v = v.to_vec();
    v.sort_unstable();
    v
}

fn swapped(t: &[u32], a: u32, b: u32) -> Box<[u32]> {
    let mut out: Box<[u32]> = t.into();
    for x in out[1..].iter_mut() {
        if *x == a {
            *x = b;
        } else if *x == b {
            *x = a;
        }
    }
    out
}

/// The classes of swappable objects among objects of one signature: each is a first object
/// with those swappable with it (transpositions (first, o) generate every permutation of the
/// class); the rest are split again.
fn split_into_classes(task: &Task, g: &Ground, mut group: Vec<u32>) -> Vec<Vec<u32>> {
    let mut classes = Vec::new();
    while group.len() > 1 {
        let first = group[0];
        let (class, rest): (Vec<u32>, Vec<u32>) = group
            .iter()
            .partition(|&&o| o == first || g.swappable(task, first, o));
        if class.len() > 1 && !g.co_occurs(&class) {
            classes.push(class);
        }
        group = rest;
    }
    classes
}

/// Reusable buffers of [`Symmetry::representatives`].
#[derive(Default)]
pub struct RepScratch {
    entries: Vec<(u32, u32)>,
    start: Vec<u32>,
    /// Per hash of class and profile: the first member with it.
    leaders: HashMap<u64, u32, crate::search::IdentityBuild>,
    /// Per leading member: the next leader of its class with the same profile hash.
    next_leader: Vec<u32>,
}

/// No member stands here.
const NONE: u32 = u32::MAX;

/// A hash of a member's profile (its templates, in order).
fn profile_hash(entries: &[(u32, u32)]) -> u64 {
    entries.iter().fold(entries.len() as u64, |h, &(_, t)| {
        (h.rotate_left(5) ^ u64::from(t)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95)
    })
}

fn same_profile(a: &[(u32, u32)], b: &[(u32, u32)]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.1 == y.1)
}

impl Symmetry {
    /// The task's classes of interchangeable objects; `None` when there is none.
    pub fn new(task: &Task) -> Option<Symmetry> {
        let g = Ground::new(task);
        let mut objects: Vec<u32> = g
            .facts_of
            .keys()
            .chain(g.actions_of.keys())
            .copied()
            .collect();
        objects.sort_unstable();
        objects.dedup();
        let mut by_signature: HashMap<Vec<Box<[u32]>>, Vec<u32>> = HashMap::new();
        for o in objects {
            if g.in_vars.binary_search(&o).is_err() {
                by_signature.entry(g.signature(o)).or_default().push(o);
            }
        }
        let mut candidates: Vec<Vec<u32>> =
            by_signature.into_values().filter(|c| c.len() > 1).collect();
        candidates.sort_unstable();
        let mut classes: Vec<Vec<u32>> = Vec::new();
        for group in candidates {
            classes.extend(split_into_classes(task, &g, group));
        }
        if classes.is_empty() {
            return None;
        }
        Some(Symmetry::from_classes(task, g, &classes))
    }

    fn from_classes(task: &Task, g: Ground, classes: &[Vec<u32>]) -> Symmetry {
        let mut member_of: HashMap<u32, u32> = HashMap::new();
        let (mut class_of, mut member_token) = (Vec::new(), Vec::new());
        for (c, class) in classes.iter().enumerate() {
            for &o in class {
                member_of.insert(o, member_token.len() as u32);
                member_token.push(o);
                class_of.push(c as u32);
            }
        }
        let mut templates: HashMap<Box<[u32]>, u32> = HashMap::new();
        let fact_entries = g
            .fact_tokens
            .iter()
            .map(|t| {
                t[1..]
                    .iter()
                    .filter_map(|o| member_of.get(o).map(|&m| (m, *o)))
                    .map(|(m, o)| {
                        let n = templates.len() as u32;
                        (m, *templates.entry(template(t, o)).or_insert(n))
                    })
                    .collect()
            })
            .collect();
        let action_members = g
            .action_tokens
            .iter()
            .map(|t| {
                t[1..]
                    .iter()
                    .filter_map(|o| member_of.get(o).copied())
                    .collect()
            })
            .collect();
        debug_assert_eq!(g.action_tokens.len(), task.actions.len());
        tracing::debug!(
            classes = classes.len(),
            members = member_token.len(),
            "interchangeable objects"
        );
        Symmetry {
            class_of,
            member_token,
            fact_entries,
            action_members,
            action_tokens: g.action_tokens,
            action_by_tokens: g.action_by_tokens,
        }
    }

    /// Number of objects in some class.
    pub fn members(&self) -> usize {
        self.member_token.len()
    }

    /// Per member, the lowest member of its class with the same profile in `s`.
    pub fn representatives(&self, s: &State, rep: &mut Vec<u32>, scratch: &mut RepScratch) {
        let RepScratch {
            entries,
            start,
            leaders,
            next_leader,
        } = scratch;
        entries.clear();
        for f in s.true_facts() {
            entries.extend_from_slice(&self.fact_entries[f as usize]);
        }
        entries.sort_unstable();
        let n = self.members();
        start.clear();
        start.resize(n + 1, entries.len() as u32);
        for (i, &(m, _)) in entries.iter().enumerate().rev() {
            start[m as usize] = i as u32;
        }
        for m in (0..n).rev() {
            start[m] = start[m].min(start[m + 1]);
        }
        let profile = |m: usize| &entries[start[m] as usize..start[m + 1] as usize];
        // The first member of each (class, profile) leads it. Members are visited in order,
        // so the leader is the lowest; members whose profiles share a hash but differ are
        // chained, so a collision (of class or profile) never merges them. (Sorting the members' keys instead took
        // 8 % of the search on tied numeric kitting at 1,024 parts.)
        leaders.clear();
        next_leader.clear();
        next_leader.resize(n, NONE);
        rep.clear();
        rep.extend((0..n).map(|m| {
            let class = self.class_of[m];
            // Mixed, as the map passes its keys through and takes buckets from the low bits.
            let key = crate::search::mix(profile_hash(profile(m)) ^ u64::from(class));
            let mut l = *leaders.entry(key).or_insert(m as u32);
            loop {
                let li = l as usize;
                if li == m || self.class_of[li] == class && same_profile(profile(li), profile(m)) {
                    break l;
                }
                if next_leader[li] == NONE {
                    next_leader[li] = m as u32;
                    break m as u32;
                }
                l = next_leader[li];
            }
        }));
    }

    /// Whether action `a` mentions only representatives.
    pub fn keeps(&self, a: u32, rep: &[u32]) -> bool {
        self.action_members[a as usize]
            .iter()
            .all(|&m| rep[m as usize] == m)
    }

    /// The kept action that `a` is symmetric to in the state `rep` was computed for.
    pub fn image(&self, a: u32, rep: &[u32]) -> Option<u32> {
        let members = &self.action_members[a as usize];
        if members.is_empty() {
            return Some(a);
        }
        let mut t = self.action_tokens[a as usize].clone();
        for x in t[1..].iter_mut() {
            if let Some(&m) = members
                .iter()
                .find(|&&m| self.member_token[m as usize] == *x)
            {
                *x = self.member_token[rep[m as usize] as usize];
            }
        }
        self.action_by_tokens.get(&t).copied()
    }
}
