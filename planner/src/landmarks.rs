//! Fact landmarks and the landmark-count heuristic of LAMA (Richter & Westphal 2010).
//!
//! Landmarks are found by backchaining from the goal: the preconditions every achiever of a
//! landmark shares are landmarks too, ordered greedy-necessarily before it (they hold whenever
//! it is first achieved). Intersecting over all achievers, not only the first ones, finds fewer
//! landmarks but needs no reachability analysis per landmark. Numeric conditions are not
//! landmarks. The heuristic counts landmarks not yet accepted on the path to a state, plus
//! accepted ones that are false and needed again (goals, and those ordered before an
//! unaccepted landmark).

use crate::state::State;
use crate::task::Task;

/// The landmark graph of a task.
pub struct Landmarks {
    /// Per landmark: its fact.
    facts: Vec<u32>,
    /// Per landmark: whether it is a goal.
    goal: Vec<bool>,
    /// Per landmark: landmarks it is ordered before.
    children: Vec<Vec<u32>>,
    /// Per fact: its landmark, or `u32::MAX`.
    of_fact: Vec<u32>,
}

impl Landmarks {
    /// Backchain from the goal's facts.
    pub fn new(task: &Task) -> Landmarks {
        let n = task.facts.len();
        let mut achievers: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (i, a) in task.actions.iter().enumerate() {
            let adds = a
                .eff
                .add
                .iter()
                .chain(a.cond_effs.iter().flat_map(|c| &c.add));
            for &f in adds {
                achievers[f as usize].push(i as u32);
            }
        }
        let mut lm = Landmarks {
            facts: Vec::new(),
            goal: Vec::new(),
            children: Vec::new(),
            of_fact: vec![u32::MAX; n],
        };
        for &g in &task.goal.pos {
            lm.add(g, true);
        }
        let mut next = 0;
        while next < lm.facts.len() {
            let f = lm.facts[next];
            next += 1;
            if task.init.has(f) {
                continue;
            }
            for p in shared_preconditions(task, &achievers[f as usize], f) {
                let parent = lm.add(p, false);
                lm.children[parent as usize].push(next as u32 - 1);
            }
        }
        lm
    }

    fn add(&mut self, f: u32, goal: bool) -> u32 {
        let existing = self.of_fact[f as usize];
        if existing != u32::MAX {
            self.goal[existing as usize] |= goal;
            return existing;
        }
        let id = self.facts.len() as u32;
        self.of_fact[f as usize] = id;
        self.facts.push(f);
        self.goal.push(goal);
        self.children.push(Vec::new());
        id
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

    /// The landmarks accepted on reaching `s`: the parent's and those true in `s`.
    pub fn accept(&self, parent: Option<&[u64]>, s: &State, out: &mut Vec<u64>) {
        out.clear();
        match parent {
            Some(p) => out.extend_from_slice(p),
            None => out.resize(self.words(), 0),
        }
        for (i, &f) in self.facts.iter().enumerate() {
            if s.has(f) {
                out[i / 64] |= 1 << (i % 64);
            }
        }
    }

    /// The landmark count of `s` with landmarks `accepted`.
    pub fn count(&self, accepted: &[u64], s: &State) -> u32 {
        let is_accepted = |i: usize| accepted[i / 64] >> (i % 64) & 1 == 1;
        let mut h = 0;
        for (i, &f) in self.facts.iter().enumerate() {
            // Not yet reached, or reached but false and needed again.
            let needed_again = || {
                !s.has(f)
                    && (self.goal[i] || self.children[i].iter().any(|&c| !is_accepted(c as usize)))
            };
            if !is_accepted(i) || needed_again() {
                h += 1;
            }
        }
        h
    }
}

/// Positive preconditions every achiever of `f` has, except `f` itself.
fn shared_preconditions(task: &Task, achievers: &[u32], f: u32) -> Vec<u32> {
    let Some((&first, rest)) = achievers.split_first() else {
        return Vec::new();
    };
    let mut shared: Vec<u32> = task.actions[first as usize].pre.pos.clone();
    shared.sort_unstable();
    for &a in rest {
        let pre = &task.actions[a as usize].pre.pos;
        shared.retain(|p| pre.contains(p));
        if shared.is_empty() {
            break;
        }
    }
    shared.retain(|&p| p != f);
    shared
}
