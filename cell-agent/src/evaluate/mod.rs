//! PredicateEvaluation (paper section 4.1): every PDDL predicate is evaluated through its
//! definition in the skill documents. Measurable ISRs become RCC-8 relations per plane and
//! cardinal directions between sensed bodies (`crate::spatial`), observable ISRs are
//! answered by vision, recursive ISRs join their operands (Figure 10's PARAMETER join feeds
//! the list `In-Contact-With(endeffector)` yields into `MatchSKU`), Bound predicates read a
//! SystemConstant a vision action filled, and WorldModel predicates read the facts the
//! execution world model records. Functional predicates compare fluents and SystemConstants.

pub mod bodies;

use std::collections::HashMap;

use futures::future::BoxFuture;
use ontology::skill::basis::{FunctionalPredicate, JoinType, Observable};
use ontology::skill::{
    Arg, ArgValue, Definition, IntermediateStateRelation, IsrKind, Operand, RelationCall,
    SensingTolerance, SkillSet, SpatialExpr, Statement,
};
use wire::msg::{self, PredicateResult, RelationValue, VisionQuery, vision_query::Query};

use ontology::workstation::ObjectClass;

use crate::spatial::{Bands, Relation, SpatialIndex, holds};
use crate::state::{ConstantValue, Ground, WorldState};
use crate::vision::{VisionSource, checked};

/// The truth of one predicate or ISR, with why and what was measured.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Verdict {
    /// Whether it holds.
    pub holds: bool,
    /// Why not, or how it was decided.
    pub reason: String,
    /// The RCC-8 relations measured on the way.
    pub relations: Vec<RelationValue>,
}

impl Verdict {
    fn yes(reason: impl Into<String>) -> Verdict {
        Verdict {
            holds: true,
            reason: reason.into(),
            relations: vec![],
        }
    }
    fn no(reason: impl Into<String>) -> Verdict {
        Verdict {
            holds: false,
            reason: reason.into(),
            relations: vec![],
        }
    }
}

/// Parameter name to object name.
type Env = HashMap<String, String>;

/// Evaluates predicates against one sensed state.
pub struct PredicateEvaluation<'a> {
    skills: &'a SkillSet,
    state: &'a WorldState,
    index: SpatialIndex,
    vision: &'a dyn VisionSource,
    /// The skill set's sensing tolerance, or why it has none (every measurable ISR then
    /// fails with that reason: a guessed band would hide it).
    tolerance: Result<SensingTolerance, String>,
    /// The largest lever of any body, bounding the band of a one-argument ISR's targets.
    widest: f64,
}

impl<'a> PredicateEvaluation<'a> {
    /// An evaluator over `state`'s bodies, deciding measurable ISRs within the sensing
    /// tolerance of the skill set in force (`SkillSet::sensing_tolerance`).
    pub fn new(
        skills: &'a SkillSet,
        state: &'a WorldState,
        vision: &'a dyn VisionSource,
    ) -> Result<Self, crate::spatial::SpatialError> {
        let index = bodies::index(state)?;
        let widest = index.bodies().iter().map(|b| b.lever()).fold(0.0, f64::max);
        Ok(PredicateEvaluation {
            index,
            skills,
            state,
            vision,
            tolerance: skills.sensing_tolerance().map_err(|e| e.to_string()),
            widest,
        })
    }

    /// The bands for relating `a` to `b`: the sensing tolerance at their levers for
    /// boundaries, and the direction band for centres.
    pub fn bands(&self, a: &str, b: &str) -> Result<Bands, String> {
        let t = self.tolerance.as_ref().map_err(String::clone)?;
        let lever = |n: &str| {
            self.index
                .body(n)
                .map(|b| b.lever())
                .map_err(|e| e.to_string())
        };
        Ok(Bands {
            boundary: t.band(lever(a)?, lever(b)?),
            direction: t.direction,
        })
    }

    /// The bands for relating `reference` to whichever body is widest: the bound that a
    /// one-argument ISR's search uses for every target.
    fn bands_for_any(&self, reference: &str) -> Result<Bands, String> {
        let t = self.tolerance.as_ref().map_err(String::clone)?;
        let lever = self
            .index
            .body(reference)
            .map_err(|e| e.to_string())?
            .lever();
        Ok(Bands {
            boundary: t.band(lever, self.widest),
            direction: t.direction,
        })
    }

