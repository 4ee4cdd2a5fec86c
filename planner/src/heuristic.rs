//! Relaxed-reachability heuristics over the ground task, aware of numeric conditions.
//!
//! Delete effects and negative preconditions are ignored; a numeric condition is reached through
//! one achiever applied `k` times, `k` being how often its constant change must repeat to close
//! the gap from the evaluated state (an additive interval relaxation in the style of Metric-FF).
//! `h_ff` extracts a relaxed plan (and its applicable actions as preferred operators); `h_max`
//! is admissible and drives the optimal search.

mod factor;
mod true_nodes;

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use factor::{Family, Origin};
use true_nodes::TrueNodes;

use crate::ast::{AssignOp, CmpOp};
use crate::state::State;
use crate::task::Task;

const INF: f64 = f64::INFINITY;
const NONE: u32 = u32::MAX;

/// Which value to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Relaxed-plan length (inadmissible, informative) with preferred operators.
    Ff,
    /// Max-cost of the relaxed goal (admissible).
    Max,
}

/// A relaxed operator: an action's precondition (plus a conditional effect's condition) and effects.
#[derive(Debug, Clone)]
struct ROp {
    action: u32,
    pre_nodes: Vec<u32>,
    add: Vec<u32>,
    /// Numeric conditions this operator moves, with the constant change per application
    /// (`None` when the change depends on the state, counted as one application).
    moves: Vec<(u32, Option<f64>)>,
    cost: f64,
}

/// What an evaluation found.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The heuristic value.
    pub h: f64,
    /// Actions of the relaxed plan applicable in the state (only for [`Kind::Ff`]).
    pub preferred: Vec<u32>,
    /// The relaxed plan's actions, by increasing level (only for [`Kind::Ff`]).
    pub relaxed_plan: Vec<u32>,
}

/// Reusable heuristic evaluator for one task.
pub struct Heuristic<'t> {
    task: &'t Task,
    kind: Kind,
    /// Per relaxed operator: its action, cost, preconditions, adds and numeric moves, stored
    /// flat (one array each) because the exploration touches every operator per evaluation.
    op_action: Vec<u32>,
    /// Per operator: its cost and the range of its adds in `op_add`, side by side for
    /// [`Self::trigger`], which reads both for each operator (two cache misses apart).
    op_trigger: Vec<(f64, u32, u32)>,
    op_pre: Csr<u32>,
    op_add: Csr<u32>,
    op_moves: Csr<(u32, Option<f64>)>,
    /// Per node: the operators adding it.
    achievers: Csr<u32>,
    node_ops_start: Vec<u32>,
    node_ops_list: Vec<u32>,
    /// Initial precondition counters, copied in at each evaluation.
    pre_count: Vec<u32>,
    /// Whether callers want the relaxed plan in level order (for lookahead).
    pub want_order: bool,
    /// Operators with no precondition.
    free_ops: Vec<u32>,
    goal_nodes: Vec<u32>,
    n_facts: usize,
    /// Nodes standing for facts being false, for negative conditions.
    neg: NegNodes,
    /// Per numeric condition: the largest constant step up and down, and the cheapest mover.
    best_step: Vec<(f64, f64, f64)>,
    // scratch
    cost: Vec<f64>,
    supp: Vec<(u32, u32)>,
    counter: Vec<u32>,
    /// Operators the state's true nodes trigger, by [`Self::trigger_order`] (scratch of
    /// [`Self::explore`]).
    ready: Vec<true_nodes::TriggerOrder>,
    /// Per operator: the sum of its preconditions' costs so far (h_add, for [`Kind::Ff`]).
    sum: Vec<f64>,
    /// Choose relaxed-plan supporters by h_add (Fast Downward's h^FF) rather than by planning
    /// graph level (FF's): on numeric tasks, and beside the landmark count
    /// ([`Self::choose_add_supporters`]; there it took Depots-20 from 13.6 s to 11.5 s and
    /// Depots-30 from 24.0 s to 21.2 s, with plans 78 and 108 steps long against 86 and 114).
    /// Measured: on numeric interchangeable-part kitting h_add's relaxed plans lead to optimal
    /// plans (577 steps at 256 parts, against 605 by levels); on STRIPS Logistics-40 they cost
    /// 9x the evaluations (138k against 15k).
    add_supporters: bool,
    level: Vec<f64>,
    queue: Queue,
    mark: Vec<u32>,
    epoch: u32,
    is_goal_node: Vec<bool>,
    settled_goal: Vec<bool>,
    mult: Vec<u32>,
    /// Per action: what one application counts in h^FF (0 for synthetic actions; kept here
    /// rather than read from the task's actions, a cache miss each).
    counted: Vec<f64>,
    /// Per operator: a ground action's, or part of a factored family ([`factor`]).
    origin: Vec<Origin>,
    families: Vec<Family>,
    /// The first auxiliary node of factored families.
    aux_start: usize,
    /// Per auxiliary node: the member its relaxed-plan supporter stands for (this epoch).
    choice: Vec<u32>,
    /// Operators that must come after some goals ([`last_chances`]): the operator, its guard
    /// fact (`NONE`: always) and the goals.
    ordered: Vec<(u32, u32, Vec<u32>)>,
    /// Per node: the ordered operators (indices into `ordered`) waiting for it.
    waiting: Csr<u32>,
    /// Per operator: its entry in `ordered` (`NONE`: none).
    op_ordered: Vec<u32>,
    /// The nodes the last evaluated state made true and the counts they left; `None` on
    /// tasks with zero-cost operators ([`true_nodes`]).
    true_nodes: Option<TrueNodes>,
    /// Per entry of `ordered`: whether its goals bind in the evaluated state.
    binding: Vec<bool>,
    /// Drop redundant operators from relaxed plans ([`Self::drop_redundant_ops`]): on tasks
    /// without numeric conditions.
    drop_redundant: bool,
    /// Per node: whether two operators of the relaxed plan add it (scratch of
    /// [`Self::drop_redundant_ops`]).
    in_plan: Vec<u64>,
    /// Per operator: whether every fact it adds has another adder (else it is never redundant).
    op_shares: Vec<bool>,
    /// Per operator: the facts it adds that an operator of [`Self::op_shares`] adds too.
    op_shared_adds: Csr<u32>,
    /// Per node: the pass that reached it in [`Self::relaxed_reaches_goals`].
    reach: Vec<u32>,
    reach_epoch: u32,
    /// The vectors [`Self::relaxed_plan`] fills, kept between evaluations (growing them anew
    /// took 4 % of Logistics-40's search).
    plan_scratch: PlanScratch,
    /// Per numeric condition: the evaluation that computed its gap, and the gap.
    gaps: Vec<(u32, Gap)>,
    /// The evaluation under way, for `gaps` (never 0, which marks none computed).
    gap_epoch: u32,
}

/// Scratch of [`Heuristic::relaxed_plan`].
#[derive(Default)]
struct PlanScratch {
    /// Nodes still to support.
    stack: Vec<u32>,
    /// The relaxed plan's actions, each once.
    chosen: Vec<u32>,
    /// The chosen actions' levels and actions, to sort by level.
    levels: Vec<(u64, u32)>,
    /// Chosen actions applicable in the state.
    preferred: Vec<u32>,
    /// The operators taken (one per action), for dropping redundant ones.
    taken: Vec<u32>,
    /// Those of `taken` adding a fact another operator could share (ground actions' only).
    sharing: Vec<u32>,
}

impl<'t> Heuristic<'t> {
    /// Prepare the relaxed operators of a task. `unit` makes every real action cost 1.
    pub fn new(task: &'t Task, kind: Kind, unit: bool) -> Self {
        Self::factoring(task, kind, unit, factor::MIN_FAMILY)
    }

