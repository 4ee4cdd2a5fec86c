//! Normalising conditions and effects: each action's precondition to negation normal form
//! and then to disjunctive normal form (one schema variant per disjunct), universal
//! quantifiers expanded over their objects, effects flattened to literals under `forall`
//! variables and `when` conditions.

use crate::ast::{self, CmpOp, Cond, Effect, Expr, Term};
use crate::error::PlanError;

use super::lifted::{ELit, F, Grounder, LAtom, LExpr, LTerm, Lit, Schema, SimpleEff, VarDom};

/// Upper bound on disjuncts of one normalised condition.
const DNF_LIMIT: usize = 4096;

impl Grounder<'_> {
    pub(super) fn compile(&self, a: &ast::Action) -> Result<Schema, PlanError> {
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
    pub(super) fn formula(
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
}

pub(super) fn dnf(f: F, action: &str) -> Result<Vec<Vec<Lit>>, PlanError> {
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
