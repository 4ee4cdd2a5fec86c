//! The built-in plan validator: it simulates the plan on the lifted domain (not on the grounded
//! task, so grounding bugs cannot hide) and reports the first step that fails and why.

use std::collections::{HashMap, HashSet};
use std::fmt;

use crate::ast::{AssignOp, BinOp, Cond, Domain, Effect, Expr, Problem, Term, TypedName};
use crate::plan_format::Plan;

/// Why a plan is not valid.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// A step names an action the domain does not have.
    UnknownAction {
        /// 1-based step number.
        step: usize,
        /// The step as written.
        text: String,
    },
    /// A step has the wrong number of arguments.
    Arity {
        /// 1-based step number.
        step: usize,
        /// The step as written.
        text: String,
        /// Parameters of the action.
        expected: usize,
    },
    /// A step names an object the problem does not have, or one of the wrong type.
    BadArgument {
        /// 1-based step number.
        step: usize,
        /// The step as written.
        text: String,
        /// What is wrong with which argument.
        detail: String,
    },
    /// A precondition is false where the step is applied.
    Precondition {
        /// 1-based step number.
        step: usize,
        /// The step as written.
        text: String,
        /// The failing part of the precondition, instantiated.
        condition: String,
    },
    /// A step reads or changes a fluent that has no value.
    Undefined {
        /// 1-based step number.
        step: usize,
        /// The step as written.
        text: String,
        /// The fluent.
        fluent: String,
    },
    /// All steps apply but the goal does not hold at the end.
    Goal {
        /// The failing part of the goal.
        condition: String,
    },
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::UnknownAction { step, text } => {
                write!(f, "step {step} {text}: no such action in the domain")
            }
            Failure::Arity {
                step,
                text,
                expected,
            } => write!(
                f,
                "step {step} {text}: the action takes {expected} argument(s)"
            ),
            Failure::BadArgument { step, text, detail } => {
                write!(f, "step {step} {text}: {detail}")
            }
            Failure::Precondition {
                step,
                text,
                condition,
            } => {
                write!(
                    f,
                    "step {step} {text}: precondition {condition} does not hold"
                )
            }
            Failure::Undefined { step, text, fluent } => {
                write!(f, "step {step} {text}: fluent {fluent} has no value")
            }
            Failure::Goal { condition } => {
                write!(f, "the plan ends with goal {condition} unsatisfied")
            }
        }
    }
}

/// The verdict on a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationReport {
    /// Steps applied before the failure (all of them when the goal is the problem or none).
    pub steps_applied: usize,
    /// The first failure, if any.
    pub failure: Option<Failure>,
    /// The metric's value at the end (the plan length when there is no metric).
    pub metric: Option<f64>,
}

impl ValidationReport {
    /// Whether the plan is valid.
    pub fn is_valid(&self) -> bool {
        self.failure.is_none()
    }
}

type Env = Vec<(String, String)>;

struct World<'a> {
    domain: &'a Domain,
    objects: HashMap<String, Vec<String>>,
    by_type: HashMap<String, Vec<String>>,
    atoms: HashSet<(String, Vec<String>)>,
    values: HashMap<(String, Vec<String>), f64>,
}

