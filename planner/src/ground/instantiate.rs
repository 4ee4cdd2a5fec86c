//! Instantiating the reached actions into the ground [`Task`]: facts and numeric variables
//! numbered, conditions grounded (a literal that can never hold drops its action), effects and
//! costs gathered, a disjunctive goal compiled into one synthetic action per disjunct.

use std::collections::HashMap;

use crate::ast::{AssignOp, BinOp, Problem};
use crate::error::PlanError;
use crate::state::State;
use crate::task::{CondEffect, Conj, GAction, GExpr, NumCond, NumEff, Task};

use super::lifted::{ELit, Grounder, LExpr, Lit, Schema};
use super::normalise::dnf;
use super::{Reached, UNBOUND, for_each_assignment, subst_args};

impl Grounder<'_> {
    pub(super) fn build(
        &self,
        problem: &Problem,
        schemas: &[Schema],
        found: &[Reached],
    ) -> Result<Task, PlanError> {
        let mut b = Builder {
            g: self,
            facts: HashMap::new(),
            fact_names: Vec::new(),
            vars: HashMap::new(),
            var_names: Vec::new(),
            var_init: Vec::new(),
            conds: HashMap::new(),
            num_conds: Vec::new(),
        };
        for (p, rel) in self.rels.iter().enumerate() {
            if self.fluent_pred[p] {
                for t in &rel.tuples {
                    b.fact_id_insert(p as u32, t);
                }
            }
        }
        let mut actions = Vec::with_capacity(found.len());
        for (si, vi, binding) in found {
            let s = &schemas[*si as usize];
            if let Some(a) = b.action(s, &s.variants[*vi as usize], binding)? {
                actions.push(a);
            }
        }
        let mut env = Vec::new();
        let mut vars = Vec::new();
        let goal_f = self.formula(&problem.goal, &mut env, &mut vars, false, true, "the goal")?;
        let mut goals = Vec::new();
        let mut first_failure = None;
        for lits in dnf(goal_f, "the goal")? {
            match b.conj(&lits, &[]) {
                Ok(c) => goals.push(c),
                Err(why) => {
                    first_failure.get_or_insert(why);
                }
            }
        }
        let mut impossible = None;
        let goal = match goals.len() {
            0 => {
                impossible = Some(first_failure.unwrap_or_else(|| "the goal is false".into()));
                Conj::default()
            }
            1 => goals.remove(0),
            _ => {
                // One synthetic action per disjunct, each adding a fresh goal fact.
                let f = b.fact_names.len() as u32;
                b.fact_names.push("(goal-reached)".into());
                for (i, c) in goals.into_iter().enumerate() {
                    actions.push(GAction {
                        schema: format!("reach-goal-{i}"),
                        args: Vec::new(),
                        pre: c,
                        eff: CondEffect {
                            when: Vec::new(),
                            add: vec![f],
                            del: Vec::new(),
                            num: Vec::new(),
                        },
                        cond_effs: Vec::new(),
                        cost: 0.0,
                        synthetic: true,
                    });
                }
                Conj {
                    pos: vec![f],
                    ..Conj::default()
                }
            }
        };
        let mut init = State::new(b.fact_names.len(), b.var_init.clone());
        for (p, rel) in self.rels.iter().enumerate() {
            if !self.fluent_pred[p] {
                continue;
            }
            for atom in &problem.init {
                if self.preds.get(&atom.pred) == Some(&(p as u32))
                    && let Some(args) = self.obj_ids(&atom.args)
                    && let Some(&f) = b.facts.get(&(p as u32, args.into_boxed_slice()))
                {
                    init.set(f, true);
                }
            }
            let _ = rel;
        }
        let unit_cost = actions.iter().all(|a| a.cost == 1.0 || a.synthetic);
        Ok(Task {
            facts: b.fact_names,
            vars: b.var_names,
            num_conds: b.num_conds,
            actions,
            init,
            goal,
            unit_cost,
            impossible,
        })
    }
}

struct Builder<'g, 'a> {
    g: &'g Grounder<'a>,
    facts: HashMap<(u32, Box<[u32]>), u32>,
    fact_names: Vec<String>,
    vars: HashMap<(u32, Box<[u32]>), u32>,
    var_names: Vec<String>,
    var_init: Vec<f64>,
    conds: HashMap<String, u32>,
    num_conds: Vec<NumCond>,
}

