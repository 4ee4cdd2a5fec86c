//! Lazy greedy best-first search as in LAMA's first iteration: a state is evaluated when it is
//! taken from an open list, its successors enter with the parent's value; h^FF (and the
//! landmark count, when [`SearchOptions::landmarks`]) each order a regular list (every
//! successor) and a preferred list (helpful actions only); the list used least goes next, and
//! the preferred lists are boosted by 1,000 turns whenever a heuristic improves. Ties are
//! first-in first-out on STRIPS tasks, which keeps plateau walks from wandering deep, and
//! newest first on numeric ones (see [`lifo_ties`]).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::heuristic::{Estimate, Heuristic, Kind};
use crate::landmarks::Landmarks;
use crate::search::{
    Clock, RawOutcome, Registry, SearchOptions, SearchStats, Successors, eliminate, extract_macro,
    lookahead, relaxed_dead_end, remove_cycles, shortcut,
};
use crate::state::State;
use crate::task::Task;

/// Turns the preferred lists gain when a heuristic improves (LAMA's value).
const BOOST: i64 = 1000;

/// Open-list entries: (parent's value, insertion order, parent id, action).
type Entry = Reverse<(u64, u64, u32, u32)>;

/// The alternating open lists.
struct OpenLists {
    queues: Vec<BinaryHeap<Entry>>,
    /// Turns taken by each list, less boosts; the lowest goes next.
    priority: Vec<i64>,
    preferred_only: Vec<bool>,
    seq: u64,
    /// Ties newest first (depth-first on plateaus) instead of first-in first-out.
    lifo: bool,
}

impl OpenLists {
    /// Lists for `heuristics` heuristics, each with a preferred twin when `preferred`.
    fn new(heuristics: usize, preferred: bool, lifo: bool) -> OpenLists {
        let per = if preferred { 2 } else { 1 };
        OpenLists {
            queues: (0..heuristics * per).map(|_| BinaryHeap::new()).collect(),
            priority: vec![0; heuristics * per],
            preferred_only: (0..heuristics * per).map(|q| q % per == 1).collect(),
            seq: 0,
            lifo,
        }
    }

    /// Insert a successor under each heuristic's value of its parent.
    fn push(&mut self, values: &[u64], preferred: bool, parent: u32, action: u32) {
        self.seq += 1;
        let per = self.queues.len() / values.len();
        for (q, queue) in self.queues.iter_mut().enumerate() {
            if !self.preferred_only[q] || preferred {
                let order = if self.lifo {
                    u64::MAX - self.seq
                } else {
                    self.seq
                };
                queue.push(Reverse((values[q / per], order, parent, action)));
            }
        }
    }

    fn pop(&mut self) -> Option<(u32, u32)> {
        let q = (0..self.queues.len())
            .filter(|&q| !self.queues[q].is_empty())
            .min_by_key(|&q| self.priority[q])?;
        self.priority[q] += 1;
        self.queues[q].pop().map(|Reverse((_, _, p, a))| (p, a))
    }

    fn boost(&mut self) {
        for (q, p) in self.priority.iter_mut().enumerate() {
            if self.preferred_only[q] {
                *p -= BOOST;
            }
        }
    }
}

/// Per-state landmark bookkeeping: the accepted sets, indexed by state id.
struct Accepted {
    lm: Landmarks,
    sets: Vec<u64>,
    scratch: Vec<u64>,
    /// The last recorded state's counted landmarks.
    future: Vec<u64>,
}

impl Accepted {
    fn words(&self) -> usize {
        self.lm.words()
    }

    /// Record the accepted set of a new state `id` reached from `parent`, and return its count.
    fn record(&mut self, id: u32, parent: Option<u32>, s: &State) -> u64 {
        let w = self.words();
        let from = parent.map(|p| &self.sets[p as usize * w..(p as usize + 1) * w]);
        self.lm.accept(from, s, &mut self.scratch);
        debug_assert_eq!(self.sets.len(), id as usize * w);
        self.sets.extend_from_slice(&self.scratch);
        u64::from(self.lm.count(&self.scratch, s, &mut self.future))
    }
}

/// Search state shared by the loop's steps.
struct Lazy<'t> {
    task: &'t Task,
    opts: &'t SearchOptions,
    reg: Registry,
    parent: Vec<(u32, u32)>,
    open: OpenLists,
    /// The state to evaluate before taking another from the open lists.
    next: Option<(u32, Option<u32>)>,
    succ: Successors,
    ff: Heuristic<'t>,
    accepted: Option<Accepted>,
    best: Vec<u64>,
    macros: Vec<Vec<u32>>,
    stats: SearchStats,
    apps: Vec<u32>,
    /// When to give up as stalled, if ever.
    patience: Option<Patience>,
    /// Evaluations when a heuristic last improved.
    last_progress: u64,
    /// Whether an action that makes a counted landmark true is preferred.
    landmark_preferred: bool,
    /// `KF_TRACE` set: print every evaluated state (2: with its relaxed plan), for debugging.
    trace: u8,
}

