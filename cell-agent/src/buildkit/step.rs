//! One action of Figure 6 (lines 2-15): preconditions, execution, effects, each reported as an
//! event; and the late-binding rebind of a Bound precondition.

use super::*;

/// Why one step did not verify.
pub(super) enum StepFailure {
    /// A precondition or effect did not hold (or execution could not bind or find).
    Predicate {
        predicate: String,
        reason: String,
        /// A precondition defined as Bound that failed: the SystemConstant it reads was
        /// bound again since (for another object) or consumed, which a re-run of the vision
        /// action that bound it may repair.
        unbound: Option<Unbound>,
    },
    /// The controller reported an error.
    Fault(String),
}

impl StepFailure {
    /// What failed, in a line.
    pub(super) fn cause(&self) -> String {
        match self {
            StepFailure::Predicate {
                predicate, reason, ..
            } => format!("{predicate}: {reason}"),
            StepFailure::Fault(why) => why.clone(),
        }
    }
}

/// A late-binding rebind: the step whose Bound precondition failed, and its binder.
pub(super) struct Rebind<'a> {
    /// The kit.
    job: &'a KitJob,
    /// The failed step's index in the kit.
    index: u32,
    /// The failed step.
    step: &'a PlanStep,
    /// The precondition that failed.
    predicate: &'a str,
    /// The vision action to run again.
    again: &'a PlanStep,
}

/// A Bound precondition that failed, and its failure event, held back: a rebind is late
/// binding at work, not a failure, so the event is emitted only if no rebind repairs it.
pub(super) struct Unbound {
    /// The ground predicate.
    fact: Ground,
    /// The FAILED event for it, not yet emitted.
    event: Box<BuildKitEvent>,
}

/// The latest step done that is a vision action asserting `fact` as an effect: the one whose
/// binding a re-run renews.
pub(super) fn binder_of(skills: &SkillSet, done: &[PlanStep], fact: &Ground) -> Option<PlanStep> {
    done.iter().rev().find_map(|s| {
        let v = skills.vision_action(&s.action)?;
        let binding: Binding = v
            .action
            .params
            .iter()
            .map(|p| p.name.clone())
            .zip(s.args.iter().cloned())
            .collect();
        v.action
            .effects
            .iter()
            .any(|e| match e {
                Statement::Predicate {
                    name,
                    args,
                    assert: true,
                    ..
                } => *name == fact.0 && crate::evaluate::resolve_all(args, &binding) == fact.1,
                _ => false,
            })
            .then(|| s.clone())
    })
}

impl CellAgent {
    /// Lines 2-15 of Figure 6 over `steps`, recovering within the kit's bound; `Err` is how
    /// the kit ends when a step cannot be recovered from.
    pub(super) async fn run_steps(
        &mut self,
        state: &mut WorldState,
        problem: &mut Problem,
        job: &KitJob,
        steps: &mut Vec<PlanStep>,
        run: &mut Run,
    ) -> Result<(), KitFailure> {
        let mut i = 0usize;
        let mut rebound_at: Option<usize> = None;
        while i < steps.len() {
            let skills = self.skills();
            let step = steps[i].clone();
            let index = run.done.len() as u32;
            let before = Before::of(state);
            let (predicate, reason, unbound) =
                match self.step(&skills, state, job, index, &step).await {
                    Ok(()) => {
                        run.done.push(step);
                        i += 1;
                        continue;
                    }
                    Err(StepFailure::Fault(why)) => {
                        return Err(KitFailure::Faulted {
                            state_description: why,
                        });
                    }
                    Err(StepFailure::Predicate {
                        predicate,
                        reason,
                        unbound,
                        ..
                    }) => (predicate, reason, unbound),
                };
            // Late binding: the vision action that bound the constant ran earlier in the kit,
            // and the single buffer it fills was bound again since (the planner treats
            // found-ness per object, the cell has one FOUND_* buffer per kind). Binding it
            // again just before the action that needs it is no failure of the world, so it
            // costs no recovery; once per step.
            let (fact, held_back) = match unbound {
                Some(u) => (Some(u.fact), Some(u.event)),
                None => (None, None),
            };
            let mut reason = reason;
            if let Some(fact) = fact.filter(|_| rebound_at != Some(i))
                && let Some(again) = binder_of(&skills, &run.done, &fact)
            {
                rebound_at = Some(i);
                let rebound = Rebind {
                    job,
                    index,
                    step: &step,
                    predicate: &predicate,
                    again: &again,
                };
                match self.rebind(&skills, state, rebound, run.done.len()).await {
                    Ok(()) => {
                        run.done.push(again);
                        continue;
                    }
                    // The binder's own failure is what went wrong in the world; the stale
                    // buffer is only how it showed.
                    Err(cause) => {
                        reason = format!("{reason}; running {again} again failed: {cause}")
                    }
                }
            }
            // No rebind repaired it: the precondition failed after all.
            if let Some(ev) = held_back {
                self.sink.emit(*ev);
            }
            let failure = (Stage::action(&step), predicate.clone(), reason.clone());
            let first = run.first_failure.get_or_insert(failure).clone();
            if run.recoveries >= self.config.max_recoveries {
                return Err(ran_out(first, run.recoveries, &step, &predicate, &reason));
            }
            run.recoveries += 1;
            let mut diagnosis =
                recovery::diagnose(self.vision.as_ref(), state, &step, &before).await;
            let now = skills.hash();
            if diagnosis.cause == Cause::Predicate && now != run.planned_with {
                diagnosis = Diagnosis {
                    cause: Cause::SkillSetChanged,
                    part: None,
                    detail: format!(
                        "skill set {} replaced {} since the plan was made",
                        &now[..now.len().min(12)],
                        &run.planned_with[..run.planned_with.len().min(12)]
                    ),
                };
            }
            let attempt = Attempt {
                job,
                index,
                number: run.recoveries,
            };
            match self
                .recover(&skills, state, problem, attempt, diagnosis, &mut run.done)
                .await
            {
                Ok(new) => {
                    *steps = new;
                    i = 0;
                    rebound_at = None;
                    run.planned_with = now;
                }
                Err(outcome) => {
                    return Err(after_failed_recovery(&step, predicate, reason, outcome));
                }
            }
        }
        Ok(())
    }