/// Check a plan against a domain and problem.
pub fn validate(domain: &Domain, problem: &Problem, plan: &Plan) -> ValidationReport {
    let mut w = World::new(domain, problem);
    for (i, step) in plan.steps.iter().enumerate() {
        let n = i + 1;
        let text = step.display();
        let report = |failure| ValidationReport {
            steps_applied: i,
            failure: Some(failure),
            metric: None,
        };
        let Some(action) = domain.action(&step.name) else {
            return report(Failure::UnknownAction { step: n, text });
        };
        if action.params.len() != step.args.len() {
            return report(Failure::Arity {
                step: n,
                text,
                expected: action.params.len(),
            });
        }
        let mut env: Env = Vec::new();
        for (p, a) in action.params.iter().zip(&step.args) {
            if let Err(detail) = w.check_object(a, p) {
                return report(Failure::BadArgument {
                    step: n,
                    text,
                    detail,
                });
            }
            env.push((p.name.clone(), a.clone()));
        }
        match w.failing(&action.precondition, &mut env) {
            Ok(None) => {}
            Ok(Some(condition)) => {
                return report(Failure::Precondition {
                    step: n,
                    text,
                    condition,
                });
            }
            Err(fluent) => {
                return report(Failure::Undefined {
                    step: n,
                    text,
                    fluent,
                });
            }
        }
        if let Err(fluent) = w.apply(&action.effect, &mut env) {
            return report(Failure::Undefined {
                step: n,
                text,
                fluent,
            });
        }
    }
    let n = plan.steps.len();
    let metric = match &problem.metric {
        Some(m) => w.eval(&m.expr, &Vec::new()).ok(),
        None => Some(n as f64),
    };
    match w.failing(&problem.goal, &mut Vec::new()) {
        Ok(None) => ValidationReport {
            steps_applied: n,
            failure: None,
            metric,
        },
        Ok(Some(condition)) => ValidationReport {
            steps_applied: n,
            failure: Some(Failure::Goal { condition }),
            metric,
        },
        Err(fluent) => ValidationReport {
            steps_applied: n,
            failure: Some(Failure::Goal {
                condition: format!("(reads {fluent}, which has no value)"),
            }),
            metric,
        },
    }
}

fn show_atom(pred: &str, args: &[String]) -> String {
    if args.is_empty() {
        format!("({pred})")
    } else {
        format!("({pred} {})", args.join(" "))
    }
}

impl<'a> World<'a> {
    fn new(domain: &'a Domain, problem: &Problem) -> Self {
        let mut objects = HashMap::new();
        let mut by_type: HashMap<String, Vec<String>> = HashMap::new();
        for o in domain.constants.iter().chain(&problem.objects) {
            objects.insert(o.name.clone(), o.types.clone());
        }
        let mut names: Vec<&String> = objects.keys().collect();
        names.sort();
        for name in names {
            for t in std::iter::once("object").chain(domain.types.iter().map(|(n, _)| n.as_str())) {
                if objects[name].iter().any(|ot| domain.is_subtype(ot, t)) {
                    by_type.entry(t.to_string()).or_default().push(name.clone());
                }
            }
        }
        let atoms = problem
            .init
            .iter()
            .map(|a| (a.pred.clone(), a.args.clone()))
            .collect();
        let mut values: HashMap<(String, Vec<String>), f64> = problem
            .init_values
            .iter()
            .map(|(a, v)| ((a.pred.clone(), a.args.clone()), *v))
            .collect();
        // `total-cost` starts at 0 when the problem does not say otherwise, as planners assume.
        if domain.function("total-cost").is_some() {
            values
                .entry(("total-cost".into(), Vec::new()))
                .or_insert(0.0);
        }
        World {
            domain,
            objects,
            by_type,
            atoms,
            values,
        }
    }

    fn check_object(&self, name: &str, param: &TypedName) -> Result<(), String> {
        let types = self
            .objects
            .get(name)
            .ok_or_else(|| format!("unknown object `{name}`"))?;
        if types
            .iter()
            .any(|t| param.types.iter().any(|p| self.domain.is_subtype(t, p)))
        {
            Ok(())
        } else {
            Err(format!(
                "`{name}` is a {}, but {} must be {}",
                types.join("|"),
                param.name,
                param.types.join("|")
            ))
        }
    }

    fn term(&self, t: &Term, env: &Env) -> String {
        match t {
            Term::Const(c) => c.clone(),
            Term::Var(v) => env
                .iter()
                .rev()
                .find(|(n, _)| n == v)
                .map_or_else(|| v.clone(), |(_, o)| o.clone()),
        }
    }

    fn args(&self, ts: &[Term], env: &Env) -> Vec<String> {
        ts.iter().map(|t| self.term(t, env)).collect()
    }