    /// Choose h^FF's supporters by h_add on STRIPS tasks too, as Fast Downward's h^FF does.
    pub(crate) fn choose_add_supporters(&mut self) {
        self.add_supporters = self.kind == Kind::Ff;
    }

    /// As [`Self::new`], factoring schemas of at least `min_family` ground operators.
    fn factoring(task: &'t Task, kind: Kind, unit: bool, min_family: usize) -> Self {
        let n_facts = task.facts.len();
        let neg = NegNodes::new(task);
        let n_nodes = neg.base + neg.facts.len();
        let mut var_conds: Vec<Vec<u32>> = vec![Vec::new(); task.vars.len()];
        for (c, nc) in task.num_conds.iter().enumerate() {
            let mut vs = Vec::new();
            vars_of(&nc.lhs, &mut vs);
            vars_of(&nc.rhs, &mut vs);
            vs.sort_unstable();
            vs.dedup();
            for v in vs {
                var_conds[v as usize].push(c as u32);
            }
        }
        let mut ops = Vec::new();
        for (ai, a) in task.actions.iter().enumerate() {
            let cost = if a.synthetic {
                0.0
            } else if unit {
                1.0
            } else {
                a.cost
            };
            let base: Vec<u32> = a
                .pre
                .pos
                .iter()
                .copied()
                .chain(a.pre.num.iter().map(|&c| (n_facts as u32) + c))
                .chain(a.pre.neg.iter().map(|&f| neg.node[f as usize]))
                .collect();
            let mut push = |extra: &crate::task::Conj, eff: &crate::task::CondEffect| {
                let mut pre = base.clone();
                pre.extend(extra.pos.iter().copied());
                pre.extend(extra.num.iter().map(|&c| n_facts as u32 + c));
                pre.extend(extra.neg.iter().map(|&f| neg.node[f as usize]));
                pre.sort_unstable();
                pre.dedup();
                let moves = moved_conds(task, eff, &var_conds);
                ops.push(ROp {
                    action: ai as u32,
                    pre_nodes: pre,
                    add: neg.adds(eff),
                    moves,
                    cost,
                });
            };
            push(&crate::task::Conj::default(), &a.eff);
            for ce in &a.cond_effs {
                for w in &ce.when {
                    push(w, ce);
                }
            }
        }
        let goal_nodes: Vec<u32> = task
            .goal
            .pos
            .iter()
            .copied()
            .chain(task.goal.num.iter().map(|&c| n_facts as u32 + c))
            .chain(task.goal.neg.iter().map(|&f| neg.node[f as usize]))
            .collect();
        prune_irrelevant(&mut ops, &goal_nodes, n_nodes, n_facts);
        let mut best_step = vec![(0.0f64, 0.0f64, INF); task.num_conds.len()];
        for op in &ops {
            for &(c, d) in &op.moves {
                let b = &mut best_step[c as usize];
                match d {
                    Some(d) if d > 0.0 => b.0 = b.0.max(d),
                    Some(d) if d < 0.0 => b.1 = b.1.max(-d),
                    _ => {}
                }
                b.2 = b.2.min(op.cost);
            }
        }
        let node_text = |n: u32| -> String {
            let n = n as usize;
            if n & factor::MOVE_BIT as usize != 0 {
                task.num_conds[n & !(factor::MOVE_BIT as usize)]
                    .text
                    .clone()
            } else if n < n_facts {
                task.facts[n].clone()
            } else if n < neg.base {
                task.num_conds[n - n_facts].text.clone()
            } else {
                task.facts[neg.facts[n - neg.base] as usize].clone()
            }
        };
        let factored = factor::factor(task, ops, n_nodes as u32, &node_text, min_family);
        let aux_start = n_nodes;
        let n_nodes = n_nodes + factored.n_aux;
        let ops = factored.ops;
        let mut node_ops = vec![Vec::new(); n_nodes];
        let mut free_ops = Vec::new();
        let pre_count: Vec<u32> = ops.iter().map(|o| o.pre_nodes.len() as u32).collect();
        for (i, op) in ops.iter().enumerate() {
            if op.pre_nodes.is_empty() {
                free_ops.push(i as u32);
            }
            for &n in &op.pre_nodes {
                node_ops[n as usize].push(i as u32);
            }
        }
        let mut node_ops_start = Vec::with_capacity(n_nodes + 1);
        let mut node_ops_list = Vec::new();
        for list in &node_ops {
            node_ops_start.push(node_ops_list.len() as u32);
            node_ops_list.extend_from_slice(list);
        }
        node_ops_start.push(node_ops_list.len() as u32);
        drop(node_ops);
        let mut adders = vec![Vec::new(); n_nodes];
        for (i, op) in ops.iter().enumerate() {
            for &f in &op.add {
                adders[f as usize].push(i as u32);
            }
        }
        let achievers = Csr::new(adders.iter().map(|l| &l[..]));
        let n_ops = ops.len();
        let mut ordered = Vec::new();
        if kind == Kind::Ff {
            let last = last_chances(task);
            for (i, op) in ops.iter().enumerate() {
                if factored.origin[i] != Origin::Action {
                    continue;
                }
                if let Some((guard, goals)) = last.get(&op.action) {
                    ordered.push((i as u32, *guard, goals.clone()));
                }
            }
        }
        let mut waits = vec![Vec::new(); n_nodes];
        for (k, (_, _, goals)) in ordered.iter().enumerate() {
            for &g in goals {
                waits[g as usize].push(k as u32);
            }
        }
        let waiting = Csr::new(waits.iter().map(|l| &l[..]));
        let mut op_ordered = vec![NONE; n_ops];
        for (k, (op, _, _)) in ordered.iter().enumerate() {
            op_ordered[*op as usize] = k as u32;
        }
        let op_shares: Vec<bool> = ops
            .iter()
            .map(|o| o.add.iter().all(|&f| achievers.get(f as usize).len() > 1))
            .collect();
        let mut shareable = vec![false; n_nodes];
        for (op, _) in ops.iter().zip(&op_shares).filter(|(_, s)| **s) {
            for &f in &op.add {
                shareable[f as usize] = true;
            }
        }
        let shared_adds: Vec<Vec<u32>> = ops
            .iter()
            .map(|o| {
                o.add
                    .iter()
                    .copied()
                    .filter(|&f| shareable[f as usize])
                    .collect()
            })
            .collect();
        let mut is_goal_node = vec![false; n_nodes];
        for &g in &goal_nodes {
            is_goal_node[g as usize] = true;
        }
        let op_add = Csr::new(ops.iter().map(|o| &o.add[..]));
        let mut h = Heuristic {
            is_goal_node,
            settled_goal: vec![false; n_nodes],
            task,
            kind,
            op_action: ops.iter().map(|o| o.action).collect(),
            op_pre: Csr::new(ops.iter().map(|o| &o.pre_nodes[..])),
            op_trigger: ops
                .iter()
                .enumerate()
                .map(|(i, o)| (o.cost, op_add.start[i], op_add.start[i + 1]))
                .collect(),
            op_add,
            op_moves: Csr::new(ops.iter().map(|o| &o.moves[..])),
            node_ops_start,
            node_ops_list,
            pre_count,
            want_order: false,
            free_ops,
            goal_nodes,
            n_facts,
            neg,
            best_step,
            cost: vec![INF; n_nodes],
            supp: vec![(NONE, 0); n_nodes],
            counter: vec![0; n_ops],
            ready: Vec::new(),
            sum: vec![0.0; n_ops],
            add_supporters: kind == Kind::Ff && !task.num_conds.is_empty(),
            level: vec![INF; n_ops],
            queue: Queue::default(),
            mark: vec![0; n_nodes],
            epoch: 0,
            mult: vec![0; task.actions.len()],
            counted: task
                .actions
                .iter()
                .map(|a| if a.synthetic { 0.0 } else { 1.0 })
                .collect(),
            origin: factored.origin,
            families: factored.families,
            aux_start,
            choice: vec![0; n_nodes],
            drop_redundant: kind == Kind::Ff && task.num_conds.is_empty(),
            in_plan: vec![0; n_nodes],
            op_shared_adds: Csr::new(shared_adds.iter().map(|l| &l[..])),
            op_shares,
            reach: vec![0; n_nodes],
            reach_epoch: 0,
            achievers,
            binding: vec![false; ordered.len()],
            ordered,
            waiting,
            op_ordered,
            true_nodes: None,
            plan_scratch: PlanScratch::default(),
            gaps: vec![(0, None); task.num_conds.len()],
            gap_epoch: 0,
        };
        if h.op_trigger.iter().all(|&(c, _, _)| c > 0.0) {
            h.true_nodes = Some(TrueNodes::new(&h));
        }
        h
    }