/// Whether ties go newest first: on numeric tasks only. Measured on the numeric kitting
/// families: 1.5-5x fewer evaluations, plans as long or shorter (the project's own family at
/// 1,024 parts: 7.7k evaluations against 42k). On STRIPS, newest-first ties made Logistics-20
/// plans 1.6x and Miconic-60 plans 9x longer, so STRIPS ties stay first-in first-out.
fn lifo_ties(task: &Task) -> bool {
    !task.num_conds.is_empty()
}

/// Lazy greedy search for any plan: h^FF alone, and, when it stalls, two searches with h^FF
/// and the landmark count as LAMA's (one with the landmark count's preferred operators, one
/// without) from the start beside it, the three taking turns; or the first of those alone
/// from the outset with [`SearchOptions::landmarks`].
pub(crate) fn lazy_gbfs(task: &Task, opts: &SearchOptions) -> (RawOutcome, SearchStats) {
    let mut clock = Clock::new(opts);
    if opts.landmarks || !opts.join_landmark_searches {
        let mut only = Lazy::new(task, opts, None, true);
        let outcome = match only.run(&mut clock, u64::MAX) {
            Step::Done(outcome) | Step::Full(outcome) => outcome,
            Step::Stalled | Step::Paused => {
                unreachable!("an unbounded search without patience ends")
            }
        };
        return (outcome, only.into_stats());
    }
    let mut ff = Lazy::new(task, opts, Some(Patience::default()), true);
    match ff.run(&mut clock, u64::MAX) {
        Step::Done(outcome) | Step::Full(outcome) => return (outcome, ff.into_stats()),
        Step::Stalled => ff.patience = None,
        Step::Paused => unreachable!("an unbounded search does not pause"),
    }
    tracing::debug!(
        evaluated = ff.stats.evaluated,
        "h^FF stalled: two landmark searches join it"
    );
    let with_landmarks = SearchOptions {
        landmarks: true,
        ..opts.clone()
    };
    let mut all = [
        (Lazy::new(task, &with_landmarks, None, true), 3 * TURN),
        (Lazy::new(task, &with_landmarks, None, false), TURN),
        (ff, TURN),
    ];
    let outcome = take_turns(&mut all, &mut clock);
    let mut stats = SearchStats {
        joined_searches: all.len() as u64 - 1,
        ..SearchStats::default()
    };
    for (search, _) in all {
        let more = search.into_stats();
        stats.expanded += more.expanded;
        stats.evaluated += more.evaluated;
        stats.stored += more.stored;
    }
    (outcome, stats)
}

/// Evaluations a search takes in its turn; the landmark search with landmark preferred
/// operators takes three turns' worth. Measured (planner README): that one solved Depots from
/// 15 crates up, which h^FF alone never does; the one without them solved Childsnack-15 in
/// under 2,000 evaluations where the other found no plan in 60 s.
const TURN: u64 = 1_000;

