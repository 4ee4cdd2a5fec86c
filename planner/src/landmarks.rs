//! Fact landmarks and the landmark-count heuristic of LAMA (Richter & Westphal 2010).
//!
//! Landmarks are found by backchaining from the goal: the preconditions every *first* achiever
//! of a landmark shares are landmarks too, ordered greedy-necessarily before it (they hold
//! whenever it is first achieved). A first achiever is one whose preconditions the relaxed
//! task reaches without the landmark (as in Richter, Helmert and Westphal's backchaining):
//! achievers that need the landmark, or something only reachable through it, cannot be the
//! first. Where the first achievers share no fact of a predicate but each needs one, the set
//! of those facts is a disjunctive landmark. Numeric conditions are not landmarks and count
//! as reachable. The heuristic counts landmarks not yet accepted on the path to a state, plus
//! accepted ones that are false and needed again (goals, and those ordered before an
//! unaccepted landmark).

use crate::state::State;
use crate::task::{GAction, Task};

/// Facts of a disjunctive landmark at most: larger sets say little (Fast Downward's bound).
const MAX_DISJUNCTION: usize = 4;

/// The landmark graph of a task.
pub struct Landmarks {
    /// Per landmark: its facts (one, or a disjunction of up to [`MAX_DISJUNCTION`]).
    facts: Vec<Vec<u32>>,
    /// Per landmark: whether it is a goal.
    goal: Vec<bool>,
    /// Per landmark: landmarks it is ordered before.
    children: Vec<Vec<u32>>,
    /// Per fact: the landmark of it alone, or `u32::MAX`.
    of_fact: Vec<u32>,
    /// Per fact: the disjunctive landmark it is in, or `u32::MAX`.
    of_disjunction: Vec<u32>,
}

impl Landmarks {
    /// Backchain from the goal's facts.
    pub fn new(task: &Task) -> Landmarks {
        let n = task.facts.len();
        let achievers = task.adders();
        let mut lm = Landmarks {
            facts: Vec::new(),
            goal: Vec::new(),
            children: Vec::new(),
            of_fact: vec![u32::MAX; n],
            of_disjunction: vec![u32::MAX; n],
        };
        for &g in &task.goal.pos {
            lm.add_fact(g, true);
        }
        let relaxed = Relaxed::new(task);
        let mut next = 0;
        while next < lm.facts.len() {
            let id = next as u32;
            next += 1;
            let members = lm.facts[id as usize].clone();
            if members.iter().any(|&f| task.init.has(f)) {
                continue;
            }
            let reached = relaxed.reachable_without(task, &members);
            let first: Vec<u32> = members
                .iter()
                .flat_map(|&f| &achievers[f as usize])
                .copied()
                .filter(|&a| {
                    let pre = &task.actions[a as usize].pre.pos;
                    pre.iter().all(|&p| reached[p as usize])
                })
                .collect();
            let shared = shared_preconditions(task, &first, &members);
            for &p in &shared {
                let parent = lm.add_fact(p, false);
                lm.children[parent as usize].push(id);
            }
            for d in disjunctions(task, &first, &members, &shared) {
                if let Some(parent) = lm.add_disjunction(task, d) {
                    lm.children[parent as usize].push(id);
                }
            }
        }
        lm
    }

    fn push(&mut self, facts: Vec<u32>, goal: bool) -> u32 {
        let id = self.facts.len() as u32;
        self.facts.push(facts);
        self.goal.push(goal);
        self.children.push(Vec::new());
        id
    }

    fn add_fact(&mut self, f: u32, goal: bool) -> u32 {
        let existing = self.of_fact[f as usize];
        if existing != u32::MAX {
            self.goal[existing as usize] |= goal;
            return existing;
        }
        let id = self.push(vec![f], goal);
        self.of_fact[f as usize] = id;
        id
    }

    /// A disjunctive landmark, unless one of its facts is in a landmark already (or true at
    /// the start, where it says nothing).
    fn add_disjunction(&mut self, task: &Task, d: Vec<u32>) -> Option<u32> {
        let known = |f: u32| {
            self.of_fact[f as usize] != u32::MAX || self.of_disjunction[f as usize] != u32::MAX
        };
        if d.iter().any(|&f| known(f) || task.init.has(f)) {
            let first = self.of_disjunction[d[0] as usize];
            let same = first != u32::MAX && self.facts[first as usize] == d;
            return same.then_some(first);
        }
        let id = self.push(d.clone(), false);
        for f in d {
            self.of_disjunction[f as usize] = id;
        }
        Some(id)
    }

    /// Number of landmarks.
    pub fn len(&self) -> usize {
        self.facts.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.facts.is_empty()
    }

    /// Words of an accepted set.
    pub fn words(&self) -> usize {
        self.len().div_ceil(64)
    }

    fn holds(&self, i: usize, s: &State) -> bool {
        self.facts[i].iter().any(|&f| s.has(f))
    }

    /// The landmarks accepted on reaching `s`: the parent's and those true in `s`.
    pub fn accept(&self, parent: Option<&[u64]>, s: &State, out: &mut Vec<u64>) {
        out.clear();
        match parent {
            Some(p) => out.extend_from_slice(p),
            None => out.resize(self.words(), 0),
        }
        for i in 0..self.len() {
            if self.holds(i, s) {
                out[i / 64] |= 1 << (i % 64);
            }
        }
    }