    /// Evaluate a state; `None` when the goal is unreachable even in the relaxation (a dead end).
    pub fn eval(&mut self, s: &State) -> Option<Estimate> {
        self.explore(s);
        if self
            .goal_nodes
            .iter()
            .any(|&g| self.cost[g as usize] == INF)
        {
            return None;
        }
        Some(match self.kind {
            Kind::Max => Estimate {
                h: self
                    .goal_nodes
                    .iter()
                    .map(|&g| self.cost[g as usize])
                    .fold(0.0, f64::max),
                preferred: Vec::new(),
                relaxed_plan: Vec::new(),
            },
            Kind::Ff => self.relaxed_plan(),
        })
    }

    /// A goal that stays unreachable in the relaxation from `s`, for explaining unsolvability.
    pub fn unreachable_goal(&mut self, s: &State) -> Option<String> {
        self.explore(s);
        let g = *self
            .goal_nodes
            .iter()
            .find(|&&g| self.cost[g as usize] == INF)?;
        Some(self.node_name(g))
    }

    fn node_name(&self, n: u32) -> String {
        let n = n as usize;
        if n >= self.neg.base {
            let f = self.neg.facts[n - self.neg.base];
            format!("(not {})", self.task.facts[f as usize])
        } else if n < self.n_facts {
            self.task.facts[n].clone()
        } else {
            self.task.num_conds[n - self.n_facts].text.clone()
        }
    }

    fn push(&mut self, node: u32, c: f64) {
        self.cost[node as usize] = c;
        self.queue.push(c, node);
    }

    /// Generalised Dijkstra over facts and numeric conditions from `s`.
    fn explore(&mut self, s: &State) {
        self.gap_epoch = self.gap_epoch.wrapping_add(1).max(1);
        self.cost.fill(INF);
        self.level.fill(INF);
        self.queue.clear();
        for (k, (_, guard, _)) in self.ordered.iter().enumerate() {
            self.binding[k] = *guard == NONE || !s.has(*guard);
        }
        let mut kept = self.true_nodes.take();
        match &mut kept {
            Some(t) => {
                self.recount(t, s);
                self.counter.copy_from_slice(t.left());
            }
            None => {
                self.counter.copy_from_slice(&self.pre_count);
                for (k, (op, _, goals)) in self.ordered.iter().enumerate() {
                    if self.binding[k] {
                        self.counter[*op as usize] += goals.len() as u32;
                    }
                }
            }
        }
        let pop_true = kept.is_none();
        if self.add_supporters {
            self.sum.fill(0.0);
        }
        for f in s.true_facts() {
            let n = f as usize;
            if n < self.n_facts {
                // A fact no operator needs and no goal names only needs its cost: popping it
                // would do nothing. Such facts (filled slots' `part-in-slot`) are most of a
                // kitting state's true facts.
                let pop = pop_true
                    && (self.node_ops_start[n] < self.node_ops_start[n + 1]
                        || self.is_goal_node[n]);
                self.make_true(n, pop);
            }
        }
        for k in 0..self.neg.facts.len() {
            if !s.has(self.neg.facts[k]) {
                self.make_true(self.neg.base + k, pop_true);
            }
        }
        for (c, nc) in self.task.num_conds.iter().enumerate() {
            if nc.holds_fast(&s.vals) {
                self.make_true(self.n_facts + c, pop_true);
            }
        }
        for i in 0..self.free_ops.len() {
            let op = self.free_ops[i];
            if self.binding_goals(op).is_empty() {
                self.trigger(op, 0.0, s);
            }
        }
        let mut goals_left = self.goal_nodes.len();
        self.settled_goal.fill(false);
        if let Some(t) = &kept {
            for i in 0..self.goal_nodes.len() {
                let g = self.goal_nodes[i] as usize;
                if self.cost[g] == 0.0 && !self.settled_goal[g] {
                    self.settled_goal[g] = true;
                    goals_left -= 1;
                }
            }
            if goals_left == 0 {
                self.true_nodes = kept;
                return;
            }
            // Free operators not waiting for a goal went above.
            let mut awaiting = std::mem::take(&mut self.ready);
            awaiting.clear();
            awaiting.extend(
                t.awaiting()
                    .iter()
                    .filter(|&&op| {
                        self.pre_count[op as usize] > 0 || !self.binding_goals(op).is_empty()
                    })
                    .map(|&op| self.trigger_order(op)),
            );
            awaiting.sort_unstable();
            let mut plain = t.plain().peekable();
            let mut awaited = awaiting.iter().copied().peekable();
            loop {
                let next = match (plain.peek(), awaited.peek()) {
                    (Some(p), Some(a)) if a < p => awaited.next(),
                    (Some(_), _) => plain.next(),
                    (None, _) => awaited.next(),
                };
                let Some((_, _, op)) = next else { break };
                self.trigger(op, 0.0, s);
            }
            self.ready = awaiting;
        }
        self.true_nodes = kept;
        let mut depth = f64::NEG_INFINITY;
        while let Some((c, node)) = self.queue.pop() {
            if c > self.cost[node as usize] {
                continue;
            }
            // At the first pop of a deeper level, stop if every goal left is reached at it:
            // costs are not negative, so nothing popped from here on offers a goal less, and
            // the pops at this level would only reach nodes deeper than every goal.
            if c > depth {
                depth = c;
                if self.goals_reached_by(c) {
                    break;
                }
            }
            // Goals are settled once popped; stop when all are.
            if self.is_goal_node[node as usize] && !self.settled_goal[node as usize] {
                self.settled_goal[node as usize] = true;
                goals_left -= 1;
                if goals_left == 0 {
                    break;
                }
            }
            let (from, to) = (
                self.node_ops_start[node as usize] as usize,
                self.node_ops_start[node as usize + 1] as usize,
            );
            for k in from..to {
                self.reached_one(self.node_ops_list[k], c, s);
            }
            // A goal an ordered operator waits for counts as one more precondition of it.
            if self.ordered.is_empty() {
                continue;
            }
            let (from, to) = self.waiting.range(node as usize);
            for k in from..to {
                let e = self.waiting.items[k] as usize;
                if self.binding[e] {
                    self.reached_one(self.ordered[e].0, c, s);
                }
            }
        }
    }

    /// Node `n` holds in the explored state: cost 0, no supporter, and popped if `pop`.
    // Inlined: it runs for every true fact at every evaluation, and as a call it cost 1.5-2 %
    // of tied numeric and many STRIPS kitting.
    #[inline(always)]
    fn make_true(&mut self, n: usize, pop: bool) {
        self.cost[n] = 0.0;
        self.supp[n] = (NONE, 0);
        if pop {
            self.queue.push(0.0, n as u32);
        }
    }

    /// Whether every goal not yet popped is reached at cost `c` or less.
    fn goals_reached_by(&self, c: f64) -> bool {
        self.goal_nodes
            .iter()
            .all(|&g| self.settled_goal[g as usize] || self.cost[g as usize] <= c)
    }

