//! Recovery from the sensed state: a bad part set aside, a kit reworked, a plan from what is
//! there with parts substituted, or the kit blocked for want of them.

use super::*;

/// The set-aside action ground for `part`: the robot, the effector on it and the part's SKU;
/// `Err` says why it cannot be.
pub(super) fn set_aside_step(
    skills: &SkillSet,
    state: &WorldState,
    part: &str,
) -> Result<PlanStep, String> {
    let sig = skills
        .action(recovery::SET_ASIDE_ACTION)
        .ok_or_else(|| format!("the skill set has no {}", recovery::SET_ASIDE_ACTION))?;
    let is_a = |t: &str, ty: &str| skills.types().is_a(t, ty);
    let of_type = |ty: &str| -> Option<String> {
        if is_a("Part", ty) {
            return Some(part.to_string());
        }
        if is_a("EndEffector", ty) {
            return state.robot.as_ref()?.effector.clone();
        }
        if is_a("StockKeepingUnit", ty) {
            return state.seen_skus.get(part).cloned();
        }
        state.objects_of(ty, &is_a).next().map(str::to_string)
    };
    let args = sig
        .params
        .iter()
        .map(|p| of_type(&p.ty).ok_or_else(|| format!("nothing to bind ?{} ({}) to", p.name, p.ty)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(PlanStep {
        action: recovery::SET_ASIDE_ACTION.to_string(),
        args,
    })
}

/// Every combination of one choice per position.
pub(super) fn product(choices: &[Vec<&str>]) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = vec![vec![]];
    for c in choices {
        out = out
            .into_iter()
            .flat_map(|prefix| {
                c.iter().map(move |x| {
                    let mut p = prefix.clone();
                    p.push((*x).to_string());
                    p
                })
            })
            .collect();
    }
    out
}

/// Goal parts that are set aside or not seen give way to unused seen parts of their SKU.
pub(super) fn substitute_missing_parts(state: &WorldState, problem: &mut Problem) {
    let goal = plan::goal_objects(problem);
    let gone: Vec<String> = goal
        .iter()
        .filter(|o| state.class_of(o) == Some(&ObjectClass::Part))
        .filter(|o| state.rejected.contains(*o) || !state.detected.contains(*o))
        .cloned()
        .collect();
    let mut used: BTreeSet<String> = goal.clone();
    for old in gone {
        let Some(sku) = state
            .workstation
            .objects
            .get(&old)
            .and_then(|o| o.sku.clone())
        else {
            continue;
        };
        let spare = state
            .detected
            .iter()
            .find(|n| {
                state.seen_skus.get(*n) == Some(&sku)
                    && !used.contains(*n)
                    && !state.rejected.contains(*n)
                    && state.class_of(n) == Some(&ObjectClass::Part)
            })
            .cloned();
        if let Some(new) = spare {
            plan::substitute(problem, &old, &new);
            used.insert(new);
        }
    }
}

/// SKUs the goal needs more parts of than the cell has: goal parts neither seen nor replaced.
pub(super) fn missing_skus(state: &WorldState, problem: &Problem) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    // What the goal's kits hold, against the usable parts of each SKU sensing sees.
    for (sku, need) in &state.needed {
        let have = state
            .detected
            .iter()
            .filter(|n| state.class_of(n) == Some(&ObjectClass::Part))
            .filter(|n| !state.rejected.contains(*n))
            .filter(|n| state.seen_skus.get(*n) == Some(sku))
            .count();
        if have < *need {
            out.insert(sku.clone(), need - have);
        }
    }
    // Parts the PDDL goal names itself that are gone.
    let mut named: BTreeMap<String, usize> = BTreeMap::new();
    for o in plan::goal_objects(problem) {
        if state.class_of(&o) != Some(&ObjectClass::Part) {
            continue;
        }
        if state.rejected.contains(&o) || !state.detected.contains(&o) {
            let sku = state
                .workstation
                .objects
                .get(&o)
                .and_then(|x| x.sku.clone())
                .unwrap_or_default();
            *named.entry(sku).or_insert(0) += 1;
        }
    }
    for (sku, n) in named {
        let e = out.entry(sku).or_insert(0);
        *e = (*e).max(n);
    }
    out
}

