//! Search over the ground task: lazy greedy best-first with preferred operators (satisficing)
//! and A* with h_max (optimal). Both prune only relaxed dead ends, so an exhausted search proves
//! the problem unsolvable.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::time::{Duration, Instant};

use crate::heuristic::{Heuristic, Kind};
use crate::state::State;
use crate::symmetry::{RepScratch, Symmetry};
use crate::task::Task;

/// How to search.
#[derive(Debug, Clone)]
pub struct SearchOptions {
    /// A* with an admissible heuristic instead of greedy search.
    pub optimal: bool,
    /// Give up after this long.
    pub timeout: Option<Duration>,
    /// Give up after storing this many states (a memory bound).
    pub max_states: usize,
    /// In greedy search, also try applying the relaxed plan's actions in order (fewer evaluations).
    pub lookahead: bool,
    /// Give up as soon as this is set (checked with the timeout, every 128 expansions): how
    /// a caller whose asker has gone stops a search running on another thread.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Prune successors that differ only by interchangeable objects (complete: see
    /// [`crate::symmetry`]).
    pub symmetry: bool,
    /// In greedy search, alternate h^FF (with h_add supporters) with the landmark count, as
    /// LAMA does, from the start.
    pub landmarks: bool,
    /// In greedy search without `landmarks`, start two searches with them beside h^FF's when
    /// that stalls, all three taking turns (see `lazy::Patience`): single greedy runs are
    /// heavy-tailed, and the configurations fail on different problems.
    pub join_landmark_searches: bool,
    /// In greedy search, keep preferred operators (helpful actions) in boosted queues of their own.
    pub preferred_operators: bool,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            optimal: false,
            timeout: None,
            max_states: 20_000_000,
            lookahead: false,
            cancel: None,
            symmetry: true,
            landmarks: false,
            join_landmark_searches: true,
            preferred_operators: true,
        }
    }
}

/// How a search ended, in terms of ground action indices.
#[derive(Debug, Clone, PartialEq)]
pub enum RawOutcome {
    /// Action indices from the initial state to a goal state.
    Plan(Vec<u32>),
    /// Proven unsolvable, with the reason.
    Unsolvable(String),
    /// The time or state limit ran out first.
    Timeout(String),
}

/// Counters of one search.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SearchStats {
    /// States expanded.
    pub expanded: u64,
    /// Heuristic evaluations.
    pub evaluated: u64,
    /// Distinct states stored.
    pub stored: u64,
    /// Searches started beside the first, with another configuration, after it stalled.
    pub joined_searches: u64,
}

/// Which actions can be applicable where: each action is listed under one of its precondition
/// facts, so a state only tests actions whose listed fact it has.
pub(crate) struct Successors {
    by_fact: Vec<Vec<u32>>,
    always: Vec<u32>,
    /// Interchangeable objects, when pruning them.
    symmetry: Option<Symmetry>,
    /// Per symmetry member, its representative in the last expanded state.
    rep: Vec<u32>,
    scratch: RepScratch,
}

impl Successors {
    pub(crate) fn new(task: &Task, symmetry: bool) -> Self {
        let mut uses = vec![0u32; task.facts.len()];
        for a in &task.actions {
            for &f in &a.pre.pos {
                uses[f as usize] += 1;
            }
        }
        let mut by_fact = vec![Vec::new(); task.facts.len()];
        let mut always = Vec::new();
        for (i, a) in task.actions.iter().enumerate() {
            // The fact fewest actions need is the most selective one to list the action under.
            match a.pre.pos.iter().min_by_key(|&&f| uses[f as usize]) {
                Some(&f) => by_fact[f as usize].push(i as u32),
                None => always.push(i as u32),
            }
        }
        Successors {
            by_fact,
            always,
            symmetry: symmetry.then(|| Symmetry::new(task)).flatten(),
            rep: Vec::new(),
            scratch: RepScratch::default(),
        }
    }

    /// The actions applicable in `s`, less those symmetric to a kept one.
    pub(crate) fn applicable(&mut self, task: &Task, s: &State, out: &mut Vec<u32>) {
        self.all_applicable(task, s, out);
        if let Some(sym) = &self.symmetry {
            sym.representatives(s, &mut self.rep, &mut self.scratch);
            out.retain(|&a| sym.keeps(a, &self.rep));
        }
    }