    /// The goals ordered operator `op` waits for in the state explored (none if it is not one).
    fn binding_goals(&self, op: u32) -> &[u32] {
        match self.op_ordered[op as usize] {
            k if k != NONE && self.binding[k as usize] => &self.ordered[k as usize].2,
            _ => &[],
        }
    }

    /// One more precondition of `op` reached at cost `c`; the last one triggers it.
    fn reached_one(&mut self, op: u32, c: f64, s: &State) {
        let o = op as usize;
        self.counter[o] -= 1;
        if self.add_supporters {
            self.sum[o] += c;
        }
        // Nodes come out in order of cost, so the last precondition reached is the deepest: an
        // operator is as deep as that (levels of FF's planning graph).
        if self.counter[o] == 0 {
            let base = if self.add_supporters { self.sum[o] } else { c };
            self.trigger(op, base, s);
        }
    }

    /// Reach `op_i` at level `base`: its adds (and numeric moves) get what it offers.
    fn trigger(&mut self, op_i: u32, base: f64, s: &State) {
        let o = op_i as usize;
        self.level[o] = base;
        let (op_cost, from, to) = self.op_trigger[o];
        let (from, to) = (from as usize, to as usize);
        let through = base + op_cost;
        for k in from..to {
            let f = self.op_add.items[k];
            if through < self.cost[f as usize] {
                self.push(f, through);
                self.supp[f as usize] = (op_i, 1);
            }
        }
        // STRIPS tasks skip the numeric moves' offsets, a cache miss per trigger.
        if !self.op_moves.items.is_empty() {
            self.trigger_moves(op_i, base, s);
        }
    }

    /// The numeric part of [`Self::trigger`]: the conditions `op_i`'s moves bring closer.
    // Apart, so that the part every operator runs saves fewer registers: 5 % of Logistics-20's
    // instructions, and 1.5 % more on tied numeric kitting, which makes the call.
    #[inline(never)]
    fn trigger_moves(&mut self, op_i: u32, base: f64, s: &State) {
        let o = op_i as usize;
        let op_cost = self.op_trigger[o].0;
        let (from, to) = self.op_moves.range(o);
        for k in from..to {
            let (c, step) = self.op_moves.items[k];
            let node = self.n_facts as u32 + c;
            if self.cost[node as usize] == 0.0 {
                continue;
            }
            let gap = self.gap(c, s);
            let Some(reps) = repetitions(step, gap) else {
                continue;
            };
            let value = match self.kind {
                Kind::Ff => base + reps as f64 * op_cost,
                Kind::Max => {
                    // Admissible: the last application needs this operator; the others cost at
                    // least the cheapest mover each and move at most the largest step.
                    let (up, down, cheapest) = self.best_step[c as usize];
                    let others = match (step, gap) {
                        (Some(_), Some((dir, d, strict))) => {
                            let big = if dir > 0.0 { up } else { down };
                            steps_needed(d, big, strict).saturating_sub(1)
                        }
                        _ => 0,
                    };
                    base + op_cost + others as f64 * cheapest.min(op_cost)
                }
            };
            if value < self.cost[node as usize] {
                self.push(node, value);
                self.supp[node as usize] = (op_i, reps);
            }
        }
    }

    /// [`Self::compute_gap`], once per condition and evaluation: every mover of a condition
    /// asks (on tied numeric kitting, each kit's counter has a mover per part).
    fn gap(&mut self, c: u32, s: &State) -> Gap {
        let (stamp, gap) = self.gaps[c as usize];
        if stamp == self.gap_epoch {
            return gap;
        }
        let gap = self.compute_gap(c, s);
        self.gaps[c as usize] = (self.gap_epoch, gap);
        gap
    }

    /// Direction (+1 up, -1 down) and size of the change `lhs - rhs` needs, and whether strict.
    fn compute_gap(&self, c: u32, s: &State) -> Gap {
        let nc = &self.task.num_conds[c as usize];
        let lin = nc.diff.as_ref()?;
        let v = lin
            .terms
            .iter()
            .map(|&(x, w)| w * s.vals[x as usize])
            .sum::<f64>()
            + lin.constant;
        if v.is_nan() {
            return None;
        }
        Some(match nc.op {
            CmpOp::Gt => (1.0, -v, true),
            CmpOp::Ge => (1.0, -v, false),
            CmpOp::Lt => (-1.0, v, true),
            CmpOp::Le => (-1.0, v, false),
            CmpOp::Eq => {
                if v < 0.0 {
                    (1.0, -v, false)
                } else {
                    (-1.0, v, false)
                }
            }
        })
    }

    fn relaxed_plan(&mut self) -> Estimate {
        self.epoch = self.epoch.wrapping_add(1).max(1);
        let epoch = self.epoch;
        let mut scratch = std::mem::take(&mut self.plan_scratch);
        let PlanScratch {
            stack,
            chosen,
            levels,
            preferred,
            taken,
            sharing,
        } = &mut scratch;
        stack.clear();
        chosen.clear();
        levels.clear();
        preferred.clear();
        taken.clear();
        sharing.clear();
        stack.extend_from_slice(&self.goal_nodes);
        let mut plain = self.drop_redundant;
        while let Some(n) = stack.pop() {
            if self.mark[n as usize] == epoch || self.cost[n as usize] == 0.0 {
                continue;
            }
            self.mark[n as usize] = epoch;
            let (op, reps) = self.supp[n as usize];
            if op == NONE {
                continue;
            }
            let op = self.reusing_supporter(n, op);
            plain &= reps == 1;
            // Unfactored tasks skip reading the origins, a cache miss per step.
            let origin = if self.families.is_empty() {
                Origin::Action
            } else {
                self.origin[op as usize]
            };
            let a = match origin {
                Origin::Action => self.op_action[op as usize] as usize,
                Origin::Side {
                    family,
                    member,
                    aux,
                    first,
                } => {
                    plain = false;
                    let chosen = self.resolve_aux(aux, stack);
                    self.families[family as usize].action(member, chosen, first) as usize
                }
                Origin::Aux { .. } => {
                    // Auxiliary nodes are resolved with their side operator, never popped
                    // unmarked.
                    stack.extend_from_slice(self.op_pre.get(op as usize));
                    continue;
                }
            };
            if self.mult[a] == 0 {
                chosen.push(a as u32);
                levels.push((self.level[op as usize].to_bits(), a as u32));
                if plain {
                    taken.push(op);
                    if !self.op_shared_adds.get(op as usize).is_empty() {
                        sharing.push(op);
                    }
                }
            }
            self.mult[a] = self.mult[a].max(reps);
            if self.level[op as usize] == 0.0 {
                preferred.push(a as u32);
            }
            stack.extend_from_slice(self.op_pre.get(op as usize));
        }
        if plain && self.drop_redundant_ops(taken, sharing) {
            for &a in chosen.iter() {
                self.mult[a as usize] = 0;
            }
            // Preferred operators stay those of the whole relaxed plan: taking the dropped
            // ones out of the preferred lists too made Blocksworld-40 find no plan in 30 s
            // (1,485 evaluations before), as holding a block no longer preferred putting it
            // down.
            chosen.clear();
            levels.clear();
            for &op in taken.iter() {
                let a = self.op_action[op as usize];
                if self.mult[a as usize] == 0 {
                    chosen.push(a);
                    levels.push((self.level[op as usize].to_bits(), a));
                }
                self.mult[a as usize] = 1;
            }
        }
        let mut h = 0.0;
        for &a in chosen.iter() {
            h += self.counted[a as usize] * self.mult[a as usize] as f64;
            self.mult[a as usize] = 0;
        }
        preferred.sort_unstable();
        preferred.dedup();
        if self.want_order {
            levels.sort_unstable();
        } else {
            levels.clear();
        }
        let estimate = Estimate {
            h,
            preferred: preferred.clone(),
            relaxed_plan: levels.iter().map(|&(_, a)| a).collect(),
        };
        self.plan_scratch = scratch;
        estimate
    }
}

