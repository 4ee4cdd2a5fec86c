//! Grounding: from lifted schemas to the ground [`Task`], instantiating only what a relaxed
//! reachability fixpoint can reach.
//!
//! Bindings are found by joining each schema's positive precondition atoms against the facts
//! reached so far (static facts come from the initial state), so the cross product of parameter
//! domains is never built; only parameters that occur in no positive atom are enumerated.

use std::collections::{HashMap, HashSet};

use crate::ast::{self, AssignOp, BinOp, CmpOp, Cond, Domain, Effect, Expr, Problem, Term};
use crate::error::PlanError;
use crate::state::State;
use crate::task::{CondEffect, Conj, GAction, GExpr, NumCond, NumEff, Task};

const UNBOUND: u32 = u32::MAX;
/// A reachable ground action: schema index, variant index and the objects bound to the
/// schema's parameters.
type Reached = (u32, u32, Box<[u32]>);

/// Upper bound on disjuncts of one normalised condition.
const DNF_LIMIT: usize = 4096;
/// Upper bound on ground actions.
const ACTION_LIMIT: usize = 5_000_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum LTerm {
    Var(u32),
    Obj(u32),
}

#[derive(Debug, Clone, PartialEq)]
struct LAtom {
    pred: u32,
    args: Vec<LTerm>,
}

#[derive(Debug, Clone, PartialEq)]
enum LExpr {
    Num(f64),
    Fl(u32, Vec<LTerm>),
    Bin(BinOp, Box<LExpr>, Box<LExpr>),
    Neg(Box<LExpr>),
}

#[derive(Debug, Clone, PartialEq)]
enum Lit {
    Pos(LAtom),
    Neg(LAtom),
    Eq(LTerm, LTerm),
    Neq(LTerm, LTerm),
    Num(CmpOp, LExpr, LExpr),
}

/// A formula in negation normal form.
#[derive(Debug, Clone)]
enum F {
    True,
    False,
    Lit(Lit),
    And(Vec<F>),
    Or(Vec<F>),
}

#[derive(Debug, Clone)]
enum ELit {
    Add(LAtom),
    Del(LAtom),
    Num(AssignOp, u32, Vec<LTerm>, LExpr),
}

/// One literal effect, under `forall` variables and a `when` condition (in DNF).
#[derive(Debug, Clone)]
struct SimpleEff {
    qvars: Vec<u32>,
    when: Vec<Vec<Lit>>,
    lit: ELit,
}

/// The objects a variable may take.
#[derive(Debug, Clone)]
struct VarDom {
    list: Vec<u32>,
    mask: Vec<bool>,
}

struct Schema {
    name: String,
    n_params: usize,
    vars: Vec<VarDom>,
    /// Variables bound by the precondition (parameters and existential witnesses).
    n_pre_vars: usize,
    variants: Vec<Vec<Lit>>,
    effects: Vec<SimpleEff>,
}

#[derive(Default)]
struct Relation {
    tuples: Vec<Box<[u32]>>,
    set: HashSet<Box<[u32]>>,
    by_arg: Vec<HashMap<u32, Vec<u32>>>,
}

impl Relation {
    fn insert(&mut self, t: &[u32]) -> bool {
        if self.set.contains(t) {
            return false;
        }
        if self.by_arg.len() < t.len() {
            self.by_arg.resize_with(t.len(), HashMap::new);
        }
        let idx = self.tuples.len() as u32;
        for (i, &o) in t.iter().enumerate() {
            self.by_arg[i].entry(o).or_default().push(idx);
        }
        let b: Box<[u32]> = t.into();
        self.set.insert(b.clone());
        self.tuples.push(b);
        true
    }
}

struct Grounder<'a> {
    domain: &'a Domain,
    objects: Vec<String>,
    obj_index: HashMap<String, u32>,
    type_members: HashMap<String, Vec<u32>>,
    preds: HashMap<String, u32>,
    funcs: HashMap<String, u32>,
    fluent_pred: Vec<bool>,
    fluent_func: Vec<bool>,
    total_cost: Option<u32>,
    static_values: HashMap<(u32, Box<[u32]>), f64>,
    rels: Vec<Relation>,
}