impl Builder<'_, '_> {
    fn display(&self, name: &str, args: &[u32]) -> String {
        let mut s = format!("({name}");
        for &a in args {
            s.push(' ');
            s.push_str(&self.g.objects[a as usize]);
        }
        s.push(')');
        s
    }

    fn fact_id_insert(&mut self, p: u32, t: &[u32]) -> u32 {
        if let Some(&f) = self.facts.get(&(p, t.into())) {
            return f;
        }
        let id = self.fact_names.len() as u32;
        self.fact_names
            .push(self.display(&self.g.domain.predicates[p as usize].name, t));
        self.facts.insert((p, t.into()), id);
        id
    }

    fn var_id(&mut self, f: u32, t: &[u32]) -> u32 {
        if let Some(&v) = self.vars.get(&(f, t.into())) {
            return v;
        }
        let id = self.var_names.len() as u32;
        self.var_names
            .push(self.display(&self.g.domain.functions[f as usize].name, t));
        self.var_init.push(
            self.g
                .static_values
                .get(&(f, t.into()))
                .copied()
                .unwrap_or(f64::NAN),
        );
        self.vars.insert((f, t.into()), id);
        id
    }

    fn gexpr(&mut self, e: &LExpr, b: &[u32]) -> GExpr {
        match e {
            LExpr::Num(n) => GExpr::Const(*n),
            LExpr::Fl(f, args) => {
                let t = subst_args(args, b).unwrap_or_default();
                if self.g.fluent_func[*f as usize] && Some(*f) != self.g.total_cost {
                    GExpr::Var(self.var_id(*f, &t))
                } else {
                    GExpr::Const(
                        self.g
                            .static_values
                            .get(&(*f, t.into_boxed_slice()))
                            .copied()
                            .unwrap_or(f64::NAN),
                    )
                }
            }
            LExpr::Neg(a) => match self.gexpr(a, b) {
                GExpr::Const(c) => GExpr::Const(-c),
                x => GExpr::Neg(Box::new(x)),
            },
            LExpr::Bin(op, x, y) => {
                let (x, y) = (self.gexpr(x, b), self.gexpr(y, b));
                match (x.constant(), y.constant()) {
                    (Some(_), Some(_)) => {
                        GExpr::Const(GExpr::Bin(*op, Box::new(x), Box::new(y)).eval(&[]))
                    }
                    _ => GExpr::Bin(*op, Box::new(x), Box::new(y)),
                }
            }
        }
    }