    /// Preferred operators of the last state given to [`Self::applicable`], each replaced by
    /// the kept action it is symmetric to.
    pub(crate) fn kept_preferred(&self, preferred: &mut Vec<u32>) {
        if let Some(sym) = &self.symmetry {
            for p in preferred.iter_mut() {
                *p = sym.image(*p, &self.rep).unwrap_or(*p);
            }
            preferred.sort_unstable();
            preferred.dedup();
        }
    }

    fn all_applicable(&self, task: &Task, s: &State, out: &mut Vec<u32>) {
        out.clear();
        for &a in &self.always {
            if task.applicable(&task.actions[a as usize], s) {
                out.push(a);
            }
        }
        for f in s.true_facts() {
            if let Some(list) = self.by_fact.get(f as usize) {
                for &a in list {
                    if task.applicable(&task.actions[a as usize], s) {
                        out.push(a);
                    }
                }
            }
        }
    }
}

/// A multiply-rotate hash of a state's words: keys are long word arrays, SipHash is
/// needlessly slow on them.
fn hash_words(words: impl Iterator<Item = u64>) -> u64 {
    let mut h = 0u64;
    for w in words {
        h = (h.rotate_left(5) ^ w).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    h
}

/// States stored once each, numbered in order of discovery. Every state's words (fact bits,
/// then value bits) sit in one arena; the index maps a hash to the first state with it, and
/// states sharing a hash are chained. Boxed keys held twice (a list and the map's keys) took
/// 245 MiB on slots-1024 STRIPS.
pub(crate) struct Registry {
    words: Vec<u64>,
    /// Per state: the next state with the same hash, or `u32::MAX`.
    next: Vec<u32>,
    index: HashMap<u64, u32, IdentityBuild>,
    n_words: usize,
    width: usize,
}

/// The index's keys are hashes already.
#[derive(Default, Clone, Copy)]
pub(crate) struct IdentityHasher(u64);

/// Maps keyed by hashes: [`IdentityHasher`] passes them through.
pub(crate) type IdentityBuild = std::hash::BuildHasherDefault<IdentityHasher>;

impl std::hash::Hasher for IdentityHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8) ^ u64::from(b);
        }
    }
    fn write_u64(&mut self, w: u64) {
        self.0 = w;
    }
}

impl Registry {
    /// A registry for states of `n_words` fact words and `n_vals` numeric values.
    pub(crate) fn new(n_words: usize, n_vals: usize) -> Self {
        Registry {
            words: Vec::new(),
            next: Vec::new(),
            index: HashMap::default(),
            n_words,
            width: n_words + n_vals,
        }
    }

    /// How many states are stored.
    pub(crate) fn len(&self) -> usize {
        self.next.len()
    }

    fn key(&self, id: u32) -> &[u64] {
        let at = id as usize * self.width;
        &self.words[at..at + self.width]
    }

    /// The state's id and whether it is new.
    pub(crate) fn insert(&mut self, s: &State) -> (u32, bool) {
        debug_assert_eq!(s.bits.len() + s.vals.len(), self.width);
        let key = || {
            s.bits
                .iter()
                .copied()
                .chain(s.vals.iter().map(|v| v.to_bits()))
        };
        let h = hash_words(key());
        let id = self.next.len() as u32;
        let head = match self.index.get(&h) {
            Some(&first) => {
                let mut at = first;
                while at != u32::MAX {
                    if self.key(at).iter().copied().eq(key()) {
                        return (at, false);
                    }
                    at = self.next[at as usize];
                }
                first
            }
            None => u32::MAX,
        };
        self.words.extend(key());
        self.next.push(head);
        self.index.insert(h, id);
        (id, true)
    }

    pub(crate) fn get(&self, id: u32) -> State {
        let k = self.key(id);
        State {
            bits: k[..self.n_words].to_vec(),
            vals: k[self.n_words..]
                .iter()
                .map(|&b| f64::from_bits(b))
                .collect(),
        }
    }
}

pub(crate) struct Clock {
    start: Instant,
    timeout: Option<Duration>,
    cancel: Option<Arc<AtomicBool>>,
    ticks: u32,
}

impl Clock {
    pub(crate) fn new(opts: &SearchOptions) -> Clock {
        Clock {
            start: Instant::now(),
            timeout: opts.timeout,
            cancel: opts.cancel.clone(),
            ticks: 0,
        }
    }