    /// The spatial index of the sensed bodies.
    pub fn index(&self) -> &SpatialIndex {
        &self.index
    }

    /// A precondition or effect of an action whose parameters are bound by `binding`:
    /// holds when the predicate's truth is what the statement asserts.
    pub async fn statement(&self, st: &Statement, binding: &Env) -> PredicateResult {
        match st {
            Statement::Predicate {
                name, args, assert, ..
            } => {
                let args = resolve_all(args, binding);
                let v = self.predicate(name, &args).await;
                let holds = v.holds == *assert;
                let shown = if *assert {
                    name.clone()
                } else {
                    format!("not {name}")
                };
                PredicateResult {
                    predicate: shown,
                    args,
                    holds,
                    reason: v.reason,
                    relations: v.relations,
                }
            }
            Statement::Functional { op, lhs, rhs, .. } => self.functional(*op, lhs, rhs, binding),
        }
    }

    /// A functional predicate: tests compare; updates (already applied) hold when the
    /// fluent exists and has a numeric value.
    fn functional(
        &self,
        op: FunctionalPredicate,
        lhs: &Operand,
        rhs: &Operand,
        binding: &Env,
    ) -> PredicateResult {
        let (l_name, l) = self.operand(lhs, binding);
        let (r_name, r) = self.operand(rhs, binding);
        let (holds, reason) = match (op, l, r) {
            (_, None, _) => (false, format!("{l_name} has no value")),
            (_, _, None) => (false, format!("{r_name} has no value")),
            (FunctionalPredicate::EqualTo, Some(a), Some(b)) => (
                (a - b).abs() < 1e-9,
                format!("{l_name} = {a}, {r_name} = {b}"),
            ),
            (FunctionalPredicate::GreaterThan, Some(a), Some(b)) => {
                (a > b, format!("{l_name} = {a}, {r_name} = {b}"))
            }
            (FunctionalPredicate::LessThan, Some(a), Some(b)) => {
                (a < b, format!("{l_name} = {a}, {r_name} = {b}"))
            }
            (_, Some(a), Some(_)) => (true, format!("{l_name} is now {a}")),
        };
        PredicateResult {
            predicate: op.as_str().to_string(),
            args: vec![l_name, r_name],
            holds,
            reason,
            relations: vec![],
        }
    }

    /// An operand's ground name and value.
    pub fn operand(&self, o: &Operand, binding: &Env) -> (String, Option<f64>) {
        match o {
            Operand::Number(n) => (n.to_string(), Some(*n)),
            Operand::Function { name, args, .. } => {
                let atom: Ground = (name.clone(), resolve_all(args, binding));
                let constant = self.skills.function(name).and_then(|f| f.constant.clone());
                let shown = format!("({} {})", atom.0, atom.1.join(" "));
                (shown, self.state.fluent(&atom, constant.as_deref()))
            }
        }
    }