impl CellAgent {
    /// A kit that failed its final check: the bad parts in its slots set aside, and a plan
    /// from the sensed state that fills what is missing; `Err` scraps the kit.
    pub(super) async fn rework(
        &mut self,
        state: &mut WorldState,
        problem: &mut Problem,
        job: &KitJob,
        run: &mut Run,
        report: &KitReport,
    ) -> Result<Vec<PlanStep>, KitFailure> {
        let scrapped = |why: String| KitFailure::Failed {
            stage: Stage::KitCheck,
            predicate: format!(
                "kit tray {:?} against design {:?}",
                report.tray, report.design
            ),
            reason: format!("scrapped: {why}"),
        };
        if run.recoveries >= self.config.max_recoveries {
            return Err(scrapped(report.shortfall()));
        }
        run.recoveries += 1;
        let skills = self.skills();
        let index = run.done.len() as u32;
        let bad: Vec<&SlotCheck> = report.slots.iter().filter(|s| takes_out(s.issue)).collect();
        let mut detail = format!("the kit failed its check: {}; ", report.shortfall());
        for s in bad {
            if let Some(part) = &s.part {
                let said = self
                    .set_aside(&skills, state, job, part, &mut run.done)
                    .await?;
                detail.push_str(&format!("{part} from slot {}: {said}; ", s.slot));
            }
        }
        let diagnosis = Diagnosis {
            cause: Cause::KitCheck,
            part: None,
            detail,
        };
        let attempt = Attempt {
            job,
            index,
            number: run.recoveries,
        };
        let steps = self
            .recover(&skills, state, problem, attempt, diagnosis, &mut run.done)
            .await
            .map_err(|o| match o {
                KitFailure::Blocked {
                    missing, reason, ..
                } if missing.is_empty() => scrapped(reason),
                other => other,
            })?;
        if steps.is_empty() {
            // The goal holds as sensed, yet the kit does not check: no plan can fix it.
            return Err(scrapped(report.shortfall()));
        }
        Ok(steps)
    }

    /// Recovery (Figure 6's failure branch): what the diagnosis says the world needs first (a
    /// flipped or faulty part set aside), then re-sense and replan from the sensed state, with
    /// another part of the same SKU where one was set aside or is gone; a kit that cannot be
    /// planned is blocked. The recovery is reported as an event with its cause.
    pub(super) async fn recover(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        problem: &mut Problem,
        attempt: Attempt<'_>,
        diagnosis: Diagnosis,
        done: &mut Vec<PlanStep>,
    ) -> Result<Vec<PlanStep>, KitFailure> {
        let mut detail = diagnosis.detail.clone();
        if diagnosis.rejects_part()
            && let Some(part) = &diagnosis.part
        {
            let said = self
                .set_aside(skills, state, attempt.job, part, done)
                .await?;
            detail = format!("{detail}; {said}");
        }
        // Nothing vision found before the failure is trusted: the SystemConstants (the FOUND_*
        // buffers and the flags that guard them, such as NIST's part-found-flag) return to
        // their initial values, so the new plan looks again. Left as they were, a flag that a
        // dropped or rejected part consumed would make the goal unreachable.
        reset_constants(skills, state);
        if let Err(e) = self.sense(state).await {
            return Err(e.outcome(Stage::Recovery));
        }
        let outcome = self.replan(skills, state, problem).await;
        let mut ev = self.event(
            attempt.job,
            attempt.index,
            &PlanStep {
                action: "recovery".into(),
                args: vec![],
            },
            EventPhase::Failed,
            skills,
        );
        if !detail.is_empty() {
            detail.push_str("; ");
        }
        ev.failure_reason = detail.clone();
        ev.recovery = Some(RecoveryInfo {
            attempted: true,
            strategy_kind: RecoveryStrategy::Replan as i32,
            attempt: attempt.number,
            succeeded: outcome.is_ok(),
            detail: match &outcome {
                Ok(p) => format!(
                    "{detail}replanned {} actions from the sensed state",
                    p.len()
                ),
                Err(e) => format!("{detail}{e:?}"),
            },
            cause: diagnosis.cause as i32,
            part: diagnosis.part.clone().unwrap_or_default(),
        });
        self.sink.emit(ev);
        outcome
    }

    /// Put `part` at the reject location with the skill set's set-aside action, verified like
    /// any action, and never plan with it again; says what happened. Only an arm fault is an
    /// `Err`: a part that cannot be moved stays where it is, still never planned with.
    pub(super) async fn set_aside(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        job: &KitJob,
        part: &str,
        done: &mut Vec<PlanStep>,
    ) -> Result<String, KitFailure> {
        let step = match set_aside_step(skills, state, part) {
            Ok(step) => step,
            Err(why) => {
                state.rejected.insert(part.to_string());
                return Ok(format!("{part} left where it lies ({why})"));
            }
        };
        let outcome = self
            .step(skills, state, job, done.len() as u32, &step)
            .await;
        state.rejected.insert(part.to_string());
        match outcome {
            Ok(()) => {
                let said = format!("{part} set aside at REJECT_LOCATION by {step}");
                done.push(step);
                Ok(said)
            }
            Err(StepFailure::Fault(why)) => Err(KitFailure::Faulted {
                state_description: why,
            }),
            Err(f) => Ok(format!(
                "setting {part} aside failed ({}); left there",
                f.cause()
            )),
        }
    }

