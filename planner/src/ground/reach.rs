//! Relaxed reachability: the fixpoint of every schema variant's bindings against the facts
//! reached so far, delete effects and changing numeric conditions ignored.

use std::collections::HashSet;

use crate::ast::BinOp;
use crate::error::PlanError;

use super::lifted::{ELit, Grounder, LAtom, LExpr, LTerm, Lit, Schema};
use super::{Reached, UNBOUND, for_each_assignment, subst_args};

/// Upper bound on ground actions.
const ACTION_LIMIT: usize = 5_000_000;

impl Grounder<'_> {
    /// Relaxed reachability fixpoint; returns the reached bindings of each schema variant.
    pub(super) fn reach(&mut self, schemas: &[Schema]) -> Result<Vec<Reached>, PlanError> {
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
    pub(super) fn relaxed_holds(&self, l: &Lit, b: &[u32]) -> bool {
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
}
