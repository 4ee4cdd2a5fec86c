//! The final check of a finished kit against its KitDesign, slot by slot (ARIAC's quality
//! check: missing, flipped, faulty part, wrong part type), over averaged sightings.

use super::*;

/// A finished kit checked against its KitDesign.
#[derive(Debug, Clone, PartialEq)]
pub struct KitReport {
    /// The kit tray checked.
    pub tray: String,
    /// The design.
    pub design: String,
    /// Each slot: its name, SKU, the part found there and how far off it lies.
    pub slots: Vec<SlotCheck>,
}

/// One slot of a kit checked.
#[derive(Debug, Clone, PartialEq)]
pub struct SlotCheck {
    /// The design's PartRefAndPose.
    pub slot: String,
    /// The SKU it wants.
    pub sku: String,
    /// The part found there, if any (of another SKU when `issue` is a wrong type).
    pub part: Option<String>,
    /// Its distance from the slot pose (or the nearest part of the SKU's), metres.
    pub offset: f64,
    /// What ARIAC's quality check finds wrong with it; `None` for a good slot.
    pub issue: SlotIssue,
}

/// Whether a slot's part must come out before the slot can be filled right.
pub fn takes_out(issue: SlotIssue) -> bool {
    matches!(
        issue,
        SlotIssue::FlippedPart | SlotIssue::FaultyPart | SlotIssue::WrongType
    )
}

/// ARIAC's name of a slot issue, as reports print it.
pub fn issue_name(issue: SlotIssue) -> &'static str {
    match issue {
        SlotIssue::None => "ok",
        SlotIssue::MissingPart => "missing part",
        SlotIssue::FlippedPart => "flipped part",
        SlotIssue::FaultyPart => "faulty part",
        SlotIssue::WrongType => "wrong part type",
    }
}

impl KitReport {
    /// Whether every slot holds a good part of the right SKU, each a different one; a report
    /// with no slots (no kit tray was found) is not a complete kit.
    pub fn complete(&self) -> bool {
        let parts: BTreeSet<&String> = self.slots.iter().filter_map(|s| s.part.as_ref()).collect();
        !self.tray.is_empty()
            && !self.design.is_empty()
            && !self.slots.is_empty()
            && self.slots.iter().all(|s| s.issue == SlotIssue::None)
            && parts.len() == self.slots.len()
    }

    /// Why the kit is not complete, slot by slot; empty when it is.
    pub fn shortfall(&self) -> String {
        if self.tray.is_empty() {
            return "no kit tray of the goal was seen".into();
        }
        if self.design.is_empty() || self.slots.is_empty() {
            return format!("kit tray {} has no kit design with slots", self.tray);
        }
        let mut why = Vec::new();
        let mut seen = BTreeSet::new();
        for s in &self.slots {
            let part = s.part.as_deref().unwrap_or("");
            match s.issue {
                SlotIssue::MissingPart if s.offset.is_finite() => why.push(format!(
                    "slot {} ({}) is empty: the nearest part of its SKU is {:.4} m away",
                    s.slot, s.sku, s.offset
                )),
                SlotIssue::MissingPart => why.push(format!(
                    "slot {} ({}) is empty: no part of its SKU is seen",
                    s.slot, s.sku
                )),
                SlotIssue::None if !part.is_empty() && !seen.insert(part) => why.push(format!(
                    "slot {} counts {part}, which fills another slot",
                    s.slot
                )),
                SlotIssue::None => {}
                issue => why.push(format!(
                    "slot {} ({}): {} {part}",
                    s.slot,
                    s.sku,
                    issue_name(issue)
                )),
            }
        }
        why.join("; ")
    }

    /// The report slot by slot, as `KitState.slots` carries it.
    pub fn to_wire(&self) -> Vec<msg::SlotQuality> {
        self.slots
            .iter()
            .map(|s| msg::SlotQuality {
                slot: s.slot.clone(),
                sku: s.sku.clone(),
                part: s.part.clone().unwrap_or_default(),
                issue: s.issue as i32,
                offset_m: if s.offset.is_finite() { s.offset } else { -1.0 },
            })
            .collect()
    }
}