    /// Past the timeout, or cancelled; checked on the first call and every 128th after, so a
    /// search cancelled before it starts stops at once.
    pub(crate) fn expired(&mut self) -> bool {
        self.ticks = self.ticks.wrapping_add(1);
        self.ticks % 128 == 1
            && (self.timeout.is_some_and(|t| self.start.elapsed() >= t) || self.cancelled())
    }

    fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(AtomicOrdering::Relaxed))
    }

    /// Why the search stopped: `what` within the timeout, or cancelled.
    pub(crate) fn reason(&self, what: &str) -> String {
        if self.cancelled() {
            format!("cancelled: no {what} found before the caller gave up")
        } else {
            format!("no {what} within {:?}", self.timeout.unwrap_or_default())
        }
    }
}

/// Search a ground task.
pub fn search(task: &Task, opts: &SearchOptions) -> (RawOutcome, SearchStats) {
    if let Some(why) = &task.impossible {
        return (
            RawOutcome::Unsolvable(format!("the goal can never hold: {why}")),
            SearchStats::default(),
        );
    }
    let reduced = task.without_unread_facts();
    let task = reduced.as_ref().unwrap_or(task);
    if opts.optimal {
        astar(task, opts)
    } else {
        crate::lazy::lazy_gbfs(task, opts)
    }
}

fn extract(parent: &[(u32, u32)], id: u32) -> Vec<u32> {
    extract_macro(parent, &[], 0, id)
}

/// The actions from the root to `id`; an action index `>= n_actions` is a lookahead macro.
pub(crate) fn extract_macro(
    parent: &[(u32, u32)],
    macros: &[Vec<u32>],
    n_actions: u32,
    mut id: u32,
) -> Vec<u32> {
    let mut plan = Vec::new();
    while parent[id as usize].1 != u32::MAX {
        let (p, a) = parent[id as usize];
        if a >= n_actions && !macros.is_empty() {
            plan.extend(macros[(a - n_actions) as usize].iter().rev());
        } else {
            plan.push(a);
        }
        id = p;
    }
    plan.reverse();
    plan
}

/// Cut every stretch of a plan that returns to a state visited before (lookahead can make them).
pub(crate) fn remove_cycles(task: &Task, plan: Vec<u32>) -> Vec<u32> {
    let mut out: Vec<u32> = Vec::with_capacity(plan.len());
    let mut seen: HashMap<(u64, u64), usize> = HashMap::new();
    let mut states: Vec<(u64, u64)> = Vec::new();
    let mut s = task.init.clone();
    let mut z = zobrist(&s);
    let fp = fingerprint(&s, z);
    seen.insert(fp, 0);
    states.push(fp);
    for a in plan {
        let act = &task.actions[a as usize];
        z = successor_hash(task, act, &s, z);
        s = task.apply(act, &s);
        let fp = fingerprint(&s, z);
        if let Some(&at) = seen.get(&fp) {
            // Back at the state after `at` steps: drop the loop.
            for old in states.drain(at + 1..) {
                seen.remove(&old);
            }
            out.truncate(at);
            continue;
        }
        out.push(a);
        seen.insert(fp, out.len());
        states.push(fp);
    }
    out
}

/// Plans longer than this skip action elimination, which is quadratic.
const ELIMINATION_LIMIT: usize = 1500;

/// Greedy action elimination: drop a step, then every later step that no longer applies; keep
/// the shorter plan if it still reaches the goal.
pub(crate) fn eliminate(task: &Task, mut plan: Vec<u32>) -> Vec<u32> {
    if plan.len() > ELIMINATION_LIMIT {
        return plan;
    }
    let mut prefix_state = task.init.clone();
    let mut i = 0;
    while i < plan.len() {
        let mut s = prefix_state.clone();
        let mut kept = Vec::with_capacity(plan.len());
        for &a in &plan[i + 1..] {
            let act = &task.actions[a as usize];
            if task.applicable(act, &s) {
                s = task.apply(act, &s);
                kept.push(a);
            }
        }
        if task.is_goal(&s) {
            plan.truncate(i);
            plan.extend(kept);
            continue;
        }
        prefix_state = task.apply(&task.actions[plan[i] as usize], &prefix_state);
        i += 1;
    }
    plan
}

