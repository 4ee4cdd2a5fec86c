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
        u64::from(self.lm.count(&self.scratch, s))
    }
}

/// Search state shared by the loop's steps.
struct Lazy<'t> {
    task: &'t Task,
    opts: &'t SearchOptions,
    reg: Registry,
    parent: Vec<(u32, u32)>,
    open: OpenLists,
    succ: Successors,
    ff: Heuristic<'t>,
    accepted: Option<Accepted>,
    best: Vec<u64>,
    macros: Vec<Vec<u32>>,
    stats: SearchStats,
    apps: Vec<u32>,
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

/// Lazy greedy search for any plan.
pub(crate) fn lazy_gbfs(task: &Task, opts: &SearchOptions) -> (RawOutcome, SearchStats) {
    let mut ff = Heuristic::new(task, Kind::Ff, true);
    ff.want_order = opts.lookahead || std::env::var_os("KF_TRACE").is_some();
    let lm = opts
        .landmarks
        .then(|| Landmarks::new(task))
        .filter(|l| !l.is_empty());
    let heuristics = 1 + usize::from(lm.is_some());
    let mut search = Lazy {
        task,
        opts,
        reg: Registry::new(task.init.bits.len(), task.init.vals.len()),
        parent: vec![(u32::MAX, u32::MAX)],
        open: OpenLists::new(heuristics, opts.preferred_operators, lifo_ties(task)),
        succ: Successors::new(task, opts.symmetry),
        ff,
        accepted: lm.map(|lm| Accepted {
            lm,
            sets: Vec::new(),
            scratch: Vec::new(),
        }),
        best: vec![u64::MAX; heuristics],
        macros: Vec::new(),
        stats: SearchStats::default(),
        apps: Vec::new(),
        trace: match std::env::var("KF_TRACE").as_deref() {
            Ok("2") => 2,
            Ok(_) => 1,
            Err(_) => 0,
        },
    };
    let outcome = search.run();
    search.stats.stored = search.reg.len() as u64;
    (outcome, search.stats)
}

impl Lazy<'_> {
    fn run(&mut self) -> RawOutcome {
        let mut clock = Clock::new(self.opts);
        let (root, _) = self.reg.insert(&self.task.init);
        let mut next = Some((root, None));
        loop {
            let (id, from) = match next.take() {
                Some(x) => x,
                None => {
                    if clock.expired() {
                        return RawOutcome::Timeout(clock.reason("plan"));
                    }
                    let Some((p, a)) = self.open.pop() else {
                        return self.exhausted();
                    };
                    match self.generate(p, a) {
                        Some(id) => (id, Some(p)),
                        None if self.reg.len() > self.opts.max_states => {
                            return RawOutcome::Timeout(format!(
                                "stored {} states, the limit",
                                self.opts.max_states
                            ));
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
                return RawOutcome::Plan(plan);
            }
            if let Some(dead) = self.expand(id, from, &s) {
                return dead;
            }
        }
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
            let preferred = est.preferred.binary_search(&a).is_ok();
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
