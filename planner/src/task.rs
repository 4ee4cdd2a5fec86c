//! The ground task: numbered facts, numeric variables and ground actions, ready for search.

use crate::ast::{AssignOp, BinOp, CmpOp};
use crate::state::State;

/// A ground numeric expression over numeric variables.
#[derive(Debug, Clone, PartialEq)]
pub enum GExpr {
    /// A constant (static fluents are folded into constants).
    Const(f64),
    /// A numeric state variable.
    Var(u32),
    /// A binary operation.
    Bin(BinOp, Box<GExpr>, Box<GExpr>),
    /// Unary minus.
    Neg(Box<GExpr>),
}

impl GExpr {
    /// Value in a state's numeric variables.
    pub fn eval(&self, vals: &[f64]) -> f64 {
        match self {
            GExpr::Const(c) => *c,
            GExpr::Var(v) => vals.get(*v as usize).copied().unwrap_or(f64::NAN),
            GExpr::Neg(e) => -e.eval(vals),
            GExpr::Bin(op, a, b) => {
                let (a, b) = (a.eval(vals), b.eval(vals));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                }
            }
        }
    }

    /// The expression as `Σ cᵢ·xᵢ + k` when it is linear.
    pub fn linear(&self) -> Option<Lin> {
        match self {
            GExpr::Const(c) => Some(Lin {
                terms: Vec::new(),
                constant: *c,
            }),
            GExpr::Var(v) => Some(Lin {
                terms: vec![(*v, 1.0)],
                constant: 0.0,
            }),
            GExpr::Neg(e) => Some(e.linear()?.scaled(-1.0)),
            GExpr::Bin(op, a, b) => {
                let (a, b) = (a.linear()?, b.linear()?);
                match op {
                    BinOp::Add => Some(a.plus(&b, 1.0)),
                    BinOp::Sub => Some(a.plus(&b, -1.0)),
                    BinOp::Mul if a.terms.is_empty() => Some(b.scaled(a.constant)),
                    BinOp::Mul if b.terms.is_empty() => Some(a.scaled(b.constant)),
                    BinOp::Div if b.terms.is_empty() && b.constant != 0.0 => {
                        Some(a.scaled(1.0 / b.constant))
                    }
                    _ => None,
                }
            }
        }
    }

    /// Whether the expression is a constant, and which.
    pub fn constant(&self) -> Option<f64> {
        match self {
            GExpr::Const(c) => Some(*c),
            _ => None,
        }
    }
}

/// A linear form `Σ cᵢ·xᵢ + k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Lin {
    /// Variables and coefficients, each variable once.
    pub terms: Vec<(u32, f64)>,
    /// Constant part.
    pub constant: f64,
}

impl Lin {
    fn scaled(mut self, k: f64) -> Lin {
        for t in &mut self.terms {
            t.1 *= k;
        }
        self.constant *= k;
        self
    }

    fn plus(mut self, other: &Lin, k: f64) -> Lin {
        for &(v, c) in &other.terms {
            match self.terms.iter_mut().find(|t| t.0 == v) {
                Some(t) => t.1 += k * c,
                None => self.terms.push((v, k * c)),
            }
        }
        self.terms.retain(|t| t.1 != 0.0);
        self.constant += k * other.constant;
        self
    }

    /// Coefficient of a variable (0 when absent).
    pub fn coeff(&self, v: u32) -> f64 {
        self.terms.iter().find(|t| t.0 == v).map_or(0.0, |t| t.1)
    }
}

/// A ground comparison `lhs op rhs`.
#[derive(Debug, Clone, PartialEq)]
pub struct NumCond {
    /// Comparison.
    pub op: CmpOp,
    /// Left side.
    pub lhs: GExpr,
    /// Right side.
    pub rhs: GExpr,
    /// `lhs - rhs` as a linear form, when it is one (the heuristic needs it).
    pub diff: Option<Lin>,
    /// Display form, e.g. `(< (q k) 2)`.
    pub text: String,
}

impl NumCond {
    /// Whether it holds in numeric values `vals`.
    pub fn holds(&self, vals: &[f64]) -> bool {
        self.op.holds(self.lhs.eval(vals), self.rhs.eval(vals))
    }