/// Replace stretches of a plan by one action leading to the same state further on: from each
/// state of the plan, the applicable action whose successor is the latest later state of the
/// plan. Why: the search may take a detour greedy action elimination cannot drop, as it
/// only removes steps: in Miconic the lift went down to the ground floor and up again
/// (`down f3 f0`, `up f0 f4`) where `up f3 f4` does. Returns whether the plan got shorter.
///
/// Linear in the plan's length times the actions applicable along it, but as with action
/// elimination plans past [`ELIMINATION_LIMIT`] steps are left as they are: at 1,024 parts the
/// kitting families' plans (2,177 to 6,912 steps) took 30-80 ms more, up to 12 % of the search.
pub(crate) fn shortcut(task: &Task, plan: &mut Vec<u32>) -> bool {
    if plan.len() > ELIMINATION_LIMIT {
        return false;
    }
    // States by a Zobrist hash, updated by each action's changes: keeping them whole took
    // 2.5 KiB a state on the tied family's numeric plans at 1,024 parts (6,912 states), and
    // hashing every successor whole took a third of the search's time on slots numeric.
    type Index = HashMap<u64, usize, IdentityBuild>;
    let mut at = Index::default();
    let mut s = task.init.clone();
    let mut h = zobrist(&s);
    at.insert(h, 0);
    for (i, &a) in plan.iter().enumerate() {
        let act = &task.actions[a as usize];
        h = successor_hash(task, act, &s, h);
        s = task.apply(act, &s);
        debug_assert_eq!(h, zobrist(&s), "incremental hash after {}", act.display());
        // Later occurrences win, so a jump goes as far as it can.
        at.insert(h, i + 1);
    }
    let succ = Successors::new(task, false);
    let mut apps = Vec::new();
    let mut out = Vec::with_capacity(plan.len());
    let (mut s, mut h) = (task.init.clone(), zobrist(&task.init));
    let mut i = 0;
    while i < plan.len() {
        succ.all_applicable(task, &s, &mut apps);
        let mut best = (i + 1, plan[i], NO_HASH);
        for &a in &apps {
            let t = successor_hash(task, &task.actions[a as usize], &s, h);
            match at.get(&t) {
                Some(&j) if j > best.0 => best = (j, a, t),
                _ => {}
            }
        }
        let (j, a, t) = best;
        let act = &task.actions[a as usize];
        h = if t == NO_HASH {
            successor_hash(task, act, &s, h)
        } else {
            t
        };
        s = task.apply(act, &s);
        out.push(a);
        i = j;
    }
    // A hash collision would be a wrong jump: keep the old plan then.
    if out.len() < plan.len() && reaches_goal(task, &out) {
        *plan = out;
        return true;
    }
    false
}

/// Stands for "not computed" in [`shortcut`].
const NO_HASH: u64 = 0;