impl Heuristic<'_> {
    /// Drop from a relaxed plan (`ops`, its operators, one per action) those whose needed
    /// effects other operators of it add too, when the rest still reaches the goals in the
    /// relaxation; then those no longer needed. Returns whether any went. `sharing` are the
    /// operators of `ops` with a fact in [`Self::op_shared_adds`].
    ///
    /// Why: supporters are chosen goal by goal, so a fact needed early may get a cheap
    /// supporter of its own although an operator taken for another goal adds it as well. In
    /// Gripper, with both hands full, dropping a ball back in its room frees a hand for the
    /// relaxed plan's picks, while the drop in the goal room, which the plan needs anyway,
    /// frees the same hand; h^FF counted one step too many, holding two balls looked no
    /// better than carrying one, and plans carried one ball per trip (397 steps at 100 balls,
    /// now 299 as Fast Downward's).
    ///
    /// Only operators each of whose effects has another adder in the task are candidates
    /// ([`Self::op_shares`]), needed effects or not. Testing every operator whose needed
    /// effects others add took Blocksworld-40 from 1,485 to 1,724 evaluations (128 to 132
    /// steps): a put-down, the one adder of its block's on-table, then left the relaxed plan.
    fn drop_redundant_ops(&mut self, ops: &mut Vec<u32>, sharing: &[u32]) -> bool {
        let epoch = self.epoch;
        // Needed facts (marked) two operators of the plan add: `in_plan` holds the epoch that
        // met a fact, in the high half, and whether twice, in the low bit.
        let stamp = u64::from(epoch) << 32;
        let mut shared = false;
        for &o in sharing {
            for &f in self.op_shared_adds.get(o as usize) {
                if self.mark[f as usize] == epoch {
                    let seen = &mut self.in_plan[f as usize];
                    if *seen & !1 == stamp {
                        *seen |= 1;
                        shared = true;
                    } else {
                        *seen = stamp;
                    }
                }
            }
        }
        if !shared {
            return false;
        }
        let candidates: Vec<usize> = (0..ops.len())
            .filter(|&i| {
                let o = ops[i] as usize;
                self.op_shares[o]
                    && self.op_add.get(o).iter().all(|&f| {
                        let seen = self.in_plan[f as usize];
                        seen & !1 != stamp || seen & 1 == 1
                    })
            })
            .collect();
        if candidates.is_empty() {
            return false;
        }
        // In level order, one pass of the reachability test mostly does.
        let mut order: Vec<usize> = (0..ops.len()).collect();
        order.sort_unstable_by(|&a, &b| {
            let (a, b) = (ops[a] as usize, ops[b] as usize);
            self.level[a].total_cmp(&self.level[b]).then(a.cmp(&b))
        });
        let mut rank = vec![0; ops.len()];
        for (r, &i) in order.iter().enumerate() {
            rank[i] = r;
        }
        let candidates: Vec<usize> = candidates.iter().map(|&i| rank[i]).collect();
        *ops = order.iter().map(|&i| ops[i]).collect();
        let mut removed = vec![false; ops.len()];
        let mut any = false;
        for &i in candidates.iter().take(REDUNDANT_TRIES) {
            removed[i] = true;
            if self.relaxed_reaches_goals(ops, &removed) {
                any = true;
            } else {
                removed[i] = false;
            }
        }
        if !any {
            return false;
        }
        let mut k = 0;
        ops.retain(|_| {
            k += 1;
            !removed[k - 1]
        });
        self.drop_unneeded(ops);
        true
    }

    /// Whether the operators of `ops` not `removed`, applied in the relaxation from the
    /// evaluated state, reach every goal. `ops` is in level order, so one pass mostly does.
    /// The orderings of [`last_chances`] are not checked again: they only apply to tasks with
    /// facts nothing restores, and a plan that drops an operator still has the supporters the
    /// exploration found for the goals they wait for.
    fn relaxed_reaches_goals(&mut self, ops: &[u32], removed: &[bool]) -> bool {
        let stamp = self.next_reach_stamp();
        let mut fired = removed.to_vec();
        loop {
            let mut progress = false;
            for (i, &o) in ops.iter().enumerate() {
                if fired[i] || !self.reached_pre(o, stamp) {
                    continue;
                }
                fired[i] = true;
                progress = true;
                for &f in self.op_add.get(o as usize) {
                    self.reach[f as usize] = stamp;
                }
            }
            if !progress {
                break;
            }
        }
        self.goal_nodes
            .iter()
            .all(|&g| self.cost[g as usize] == 0.0 || self.reach[g as usize] == stamp)
    }

    /// A stamp for [`Self::reach`] no node holds yet (0 is never one: the vector starts so).
    fn next_reach_stamp(&mut self) -> u32 {
        self.reach_epoch = self.reach_epoch.wrapping_add(1).max(1);
        self.reach_epoch
    }

    /// Whether every precondition of `op` holds in the state or is reached (`stamp`).
    fn reached_pre(&self, op: u32, stamp: u32) -> bool {
        self.op_pre
            .get(op as usize)
            .iter()
            .all(|&p| self.cost[p as usize] == 0.0 || self.reach[p as usize] == stamp)
    }

    /// Drop operators none of whose effects a goal or a remaining operator needs, until none.
    fn drop_unneeded(&mut self, ops: &mut Vec<u32>) {
        loop {
            let stamp = self.next_reach_stamp();
            for &g in &self.goal_nodes {
                self.reach[g as usize] = stamp;
            }
            for &o in ops.iter() {
                for &p in self.op_pre.get(o as usize) {
                    self.reach[p as usize] = stamp;
                }
            }
            let before = ops.len();
            ops.retain(|&o| {
                self.op_add
                    .get(o as usize)
                    .iter()
                    .any(|&f| self.cost[f as usize] != 0.0 && self.reach[f as usize] == stamp)
            });
            if ops.len() == before {
                return;
            }
        }
    }

    /// Among the cheapest achievers of fact `n`, one whose preconditions are already in the
    /// relaxed plan (marked) or true, else `op`. Ties between achievers are otherwise broken by
    /// the order the exploration met them, which in families of interchangeable objects makes
    /// the relaxed plan use a different part for each slot and count several needless steps.
    fn reusing_supporter(&self, n: u32, op: u32) -> u32 {
        let fact_or_aux = (n as usize) < self.n_facts || n as usize >= self.aux_start;
        let candidates = self.achievers.get(n as usize);
        // A sole achiever is the supporter itself (most kitting facts have one).
        if !fact_or_aux || candidates.len() < 2 || self.satisfied(op) {
            return op;
        }

        let target = self.cost[n as usize];
        // A long achiever list is scanned only in part: the search is per relaxed-plan fact.
        candidates
            .iter()
            .take(REUSE_SCAN)
            .copied()
            .find(|&o| {
                let l = self.level[o as usize];
                l.is_finite() && l + self.op_trigger[o as usize].0 <= target && self.satisfied(o)
            })
            .unwrap_or(op)
    }

    /// The member auxiliary node `aux` stands for in this relaxed plan: chosen (and its
    /// preconditions queued) on first use, so every side operator of a family shares it.
    fn resolve_aux(&mut self, aux: u32, stack: &mut Vec<u32>) -> u32 {
        if self.mark[aux as usize] == self.epoch {
            return self.choice[aux as usize];
        }
        self.mark[aux as usize] = self.epoch;
        // The first cheapest supporter in operator order rather than the first one reached:
        // an unfactored family's operators are triggered in that order when the other side's
        // preconditions are reached last, and on Childsnack the first reached one took 6x the
        // evaluations.
        let target = self.cost[aux as usize];
        let first = self
            .achievers
            .get(aux as usize)
            .iter()
            .copied()
            .find(|&o| self.level[o as usize] <= target)
            .unwrap_or(self.supp[aux as usize].0);
        let op = self.reusing_supporter(aux, first);
        let Origin::Aux { member } = self.origin[op as usize] else {
            unreachable!("only auxiliary operators add auxiliary nodes")
        };
        self.choice[aux as usize] = member;
        stack.extend_from_slice(self.op_pre.get(op as usize));
        member
    }

    /// Whether every precondition of `op` holds in the state or is in the relaxed plan so far.
    fn satisfied(&self, op: u32) -> bool {
        self.op_pre
            .get(op as usize)
            .iter()
            .all(|&p| self.cost[p as usize] == 0.0 || self.mark[p as usize] == self.epoch)
    }
}