    /// [`Self::holds`] through the linear form when there is one (no tree walk).
    #[inline]
    pub fn holds_fast(&self, vals: &[f64]) -> bool {
        match &self.diff {
            Some(lin) => {
                let v = lin
                    .terms
                    .iter()
                    .map(|&(x, w)| w * vals[x as usize])
                    .sum::<f64>()
                    + lin.constant;
                self.op.holds(v, 0.0)
            }
            None => self.holds(vals),
        }
    }
}

/// A ground numeric effect.
#[derive(Debug, Clone, PartialEq)]
pub struct NumEff {
    /// Target variable.
    pub var: u32,
    /// Operator.
    pub op: AssignOp,
    /// Operand, evaluated in the state before the action.
    pub expr: GExpr,
}

/// A conjunction of ground literals.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Conj {
    /// Facts that must hold.
    pub pos: Vec<u32>,
    /// Facts that must not hold.
    pub neg: Vec<u32>,
    /// Numeric conditions (indices into [`Task::num_conds`]).
    pub num: Vec<u32>,
}

impl Conj {
    /// Whether the conjunction holds in a state.
    pub fn holds(&self, task: &Task, s: &State) -> bool {
        self.pos.iter().all(|&f| s.has(f))
            && self.neg.iter().all(|&f| !s.has(f))
            && self
                .num
                .iter()
                .all(|&c| task.num_conds[c as usize].holds(&s.vals))
    }
}

/// Effects that apply when any of several conjunctions holds before the action.
#[derive(Debug, Clone, PartialEq)]
pub struct CondEffect {
    /// The condition in disjunctive normal form.
    pub when: Vec<Conj>,
    /// Facts made true.
    pub add: Vec<u32>,
    /// Facts made false.
    pub del: Vec<u32>,
    /// Numeric changes.
    pub num: Vec<NumEff>,
}

/// A ground action.
#[derive(Debug, Clone, PartialEq)]
pub struct GAction {
    /// Schema name.
    pub schema: String,
    /// Object names of the schema's declared parameters.
    pub args: Vec<String>,
    /// Precondition.
    pub pre: Conj,
    /// Unconditional effects (condition empty).
    pub eff: CondEffect,
    /// Conditional effects.
    pub cond_effs: Vec<CondEffect>,
    /// Cost under the task's metric (1 when unit-cost).
    pub cost: f64,
    /// A step the grounder added (e.g. to reach a disjunctive goal); never printed in plans.
    pub synthetic: bool,
}

impl GAction {
    /// The facts it adds, conditionally or not.
    pub fn adds(&self) -> impl Iterator<Item = &u32> + Clone {
        self.eff
            .add
            .iter()
            .chain(self.cond_effs.iter().flat_map(|c| &c.add))
    }

    /// `(name arg ...)`.
    pub fn display(&self) -> String {
        if self.args.is_empty() {
            format!("({})", self.schema)
        } else {
            format!("({} {})", self.schema, self.args.join(" "))
        }
    }
}

/// A ground planning task.
#[derive(Debug, Clone)]
pub struct Task {
    /// Display names of facts, e.g. `(on a b)`.
    pub facts: Vec<String>,
    /// Display names of numeric variables.
    pub vars: Vec<String>,
    /// Interned numeric conditions.
    pub num_conds: Vec<NumCond>,
    /// Ground actions.
    pub actions: Vec<GAction>,
    /// Initial state.
    pub init: State,
    /// Goal (a single conjunction; disjunctive goals go through synthetic actions).
    pub goal: Conj,
    /// Whether every action costs 1.
    pub unit_cost: bool,
    /// Why the goal can never hold, when grounding already shows it (e.g. a goal atom no action adds).
    pub impossible: Option<String>,
}

impl Task {
    /// Per fact: the actions that add it, conditionally or not, in action order.
    pub fn adders(&self) -> Vec<Vec<u32>> {
        let mut adders = vec![Vec::new(); self.facts.len()];
        for (i, a) in self.actions.iter().enumerate() {
            for &f in a.adds() {
                adders[f as usize].push(i as u32);
            }
        }
        adders
    }

    /// Whether an action is applicable in a state.
    pub fn applicable(&self, a: &GAction, s: &State) -> bool {
        a.pre.holds(self, s)
    }