    fn gexpr_text(&self, e: &GExpr) -> String {
        match e {
            GExpr::Const(c) => format!("{c}"),
            GExpr::Var(v) => self.var_names[*v as usize].clone(),
            GExpr::Neg(a) => format!("(- {})", self.gexpr_text(a)),
            GExpr::Bin(op, a, b) => {
                let s = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                };
                format!("({s} {} {})", self.gexpr_text(a), self.gexpr_text(b))
            }
        }
    }

    /// Ground a conjunction; `Err` names a literal that can never hold.
    fn conj(&mut self, lits: &[Lit], b: &[u32]) -> Result<Conj, String> {
        let mut c = Conj::default();
        for l in lits {
            match l {
                Lit::Pos(a) | Lit::Neg(a) => {
                    let t = subst_args(&a.args, b).unwrap_or_default();
                    let positive = matches!(l, Lit::Pos(_));
                    let name = || self.display(&self.g.domain.predicates[a.pred as usize].name, &t);
                    if self.g.fluent_pred[a.pred as usize] {
                        match (
                            self.facts.get(&(a.pred, t.clone().into_boxed_slice())),
                            positive,
                        ) {
                            (Some(&f), true) => c.pos.push(f),
                            (Some(&f), false) => c.neg.push(f),
                            (None, true) => return Err(format!("{} is never reachable", name())),
                            (None, false) => {}
                        }
                    } else {
                        let holds = self.g.rels[a.pred as usize].set.contains(&t[..]);
                        if holds != positive {
                            let n = name();
                            return Err(if positive {
                                format!("{n} is false and no action adds it")
                            } else {
                                format!("{n} is true and no action deletes it")
                            });
                        }
                    }
                }
                Lit::Eq(..) | Lit::Neq(..) => {
                    if !self.g.relaxed_holds(l, b) {
                        return Err("an equality between objects is false".into());
                    }
                }
                Lit::Num(op, x, y) => {
                    let (x, y) = (self.gexpr(x, b), self.gexpr(y, b));
                    let text = format!(
                        "({} {} {})",
                        op.symbol(),
                        self.gexpr_text(&x),
                        self.gexpr_text(&y)
                    );
                    if let (Some(xv), Some(yv)) = (x.constant(), y.constant()) {
                        if op.holds(xv, yv) {
                            continue;
                        }
                        return Err(format!("{text} is false and involves no changing fluent"));
                    }
                    let id = match self.conds.get(&text) {
                        Some(&id) => id,
                        None => {
                            let id = self.num_conds.len() as u32;
                            let diff =
                                GExpr::Bin(BinOp::Sub, Box::new(x.clone()), Box::new(y.clone()))
                                    .linear();
                            self.num_conds.push(NumCond {
                                op: *op,
                                lhs: x,
                                rhs: y,
                                diff,
                                text: text.clone(),
                            });
                            self.conds.insert(text, id);
                            id
                        }
                    };
                    if !c.num.contains(&id) {
                        c.num.push(id);
                    }
                }
            }
        }
        c.pos.sort_unstable();
        c.pos.dedup();
        c.neg.sort_unstable();
        c.neg.dedup();
        Ok(c)
    }

    fn action(
        &mut self,
        s: &Schema,
        lits: &[Lit],
        binding: &[u32],
    ) -> Result<Option<GAction>, PlanError> {
        let Ok(pre) = self.conj(lits, binding) else {
            return Ok(None);
        };
        let mut b = binding.to_vec();
        b.resize(s.vars.len(), UNBOUND);
        let mut eff = CondEffect {
            when: Vec::new(),
            add: Vec::new(),
            del: Vec::new(),
            num: Vec::new(),
        };
        let mut cond_effs: Vec<CondEffect> = Vec::new();
        let mut cost = 0.0;
        let mut failure = None;
        for e in &s.effects {
            for_each_assignment(&e.qvars, &s.vars, &mut b, &mut |b| {
                if failure.is_some() {
                    return;
                }
                let mut when = Vec::new();
                let mut always = false;
                for w in &e.when {
                    if let Ok(c) = self.conj(w, b) {
                        always |= c.pos.is_empty() && c.neg.is_empty() && c.num.is_empty();
                        when.push(c);
                    }
                }
                if when.is_empty() {
                    return;
                }
                let target: &mut CondEffect = if always {
                    &mut eff
                } else {
                    match cond_effs.iter().position(|ce| ce.when == when) {
                        Some(i) => &mut cond_effs[i],
                        None => {
                            cond_effs.push(CondEffect {
                                when,
                                add: Vec::new(),
                                del: Vec::new(),
                                num: Vec::new(),
                            });
                            let last = cond_effs.len() - 1;
                            &mut cond_effs[last]
                        }
                    }
                };
                match &e.lit {
                    ELit::Add(a) | ELit::Del(a) => {
                        let t = subst_args(&a.args, b).unwrap_or_default();
                        if let Some(&f) = self.facts.get(&(a.pred, t.into_boxed_slice())) {
                            if matches!(e.lit, ELit::Add(_)) {
                                target.add.push(f)
                            } else {
                                target.del.push(f)
                            }
                        }
                    }
                    ELit::Num(op, f, args, x) => {
                        let value = self.gexpr(x, b);
                        if Some(*f) == self.g.total_cost {
                            match (op, value.constant()) {
                                (AssignOp::Increase, Some(c)) if always => cost += c,
                                _ => failure = Some("the action cost must be a constant increase of total-cost, outside `when`".to_string()),
                            }
                        } else if self.g.fluent_func[*f as usize] {
                            let t = subst_args(args, b).unwrap_or_default();
                            let var = self.var_id(*f, &t);
                            target.num.push(NumEff {
                                var,
                                op: *op,
                                expr: value,
                            });
                        }
                    }
                }
            });
        }
        if let Some(message) = failure {
            return Err(PlanError::Grounding {
                action: s.name.clone(),
                message,
            });
        }
        let cost = if self.g.total_cost.is_some() {
            cost
        } else {
            1.0
        };
        let args = binding[..s.n_params]
            .iter()
            .map(|&o| self.g.objects[o as usize].clone())
            .collect();
        Ok(Some(GAction {
            schema: s.name.clone(),
            args,
            pre,
            eff,
            cond_effs,
            cost,
            synthetic: false,
        }))
    }
}