/// A well-mixed 64-bit image of `x` (SplitMix64's finaliser).
pub(crate) fn mix(x: u64) -> u64 {
    let x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    let x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A fact's share of a state's Zobrist hash.
fn fact_key(f: u32) -> u64 {
    mix(u64::from(f).wrapping_add(0x9e37_79b9_7f4a_7c15))
}

/// A numeric variable's share, for its value's bits.
fn value_key(v: u32, x: f64) -> u64 {
    mix(mix(u64::from(v) ^ 0x5555_0000_0000_0000) ^ x.to_bits())
}

/// The Zobrist hash of a state: its true facts' and its values' shares, xored.
fn zobrist(s: &State) -> u64 {
    let facts = s.true_facts().fold(0, |h, f| h ^ fact_key(f));
    s.vals
        .iter()
        .enumerate()
        .fold(facts, |h, (v, &x)| h ^ value_key(v as u32, x))
}

/// The Zobrist hash of `a`'s successor of `s`, whose hash is `h`, as [`Task::apply`] changes
/// it (conditions and operands read in `s`, adds win over deletes).
fn successor_hash(task: &Task, a: &crate::task::GAction, s: &State, mut h: u64) -> u64 {
    let firing = std::iter::once(&a.eff).chain(
        a.cond_effs
            .iter()
            .filter(|ce| ce.when.iter().any(|c| c.holds(task, s))),
    );
    let mut added: Vec<u32> = Vec::new();
    let mut deleted: Vec<u32> = Vec::new();
    let mut values: Vec<(u32, f64)> = Vec::new();
    for ce in firing {
        added.extend_from_slice(&ce.add);
        deleted.extend_from_slice(&ce.del);
        for ne in &ce.num {
            let old = s.vals[ne.var as usize];
            values.push((ne.var, ne.op.apply(old, ne.expr.eval(&s.vals))));
        }
    }
    // A fact both deleted and added stays true; one added twice flips once.
    let mut flips: Vec<u32> = deleted
        .iter()
        .copied()
        .filter(|&f| s.has(f) && !added.contains(&f))
        .chain(added.iter().copied().filter(|&f| !s.has(f)))
        .collect();
    flips.sort_unstable();
    flips.dedup();
    for f in flips {
        h ^= fact_key(f);
    }
    // The last change of a variable wins, as in `Task::apply`.
    for (k, &(v, x)) in values.iter().enumerate() {
        if values[k + 1..].iter().all(|&(w, _)| w != v) {
            h ^= value_key(v, s.vals[v as usize]) ^ value_key(v, x);
        }
    }
    h
}

/// Whether `plan` applies from the initial state and reaches the goal.
fn reaches_goal(task: &Task, plan: &[u32]) -> bool {
    let mut s = task.init.clone();
    for &a in plan {
        let act = &task.actions[a as usize];
        if !task.applicable(act, &s) {
            return false;
        }
        s = task.apply(act, &s);
    }
    task.is_goal(&s)
}

/// Two hashes of unlike make, to tell states apart without keeping them: [`hash_words`] over
/// the state's words, and its Zobrist hash `zobrist` (kept along the plan). Not SipHash: on
/// 6,912-step plans of 1,800 numeric values each, SipHash over boxed keys was 3 % of the whole
/// solve. Not two multiply-rotate hashes: those share collisions (a state differing from
/// another in bit 63 of one word and bit 4 of the next gets `hash_words`' value whatever its
/// seed and multiplier), and such a pair cut a step out of a Logistics-40 plan that VAL then
/// rejected.
fn fingerprint(s: &State, zobrist: u64) -> (u64, u64) {
    let words = s
        .bits
        .iter()
        .copied()
        .chain(s.vals.iter().map(|v| v.to_bits()));
    (hash_words(words), zobrist)
}

/// Apply relaxed-plan actions in level order while one applies (YAHSP-style lookahead).
pub(crate) fn lookahead(task: &Task, s: &State, relaxed_plan: &[u32]) -> Vec<u32> {
    let mut cur = s.clone();
    let mut left: Vec<u32> = relaxed_plan
        .iter()
        .copied()
        .filter(|&a| !task.actions[a as usize].synthetic)
        .collect();
    let mut path = Vec::new();
    // Restart from the lowest level after each application; the budget keeps it linear-ish.
    let mut budget = 8 * left.len() + 1000;
    let mut i = 0;
    while i < left.len() && budget > 0 {
        budget -= 1;
        let a = left[i];
        if task.applicable(&task.actions[a as usize], &cur) {
            cur = task.apply(&task.actions[a as usize], &cur);
            path.push(a);
            left.remove(i);
            i = 0;
        } else {
            i += 1;
        }
    }
    path
}

pub(crate) fn relaxed_dead_end(task: &Task, kind: Kind) -> RawOutcome {
    let mut h = Heuristic::new(task, kind, true);
    let goal = h
        .unreachable_goal(&task.init)
        .unwrap_or_else(|| "a goal".into());
    RawOutcome::Unsolvable(format!(
        "{goal} is unreachable even ignoring delete effects (but for facts nothing restores)"
    ))
}

fn astar(task: &Task, opts: &SearchOptions) -> (RawOutcome, SearchStats) {
    let mut stats = SearchStats::default();
    let mut clock = Clock::new(opts);
    let mut h = Heuristic::new(task, Kind::Max, false);
    let mut succ = Successors::new(task, opts.symmetry);
    let mut reg = Registry::new(task.init.bits.len(), task.init.vals.len());
    let (root, _) = reg.insert(&task.init);
    let Some(h0) = h.eval(&task.init) else {
        return (relaxed_dead_end(task, Kind::Max), stats);
    };
    let mut g: Vec<f64> = vec![0.0];
    let mut hv: Vec<f64> = vec![h0.h];
    let mut parent: Vec<(u32, u32)> = vec![(u32::MAX, u32::MAX)];
    let mut closed: Vec<bool> = vec![false];
    // Entries: (f, h, insertion order, state); f and h as float bits (non-negative).
    let mut open: BinaryHeap<Reverse<(u64, u64, u64, u32)>> = BinaryHeap::new();
    let mut seq = 0u64;
    open.push(Reverse((h0.h.to_bits(), h0.h.to_bits(), 0, root)));
    let mut apps = Vec::new();
    while let Some(Reverse((fbits, _, _, id))) = open.pop() {
        if clock.expired() {
            return (RawOutcome::Timeout(clock.reason("optimal plan")), stats);
        }
        let i = id as usize;
        if closed[i] || f64::from_bits(fbits) > g[i] + hv[i] {
            continue;
        }
        closed[i] = true;
        let s = reg.get(id);
        if task.is_goal(&s) {
            stats.stored = reg.len() as u64;
            return (RawOutcome::Plan(extract(&parent, id)), stats);
        }
        stats.expanded += 1;
        succ.applicable(task, &s, &mut apps);
        for &a in &apps {
            let act = &task.actions[a as usize];
            let t = task.apply(act, &s);
            let ng = g[i] + if act.synthetic { 0.0 } else { act.cost };
            let (tid, new) = reg.insert(&t);
            let ti = tid as usize;
            if new {
                stats.evaluated += 1;
                let est = h.eval(&t);
                g.push(ng);
                hv.push(est.as_ref().map_or(f64::INFINITY, |e| e.h));
                parent.push((id, a));
                closed.push(est.is_none());
                if reg.len() > opts.max_states {
                    return (
                        RawOutcome::Timeout(format!(
                            "stored {} states, the limit",
                            opts.max_states
                        )),
                        stats,
                    );
                }
            } else if ng < g[ti] && hv[ti].is_finite() {
                // A cheaper path: reopen (h_max with numeric repetitions need not be consistent).
                g[ti] = ng;
                parent[ti] = (id, a);
                closed[ti] = false;
            } else {
                continue;
            }
            if hv[ti].is_finite() {
                seq += 1;
                let f = g[ti] + hv[ti];
                open.push(Reverse((f.to_bits(), hv[ti].to_bits(), seq, tid)));
            }
        }
    }
    stats.stored = reg.len() as u64;
    (
        RawOutcome::Unsolvable(format!(
            "explored all {} reachable states (pruning only relaxed dead ends); none satisfies the goal",
            reg.len()
        )),
        stats,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Facts 63 and 68 sit at bit 63 of the first word and bit 4 of the second: `hash_words`
    /// cannot tell a state with one from a state with the other, the Zobrist half can.
    #[test]
    fn fingerprints_tell_apart_states_the_word_hash_confuses() {
        let mut a = State::new(128, Vec::new());
        let mut b = a.clone();
        a.bits[0] |= 1 << 63;
        b.bits[1] |= 1 << 4;
        let words = |s: &State| s.bits.clone().into_iter();
        assert_eq!(hash_words(words(&a)), hash_words(words(&b)));
        assert_ne!(fingerprint(&a, zobrist(&a)), fingerprint(&b, zobrist(&b)));
    }

    #[test]
    fn a_detour_becomes_one_step_to_the_state_it_reaches() {
        let d = "(define (domain lift) (:predicates (at ?f) (floor ?f))
          (:action move :parameters (?from ?to) :precondition (and (at ?from) (floor ?to))
            :effect (and (at ?to) (not (at ?from)))))";
        let p = "(define (problem l) (:domain lift) (:objects f0 f1 f2 f3)
          (:init (at f1) (floor f0) (floor f1) (floor f2) (floor f3)) (:goal (at f3)))";
        let d = crate::parse_domain("d", d).expect("domain parses");
        let p = crate::parse_problem("p", p, &d).expect("problem parses");
        let task = crate::ground::ground(&d, &p).expect("grounds");
        let named = |n: &str| {
            let i = task.actions.iter().position(|a| a.display() == n);
            i.expect("ground action") as u32
        };
        let mut plan = vec![
            named("(move f1 f0)"),
            named("(move f0 f2)"),
            named("(move f2 f3)"),
        ];
        assert!(shortcut(&task, &mut plan));
        assert_eq!(plan, vec![named("(move f1 f3)")]);
        assert!(!shortcut(&task, &mut plan), "nothing left to shorten");
    }
}