/// Per action: goals it must come after, and the fact whose falsity makes that so (`NONE`:
/// always). An action deleting a fact `f` is such when every adder of `f` needs a fact `q` no
/// action adds (or `f` has no adder): once `q` is false, `f` never returns, so a goal all of
/// whose adders need `f` must be reached before `f` goes. Without this, shipping a kit with
/// empty slots is free in the relaxation, and in STRIPS slots kitting a take whose part fits
/// no open slot on the table (a dead end: the effector can neither put nor drop it) looked as
/// good as a useful take. Sound: every real plan meets these orderings, so no state is
/// wrongly taken for a dead end.
fn last_chances(task: &Task) -> std::collections::HashMap<u32, (u32, Vec<u32>)> {
    let adders = task.adders();
    // `f`'s guard: `Some(NONE)` when no action adds `f`, `Some(q)` for a never-added fact all
    // its adders need, `None` when `f` may come back.
    let guard = |f: usize| -> Option<u32> {
        let Some((&first, rest)) = adders[f].split_first() else {
            return Some(NONE);
        };
        task.actions[first as usize]
            .pre
            .pos
            .iter()
            .copied()
            .find(|&q| {
                adders[q as usize].is_empty()
                    && rest
                        .iter()
                        .all(|&a| task.actions[a as usize].pre.pos.contains(&q))
            })
    };
    // Per fact: the goals every adder of which needs it (found from each goal's first adder,
    // not by testing every goal against every deleted fact: 33,000 actions at 1,024 parts).
    let mut needed_by: std::collections::HashMap<u32, Vec<u32>> = Default::default();
    for &g in &task.goal.pos {
        let Some((&first, rest)) = adders[g as usize].split_first() else {
            continue;
        };
        for &f in &task.actions[first as usize].pre.pos {
            if rest
                .iter()
                .all(|&a| task.actions[a as usize].pre.pos.contains(&f))
            {
                needed_by.entry(f).or_default().push(g);
            }
        }
    }
    let mut guards: std::collections::HashMap<u32, Option<u32>> = Default::default();
    let mut out = std::collections::HashMap::new();
    for (i, a) in task.actions.iter().enumerate() {
        for &f in &a.eff.del {
            let Some(needing) = needed_by.get(&f) else {
                continue;
            };
            let Some(q) = *guards.entry(f).or_insert_with(|| guard(f as usize)) else {
                continue;
            };
            let goals: Vec<u32> = needing
                .iter()
                .copied()
                .filter(|g| !a.eff.add.contains(g))
                .collect();
            if !goals.is_empty() {
                let entry = out.entry(i as u32).or_insert((q, Vec::new()));
                // One guard per action: a second deleted fact's goals join only under the same.
                if entry.0 == q {
                    entry.1.extend(goals);
                }
            }
        }
    }
    for (_, goals) in out.values_mut() {
        goals.sort_unstable();
        goals.dedup();
    }
    out
}