    /// A predicate applied to objects.
    pub fn predicate<'b>(&'b self, name: &'b str, args: &'b [String]) -> BoxFuture<'b, Verdict> {
        Box::pin(async move {
            let Some(p) = self.skills.predicate(name) else {
                return Verdict::no(format!("no skill document defines predicate {name}"));
            };
            if p.params.len() != args.len() {
                return Verdict::no(format!(
                    "{name} takes {} arguments, got {}",
                    p.params.len(),
                    args.len()
                ));
            }
            let env: Env = p
                .params
                .iter()
                .map(|q| q.name.clone())
                .zip(args.iter().cloned())
                .collect();
            self.definition(name, args, &p.definition, &env).await
        })
    }

    fn definition<'b>(
        &'b self,
        name: &'b str,
        args: &'b [String],
        def: &'b Definition,
        env: &'b Env,
    ) -> BoxFuture<'b, Verdict> {
        Box::pin(async move {
            match def {
                Definition::Relation(call) => self.call(call, env).await,
                Definition::Bound {
                    constant, param, ..
                } => self.bound(constant, env.get(param)),
                Definition::WorldModel(_) => {
                    let fact = (name.to_string(), args.to_vec());
                    if self.state.facts.contains(&fact) {
                        Verdict::yes("recorded in the world model")
                    } else {
                        Verdict::no("not recorded in the world model")
                    }
                }
                Definition::And(all) => {
                    let mut out = Verdict::yes("");
                    let mut reasons = Vec::new();
                    for d in all {
                        let v = self.definition(name, args, d, env).await;
                        out.relations.extend(v.relations);
                        if !v.holds {
                            out.holds = false;
                            out.reason = v.reason;
                            return out;
                        }
                        reasons.push(v.reason);
                    }
                    out.reason = if reasons.is_empty() {
                        "an empty conjunction holds".to_string()
                    } else {
                        reasons.join("; ")
                    };
                    out
                }
                Definition::Or(any) => {
                    let mut out = Verdict::no("no alternative holds");
                    for d in any {
                        let v = self.definition(name, args, d, env).await;
                        out.relations.extend(v.relations);
                        if v.holds {
                            out.holds = true;
                            out.reason = v.reason;
                            break;
                        }
                    }
                    out
                }
                Definition::Not(inner) => {
                    let v = self.definition(name, args, inner, env).await;
                    Verdict {
                        holds: !v.holds,
                        reason: format!("not: {}", v.reason),
                        relations: v.relations,
                    }
                }
            }
        })
    }

    /// A Bound predicate: the constant holds a pose a vision action located for `object`, or
    /// the passed outcome of a check a vision action made of `object`.
    fn bound(&self, constant: &str, object: Option<&String>) -> Verdict {
        match (self.state.constants.get(constant), object) {
            (
                Some(ConstantValue::Check {
                    passed,
                    of_object,
                    sensed_at,
                }),
                Some(o),
            ) if of_object == o => {
                let outcome = if *passed { "passed" } else { "failed" };
                Verdict {
                    holds: *passed,
                    reason: format!("{constant}: the check of {o} {outcome} at {sensed_at:.3} s"),
                    relations: vec![],
                }
            }
            (Some(ConstantValue::Check { of_object, .. }), _) => Verdict::no(format!(
                "{constant} holds the check of {of_object}, none of {}",
                object.map_or("nothing", String::as_str)
            )),
            (
                Some(ConstantValue::Pose {
                    located_for: Some(f),
                    sensed_at,
                    ..
                }),
                Some(o),
            ) if f == o => Verdict::yes(format!("{constant} located for {o} at {sensed_at:.3} s")),
            (Some(ConstantValue::Pose { located_for, .. }), _) => Verdict::no(format!(
                "{constant} holds a pose located for {}",
                located_for.as_deref().unwrap_or("nothing")
            )),
            _ => Verdict::no(format!("{constant} is not set")),
        }
    }

    /// An ISR applied to arguments; an `any` argument holds if some object of its type does.
    fn call<'b>(&'b self, call: &'b RelationCall, env: &'b Env) -> BoxFuture<'b, Verdict> {
        Box::pin(async move {
            let Some(isr) = self.skills.relation(&call.relation) else {
                return Verdict::no(format!("no skill document defines ISR {}", call.relation));
            };
            let Some(i) = call
                .args
                .iter()
                .position(|a| matches!(a.value, ArgValue::Any(_)))
            else {
                let args = resolve_all(&call.args, env);
                return self.isr(isr, &args).await;
            };
            let ArgValue::Any(ty) = &call.args[i].value else {
                unreachable!("position found an Any")
            };
            let is_a = |sub: &str, sup: &str| self.skills.types().is_a(sub, sup);
            let candidates: Vec<String> = self
                .state
                .objects_of(ty, &is_a)
                .map(str::to_string)
                .collect();
            let mut out = Verdict::no(format!("no {ty} satisfies {}", call.relation));
            for c in candidates {
                let mut args = resolve_all(&call.args, env);
                args[i] = c.clone();
                let v = self.isr(isr, &args).await;
                out.relations.extend(v.relations);
                if v.holds {
                    out.holds = true;
                    out.reason = format!("{} holds of {}", call.relation, args.join(", "));
                    break;
                }
            }
            out
        })
    }

    /// An ISR on ground arguments.
    fn isr<'b>(
        &'b self,
        isr: &'b IntermediateStateRelation,
        args: &'b [String],
    ) -> BoxFuture<'b, Verdict> {
        Box::pin(async move {
            match &isr.kind {
                IsrKind::Measurable(expr) => self.measurable(&isr.name, expr, args),
                IsrKind::Observable(o) => self.observable(*o, args).await,
                IsrKind::Recursive { join, operands } => {
                    let env: Env = isr
                        .params
                        .iter()
                        .map(|p| p.name.clone())
                        .zip(args.iter().cloned())
                        .collect();
                    match join {
                        JoinType::Parameter => self.parameter_join(operands, &env).await,
                        JoinType::And | JoinType::Or => {
                            self.bool_join(*join == JoinType::And, operands, &env).await
                        }
                    }
                }
            }
        })
    }

    /// An AND or OR join. The verdict always says why: the operand that decided it, or,
    /// when every operand agreed (all held for AND, none for OR), what each one measured.
    async fn bool_join(&self, all: bool, operands: &[RelationCall], env: &Env) -> Verdict {
        let mut relations = Vec::new();
        let mut reasons = Vec::new();
        for op in operands {
            let v = self.call(op, env).await;
            relations.extend(v.relations);
            if v.holds != all {
                return Verdict {
                    holds: v.holds,
                    reason: format!("{}: {}", op.relation, v.reason),
                    relations,
                };
            }
            reasons.push(format!("{}: {}", op.relation, v.reason));
        }
        let reason = match (all, reasons.is_empty()) {
            (true, true) => "an AND join without operands holds".to_string(),
            (false, true) => "an OR join without operands does not hold".to_string(),
            (true, false) => format!("every operand holds ({})", reasons.join("; ")),
            (false, false) => format!("no operand holds ({})", reasons.join("; ")),
        };
        Verdict {
            holds: all,
            reason,
            relations,
        }
    }

    /// Figure 10: the last operand, given only its reference, yields a list of objects; that
    /// list is the first argument of the operand before it, which must receive exactly one.
    async fn parameter_join(&self, operands: &[RelationCall], env: &Env) -> Verdict {
        let Some((last, rest)) = operands.split_last() else {
            return Verdict::no("a PARAMETER join without operands");
        };
        let mut list = match self.targets(last, env) {
            Ok(l) => l,
            Err(e) => return Verdict::no(e),
        };
        let mut relations = Vec::new();
        for (k, op) in rest.iter().enumerate().rev() {
            if list.len() != 1 {
                return Verdict::no(format!(
                    "{} needs exactly one object from {}, got {} [{}]",
                    op.relation,
                    last.relation,
                    list.len(),
                    list.join(", ")
                ));
            }
            let mut args = vec![list[0].clone()];
            args.extend(resolve_all(&op.args, env));
            if k == 0 {
                let Some(isr) = self.skills.relation(&op.relation) else {
                    return Verdict::no(format!("no ISR {}", op.relation));
                };
                let mut v = self.isr(isr, &args).await;
                v.reason = format!("{}({}): {}", op.relation, args.join(", "), v.reason);
                relations.append(&mut v.relations);
                v.relations = relations;
                return v;
            }
            let mut env2 = env.clone();
            env2.insert(String::new(), list[0].clone());
            list = match self.targets(op, &env2) {
                Ok(l) => l,
                Err(e) => return Verdict::no(e),
            };
        }
        Verdict::no("a PARAMETER join whose first operand was never applied")
    }

    /// The one-argument form of a measurable ISR: every detected object it holds of with the
    /// reference (the paper cycles obj2 "through all of the detected objects in the cell").
    fn targets(&self, call: &RelationCall, env: &Env) -> Result<Vec<String>, String> {
        let isr = self
            .skills
            .relation(&call.relation)
            .ok_or_else(|| format!("no ISR {}", call.relation))?;
        let IsrKind::Measurable(expr) = &isr.kind else {
            return Err(format!(
                "{} yields no list: only measurable ISRs do",
                call.relation
            ));
        };
        let reference = match call.args.first() {
            Some(a) => resolve(a, env),
            None => env.get("").cloned().unwrap_or_default(),
        };
        let bands = self
            .bands_for_any(&reference)
            .map_err(|e| format!("{}({reference}): {e}", call.relation))?;
        let found = self
            .index
            .targets_of(&reference, expr, bands)
            .map_err(|e| format!("{}({reference}): {e}", call.relation))?;
        // The robot's body is the flange CRCL reports, not something vision detected.
        Ok(found
            .into_iter()
            .filter(|n| self.state.detected.contains(*n))
            .filter(|n| self.state.class_of(n) != Some(&ObjectClass::Robot))
            .map(str::to_string)
            .collect())
    }

    fn measurable(&self, name: &str, expr: &SpatialExpr, args: &[String]) -> Verdict {
        let [a, b] = args else {
            return Verdict::no(format!("{name} applied to {} objects", args.len()));
        };
        let related = self
            .bands(a, b)
            .and_then(|bands| self.index.relate(a, b, bands).map_err(|e| e.to_string()));
        let r = match related {
            Ok(r) => r,
            Err(e) => return Verdict::no(format!("{name}({a}, {b}): {e}")),
        };
        let ok = holds(expr, &r);
        Verdict {
            holds: ok,
            reason: format!(
                "{name}({a}, {b}) {}: {}",
                if ok { "holds" } else { "fails" },
                describe(&r)
            ),
            relations: relation_values(&r, a, b),
        }
    }

    async fn observable(&self, o: Observable, args: &[String]) -> Verdict {
        let Some(object) = args.first() else {
            return Verdict::no(format!("{o} without an object"));
        };
        match o {
            Observable::MatchSku => {
                let want = args.get(1).cloned().unwrap_or_default();
                match self.state.seen_skus.get(object) {
                    Some(s) if *s == want => Verdict::yes(format!("vision sees {object} as {s}")),
                    Some(s) => Verdict::no(format!("vision sees {object} as {s}, not {want}")),
                    None => Verdict::no(format!("vision does not see {object}")),
                }
            }
            Observable::IsPresent => {
                if self.state.detected.contains(object) {
                    Verdict::yes(format!("vision sees {object}"))
                } else {
                    Verdict::no(format!("vision does not see {object}"))
                }
            }
            Observable::QualityOk => {
                let q = Query::QualityCheck(msg::QualityCheck {
                    object: object.clone(),
                });
                self.check(q, false).await
            }
            Observable::IsFlipped => {
                let q = Query::OrientationCheck(msg::OrientationCheck {
                    object: object.clone(),
                    ..Default::default()
                });
                self.check(q, true).await
            }
        }
    }

    /// A vision check; `invert` when the observable is the check failing.
    async fn check(&self, q: Query, invert: bool) -> Verdict {
        let reply = self
            .vision
            .query(VisionQuery { query: Some(q) })
            .await
            .and_then(checked);
        match reply {
            Ok(r) => {
                let c = r.check.unwrap_or_default();
                let reason = if c.detail.is_empty() {
                    format!(
                        "vision's check {}",
                        if c.passed { "passed" } else { "failed" }
                    )
                } else {
                    c.detail
                };
                Verdict {
                    holds: c.passed != invert,
                    reason,
                    relations: vec![],
                }
            }
            Err(e) => Verdict::no(e.to_string()),
        }
    }
}