/// Run `searches` in rotation, each for its number of evaluations, until one finds a plan,
/// proves there is none or runs out of time; one that fills its store drops out. Alternating
/// bounds the cost at a multiple of the best one's, where either can stall for good alone.
fn take_turns(searches: &mut [(Lazy<'_>, u64)], clock: &mut Clock) -> RawOutcome {
    let mut active = vec![true; searches.len()];
    let mut last_full = None;
    loop {
        for ((search, turn), on) in searches.iter_mut().zip(&mut active) {
            if !*on {
                continue;
            }
            match search.run(clock, *turn) {
                Step::Paused => {}
                Step::Done(outcome) => return outcome,
                Step::Full(outcome) => {
                    *on = false;
                    last_full = Some(outcome);
                }
                Step::Stalled => unreachable!("searches taking turns have no patience"),
            }
        }
        if !active.contains(&true) {
            return last_full.expect("a search drops out only when its store is full");
        }
    }
}

/// When a search counts as stalled: no heuristic improved for `floor` evaluations, nor for
/// `ratio` times the evaluations it took to reach the last improvement. Measured (see the
/// README): h^FF alone solved Logistics, Blocksworld, Childsnack-10 and every kitting family
/// with gaps under both, and stalled for good on Depots from 15 crates up.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Patience {
    floor: u64,
    ratio: u64,
}

impl Default for Patience {
    fn default() -> Self {
        Patience {
            floor: 5_000,
            ratio: 2,
        }
    }
}

impl Patience {
    fn exhausted(&self, evaluated: u64, last_progress: u64) -> bool {
        evaluated - last_progress > self.floor.max(self.ratio * last_progress)
    }
}

/// Where a search's [`Lazy::run`] left off.
enum Step {
    /// A plan, a proof there is none, or the clock ran out.
    Done(RawOutcome),
    /// The store reached [`SearchOptions::max_states`].
    Full(RawOutcome),
    /// Out of [`Patience`].
    Stalled,
    /// The turn's evaluations are spent; `run` again to go on.
    Paused,
}

impl<'t> Lazy<'t> {
    /// A lazy greedy search, given up as stalled when out of `patience`; with
    /// [`SearchOptions::landmarks`], the landmark count's preferred operators are used when
    /// `landmark_preferred`.
    fn new(
        task: &'t Task,
        opts: &'t SearchOptions,
        patience: Option<Patience>,
        landmark_preferred: bool,
    ) -> Lazy<'t> {
        let mut ff = Heuristic::new(task, Kind::Ff, true);
        ff.want_order = opts.lookahead || std::env::var_os("KF_TRACE").is_some();
        let lm = opts
            .landmarks
            .then(|| Landmarks::new(task))
            .filter(|l| !l.is_empty());
        if lm.is_some() {
            ff.choose_add_supporters();
        }
        let heuristics = 1 + usize::from(lm.is_some());
        let mut reg = Registry::new(task.init.bits.len(), task.init.vals.len());
        let (root, _) = reg.insert(&task.init);
        Lazy {
            task,
            opts,
            reg,
            parent: vec![(u32::MAX, u32::MAX)],
            open: OpenLists::new(heuristics, opts.preferred_operators, lifo_ties(task)),
            next: Some((root, None)),
            succ: Successors::new(task, opts.symmetry),
            ff,
            accepted: lm.map(|lm| Accepted {
                lm,
                sets: Vec::new(),
                scratch: Vec::new(),
                future: Vec::new(),
            }),
            best: vec![u64::MAX; heuristics],
            macros: Vec::new(),
            stats: SearchStats::default(),
            apps: Vec::new(),
            patience,
            last_progress: 0,
            landmark_preferred,
            trace: match std::env::var("KF_TRACE").as_deref() {
                Ok("2") => 2,
                Ok(_) => 1,
                Err(_) => 0,
            },
        }
    }

    fn into_stats(self) -> SearchStats {
        SearchStats {
            stored: self.reg.len() as u64,
            ..self.stats
        }
    }
}

