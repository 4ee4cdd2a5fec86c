//! The start of every exploration, carried from one evaluation to the next.
//!
//! An exploration begins with the nodes the state makes true (its facts, the negations of its
//! false facts, the numeric conditions it meets), all at cost 0, and counts down every operator
//! needing them. Consecutive evaluations are mostly a parent and its child, a few facts apart,
//! so the counts left by the last state are kept and only the nodes that changed are recounted.
//! On tied kitting at 1,024 parts that start was 1,300 pops and 8,300 precondition visits per
//! evaluation, nearly half of the exploration's visits.
//!
//! The operators the start triggers are then triggered in the order the pops would have met
//! them, so ties between supporters, and with them relaxed plans and searches, stay as they were.
//! That order is known only when nothing else is reached at cost 0, so a task with a zero-cost
//! operator (a factored family's, a goal disjunct's) explores from scratch as before.

use std::cmp::Reverse;
use std::collections::BTreeSet;

use super::{Heuristic, NONE};
use crate::state::State;

/// Where an operator comes in the order the pops at cost 0 trigger operators
/// ([`Heuristic::trigger_order`]).
pub(super) type TriggerOrder = (Reverse<u64>, bool, u32);

/// What the last evaluated state made true, and the precondition counts it left.
pub(super) struct TrueNodes {
    bits: Vec<u64>,
    holds: Vec<bool>,
    binding: Vec<bool>,
    /// Per operator: its preconditions (and the goals it waits for) the state leaves unmet.
    left: Vec<u32>,
    /// Per operator: the place of its lowest-placed precondition ([`Heuristic::push_place`]),
    /// or `None` for ordered operators, whose order depends on the goals they wait for.
    place: Vec<Option<u64>>,
    /// The operators with none left that are not ordered, in trigger order (kept sorted: the
    /// ready operators of Childsnack are thousands, and sorting them at each evaluation took a
    /// quarter of its search), and the ordered ones with their places in `awaiting`.
    plain: BTreeSet<TriggerOrder>,
    awaiting: Vec<u32>,
    awaiting_at: Vec<u32>,
}

impl TrueNodes {
    /// The counts of a state with no fact true and no condition met: only negations hold.
    pub(super) fn new(h: &Heuristic<'_>) -> TrueNodes {
        let n_ops = h.pre_count.len();
        let place = (0..n_ops)
            .map(|op| {
                let lowest = h.op_pre.get(op).iter().map(|&n| h.push_place(n)).min();
                lowest.filter(|_| h.op_ordered[op] == NONE)
            })
            .collect();
        let mut t = TrueNodes {
            bits: vec![0; h.task.init.bits.len()],
            holds: vec![false; h.task.num_conds.len()],
            binding: vec![false; h.ordered.len()],
            left: h.pre_count.clone(),
            place,
            plain: BTreeSet::new(),
            awaiting: Vec::new(),
            awaiting_at: vec![NONE; n_ops],
        };
        // Free operators that are not ordered never change: explore triggers them itself.
        for op in 0..n_ops {
            if t.left[op] == 0 && h.op_ordered[op] != NONE {
                t.enter(op as u32);
            }
        }
        for n in h.neg.base..h.neg.base + h.neg.facts.len() {
            h.flip(&mut t, n, true);
        }
        t
    }

    /// The counts to start an exploration with.
    pub(super) fn left(&self) -> &[u32] {
        &self.left
    }

    /// The ready operators that are not ordered, in trigger order.
    pub(super) fn plain(&self) -> impl Iterator<Item = TriggerOrder> + '_ {
        self.plain.iter().copied()
    }

    /// The ready ordered operators, in no order.
    pub(super) fn awaiting(&self) -> &[u32] {
        &self.awaiting
    }

    fn enter(&mut self, op: u32) {
        match self.place[op as usize] {
            Some(p) => {
                self.plain.insert((Reverse(p), false, op));
            }
            None => {
                self.awaiting_at[op as usize] = self.awaiting.len() as u32;
                self.awaiting.push(op);
            }
        }
    }

    fn leave(&mut self, op: u32) {
        match self.place[op as usize] {
            Some(p) => {
                self.plain.remove(&(Reverse(p), false, op));
            }
            None => {
                let at = self.awaiting_at[op as usize] as usize;
                self.awaiting.swap_remove(at);
                if let Some(&moved) = self.awaiting.get(at) {
                    self.awaiting_at[moved as usize] = at as u32;
                }
                self.awaiting_at[op as usize] = NONE;
            }
        }
    }

    /// One precondition of `op` became true (`on`) or stopped being so.
    fn count(&mut self, op: u32, on: bool) {
        let l = &mut self.left[op as usize];
        if on {
            *l -= 1;
            if *l == 0 {
                self.enter(op);
            }
        } else {
            *l += 1;
            if *l == 1 {
                self.leave(op);
            }
        }
    }
}