/// Check the sensed kit trays against the goal's kit design: every slot should hold a
/// detected part of its SKU within `tol` of the slot pose. A slot holding a part of another
/// SKU instead is a wrong type; orientation and quality are vision's to say
/// ([`CellAgent`]'s final check adds them).
pub fn kit_report(state: &WorldState, goal: &Workstation, tol: f64) -> KitReport {
    let tray = goal
        .objects
        .values()
        .find(|o| o.class == ObjectClass::KitTray && state.detected.contains(&o.name))
        .map(|o| o.name.clone())
        .unwrap_or_default();
    let nearest = |at: &Isometry3<f64>, of_sku: &dyn Fn(&str) -> bool| {
        state
            .detected
            .iter()
            .filter(|n| state.class_of(n) == Some(&ObjectClass::Part))
            .filter(|n| state.seen_skus.get(*n).is_some_and(|s| of_sku(s)))
            .filter_map(|n| {
                let d = (state.poses.get(n)?.translation.vector - at.translation.vector).norm();
                Some((d, n.clone()))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    };
    let slots = execute::slots(state)
        .into_iter()
        .filter(|(t, ..)| *t == tray)
        .map(|(_, slot, sku, at)| {
            let check = |part, offset, issue| SlotCheck {
                slot: slot.clone(),
                sku: sku.clone(),
                part,
                offset,
                issue,
            };
            match nearest(&at, &|s| s == sku) {
                Some((d, n)) if d <= tol => check(Some(n), d, SlotIssue::None),
                found => {
                    let offset = found.map_or(f64::INFINITY, |(d, _)| d);
                    match nearest(&at, &|s| s != sku) {
                        Some((d, n)) if d <= tol => check(Some(n), d, SlotIssue::WrongType),
                        _ => check(None, offset, SlotIssue::MissingPart),
                    }
                }
            }
        })
        .collect();
    let design = state
        .workstation
        .objects
        .get(&tray)
        .and_then(|o| o.sku.as_ref())
        .and_then(|s| {
            state
                .workstation
                .kit_designs
                .values()
                .find(|d| &d.kit_tray_sku == s)
        })
        .map(|d| d.name.clone())
        .unwrap_or_default();
    KitReport {
        tray,
        design,
        slots,
    }
}

impl CellAgent {
    /// The final check: the kit design's slots over the mean of the skill set's
    /// `KIT_CHECK_SIGHTINGS` sightings within its `SLOT_TOLERANCE` (else one sighting within
    /// the configured band), then vision's orientation and quality checks of every part in a
    /// slot.
    pub(super) async fn inspect_kit(&self, state: &WorldState, goal: &Workstation) -> KitReport {
        let (tolerance, sightings) = match self.skills().kit_check() {
            Ok(Some(c)) => (c.slot_tolerance, c.sightings),
            _ => (self.config.slot_tolerance, 1),
        };
        let seen = self.averaged(state, sightings).await;
        let mut report = kit_report(&seen, goal, tolerance);
        for s in report
            .slots
            .iter_mut()
            .filter(|s| s.issue == SlotIssue::None)
        {
            let Some(part) = &s.part else { continue };
            s.issue = match recovery::unfit(self.vision.as_ref(), part)
                .await
                .map(|d| d.cause)
            {
                Some(Cause::FlippedPart) => SlotIssue::FlippedPart,
                Some(Cause::FaultyPart) => SlotIssue::FaultyPart,
                _ => SlotIssue::None,
            };
        }
        report
    }

    /// `state` with every detected object's position the mean of `n` sightings (the first is
    /// `state`'s own); a sighting vision does not give is left out.
    pub(super) async fn averaged(&self, state: &WorldState, n: u32) -> WorldState {
        let mut sums: BTreeMap<String, (nalgebra::Vector3<f64>, f64)> = state
            .detected
            .iter()
            .filter_map(|o| Some((o.clone(), (state.poses.get(o)?.translation.vector, 1.0))))
            .collect();
        for _ in 1..n {
            let Ok(reply) = self.vision.query(locate_all()).await.and_then(checked) else {
                break;
            };
            for o in &reply.objects {
                if let (Some(sum), Some(p)) = (sums.get_mut(&o.name), &o.pose) {
                    sum.0 += isometry_of(p).translation.vector;
                    sum.1 += 1.0;
                }
            }
        }
        let mut out = state.clone();
        for (name, (sum, k)) in sums {
            if let Some(p) = out.poses.get_mut(&name) {
                p.translation.vector = sum / k;
            }
        }
        out
    }
}