    /// The state after applying `a` (assumed applicable) in `s`.
    pub fn apply(&self, a: &GAction, s: &State) -> State {
        let mut next = s.clone();
        // All conditions and operands are read in `s`; deletes go first so adds win.
        let mut firing: Vec<&CondEffect> = vec![&a.eff];
        firing.extend(
            a.cond_effs
                .iter()
                .filter(|ce| ce.when.iter().any(|c| c.holds(self, s))),
        );
        for ce in &firing {
            for &f in &ce.del {
                next.set(f, false);
            }
        }
        for ce in &firing {
            for &f in &ce.add {
                next.set(f, true);
            }
            for ne in &ce.num {
                let old = s.vals[ne.var as usize];
                next.vals[ne.var as usize] = ne.op.apply(old, ne.expr.eval(&s.vals));
            }
        }
        next
    }

    /// Whether the goal holds.
    pub fn is_goal(&self, s: &State) -> bool {
        self.goal.holds(self, s)
    }
}

impl Task {
    /// A copy without the facts no precondition, effect condition or goal reads (`None` when
    /// every fact is read). Actions keep their indices. Such facts cannot change what is
    /// applicable or whether the goal holds, yet each one is a bit of every state and tells
    /// apart states that are the same for planning: `part-in-slot` in the slots family, 32,768
    /// of its 35,948 facts at 1,024 parts.
    pub fn without_unread_facts(&self) -> Option<Task> {
        let mut read = vec![false; self.facts.len()];
        let mut mark = |c: &Conj| {
            for &f in c.pos.iter().chain(&c.neg) {
                read[f as usize] = true;
            }
        };
        mark(&self.goal);
        for a in &self.actions {
            mark(&a.pre);
            for ce in &a.cond_effs {
                ce.when.iter().for_each(&mut mark);
            }
        }
        if read.iter().all(|&r| r) {
            return None;
        }
        let mut new_id = vec![u32::MAX; self.facts.len()];
        let mut facts = Vec::new();
        for (f, name) in self.facts.iter().enumerate() {
            if read[f] {
                new_id[f] = facts.len() as u32;
                facts.push(name.clone());
            }
        }
        let map = |v: &[u32]| -> Vec<u32> {
            v.iter()
                .map(|&f| new_id[f as usize])
                .filter(|&f| f != u32::MAX)
                .collect()
        };
        let conj = |c: &Conj| Conj {
            pos: map(&c.pos),
            neg: map(&c.neg),
            num: c.num.clone(),
        };
        let effect = |e: &CondEffect| CondEffect {
            when: e.when.iter().map(conj).collect(),
            add: map(&e.add),
            del: map(&e.del),
            num: e.num.clone(),
        };
        let actions = self
            .actions
            .iter()
            .map(|a| GAction {
                schema: a.schema.clone(),
                args: a.args.clone(),
                pre: conj(&a.pre),
                eff: effect(&a.eff),
                cond_effs: a.cond_effs.iter().map(effect).collect(),
                cost: a.cost,
                synthetic: a.synthetic,
            })
            .collect();
        let mut init = State::new(facts.len(), self.init.vals.clone());
        for f in self.init.true_facts() {
            if let Some(&g) = new_id.get(f as usize).filter(|&&g| g != u32::MAX) {
                init.set(g, true);
            }
        }
        Some(Task {
            facts,
            vars: self.vars.clone(),
            num_conds: self.num_conds.clone(),
            actions,
            init,
            goal: conj(&self.goal),
            unit_cost: self.unit_cost,
            impossible: self.impossible.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::{ground::ground, parse_domain, parse_problem};

    #[test]
    fn unread_facts_are_dropped_and_actions_keep_their_indices() {
        let d = parse_domain(
            "d",
            "(define (domain d) (:requirements :strips)
              (:predicates (a) (b) (log))
              (:action go :parameters () :precondition (a) :effect (and (b) (log) (not (a)))))",
        )
        .expect("domain");
        let p = parse_problem(
            "p",
            "(define (problem p) (:domain d) (:init (a) (log)) (:goal (b)))",
            &d,
        )
        .expect("problem");
        let task = ground(&d, &p).expect("ground");
        let small = task
            .without_unread_facts()
            .expect("(log) is read by nothing");
        assert_eq!(small.facts.len(), task.facts.len() - 1);
        assert!(!small.facts.iter().any(|f| f.contains("log")));
        assert_eq!(small.actions.len(), task.actions.len());
        let s = small.apply(&small.actions[0], &small.init);
        assert!(small.applicable(&small.actions[0], &small.init) && small.is_goal(&s));
        assert!(small.without_unread_facts().is_none());
    }
}