impl Lazy<'_> {
    /// Search on for up to `evaluations` more state evaluations.
    fn run(&mut self, clock: &mut Clock, evaluations: u64) -> Step {
        let until = self.stats.evaluated.saturating_add(evaluations);
        loop {
            let (id, from) = match self.next.take() {
                Some(x) => x,
                None => {
                    if clock.expired() {
                        return Step::Done(RawOutcome::Timeout(clock.reason("plan")));
                    }
                    if self.stalled() {
                        return Step::Stalled;
                    }
                    if self.stats.evaluated >= until {
                        return Step::Paused;
                    }
                    let Some((p, a)) = self.open.pop() else {
                        return Step::Done(self.exhausted());
                    };
                    match self.generate(p, a) {
                        Some(id) => (id, Some(p)),
                        None if self.reg.len() > self.opts.max_states => {
                            return Step::Full(RawOutcome::Timeout(format!(
                                "stored {} states, the limit",
                                self.opts.max_states
                            )));
                        }
                        None => continue,
                    }
                }
            };
            let s = self.reg.get(id);
            if self.task.is_goal(&s) {
                let plan = extract_macro(&self.parent, &self.macros, self.n_actions(), id);
                let plan = remove_cycles(self.task, plan);
                let mut plan = eliminate(self.task, plan);
                if shortcut(self.task, &mut plan) {
                    plan = eliminate(self.task, plan);
                }
                return Step::Done(RawOutcome::Plan(plan));
            }
            if let Some(dead) = self.expand(id, from, &s) {
                return Step::Done(dead);
            }
        }
    }

    fn stalled(&self) -> bool {
        self.patience
            .is_some_and(|p| p.exhausted(self.stats.evaluated, self.last_progress))
    }

    fn n_actions(&self) -> u32 {
        self.task.actions.len() as u32
    }

    /// The successor of `p` by `a` (a macro when past the actions), if new.
    fn generate(&mut self, p: u32, a: u32) -> Option<u32> {
        let mut s = self.reg.get(p);
        if a >= self.n_actions() {
            for &m in &self.macros[(a - self.n_actions()) as usize] {
                s = self.task.apply(&self.task.actions[m as usize], &s);
            }
        } else {
            s = self.task.apply(&self.task.actions[a as usize], &s);
        }
        let (id, new) = self.reg.insert(&s);
        if !new || self.reg.len() > self.opts.max_states {
            return None;
        }
        self.parent.push((p, a));
        Some(id)
    }

    fn exhausted(&self) -> RawOutcome {
        RawOutcome::Unsolvable(format!(
            "explored all {} reachable states (pruning only relaxed dead ends and symmetric \
             duplicates); none satisfies the goal",
            self.reg.len()
        ))
    }

    /// Evaluate state `id` and queue its successors; `Some` when the initial state is a
    /// relaxed dead end.
    fn expand(&mut self, id: u32, from: Option<u32>, s: &State) -> Option<RawOutcome> {
        self.stats.evaluated += 1;
        let lm_value = self.accepted.as_mut().map(|acc| acc.record(id, from, s));
        let Some(mut est) = self.ff.eval(s) else {
            return from
                .is_none()
                .then(|| relaxed_dead_end(self.task, Kind::Ff));
        };
        self.stats.expanded += 1;
        let values: Vec<u64> = std::iter::once(est.h as u64).chain(lm_value).collect();
        if self.trace > 0 {
            let a = self.parent[id as usize].1;
            let name = self
                .task
                .actions
                .get(a as usize)
                .map(|x| x.display())
                .unwrap_or_default();
            eprintln!(
                "{id} <- {} {name} h={values:?}",
                self.parent[id as usize].0 as i64
            );
            if self.trace > 1 {
                for &a in &est.relaxed_plan {
                    eprintln!("      rp {}", self.task.actions[a as usize].display());
                }
            }
        }
        self.note_progress(&values);
        self.succ.applicable(self.task, s, &mut self.apps);
        self.succ.kept_preferred(&mut est.preferred);
        for &a in &self.apps {
            let preferred = est.preferred.binary_search(&a).is_ok()
                || self.landmark_preferred
                    && self.accepted.as_ref().is_some_and(|acc| {
                        acc.lm
                            .achieves_future(&self.task.actions[a as usize], &acc.future, s)
                    });
            self.open.push(&values, preferred, id, a);
        }
        if self.opts.lookahead {
            self.push_lookahead(id, s, &est, &values);
        }
        None
    }

    fn note_progress(&mut self, values: &[u64]) {
        let mut improved = false;
        for (b, &v) in self.best.iter_mut().zip(values) {
            if v < *b {
                *b = v;
                improved = true;
            }
        }
        if improved {
            tracing::trace!(?values, expanded = self.stats.expanded, "progress");
            self.last_progress = self.stats.evaluated;
            self.open.boost();
        }
    }

    /// Queue the relaxed plan's applicable prefix as one macro step (YAHSP-style lookahead).
    fn push_lookahead(&mut self, id: u32, s: &State, est: &Estimate, values: &[u64]) {
        let path = lookahead(self.task, s, &est.relaxed_plan);
        if path.len() >= 2 {
            let m = self.n_actions() + self.macros.len() as u32;
            self.macros.push(path);
            self.open.push(values, true, id, m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patience_runs_out_past_the_floor_and_past_twice_the_search_to_the_last_progress() {
        let p = Patience::default();
        assert!(!p.exhausted(5_000, 0));
        assert!(p.exhausted(5_001, 0));
        // Progress at 10,000: a gap of 20,000 is allowed, not more.
        assert!(!p.exhausted(30_000, 10_000));
        assert!(p.exhausted(30_001, 10_000));
    }

    #[test]
    fn the_least_used_list_goes_next_and_boosts_favour_preferred_lists() {
        let mut open = OpenLists::new(1, true, false);
        open.push(&[5], true, 0, 1);
        open.push(&[3], false, 0, 2);
        // Both lists have priority 0: the regular list (first) gives its best, action 2.
        assert_eq!(open.pop(), Some((0, 2)));
        // Now the preferred list is least used.
        assert_eq!(open.pop(), Some((0, 1)));
        open.push(&[1], false, 0, 3);
        open.push(&[9], true, 0, 4);
        open.boost();
        assert_eq!(open.pop(), Some((0, 4)));
        // The preferred list is empty: the regular one gives its best.
        assert_eq!(open.pop(), Some((0, 3)));
    }
}