/// Ground a domain and problem into a task.
pub fn ground(domain: &Domain, problem: &Problem) -> Result<Task, PlanError> {
    let mut g = Grounder::new(domain, problem);
    let mut schemas = Vec::new();
    for a in &domain.actions {
        schemas.push(g.compile(a)?);
    }
    let found = g.reach(&schemas)?;
    g.build(problem, &schemas, &found)
}

impl<'a> Grounder<'a> {
    fn new(domain: &'a Domain, problem: &Problem) -> Self {
        let mut objects = Vec::new();
        let mut obj_index = HashMap::new();
        let mut type_members: HashMap<String, Vec<u32>> = HashMap::new();
        for o in domain.constants.iter().chain(&problem.objects) {
            if obj_index.contains_key(&o.name) {
                continue;
            }
            let id = objects.len() as u32;
            objects.push(o.name.clone());
            obj_index.insert(o.name.clone(), id);
            let mut seen = HashSet::new();
            for t in &o.types {
                let mut cur = t.clone();
                // Walk up to `object`, recording membership in each ancestor.
                while seen.insert(cur.clone()) {
                    type_members.entry(cur.clone()).or_default().push(id);
                    match domain.types.iter().find(|(n, _)| *n == cur) {
                        Some((_, p)) => cur = p.clone(),
                        None => break,
                    }
                }
            }
            if seen.insert("object".into()) {
                type_members.entry("object".into()).or_default().push(id);
            }
        }
        let preds: HashMap<String, u32> = domain
            .predicates
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.clone(), i as u32))
            .collect();
        let funcs: HashMap<String, u32> = domain
            .functions
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.clone(), i as u32))
            .collect();
        let mut fluent_pred = vec![false; preds.len()];
        let mut fluent_func = vec![false; funcs.len()];
        for a in &domain.actions {
            mark_fluents(
                &a.effect,
                &preds,
                &funcs,
                &mut fluent_pred,
                &mut fluent_func,
            );
        }
        let uses_total_cost = problem.metric.as_ref().is_some_and(
            |m| matches!(&m.expr, Expr::Fluent(f, a) if f == "total-cost" && a.is_empty()),
        );
        let total_cost = funcs.get("total-cost").copied().filter(|_| uses_total_cost);
        let mut g = Grounder {
            domain,
            objects,
            obj_index,
            type_members,
            preds,
            funcs,
            fluent_pred,
            fluent_func,
            total_cost,
            static_values: HashMap::new(),
            rels: Vec::new(),
        };
        g.rels.resize_with(g.preds.len(), Relation::default);
        for atom in &problem.init {
            if let (Some(&p), Some(args)) = (g.preds.get(&atom.pred), g.obj_ids(&atom.args)) {
                g.rels[p as usize].insert(&args);
            }
        }
        for (atom, v) in &problem.init_values {
            if let (Some(&f), Some(args)) = (g.funcs.get(&atom.pred), g.obj_ids(&atom.args)) {
                g.static_values.insert((f, args.into()), *v);
            }
        }
        g
    }

    fn obj_ids(&self, names: &[String]) -> Option<Vec<u32>> {
        names
            .iter()
            .map(|n| self.obj_index.get(n).copied())
            .collect()
    }

    fn members(&self, types: &[String]) -> Vec<u32> {
        let mut out: Vec<u32> = types
            .iter()
            .flat_map(|t| self.type_members.get(t).cloned().unwrap_or_default())
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    fn dom(&self, types: &[String]) -> VarDom {
        let list = self.members(types);
        let mut mask = vec![false; self.objects.len()];
        for &o in &list {
            mask[o as usize] = true;
        }
        VarDom { list, mask }
    }

    // ---- compiling schemas -------------------------------------------------------------

    fn compile(&self, a: &ast::Action) -> Result<Schema, PlanError> {
        let mut vars: Vec<VarDom> = a.params.iter().map(|p| self.dom(&p.types)).collect();
        let mut env: Vec<(String, LTerm)> = a
            .params
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.clone(), LTerm::Var(i as u32)))
            .collect();
        let pre = self.formula(&a.precondition, &mut env, &mut vars, false, false, &a.name)?;
        let variants = dnf(pre, &a.name)?;
        let n_pre_vars = vars.len();
        let mut effects = Vec::new();
        self.effects(
            &a.effect,
            &mut env,
            &mut vars,
            &mut Vec::new(),
            &F::True,
            &mut effects,
            &a.name,
        )?;
        Ok(Schema {
            name: a.name.clone(),
            n_params: a.params.len(),
            vars,
            n_pre_vars,
            variants,
            effects,
        })
    }

    fn term(&self, t: &Term, env: &[(String, LTerm)]) -> LTerm {
        match t {
            Term::Var(v) => env
                .iter()
                .rev()
                .find(|(n, _)| n == v)
                .map_or(LTerm::Obj(0), |(_, t)| *t),
            Term::Const(c) => LTerm::Obj(self.obj_index.get(c).copied().unwrap_or(0)),
        }
    }

    fn latom(&self, a: &ast::Atom, env: &[(String, LTerm)]) -> LAtom {
        LAtom {
            pred: self.preds.get(&a.pred).copied().unwrap_or(0),
            args: a.args.iter().map(|t| self.term(t, env)).collect(),
        }
    }

    fn lexpr(&self, e: &Expr, env: &[(String, LTerm)]) -> LExpr {
        match e {
            Expr::Num(n) => LExpr::Num(*n),
            Expr::Fluent(f, args) => LExpr::Fl(
                self.funcs.get(f).copied().unwrap_or(0),
                args.iter().map(|t| self.term(t, env)).collect(),
            ),
            Expr::Bin(op, a, b) => LExpr::Bin(
                *op,
                Box::new(self.lexpr(a, env)),
                Box::new(self.lexpr(b, env)),
            ),
            Expr::Neg(a) => LExpr::Neg(Box::new(self.lexpr(a, env))),
        }
    }

    /// Convert a condition to NNF. `neg` flips polarity; universal quantifiers (and existential
    /// ones when `expand_exists`) are expanded over their objects, other existentials get fresh
    /// variables.
    #[allow(clippy::too_many_arguments)]
    fn formula(
        &self,
        c: &Cond,
        env: &mut Vec<(String, LTerm)>,
        vars: &mut Vec<VarDom>,
        neg: bool,
        expand_exists: bool,
        action: &str,
    ) -> Result<F, PlanError> {
        Ok(match c {
            Cond::True => {
                if neg {
                    F::False
                } else {
                    F::True
                }
            }
            Cond::Atom(a) => {
                let l = self.latom(a, env);
                F::Lit(if neg { Lit::Neg(l) } else { Lit::Pos(l) })
            }
            Cond::Equal(a, b) => {
                let (a, b) = (self.term(a, env), self.term(b, env));
                F::Lit(if neg { Lit::Neq(a, b) } else { Lit::Eq(a, b) })
            }
            Cond::Not(inner) => self.formula(inner, env, vars, !neg, expand_exists, action)?,
            Cond::And(cs) | Cond::Or(cs) => {
                let parts = cs
                    .iter()
                    .map(|c| self.formula(c, env, vars, neg, expand_exists, action))
                    .collect::<Result<Vec<_>, _>>()?;
                if matches!(c, Cond::And(_)) != neg {
                    F::And(parts)
                } else {
                    F::Or(parts)
                }
            }
            Cond::Imply(a, b) => {
                let na = self.formula(a, env, vars, !neg, expand_exists, action)?;
                let b = self.formula(b, env, vars, neg, expand_exists, action)?;
                if neg {
                    F::And(vec![na, b])
                } else {
                    F::Or(vec![na, b])
                }
            }
            Cond::Exists(qs, body) | Cond::Forall(qs, body) => {
                let universal = matches!(c, Cond::Forall(..)) != neg;
                if universal || expand_exists {
                    let parts = self.expand(
                        qs,
                        env,
                        |g, env| g.formula(body, env, vars, neg, expand_exists, action),
                        action,
                    )?;
                    if universal {
                        F::And(parts)
                    } else {
                        F::Or(parts)
                    }
                } else {
                    let before = env.len();
                    for q in qs {
                        env.push((q.name.clone(), LTerm::Var(vars.len() as u32)));
                        vars.push(self.dom(&q.types));
                    }
                    let f = self.formula(body, env, vars, neg, expand_exists, action);
                    env.truncate(before);
                    f?
                }
            }
            Cond::Compare(op, a, b) => {
                let (a, b) = (self.lexpr(a, env), self.lexpr(b, env));
                if !neg {
                    F::Lit(Lit::Num(*op, a, b))
                } else {
                    match op {
                        CmpOp::Lt => F::Lit(Lit::Num(CmpOp::Ge, a, b)),
                        CmpOp::Le => F::Lit(Lit::Num(CmpOp::Gt, a, b)),
                        CmpOp::Ge => F::Lit(Lit::Num(CmpOp::Lt, a, b)),
                        CmpOp::Gt => F::Lit(Lit::Num(CmpOp::Le, a, b)),
                        CmpOp::Eq => F::Or(vec![
                            F::Lit(Lit::Num(CmpOp::Lt, a.clone(), b.clone())),
                            F::Lit(Lit::Num(CmpOp::Gt, a, b)),
                        ]),
                    }
                }
            }
        })
    }

    /// Call `body` once per binding of `qs` to objects, with the binding in `env`.
    fn expand<T>(
        &self,
        qs: &[ast::TypedName],
        env: &mut Vec<(String, LTerm)>,
        mut body: impl FnMut(&Self, &mut Vec<(String, LTerm)>) -> Result<T, PlanError>,
        action: &str,
    ) -> Result<Vec<T>, PlanError> {
        let doms: Vec<Vec<u32>> = qs.iter().map(|q| self.members(&q.types)).collect();
        let total: usize = doms.iter().map(Vec::len).product();
        if total > 1_000_000 {
            return Err(PlanError::Grounding {
                action: action.into(),
                message: format!("a quantifier expands to {total} bindings"),
            });
        }
        let mut out = Vec::new();
        let mut idx = vec![0usize; qs.len()];
        if doms.iter().any(Vec::is_empty) {
            return Ok(out);
        }
        loop {
            let before = env.len();
            for (q, (d, &i)) in qs.iter().zip(doms.iter().zip(&idx)) {
                env.push((q.name.clone(), LTerm::Obj(d[i])));
            }
            let r = body(self, env);
            env.truncate(before);
            out.push(r?);
            // Odometer increment over the domains.
            let mut k = qs.len();
            loop {
                if k == 0 {
                    return Ok(out);
                }
                k -= 1;
                idx[k] += 1;
                if idx[k] < doms[k].len() {
                    break;
                }
                idx[k] = 0;
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn effects(
        &self,
        e: &Effect,
        env: &mut Vec<(String, LTerm)>,
        vars: &mut Vec<VarDom>,
        qvars: &mut Vec<u32>,
        when: &F,
        out: &mut Vec<SimpleEff>,
        action: &str,
    ) -> Result<(), PlanError> {
        let push =
            |lit: ELit, qvars: &Vec<u32>, out: &mut Vec<SimpleEff>| -> Result<(), PlanError> {
                out.push(SimpleEff {
                    qvars: qvars.clone(),
                    when: dnf(when.clone(), action)?,
                    lit,
                });
                Ok(())
            };
        match e {
            Effect::And(es) => {
                for e in es {
                    self.effects(e, env, vars, qvars, when, out, action)?;
                }
            }
            Effect::Add(a) => push(ELit::Add(self.latom(a, env)), qvars, out)?,
            Effect::Del(a) => push(ELit::Del(self.latom(a, env)), qvars, out)?,
            Effect::Numeric(op, f, args, expr) => {
                let fid = self.funcs.get(f).copied().unwrap_or(0);
                let args = args.iter().map(|t| self.term(t, env)).collect();
                push(ELit::Num(*op, fid, args, self.lexpr(expr, env)), qvars, out)?;
            }
            Effect::Forall(qs, body) => {
                let before = (env.len(), qvars.len());
                for q in qs {
                    let v = vars.len() as u32;
                    env.push((q.name.clone(), LTerm::Var(v)));
                    vars.push(self.dom(&q.types));
                    qvars.push(v);
                }
                let r = self.effects(body, env, vars, qvars, when, out, action);
                env.truncate(before.0);
                qvars.truncate(before.1);
                r?;
            }
            Effect::When(c, body) => {
                let f = self.formula(c, env, vars, false, true, action)?;
                let both = F::And(vec![when.clone(), f]);
                self.effects(body, env, vars, qvars, &both, out, action)?;
            }
        }
        Ok(())
    }

    // ---- reachability ------------------------------------------------------------------

    /// Relaxed reachability fixpoint; returns the reached bindings of each schema variant.
    fn reach(&mut self, schemas: &[Schema]) -> Result<Vec<Reached>, PlanError> {
        let mut seen: HashSet<Reached> = HashSet::new();
        let mut found = Vec::new();
        let mut first = true;
        loop {
            let mut changed = false;
            for (si, s) in schemas.iter().enumerate() {
                for (vi, lits) in s.variants.iter().enumerate() {
                    let dynamic = lits
                        .iter()
                        .any(|l| matches!(l, Lit::Pos(a) if self.fluent_pred[a.pred as usize]));
                    if !first && !dynamic {
                        continue;
                    }
                    let mut batch = Vec::new();
                    self.bindings(s, lits, &mut |b| batch.push(b.to_vec().into_boxed_slice()));
                    for b in batch {
                        let key = (si as u32, vi as u32, b);
                        if seen.contains(&key) {
                            continue;
                        }
                        changed |= self.add_effects(s, &key.2);
                        seen.insert(key.clone());
                        found.push(key);
                        if found.len() > ACTION_LIMIT {
                            return Err(PlanError::Grounding {
                                action: s.name.clone(),
                                message: format!(
                                    "more than {ACTION_LIMIT} reachable ground actions"
                                ),
                            });
                        }
                    }
                }
            }
            first = false;
            if !changed {
                return Ok(found);
            }
        }
    }

    /// Insert every add effect of a binding (conditions ignored: an over-approximation).
    fn add_effects(&mut self, s: &Schema, binding: &[u32]) -> bool {
        let mut changed = false;
        let mut b = binding.to_vec();
        b.resize(s.vars.len(), UNBOUND);
        for e in &s.effects {
            let ELit::Add(atom) = &e.lit else { continue };
            for_each_assignment(&e.qvars, &s.vars, &mut b, &mut |b| {
                if let Some(t) = subst_args(&atom.args, b) {
                    changed |= self.rels[atom.pred as usize].insert(&t);
                }
            });
        }
        changed
    }

    /// Enumerate bindings of the precondition variables satisfying the relaxed precondition.
    fn bindings(&self, s: &Schema, lits: &[Lit], emit: &mut dyn FnMut(&[u32])) {
        let atoms: Vec<&LAtom> = lits
            .iter()
            .filter_map(|l| if let Lit::Pos(a) = l { Some(a) } else { None })
            .collect();
        let mut binding = vec![UNBOUND; s.n_pre_vars];
        let mut remaining: Vec<usize> = (0..atoms.len()).collect();
        self.join(s, lits, &atoms, &mut remaining, &mut binding, emit);
    }

    fn join(
        &self,
        s: &Schema,
        lits: &[Lit],
        atoms: &[&LAtom],
        remaining: &mut Vec<usize>,
        binding: &mut Vec<u32>,
        emit: &mut dyn FnMut(&[u32]),
    ) {
        if remaining.is_empty() {
            self.finish(s, lits, binding, emit);
            return;
        }
        // Most-constrained atom first: most known arguments, then smallest relation.
        let known = |a: &LAtom, b: &[u32]| {
            a.args
                .iter()
                .filter(|t| match t {
                    LTerm::Obj(_) => true,
                    LTerm::Var(v) => b[*v as usize] != UNBOUND,
                })
                .count()
        };
        let (ri, _) = remaining
            .iter()
            .enumerate()
            .map(|(ri, &ai)| {
                let a = atoms[ai];
                (
                    ri,
                    (
                        known(a, binding),
                        usize::MAX - self.rels[a.pred as usize].tuples.len(),
                    ),
                )
            })
            .max_by_key(|&(_, k)| k)
            .unwrap_or((0, (0, 0)));
        let ai = remaining.swap_remove(ri);
        let atom = atoms[ai];
        let rel = &self.rels[atom.pred as usize];
        let value = |t: &LTerm, b: &[u32]| match t {
            LTerm::Obj(o) => Some(*o),
            LTerm::Var(v) => Some(b[*v as usize]).filter(|&x| x != UNBOUND),
        };
        let mut best: Option<&Vec<u32>> = None;
        let mut empty = false;
        for (i, t) in atom.args.iter().enumerate() {
            if let Some(o) = value(t, binding) {
                match rel.by_arg.get(i).and_then(|m| m.get(&o)) {
                    Some(list) => {
                        if best.is_none_or(|b| list.len() < b.len()) {
                            best = Some(list);
                        }
                    }
                    None => empty = true,
                }
            }
        }
        if !empty {
            let all: Vec<u32>;
            let candidates: &[u32] = match best {
                Some(l) => l,
                None => {
                    all = (0..rel.tuples.len() as u32).collect();
                    &all
                }
            };
            let mut newly = Vec::new();
            for &ti in candidates {
                let tuple = &rel.tuples[ti as usize];
                newly.clear();
                let mut ok = true;
                for (t, &o) in atom.args.iter().zip(tuple.iter()) {
                    match t {
                        LTerm::Obj(c) => ok = *c == o,
                        LTerm::Var(v) => {
                            let slot = &mut binding[*v as usize];
                            if *slot == UNBOUND {
                                if s.vars[*v as usize].mask[o as usize] {
                                    *slot = o;
                                    newly.push(*v);
                                } else {
                                    ok = false;
                                }
                            } else {
                                ok = *slot == o;
                            }
                        }
                    }
                    if !ok {
                        break;
                    }
                }
                if ok {
                    self.join(s, lits, atoms, remaining, binding, emit);
                }
                for &v in &newly {
                    binding[v as usize] = UNBOUND;
                }
            }
        }
        remaining.push(ai);
        let last = remaining.len() - 1;
        remaining.swap(ri, last);
    }

    /// Bind what equalities determine, enumerate free variables, check the other literals.
    fn finish(
        &self,
        s: &Schema,
        lits: &[Lit],
        binding: &mut Vec<u32>,
        emit: &mut dyn FnMut(&[u32]),
    ) {
        let mut newly = Vec::new();
        for l in lits {
            if let Lit::Eq(LTerm::Var(a), b) | Lit::Eq(b, LTerm::Var(a)) = l {
                let bv = match b {
                    LTerm::Obj(o) => *o,
                    LTerm::Var(v) => binding[*v as usize],
                };
                if binding[*a as usize] == UNBOUND
                    && bv != UNBOUND
                    && s.vars[*a as usize].mask[bv as usize]
                {
                    binding[*a as usize] = bv;
                    newly.push(*a);
                }
            }
        }
        let free: Vec<u32> = (0..s.n_pre_vars as u32)
            .filter(|&v| binding[v as usize] == UNBOUND)
            .collect();
        for_each_assignment(&free, &s.vars, binding, &mut |b| {
            if lits.iter().all(|l| self.relaxed_holds(l, b)) {
                emit(b);
            }
        });
        for v in newly {
            binding[v as usize] = UNBOUND;
        }
    }

    /// Whether a literal can hold in the relaxation (only static facts and values decide).
    fn relaxed_holds(&self, l: &Lit, b: &[u32]) -> bool {
        let val = |t: &LTerm| match t {
            LTerm::Obj(o) => *o,
            LTerm::Var(v) => b[*v as usize],
        };
        match l {
            Lit::Pos(_) => true,
            Lit::Neg(a) => {
                if self.fluent_pred[a.pred as usize] {
                    return true;
                }
                subst_args(&a.args, b)
                    .is_none_or(|t| !self.rels[a.pred as usize].set.contains(&t[..]))
            }
            Lit::Eq(x, y) => val(x) == val(y),
            Lit::Neq(x, y) => val(x) != val(y),
            Lit::Num(op, x, y) => match (self.static_eval(x, b), self.static_eval(y, b)) {
                (Some(x), Some(y)) => op.holds(x, y),
                _ => true,
            },
        }
    }

    /// Value of an expression built only from static fluents; `None` if it has changing ones.
    fn static_eval(&self, e: &LExpr, b: &[u32]) -> Option<f64> {
        Some(match e {
            LExpr::Num(n) => *n,
            LExpr::Fl(f, args) => {
                if self.fluent_func[*f as usize] || Some(*f) == self.total_cost {
                    return None;
                }
                let t = subst_args(args, b)?;
                self.static_values
                    .get(&(*f, t.into_boxed_slice()))
                    .copied()
                    .unwrap_or(f64::NAN)
            }
            LExpr::Neg(a) => -self.static_eval(a, b)?,
            LExpr::Bin(op, a, c) => {
                let (a, c) = (self.static_eval(a, b)?, self.static_eval(c, b)?);
                match op {
                    BinOp::Add => a + c,
                    BinOp::Sub => a - c,
                    BinOp::Mul => a * c,
                    BinOp::Div => a / c,
                }
            }
        })
    }

    // ---- building the task -------------------------------------------------------------

    fn build(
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

fn subst_args(args: &[LTerm], b: &[u32]) -> Option<Vec<u32>> {
    args.iter()
        .map(|t| match t {
            LTerm::Obj(o) => Some(*o),
            LTerm::Var(v) => b.get(*v as usize).copied().filter(|&x| x != UNBOUND),
        })
        .collect()
}

/// Call `f` for every assignment of `vars` (indices into `binding`) to their domains.
fn for_each_assignment(
    vars: &[u32],
    doms: &[VarDom],
    binding: &mut Vec<u32>,
    f: &mut dyn FnMut(&[u32]),
) {
    match vars.split_first() {
        None => f(binding),
        Some((&v, rest)) => {
            for &o in &doms[v as usize].list {
                binding[v as usize] = o;
                for_each_assignment(rest, doms, binding, f);
            }
            binding[v as usize] = UNBOUND;
        }
    }
}

fn dnf(f: F, action: &str) -> Result<Vec<Vec<Lit>>, PlanError> {
    let too_big = || PlanError::Grounding {
        action: action.into(),
        message: format!("a condition has more than {DNF_LIMIT} disjuncts"),
    };
    Ok(match f {
        F::True => vec![Vec::new()],
        F::False => Vec::new(),
        F::Lit(l) => vec![vec![l]],
        F::Or(parts) => {
            let mut out = Vec::new();
            for p in parts {
                out.extend(dnf(p, action)?);
                if out.len() > DNF_LIMIT {
                    return Err(too_big());
                }
            }
            out
        }
        F::And(parts) => {
            let mut acc: Vec<Vec<Lit>> = vec![Vec::new()];
            for p in parts {
                let d = dnf(p, action)?;
                if d.len() == 1 {
                    for a in &mut acc {
                        a.extend(d[0].iter().cloned());
                    }
                    continue;
                }
                let mut next = Vec::new();
                for a in &acc {
                    for x in &d {
                        let mut c = a.clone();
                        c.extend(x.iter().cloned());
                        next.push(c);
                    }
                }
                if next.len() > DNF_LIMIT {
                    return Err(too_big());
                }
                acc = next;
            }
            acc
        }
    })
}

fn mark_fluents(
    e: &Effect,
    preds: &HashMap<String, u32>,
    funcs: &HashMap<String, u32>,
    fp: &mut [bool],
    ff: &mut [bool],
) {
    match e {
        Effect::And(es) => es
            .iter()
            .for_each(|e| mark_fluents(e, preds, funcs, fp, ff)),
        Effect::Add(a) | Effect::Del(a) => {
            if let Some(&p) = preds.get(&a.pred) {
                fp[p as usize] = true;
            }
        }
        Effect::Forall(_, b) | Effect::When(_, b) => mark_fluents(b, preds, funcs, fp, ff),
        Effect::Numeric(_, f, _, _) => {
            if let Some(&i) = funcs.get(f) {
                ff[i as usize] = true;
            }
        }
    }
}