    /// A new plan from the sensed state; `Blocked` with the missing SKUs if there is none.
    pub(super) async fn replan(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        problem: &mut Problem,
    ) -> Result<Vec<PlanStep>, KitFailure> {
        self.reject_unfit_parts(state).await;
        substitute_missing_parts(state, problem);
        let sensed = match self.sensed_problem(skills, state, problem).await {
            Ok(p) => p,
            Err(e) => {
                return Err(KitFailure::Failed {
                    stage: Stage::Replan,
                    predicate: String::new(),
                    reason: e,
                });
            }
        };
        let short = missing_skus(state, problem);
        if !short.is_empty() {
            return Err(KitFailure::Blocked {
                reason: format!("not enough parts: {short:?}"),
                missing: short,
                scrapped: false,
            });
        }
        match plan::solve(skills, &sensed, self.config.planner_timeout) {
            Ok(p) => Ok(p),
            Err(PlanError::Unsolvable(why)) => Err(KitFailure::Blocked {
                missing: missing_skus(state, problem),
                reason: why,
                scrapped: false,
            }),
            Err(e) => Err(KitFailure::Failed {
                stage: Stage::Replan,
                predicate: String::new(),
                reason: e.to_string(),
            }),
        }
    }

    /// Parts vision finds flipped or faulty are never planned with: a goal that names one
    /// gives way to another part of its SKU, and a kit short of good parts is blocked rather
    /// than planned in vain. They stay where they lie unless a step that needs them fails
    /// (then recovery sets them aside).
    pub(super) async fn reject_unfit_parts(&self, state: &mut WorldState) {
        let candidates: Vec<String> = state
            .detected
            .iter()
            .filter(|o| state.class_of(o) == Some(&ObjectClass::Part))
            .filter(|o| !state.rejected.contains(*o) && !execute::in_a_slot(state, o))
            .cloned()
            .collect();
        for part in candidates {
            if let Some(d) = recovery::unfit(self.vision.as_ref(), &part).await {
                tracing::info!(cell = %self.cell, %part, "not planning with it: {}", d.detail);
                state.rejected.insert(part);
            }
        }
    }

    /// The problem whose initial state is what PredicateEvaluation finds true now: every
    /// predicate over typed objects present in the cell, and the current fluents.
    pub(super) async fn sensed_problem(
        &mut self,
        skills: &SkillSet,
        state: &WorldState,
        problem: &Problem,
    ) -> Result<Problem, String> {
        let eval = PredicateEvaluation::new(skills, state, self.vision.as_ref())
            .map_err(|e| e.to_string())?;
        let present = |o: &str| {
            !state.rejected.contains(o)
                && (state.detected.contains(o) || state.class_of(o) != Some(&ObjectClass::Part))
        };
        let objects: Vec<(String, String)> = problem
            .objects
            .iter()
            .filter(|(o, _)| present(o))
            .cloned()
            .collect();
        let mut init = Vec::new();
        for p in skills.predicates() {
            let choices: Vec<Vec<&str>> = p
                .params
                .iter()
                .map(|q| {
                    objects
                        .iter()
                        .filter(|(_, t)| skills.types().is_a(t, &q.ty))
                        .map(|(o, _)| o.as_str())
                        .collect()
                })
                .collect();
            for args in product(&choices) {
                if eval.predicate(&p.name, &args).await.holds {
                    init.push(Atom {
                        name: p.name.clone(),
                        args,
                    });
                }
            }
        }
        // A fluent held in a SystemConstant is stated once, from the constant: the fluent map
        // still has the problem's initial value, and a second, stale value would contradict it.
        let in_constant = |n: &str| skills.function(n).is_some_and(|f| f.constant.is_some());
        let mut numeric_init: Vec<(Atom, f64)> = state
            .fluents
            .iter()
            .filter(|((n, _), _)| !in_constant(n))
            .map(|((n, a), v)| {
                (
                    Atom {
                        name: n.clone(),
                        args: a.clone(),
                    },
                    *v,
                )
            })
            .collect();
        for f in skills.functions() {
            if let Some(c) = &f.constant
                && let Some(v) = state.fluent(&(f.name.clone(), vec![]), Some(c))
            {
                numeric_init.push((
                    Atom {
                        name: f.name.clone(),
                        args: vec![],
                    },
                    v,
                ));
            }
        }
        Ok(Problem {
            objects,
            init,
            numeric_init,
            ..problem.clone()
        })
    }
}