    /// Value of an expression; `Err` names a fluent without a value.
    fn eval(&self, e: &Expr, env: &Env) -> Result<f64, String> {
        Ok(match e {
            Expr::Num(n) => *n,
            Expr::Fluent(f, ts) => {
                let args = self.args(ts, env);
                match self.values.get(&(f.clone(), args.clone())) {
                    Some(v) => *v,
                    None => return Err(show_atom(f, &args)),
                }
            }
            Expr::Neg(a) => -self.eval(a, env)?,
            Expr::Bin(op, a, b) => {
                let (a, b) = (self.eval(a, env)?, self.eval(b, env)?);
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                }
            }
        })
    }

    fn show_expr(&self, e: &Expr, env: &Env) -> String {
        match e {
            Expr::Num(n) => format!("{n}"),
            Expr::Fluent(f, ts) => {
                let args = self.args(ts, env);
                let text = show_atom(f, &args);
                match self.values.get(&(f.clone(), args)) {
                    Some(v) => format!("{text}={v}"),
                    None => text,
                }
            }
            Expr::Neg(a) => format!("(- {})", self.show_expr(a, env)),
            Expr::Bin(op, a, b) => {
                let s = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                };
                format!(
                    "({s} {} {})",
                    self.show_expr(a, env),
                    self.show_expr(b, env)
                )
            }
        }
    }

    fn holds(&self, c: &Cond, env: &mut Env) -> Result<bool, String> {
        Ok(self.failing(c, env)?.is_none())
    }

    /// `None` when `c` holds, else the smallest failing part, instantiated.
    fn failing(&self, c: &Cond, env: &mut Env) -> Result<Option<String>, String> {
        Ok(match c {
            Cond::True => None,
            Cond::Atom(a) => {
                let args = self.args(&a.args, env);
                let text = show_atom(&a.pred, &args);
                if self.atoms.contains(&(a.pred.clone(), args)) {
                    None
                } else {
                    Some(text)
                }
            }
            Cond::Equal(a, b) => {
                let (a, b) = (self.term(a, env), self.term(b, env));
                if a == b {
                    None
                } else {
                    Some(format!("(= {a} {b})"))
                }
            }
            Cond::Not(inner) => {
                if self.holds(inner, env)? {
                    Some(format!("(not {})", self.show(inner, env)))
                } else {
                    None
                }
            }
            Cond::And(cs) => {
                for c in cs {
                    if let Some(f) = self.failing(c, env)? {
                        return Ok(Some(f));
                    }
                }
                None
            }
            Cond::Or(cs) => {
                for c in cs {
                    if self.holds(c, env)? {
                        return Ok(None);
                    }
                }
                Some(self.show(c, env))
            }
            Cond::Imply(a, b) => {
                if self.holds(a, env)? {
                    self.failing(b, env)?
                } else {
                    None
                }
            }
            Cond::Exists(vars, body) => {
                let mut found = false;
                self.each_binding(vars, env, &mut |w, env| {
                    if !found && w.holds(body, env)? {
                        found = true;
                    }
                    Ok(())
                })?;
                if found { None } else { Some(self.show(c, env)) }
            }
            Cond::Forall(vars, body) => {
                let mut first = None;
                self.each_binding(vars, env, &mut |w, env| {
                    if first.is_none() {
                        first = w.failing(body, env)?;
                    }
                    Ok(())
                })?;
                first
            }
            Cond::Compare(op, a, b) => {
                let (x, y) = (self.eval(a, env)?, self.eval(b, env)?);
                if op.holds(x, y) {
                    None
                } else {
                    Some(format!(
                        "({} {} {})",
                        op.symbol(),
                        self.show_expr(a, env),
                        self.show_expr(b, env)
                    ))
                }
            }
        })
    }

    fn show(&self, c: &Cond, env: &Env) -> String {
        match c {
            Cond::True => "(and)".into(),
            Cond::Atom(a) => show_atom(&a.pred, &self.args(&a.args, env)),
            Cond::Equal(a, b) => format!("(= {} {})", self.term(a, env), self.term(b, env)),
            Cond::Not(i) => format!("(not {})", self.show(i, env)),
            Cond::And(cs) | Cond::Or(cs) => {
                let kw = if matches!(c, Cond::And(_)) {
                    "and"
                } else {
                    "or"
                };
                let parts: Vec<String> = cs.iter().map(|c| self.show(c, env)).collect();
                format!("({kw} {})", parts.join(" "))
            }
            Cond::Imply(a, b) => format!("(imply {} {})", self.show(a, env), self.show(b, env)),
            Cond::Exists(vs, b) | Cond::Forall(vs, b) => {
                let kw = if matches!(c, Cond::Exists(..)) {
                    "exists"
                } else {
                    "forall"
                };
                let names: Vec<&str> = vs.iter().map(|v| v.name.as_str()).collect();
                format!("({kw} ({}) {})", names.join(" "), self.show(b, env))
            }
            Cond::Compare(op, a, b) => format!(
                "({} {} {})",
                op.symbol(),
                self.show_expr(a, env),
                self.show_expr(b, env)
            ),
        }
    }

    fn each_binding(
        &self,
        vars: &[TypedName],
        env: &mut Env,
        f: &mut dyn FnMut(&Self, &mut Env) -> Result<(), String>,
    ) -> Result<(), String> {
        let Some((v, rest)) = vars.split_first() else {
            return f(self, env);
        };
        let mut objs: Vec<&String> = v
            .types
            .iter()
            .flat_map(|t| self.by_type.get(t).into_iter().flatten())
            .collect();
        objs.sort();
        objs.dedup();
        for o in objs {
            env.push((v.name.clone(), o.clone()));
            let r = self.each_binding(rest, env, f);
            env.pop();
            r?;
        }
        Ok(())
    }

    /// Apply an effect: everything is read in the state before, deletes go before adds.
    fn apply(&mut self, e: &Effect, env: &mut Env) -> Result<(), String> {
        let mut adds = Vec::new();
        let mut dels = Vec::new();
        let mut nums = Vec::new();
        self.collect(e, env, &mut adds, &mut dels, &mut nums)?;
        for d in dels {
            self.atoms.remove(&d);
        }
        for a in adds {
            self.atoms.insert(a);
        }
        for (k, v) in nums {
            self.values.insert(k, v);
        }
        Ok(())
    }

    #[allow(clippy::type_complexity)]
    fn collect(
        &self,
        e: &Effect,
        env: &mut Env,
        adds: &mut Vec<(String, Vec<String>)>,
        dels: &mut Vec<(String, Vec<String>)>,
        nums: &mut Vec<((String, Vec<String>), f64)>,
    ) -> Result<(), String> {
        match e {
            Effect::And(es) => {
                for e in es {
                    self.collect(e, env, adds, dels, nums)?;
                }
            }
            Effect::Add(a) => adds.push((a.pred.clone(), self.args(&a.args, env))),
            Effect::Del(a) => dels.push((a.pred.clone(), self.args(&a.args, env))),
            Effect::When(c, body) => {
                if self.holds(c, env)? {
                    self.collect(body, env, adds, dels, nums)?;
                }
            }
            Effect::Forall(vars, body) => {
                self.each_binding(vars, env, &mut |w, env| {
                    w.collect(body, env, adds, dels, nums)
                })?;
            }
            Effect::Numeric(op, f, ts, x) => {
                let key = (f.clone(), self.args(ts, env));
                let v = self.eval(x, env)?;
                let new = match (op, self.values.get(&key)) {
                    (AssignOp::Assign, _) => v,
                    (_, Some(old)) => op.apply(*old, v),
                    (_, None) => return Err(show_atom(&key.0, &key.1)),
                };
                // Several changes of one fluent in one step add up, as the PDDL semantics says.
                match nums.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, acc)) => *acc = op.apply(*acc, v),
                    None => nums.push((key, new)),
                }
            }
        }
        Ok(())
    }
}