    /// Evaluate statements against a freshly sensed state.
    pub(super) async fn check(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        statements: &[Statement],
        binding: &Binding,
    ) -> Result<Vec<PredicateResult>, String> {
        // A blind cell still knows where things are (a cell program's dead reckoning): it
        // senses, and checks nothing.
        self.sense(state).await?;
        if !self.config.verify {
            return Ok(self.unverified(skills, state, statements, binding).await);
        }
        let eval = PredicateEvaluation::new(skills, state, self.vision.as_ref())
            .map_err(|e| e.to_string())?;
        let mut out = Vec::new();
        for st in statements {
            out.push(eval.statement(st, binding).await);
        }
        Ok(out)
    }

    /// Statements as a blind cell takes them: every one holds unchecked, except the Bound
    /// ones, which read only the cell's own SystemConstants (so late binding still renews
    /// a buffer that a later vision action overwrote, as any cell program must).
    pub(super) async fn unverified(
        &self,
        skills: &SkillSet,
        state: &WorldState,
        statements: &[Statement],
        binding: &Binding,
    ) -> Vec<PredicateResult> {
        let eval = PredicateEvaluation::new(skills, state, self.vision.as_ref()).ok();
        let mut out = Vec::new();
        for st in statements {
            let bound = matches!(st, Statement::Predicate { name, .. }
                if matches!(skills.predicate(name).map(|p| &p.definition), Some(Definition::Bound { .. })));
            match &eval {
                Some(eval) if bound => out.push(eval.statement(st, binding).await),
                _ => out.push(PredicateResult {
                    holds: true,
                    reason: "not verified: verification is off".into(),
                    ..PredicateResult::default()
                }),
            }
        }
        out
    }

    /// Runs the vision action that binds a failed Bound precondition's constant again (late
    /// binding) and reports it as a REBIND event; `Err` says why the binder failed.
    pub(super) async fn rebind(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        r: Rebind<'_>,
        at: usize,
    ) -> Result<(), String> {
        let outcome = self
            .step(skills, state, r.job, at as u32, r.again)
            .await
            .map_err(|f| f.cause());
        let mut ev = self.event(r.job, r.index, r.step, EventPhase::Rebind, skills);
        let mut detail = format!(
            "{}: ran {} again to bind its SystemConstant for this action",
            r.predicate, r.again
        );
        if let Err(cause) = &outcome {
            detail = format!("{detail}, which failed: {cause}");
        }
        ev.recovery = Some(RecoveryInfo {
            attempted: true,
            strategy_kind: RecoveryStrategy::Rebind as i32,
            attempt: 0,
            succeeded: outcome.is_ok(),
            detail,
            cause: Cause::LateBinding as i32,
            part: String::new(),
        });
        self.sink.emit(ev);
        outcome
    }