/// Which RCC-8 relation held on which plane, as the events report it.
fn relation_values(r: &Relation, a: &str, b: &str) -> Vec<RelationValue> {
    r.per_plane
        .iter()
        .map(|(plane, rel)| RelationValue {
            relation: rel.as_str().to_string(),
            plane: plane.paper_name().to_string(),
            objects: vec![a.to_string(), b.to_string()],
            holds: true,
        })
        .collect()
}

/// The measured relation in a line: RCC-8 per plane and the cardinal directions.
fn describe(r: &Relation) -> String {
    let planes: Vec<String> = r
        .per_plane
        .iter()
        .map(|(p, rel)| format!("{}-{}", p.paper_name(), rel.as_str()))
        .collect();
    let dirs: Vec<&str> = r.cardinal.iter().map(|d| d.name()).collect();
    format!("{} [{}]", planes.join(" "), dirs.join(" "))
}

/// An argument's object name: a parameter's binding, else its text.
pub fn resolve(a: &Arg, env: &Env) -> String {
    match &a.value {
        ArgValue::Param(p) => env.get(p).cloned().unwrap_or_else(|| format!("?{p}")),
        ArgValue::Constant(c) => c.clone(),
        ArgValue::Literal(l) => l.clone(),
        ArgValue::Any(t) => format!("any {t}"),
    }
}

/// Every argument resolved.
pub fn resolve_all(args: &[Arg], env: &Env) -> Vec<String> {
    args.iter().map(|a| resolve(a, env)).collect()
}