    /// The landmark count of `s` with landmarks `accepted`; `future` gets the landmarks it
    /// counts.
    pub fn count(&self, accepted: &[u64], s: &State, future: &mut Vec<u64>) -> u32 {
        let is_accepted = |i: usize| accepted[i / 64] >> (i % 64) & 1 == 1;
        future.clear();
        future.resize(self.words(), 0);
        let mut h = 0;
        for i in 0..self.len() {
            // Not yet reached, or reached but false and needed again.
            let needed_again = || {
                !self.holds(i, s)
                    && (self.goal[i] || self.children[i].iter().any(|&c| !is_accepted(c as usize)))
            };
            if !is_accepted(i) || needed_again() {
                future[i / 64] |= 1 << (i % 64);
                h += 1;
            }
        }
        h
    }

    /// Whether `a` makes a landmark of `future` true that `s` lacks: LAMA's preferred
    /// operators of the landmark count.
    pub fn achieves_future(&self, a: &GAction, future: &[u64], s: &State) -> bool {
        let is_future = |i: u32| i != u32::MAX && future[i as usize / 64] >> (i % 64) & 1 == 1;
        a.adds().any(|&f| {
            let (simple, disjunction) = (self.of_fact[f as usize], self.of_disjunction[f as usize]);
            (is_future(simple) && !s.has(f))
                || (is_future(disjunction) && !self.holds(disjunction as usize, s))
        })
    }
}

/// Positive preconditions every achiever has, except the landmark's own facts.
fn shared_preconditions(task: &Task, achievers: &[u32], members: &[u32]) -> Vec<u32> {
    let Some((&first, rest)) = achievers.split_first() else {
        return Vec::new();
    };
    let mut shared: Vec<u32> = task.actions[first as usize].pre.pos.clone();
    shared.sort_unstable();
    shared.dedup();
    for &a in rest {
        let pre = &task.actions[a as usize].pre.pos;
        shared.retain(|p| pre.contains(p));
        if shared.is_empty() {
            break;
        }
    }
    shared.retain(|p| !members.contains(p));
    shared
}

/// Disjunctive landmarks among the achievers' preconditions: for a predicate each achiever
/// needs a fact of (none of them shared by all), the set of those facts (Richter, Helmert and
/// Westphal's grouping by predicate).
fn disjunctions(task: &Task, achievers: &[u32], members: &[u32], shared: &[u32]) -> Vec<Vec<u32>> {
    let predicate = |f: u32| {
        let name = task.facts[f as usize].trim_start_matches('(');
        name.split([' ', ')']).next().unwrap_or(name)
    };
    let Some(&first) = achievers.first() else {
        return Vec::new();
    };
    let fresh = |f: &u32| !shared.contains(f) && !members.contains(f);
    let mut out = Vec::new();
    let mut names: Vec<&str> = task.actions[first as usize]
        .pre
        .pos
        .iter()
        .filter(|f| fresh(f))
        .map(|&f| predicate(f))
        .collect();
    names.sort_unstable();
    names.dedup();
    for name in names {
        let mut set: Vec<u32> = Vec::new();
        let every = achievers.iter().all(|&a| {
            let mut needs = false;
            for &p in &task.actions[a as usize].pre.pos {
                if fresh(&p) && predicate(p) == name {
                    needs = true;
                    if !set.contains(&p) {
                        set.push(p);
                    }
                }
            }
            needs && set.len() <= MAX_DISJUNCTION
        });
        if every && set.len() >= 2 {
            set.sort_unstable();
            out.push(set);
        }
    }
    out
}

/// The delete relaxation's reachability, ready to run with one fact's achievers left out.
struct Relaxed {
    /// Per fact: actions with it as a positive precondition.
    needed_by: Vec<Vec<u32>>,
    /// Per action: its number of positive preconditions.
    pre_count: Vec<u32>,
}

impl Relaxed {
    fn new(task: &Task) -> Relaxed {
        let mut needed_by = vec![Vec::new(); task.facts.len()];
        for (i, a) in task.actions.iter().enumerate() {
            for &p in &a.pre.pos {
                needed_by[p as usize].push(i as u32);
            }
        }
        let pre_count = task
            .actions
            .iter()
            .map(|a| a.pre.pos.len() as u32)
            .collect();
        Relaxed {
            needed_by,
            pre_count,
        }
    }

    /// Facts the relaxation reaches from the initial state with no action that adds one of
    /// `facts`.
    fn reachable_without(&self, task: &Task, facts: &[u32]) -> Vec<bool> {
        let mut reached = vec![false; task.facts.len()];
        let mut missing = self.pre_count.clone();
        let mut queue: Vec<u32> = task.init.true_facts().collect();
        for &g in &queue {
            reached[g as usize] = true;
        }
        let fire = |a: usize, queue: &mut Vec<u32>, reached: &mut Vec<bool>| {
            if task.actions[a].adds().any(|x| facts.contains(x)) {
                return;
            }
            for &x in task.actions[a].adds() {
                if !reached[x as usize] {
                    reached[x as usize] = true;
                    queue.push(x);
                }
            }
        };
        for (a, &m) in self.pre_count.iter().enumerate() {
            if m == 0 {
                fire(a, &mut queue, &mut reached);
            }
        }
        while let Some(x) = queue.pop() {
            for &a in &self.needed_by[x as usize] {
                let m = &mut missing[a as usize];
                *m -= 1;
                if *m == 0 {
                    fire(a as usize, &mut queue, &mut reached);
                }
            }
        }
        reached
    }
}