/// Drop effects no goal needs, even through other operators (backward relevance to a
/// fixpoint), and operators left with none. Their nodes would never enter a relaxed plan, yet
/// the exploration pushed each one: `part-in-slot` in the slots family, one per ground
/// `put-part`, about 33,000 at 1,024 parts.
fn prune_irrelevant(ops: &mut Vec<ROp>, goal_nodes: &[u32], n_nodes: usize, n_facts: usize) {
    let mut relevant = vec![false; n_nodes];
    for &g in goal_nodes {
        relevant[g as usize] = true;
    }
    let mut useful = vec![false; ops.len()];
    loop {
        let mut changed = false;
        for (i, op) in ops.iter().enumerate() {
            if useful[i] {
                continue;
            }
            let reaches = op.add.iter().any(|&n| relevant[n as usize])
                || op
                    .moves
                    .iter()
                    .any(|&(c, _)| relevant[n_facts + c as usize]);
            if reaches {
                useful[i] = true;
                changed = true;
                for &p in &op.pre_nodes {
                    relevant[p as usize] = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let mut i = 0;
    ops.retain(|_| {
        i += 1;
        useful[i - 1]
    });
    for op in ops.iter_mut() {
        op.add.retain(|&n| relevant[n as usize]);
        op.moves.retain(|&(c, _)| relevant[n_facts + c as usize]);
    }
}

/// How many achievers of a fact [`Heuristic::reusing_supporter`] looks at.
const REUSE_SCAN: usize = 256;

/// At most this many redundancy candidates are tested per relaxed plan (each test is a pass
/// over the plan).
const REDUNDANT_TRIES: usize = 8;

/// A numeric condition's [`Heuristic::compute_gap`]: direction, size, whether strict.
type Gap = Option<(f64, f64, bool)>;

/// How many applications of a mover with per-application `step` close `gap`.
fn repetitions(step: Option<f64>, gap: Gap) -> Option<u32> {
    let Some(step) = step else { return Some(1) };
    let Some((dir, d, strict)) = gap else {
        return Some(1);
    };
    if step * dir <= 0.0 {
        return None;
    }
    Some(steps_needed(d, step.abs(), strict).max(1))
}

fn steps_needed(d: f64, step: f64, strict: bool) -> u32 {
    if step <= 0.0 {
        return 1;
    }
    let q = d / step;
    let n = if strict { q.floor() + 1.0 } else { q.ceil() };
    n.clamp(1.0, u32::MAX as f64 / 2.0) as u32
}

/// The numeric conditions an effect moves, with the change of `lhs - rhs` per application.
fn moved_conds(
    task: &Task,
    eff: &crate::task::CondEffect,
    var_conds: &[Vec<u32>],
) -> Vec<(u32, Option<f64>)> {
    let mut out = Vec::new();
    let mut candidates: Vec<u32> = eff
        .num
        .iter()
        .flat_map(|ne| var_conds[ne.var as usize].iter().copied())
        .collect();
    candidates.sort_unstable();
    candidates.dedup();
    for c in candidates {
        let nc = &task.num_conds[c as usize];
        let mut step = Some(0.0);
        let mut touches = false;
        for ne in &eff.num {
            let w = match &nc.diff {
                Some(lin) => lin.coeff(ne.var),
                None => {
                    if mentions(&nc.lhs, ne.var) || mentions(&nc.rhs, ne.var) {
                        f64::NAN
                    } else {
                        0.0
                    }
                }
            };
            if w == 0.0 {
                continue;
            }
            touches = true;
            let delta = match (ne.op, ne.expr.constant()) {
                (AssignOp::Increase, Some(k)) => Some(k),
                (AssignOp::Decrease, Some(k)) => Some(-k),
                _ => None,
            };
            step = match (step, delta) {
                (Some(s), Some(d)) if !w.is_nan() => Some(s + w * d),
                _ => None,
            };
        }
        if touches && step != Some(0.0) {
            out.push((c, step));
        }
    }
    out
}

fn mentions(e: &crate::task::GExpr, v: u32) -> bool {
    use crate::task::GExpr;
    match e {
        GExpr::Const(_) => false,
        GExpr::Var(x) => *x == v,
        GExpr::Neg(a) => mentions(a, v),
        GExpr::Bin(_, a, b) => mentions(a, v) || mentions(b, v),
    }
}

fn vars_of(e: &crate::task::GExpr, out: &mut Vec<u32>) {
    use crate::task::GExpr;
    match e {
        GExpr::Const(_) => {}
        GExpr::Var(x) => out.push(*x),
        GExpr::Neg(a) => vars_of(a, out),
        GExpr::Bin(_, a, b) => {
            vars_of(a, out);
            vars_of(b, out);
        }
    }
}

/// Negative conditions as nodes of their own (as Fast Downward's binary variables have a false
/// value): "f is false" holds where `f` does not and is reached by actions deleting `f`.
/// Ignoring them instead let a relaxed plan take a part while the gripper is full, so every
/// part of a later kit looked one step closer to the goal.
struct NegNodes {
    /// Index of the first such node (after facts and numeric conditions).
    base: usize,
    /// Per node: its fact.
    facts: Vec<u32>,
    /// Per fact: its node, or [`NONE`].
    node: Vec<u32>,
}

impl NegNodes {
    fn new(task: &Task) -> NegNodes {
        let base = task.facts.len() + task.num_conds.len();
        let mut neg = NegNodes {
            base,
            facts: Vec::new(),
            node: vec![NONE; task.facts.len()],
        };
        let conds = task
            .actions
            .iter()
            .flat_map(|a| std::iter::once(&a.pre).chain(a.cond_effs.iter().flat_map(|c| &c.when)));
        for f in conds.flat_map(|c| &c.neg).chain(&task.goal.neg) {
            if neg.node[*f as usize] == NONE {
                neg.node[*f as usize] = (base + neg.facts.len()) as u32;
                neg.facts.push(*f);
            }
        }
        neg
    }

    /// The nodes an effect reaches: its adds, and "false" of what it deletes (and not re-adds).
    fn adds(&self, eff: &crate::task::CondEffect) -> Vec<u32> {
        let deleted = eff
            .del
            .iter()
            .filter(|f| !eff.add.contains(f))
            .map(|&f| self.node[f as usize])
            .filter(|&n| n != NONE);
        eff.add.iter().copied().chain(deleted).collect()
    }
}

/// Lists of lists in one array: list `i` is `items[start[i]..start[i + 1]]`.
struct Csr<T> {
    start: Vec<u32>,
    items: Vec<T>,
}

impl<T: Copy> Csr<T> {
    fn new<'a>(lists: impl Iterator<Item = &'a [T]>) -> Csr<T>
    where
        T: 'a,
    {
        let mut csr = Csr {
            start: vec![0],
            items: Vec::new(),
        };
        for l in lists {
            csr.items.extend_from_slice(l);
            csr.start.push(csr.items.len() as u32);
        }
        csr
    }

    fn range(&self, i: usize) -> (usize, usize) {
        (self.start[i] as usize, self.start[i + 1] as usize)
    }

    fn get(&self, i: usize) -> &[T] {
        let (a, b) = self.range(i);
        &self.items[a..b]
    }
}

/// A priority queue of nodes by cost: buckets for small integral costs (the common case of unit
/// costs, where this is much cheaper than a heap), a binary heap for the rest.
#[derive(Default)]
struct Queue {
    buckets: Vec<Vec<u32>>,
    cur: usize,
    in_buckets: usize,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
}

impl Queue {
    const MAX_BUCKET: f64 = 65_536.0;

    fn clear(&mut self) {
        for b in &mut self.buckets {
            b.clear();
        }
        self.cur = 0;
        self.in_buckets = 0;
        self.heap.clear();
    }

    fn push(&mut self, c: f64, node: u32) {
        // Compared through an integer: `f64::fract` is a libm call, 2 % of a search's time.
        // The range test comes first so that the conversion needs no saturating.
        let i = if (0.0..Self::MAX_BUCKET).contains(&c) {
            c as u32
        } else {
            u32::MAX
        };
        if i != u32::MAX && f64::from(i) == c {
            let i = i as usize;
            if i >= self.buckets.len() {
                self.buckets.resize_with(i + 1, Vec::new);
            }
            self.buckets[i].push(node);
            self.in_buckets += 1;
            self.cur = self.cur.min(i);
        } else {
            self.heap.push(Reverse((c.to_bits(), node)));
        }
    }

    fn pop(&mut self) -> Option<(f64, u32)> {
        while self.in_buckets > 0 && self.buckets[self.cur].is_empty() {
            self.cur += 1;
        }
        let heap_top = self.heap.peek().map(|Reverse((b, _))| f64::from_bits(*b));
        if self.in_buckets > 0 && heap_top.is_none_or(|h| (self.cur as f64) <= h) {
            let node = self.buckets[self.cur].pop()?;
            self.in_buckets -= 1;
            return Some((self.cur as f64, node));
        }
        self.heap
            .pop()
            .map(|Reverse((b, n))| (f64::from_bits(b), n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Slots kitting in miniature: `put` exists for every part and slot of a SKU.
    const DOMAIN: &str =
        "(define (domain mini) (:requirements :strips :typing :negative-preconditions)
  (:types part slot sku kit)
  (:predicates (in-tray ?p - part) (held ?p - part) (hand-empty) (part-sku ?p - part ?s - sku)
    (slot-sku ?l - slot ?s - sku) (slot-of ?l - slot ?k - kit) (on-table ?k - kit)
    (filled ?l - slot) (in-slot ?p - part ?l - slot) (shipped ?k - kit) (table-free))
  (:action take :parameters (?p - part)
    :precondition (and (in-tray ?p) (hand-empty))
    :effect (and (held ?p) (not (in-tray ?p)) (not (hand-empty))))
  (:action put :parameters (?p - part ?s - sku ?l - slot ?k - kit)
    :precondition (and (held ?p) (part-sku ?p ?s) (slot-sku ?l ?s) (slot-of ?l ?k) (on-table ?k)
      (not (filled ?l)))
    :effect (and (filled ?l) (in-slot ?p ?l) (hand-empty) (not (held ?p))))
  (:action load :parameters (?k - kit) :precondition (table-free)
    :effect (and (on-table ?k) (not (table-free))))
  (:action ship :parameters (?k - kit) :precondition (on-table ?k)
    :effect (and (shipped ?k) (table-free) (not (on-table ?k)))))";

    fn problem() -> String {
        let mut p = String::from("(define (problem m) (:domain mini) (:objects");
        for i in 0..16 {
            p += &format!(" p{i} - part l{i} - slot");
        }
        p += " s0 s1 - sku k0 k1 - kit) (:init (hand-empty) (table-free)";
        for i in 0..16 {
            p += &format!(
                " (in-tray p{i}) (part-sku p{i} s{}) (slot-sku l{i} s{}) (slot-of l{i} k{})",
                i % 2,
                i % 2,
                i / 8
            );
        }
        p += ") (:goal (and (shipped k0) (shipped k1)";
        for i in 0..16 {
            p += &format!(" (filled l{i})");
        }
        p + ")))"
    }

    const GRIPPER: &str = "(define (domain gripper) (:predicates (room ?r) (ball ?b)
    (gripper ?g) (at-robby ?r) (at ?b ?r) (free ?g) (carry ?o ?g))
  (:action move :parameters (?from ?to) :precondition (and (room ?from) (room ?to)
    (at-robby ?from)) :effect (and (at-robby ?to) (not (at-robby ?from))))
  (:action pick :parameters (?obj ?room ?gripper) :precondition (and (ball ?obj) (room ?room)
    (gripper ?gripper) (at ?obj ?room) (at-robby ?room) (free ?gripper))
    :effect (and (carry ?obj ?gripper) (not (at ?obj ?room)) (not (free ?gripper))))
  (:action drop :parameters (?obj ?room ?gripper) :precondition (and (ball ?obj) (room ?room)
    (gripper ?gripper) (carry ?obj ?gripper) (at-robby ?room))
    :effect (and (at ?obj ?room) (free ?gripper) (not (carry ?obj ?gripper)))))";

    #[test]
    fn a_supporter_another_relaxed_plan_step_makes_redundant_is_not_counted() {
        let d = crate::parse_domain("d", GRIPPER).expect("domain parses");
        // Both hands full in room a, a third ball waiting there.
        let p = "(define (problem g) (:domain gripper) (:objects a b l r b1 b2 b3)
          (:init (room a) (room b) (gripper l) (gripper r) (ball b1) (ball b2) (ball b3)
            (at-robby a) (carry b1 l) (carry b2 r) (at b3 a))
          (:goal (and (at b1 b) (at b2 b) (at b3 b))))";
        let p = crate::parse_problem("p", p, &d).expect("problem parses");
        let task = crate::ground::ground(&d, &p).expect("grounds");
        let mut ff = Heuristic::new(&task, Kind::Ff, true);
        ff.want_order = true;
        ff.drop_redundant = false;
        // The cheapest supporter of a free hand for picking b3 is dropping b1 back in room a.
        assert_eq!(ff.eval(&task.init).map(|e| e.h), Some(6.0));
        ff.drop_redundant = true;
        let est = ff.eval(&task.init).expect("solvable");
        // Move, drop b1 and b2 in b (which frees a hand too), pick b3, drop it.
        assert_eq!(est.h, 5.0);
        let names: Vec<String> = est
            .relaxed_plan
            .iter()
            .map(|&a| task.actions[a as usize].display())
            .collect();
        assert!(
            !names.iter().any(|n| n.starts_with("(drop b1 a")),
            "{names:?}"
        );
    }

    /// A counter raised to 3 while a switch is on, then a finish: numeric conditions and a
    /// negative precondition that come and go.
    const COUNTER: &str = "(define (domain count) (:requirements :numeric-fluents
      :negative-preconditions) (:predicates (on) (done)) (:functions (n))
      (:action up :parameters () :precondition (and (on) (< (n) 3)) :effect (increase (n) 1))
      (:action off :parameters () :precondition (on) :effect (not (on)))
      (:action start :parameters () :precondition (not (on)) :effect (on))
      (:action finish :parameters () :precondition (and (on) (>= (n) 3)) :effect (done)))";

    /// Kits loaded once and shipped: shipping must wait for the kit's goals ([`last_chances`]),
    /// from the moment the kit leaves the supply.
    const SHIP: &str = "(define (domain ship) (:predicates (in-supply ?k) (on-table ?k)
      (held ?p) (in-tray ?p) (filled ?p ?k) (shipped ?k) (part-for ?p ?k))
      (:action load :parameters (?k) :precondition (in-supply ?k)
        :effect (and (on-table ?k) (not (in-supply ?k))))
      (:action take :parameters (?p) :precondition (in-tray ?p)
        :effect (and (held ?p) (not (in-tray ?p))))
      (:action put :parameters (?p ?k) :precondition (and (held ?p) (on-table ?k) (part-for ?p ?k))
        :effect (and (filled ?p ?k) (not (held ?p))))
      (:action ship :parameters (?k) :precondition (on-table ?k)
        :effect (and (shipped ?k) (not (on-table ?k)))))";

    /// Evaluations with the counts kept from the last state ([`true_nodes`]) equal those from
    /// scratch, along a random walk that also jumps back to states seen before.
    fn kept_counts_explore_as_from_scratch(task: &Task) {
        for kind in [Kind::Ff, Kind::Max] {
            let mut kept = Heuristic::factoring(task, kind, true, usize::MAX);
            assert!(kept.true_nodes.is_some(), "no zero-cost operator");
            let mut scratch = Heuristic::factoring(task, kind, true, usize::MAX);
            scratch.true_nodes = None;
            kept.want_order = true;
            scratch.want_order = true;
            let mut seen = vec![task.init.clone()];
            let mut s = task.init.clone();
            let mut rng = 7u64;
            for step in 0..80 {
                assert_eq!(kept.eval(&s), scratch.eval(&s), "{kind:?} at step {step}");
                rng = rng
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let pick = (rng >> 33) as usize;
                let apps: Vec<_> = task
                    .actions
                    .iter()
                    .filter(|a| task.applicable(a, &s))
                    .collect();
                if apps.is_empty() || rng >> 61 == 0 {
                    s = seen[pick % seen.len()].clone();
                    continue;
                }
                s = task.apply(apps[pick % apps.len()], &s);
                seen.push(s.clone());
            }
        }
    }

    #[test]
    fn counts_kept_between_evaluations_give_what_exploring_from_scratch_gives() {
        let tasks = [
            (DOMAIN, problem()),
            (
                GRIPPER,
                "(define (problem g) (:domain gripper) (:objects a b l r b1 b2 b3)
                  (:init (room a) (room b) (gripper l) (gripper r) (ball b1) (ball b2)
                    (ball b3) (at-robby a) (free l) (free r) (at b1 a) (at b2 a) (at b3 b))
                  (:goal (and (at b1 b) (at b2 b) (at b3 a))))"
                    .to_string(),
            ),
            (
                SHIP,
                "(define (problem s) (:domain ship) (:objects k1 k2 p1 p2 p3 p4)
                  (:init (in-supply k1) (in-supply k2) (in-tray p1) (in-tray p2) (in-tray p3)
                    (in-tray p4) (part-for p1 k1) (part-for p2 k1) (part-for p3 k2)
                    (part-for p4 k2))
                  (:goal (and (filled p1 k1) (filled p2 k1) (filled p3 k2) (filled p4 k2)
                    (shipped k1) (shipped k2))))"
                    .to_string(),
            ),
            (
                COUNTER,
                "(define (problem c) (:domain count) (:init (= (n) 0)) (:goal (done)))".to_string(),
            ),
        ];
        for (domain, problem) in &tasks {
            let d = crate::parse_domain("d", domain).expect("domain parses");
            let p = crate::parse_problem("p", problem, &d).expect("problem parses");
            let task = crate::ground::ground(&d, &p).expect("grounds");
            kept_counts_explore_as_from_scratch(&task);
        }
    }

    #[test]
    fn factored_families_reach_the_same_costs() {
        let d = crate::parse_domain("d", DOMAIN).expect("domain parses");
        let p = crate::parse_problem("p", &problem(), &d).expect("problem parses");
        let task = crate::ground::ground(&d, &p).expect("grounds");
        let mut plain = Heuristic::factoring(&task, Kind::Max, true, usize::MAX);
        let mut factored = Heuristic::factoring(&task, Kind::Max, true, 1);
        assert!(!factored.families.is_empty(), "put is a product family");
        assert!(factored.op_action.len() < plain.op_action.len());
        let mut ff = Heuristic::factoring(&task, Kind::Ff, true, 1);
        // A walk through the state space, taking the last applicable action each time.
        let mut s = task.init.clone();
        for step in 0..40 {
            let a = plain.eval(&s).map(|e| e.h);
            let b = factored.eval(&s).map(|e| e.h);
            assert_eq!(a, b, "h_max at step {step}");
            let est = ff.eval(&s);
            assert_eq!(est.is_some(), a.is_some(), "dead ends agree");
            for &a in est.iter().flat_map(|e| &e.preferred) {
                assert!(
                    task.applicable(&task.actions[a as usize], &s),
                    "preferred applies"
                );
            }
            let Some(next) = task.actions.iter().rev().find(|a| task.applicable(a, &s)) else {
                break;
            };
            s = task.apply(next, &s);
        }
    }
}