impl Heuristic<'_> {
    /// Bring the kept counts from the last evaluated state to `s`; [`Self::binding`] is `s`'s.
    pub(super) fn recount(&self, t: &mut TrueNodes, s: &State) {
        for w in 0..s.bits.len() {
            let mut changed = t.bits[w] ^ s.bits[w];
            while changed != 0 {
                let f = w * 64 + changed.trailing_zeros() as usize;
                changed &= changed - 1;
                let on = s.has(f as u32);
                self.flip(t, f, on);
                let neg = self.neg.node[f];
                if neg != NONE {
                    self.flip(t, neg as usize, !on);
                }
            }
        }
        t.bits.copy_from_slice(&s.bits);
        for (c, nc) in self.task.num_conds.iter().enumerate() {
            let holds = nc.holds_fast(&s.vals);
            if holds != t.holds[c] {
                t.holds[c] = holds;
                self.flip(t, self.n_facts + c, holds);
            }
        }
        // With the nodes up to date, the ordered operators whose waiting changed gain or lose
        // their goals the state does not meet.
        for (k, (op, _, goals)) in self.ordered.iter().enumerate() {
            let binds = self.binding[k];
            if binds == t.binding[k] {
                continue;
            }
            t.binding[k] = binds;
            for &g in goals {
                if !self.is_true(t, g as usize, s) {
                    t.count(*op, !binds);
                }
            }
        }
    }

    /// Node `n` became true (`on`) or false: count its operators, and the ordered operators
    /// waiting for it as a goal, up or down.
    fn flip(&self, t: &mut TrueNodes, n: usize, on: bool) {
        let (from, to) = (
            self.node_ops_start[n] as usize,
            self.node_ops_start[n + 1] as usize,
        );
        for &op in &self.node_ops_list[from..to] {
            t.count(op, on);
        }
        for &e in self.waiting.get(n) {
            if t.binding[e as usize] {
                t.count(self.ordered[e as usize].0, on);
            }
        }
    }

    fn is_true(&self, t: &TrueNodes, n: usize, s: &State) -> bool {
        if n < self.n_facts {
            s.has(n as u32)
        } else if n < self.neg.base {
            t.holds[n - self.n_facts]
        } else {
            !s.has(self.neg.facts[n - self.neg.base])
        }
    }

    /// Where the exploration from scratch pushes node `n` at cost 0: facts first, then
    /// negations, then numeric conditions, each by increasing number. Cost 0 pops come out
    /// last pushed first, so an operator triggers at the pop of its lowest-placed node.
    fn push_place(&self, n: u32) -> u64 {
        let n = n as usize;
        let group = if n < self.n_facts {
            0
        } else if n < self.neg.base {
            2
        } else {
            1
        };
        (group << 32) | n as u64
    }

    /// The order in which the pops at cost 0 trigger a ready operator: its lowest-placed node
    /// (later pops for lower places), then whether it waits for that node as a goal (those are
    /// counted after the node's operators), then the operator.
    pub(super) fn trigger_order(&self, op: u32) -> TriggerOrder {
        let goals = self.binding_goals(op);
        let last = self
            .op_pre
            .get(op as usize)
            .iter()
            .chain(goals)
            .map(|&n| self.push_place(n))
            .min()
            .unwrap_or(0);
        let awaited = goals.iter().any(|&g| self.push_place(g) == last);
        (Reverse(last), awaited, op)
    }
}
