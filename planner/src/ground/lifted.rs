//! The lifted task as the grounder holds it: objects, predicates and functions numbered,
//! conditions and effects over numbered terms, the schemas compiled from the domain's
//! actions, and the facts reached so far.

use std::collections::{HashMap, HashSet};

use crate::ast::{AssignOp, BinOp, CmpOp, Domain, Effect, Expr, Problem};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum LTerm {
    Var(u32),
    Obj(u32),
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct LAtom {
    pub(super) pred: u32,
    pub(super) args: Vec<LTerm>,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum LExpr {
    Num(f64),
    Fl(u32, Vec<LTerm>),
    Bin(BinOp, Box<LExpr>, Box<LExpr>),
    Neg(Box<LExpr>),
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Lit {
    Pos(LAtom),
    Neg(LAtom),
    Eq(LTerm, LTerm),
    Neq(LTerm, LTerm),
    Num(CmpOp, LExpr, LExpr),
}

/// A formula in negation normal form.
#[derive(Debug, Clone)]
pub(super) enum F {
    True,
    False,
    Lit(Lit),
    And(Vec<F>),
    Or(Vec<F>),
}

#[derive(Debug, Clone)]
pub(super) enum ELit {
    Add(LAtom),
    Del(LAtom),
    Num(AssignOp, u32, Vec<LTerm>, LExpr),
}

/// One literal effect, under `forall` variables and a `when` condition (in DNF).
#[derive(Debug, Clone)]
pub(super) struct SimpleEff {
    pub(super) qvars: Vec<u32>,
    pub(super) when: Vec<Vec<Lit>>,
    pub(super) lit: ELit,
}

/// The objects a variable may take.
#[derive(Debug, Clone)]
pub(super) struct VarDom {
    pub(super) list: Vec<u32>,
    pub(super) mask: Vec<bool>,
}

pub(super) struct Schema {
    pub(super) name: String,
    pub(super) n_params: usize,
    pub(super) vars: Vec<VarDom>,
    /// Variables bound by the precondition (parameters and existential witnesses).
    pub(super) n_pre_vars: usize,
    pub(super) variants: Vec<Vec<Lit>>,
    pub(super) effects: Vec<SimpleEff>,
}

#[derive(Default)]
pub(super) struct Relation {
    pub(super) tuples: Vec<Box<[u32]>>,
    pub(super) set: HashSet<Box<[u32]>>,
    pub(super) by_arg: Vec<HashMap<u32, Vec<u32>>>,
}

impl Relation {
    pub(super) fn insert(&mut self, t: &[u32]) -> bool {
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

pub(super) struct Grounder<'a> {
    pub(super) domain: &'a Domain,
    pub(super) objects: Vec<String>,
    pub(super) obj_index: HashMap<String, u32>,
    pub(super) type_members: HashMap<String, Vec<u32>>,
    pub(super) preds: HashMap<String, u32>,
    pub(super) funcs: HashMap<String, u32>,
    pub(super) fluent_pred: Vec<bool>,
    pub(super) fluent_func: Vec<bool>,
    pub(super) total_cost: Option<u32>,
    pub(super) static_values: HashMap<(u32, Box<[u32]>), f64>,
    pub(super) rels: Vec<Relation>,
}

impl<'a> Grounder<'a> {
    pub(super) fn new(domain: &'a Domain, problem: &Problem) -> Self {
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

    pub(super) fn obj_ids(&self, names: &[String]) -> Option<Vec<u32>> {
        names
            .iter()
            .map(|n| self.obj_index.get(n).copied())
            .collect()
    }

    pub(super) fn members(&self, types: &[String]) -> Vec<u32> {
        let mut out: Vec<u32> = types
            .iter()
            .flat_map(|t| self.type_members.get(t).cloned().unwrap_or_default())
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    pub(super) fn dom(&self, types: &[String]) -> VarDom {
        let list = self.members(types);
        let mut mask = vec![false; self.objects.len()];
        for &o in &list {
            mask[o as usize] = true;
        }
        VarDom { list, mask }
    }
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