    /// One action: preconditions, execution, effects.
    pub(super) async fn step(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        job: &KitJob,
        index: u32,
        step: &PlanStep,
    ) -> Result<(), StepFailure> {
        let t0 = Instant::now();
        let started_at_ms = sql_store::now_ms();
        let Some(sig) = skills.action(&step.action).cloned() else {
            let why = format!("no skill document defines action {}", step.action);
            let mut ev = self.event(job, index, step, EventPhase::Failed, skills);
            ev.failure_reason = why.clone();
            self.sink.emit(ev);
            return Err(StepFailure::Predicate {
                predicate: step.action.clone(),
                reason: why,
                unbound: None,
            });
        };
        let binding: Binding = sig
            .params
            .iter()
            .map(|p| p.name.clone())
            .zip(step.args.iter().cloned())
            .collect();
        // Line 3-6: every precondition.
        let pre = self
            .check(skills, state, &sig.preconditions, &binding)
            .await;
        let pre_us = t0.elapsed().as_micros() as u64;
        let mut ev = self.event(job, index, step, EventPhase::Precondition, skills);
        let pre = match pre {
            Ok(p) => p,
            Err(e) => return Err(self.fail(ev, "sensing", &e)),
        };
        ev.predicates = pre.clone();
        self.sink.emit(ev);
        if let Some(k) = pre.iter().position(|r| !r.holds) {
            let bad = &pre[k];
            let ev = self.event(job, index, step, EventPhase::Failed, skills);
            let (mut failure, ev) = self.failure(
                ev,
                &format!("precondition {} {}", bad.predicate, bad.args.join(" ")),
                &bad.reason,
            );
            // `check` evaluates the preconditions in order, so result k is statement k.
            if let (
                StepFailure::Predicate { unbound, .. },
                Some(Statement::Predicate {
                    name, assert: true, ..
                }),
            ) = (&mut failure, sig.preconditions.get(k))
                && matches!(
                    skills.predicate(name).map(|p| &p.definition),
                    Some(Definition::Bound { .. })
                )
            {
                *unbound = Some(Unbound {
                    fact: (name.clone(), bad.args.clone()),
                    event: Box::new(ev),
                });
            } else {
                self.sink.emit(ev);
            }
            return Err(failure);
        }
        // Line 8: execute.
        let t1 = Instant::now();
        let mut records = Vec::new();
        let exec = self
            .execute(skills, state, &step.action, &binding, &mut records)
            .await;
        let exec_us = t1.elapsed().as_micros() as u64;
        let mut ev = self.event(job, index, step, EventPhase::Execute, skills);
        ev.crcl_commands = records;
        self.sink.emit(ev);
        if let Err(e) = exec {
            let ev = self.event(job, index, step, EventPhase::Failed, skills);
            return Err(match e {
                ExecError::Command(c) if c.controller_error => {
                    let mut ev = ev;
                    ev.failure_reason = format!("arm fault: {}", c.description);
                    self.sink.emit(ev);
                    StepFailure::Fault(c.description)
                }
                ExecError::Command(c) => {
                    let mut ev = ev;
                    ev.failure_reason = format!("controller unreachable: {c}");
                    self.sink.emit(ev);
                    StepFailure::Fault(c.description)
                }
                other => self.fail(ev, "execution", &other.to_string()),
            });
        }
        // Line 9-12: every effect, after the world model records the bookkeeping ones.
        let t2 = Instant::now();
        let before = Bookkeeping::of(state);
        apply_effects(skills, state, &sig, &binding);
        let post = self.check(skills, state, &sig.effects, &binding).await;
        let effect_us = t2.elapsed().as_micros() as u64;
        let mut ev = self.event(job, index, step, EventPhase::Effect, skills);
        let post = match post {
            Ok(p) => p,
            Err(e) => {
                before.restore(state);
                return Err(self.fail(ev, "sensing", &e));
            }
        };
        ev.predicates = post.clone();
        self.sink.emit(ev);
        if let Some(bad) = post.iter().find(|r| !r.holds) {
            // The action did not do what it says, so its bookkeeping is not kept: a part
            // dropped on the way to the kit must not count in the kit's quantities, or the
            // replan from the sensed state would never take it (or another) again.
            before.restore(state);
            let ev = self.event(job, index, step, EventPhase::Failed, skills);
            return Err(self.fail(
                ev,
                &format!("effect {} {}", bad.predicate, bad.args.join(" ")),
                &bad.reason,
            ));
        }
        // Line 14: action success.
        let mut ev = self.event(job, index, step, EventPhase::Done, skills);
        ev.timings = Some(ActionTimings {
            started_at_ms,
            precondition_us: pre_us,
            execute_us: exec_us,
            effect_us,
            total_us: t0.elapsed().as_micros() as u64,
        });
        self.sink.emit(ev);
        Ok(())
    }

    /// Report a failed step.
    pub(super) fn fail(&self, ev: BuildKitEvent, predicate: &str, reason: &str) -> StepFailure {
        let (failure, ev) = self.failure(ev, predicate, reason);
        self.sink.emit(ev);
        failure
    }

    /// A failed step and its FAILED event, which the caller emits.
    pub(super) fn failure(
        &self,
        mut ev: BuildKitEvent,
        predicate: &str,
        reason: &str,
    ) -> (StepFailure, BuildKitEvent) {
        ev.phase = EventPhase::Failed as i32;
        ev.failure_reason = format!("{predicate}: {reason}");
        let failure = StepFailure::Predicate {
            predicate: predicate.to_string(),
            reason: reason.to_string(),
            unbound: None,
        };
        (failure, ev)
    }

    pub(super) async fn execute(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        action: &str,
        binding: &Binding,
        records: &mut Vec<CrclCommandRecord>,
    ) -> Result<(), ExecError> {
        let mut io = CellIo {
            robot: &mut self.robot,
            vision: self.vision.as_ref(),
            model: &self.model,
        };
        if let Some(r) = skills.robot_action(action) {
            execute::run_robot_action(&mut io, state, skills, &r.commands, binding, records).await
        } else if let Some(v) = skills.vision_action(action) {
            execute::run_vision_action(&mut io, state, &v.steps, binding).await
        } else {
            Err(ExecError::Unsupported(action.to_string()))
        }
    }
}
