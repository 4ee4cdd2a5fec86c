//! Recursive ISRs that refer to each other in a loop, found without recursion: a chain of
//! ISRs is as long as a document is big, not bounded by the XML depth limit.

use super::NameMap;
use super::error::{SkillError, SkillProblem};
use super::model::{IntermediateStateRelation, IsrKind, RelationCall};
use super::set::SkillSet;

/// Every cycle of recursive ISRs, each reported at the ISR that closes it.
pub(super) fn problems(set: &SkillSet) -> Vec<SkillError> {
    let mut search = Search {
        set,
        done: NameMap::default(),
        path: Vec::new(),
        errors: Vec::new(),
    };
    let names: Vec<&str> = set.relations().map(|r| r.name.as_str()).collect();
    for name in names {
        search.from(name);
    }
    search.errors
}

/// A depth-first search with its path on the heap.
struct Search<'a> {
    set: &'a SkillSet,
    /// false: on the path, true: every ISR reachable from it has been searched.
    done: NameMap<&'a str, bool>,
    /// The ISRs being searched, each with how many of its operands have been followed.
    path: Vec<(&'a IntermediateStateRelation, usize)>,
    errors: Vec<SkillError>,
}

impl<'a> Search<'a> {
    /// Search everything reachable from `name`, in operand order.
    fn from(&mut self, name: &str) {
        self.enter(name);
        while let Some(&mut (isr, ref mut next)) = self.path.last_mut() {
            match operands(isr).get(*next) {
                Some(op) => {
                    *next += 1;
                    let callee = op.relation.as_str();
                    self.enter(callee);
                }
                None => {
                    self.done.insert(isr.name.as_str(), true);
                    self.path.pop();
                }
            }
        }
    }

    /// Step onto an ISR: report a cycle if it is already on the path.
    fn enter(&mut self, name: &str) {
        let Some(isr) = self.set.relation(name) else {
            return;
        };
        match self.done.get(name) {
            Some(true) => {}
            Some(false) => self.report_cycle(isr),
            None => {
                self.done.insert(isr.name.as_str(), false);
                self.path.push((isr, 0));
            }
        }
    }

    fn report_cycle(&mut self, isr: &IntermediateStateRelation) {
        let start = self
            .path
            .iter()
            .position(|(on, _)| on.name == isr.name)
            .unwrap_or(0);
        let mut cycle: Vec<String> = self.path[start..]
            .iter()
            .map(|(on, _)| on.name.clone())
            .collect();
        cycle.push(isr.name.clone());
        self.errors
            .push(SkillError::new(&isr.loc, SkillProblem::Cycle(cycle)));
    }
}

/// The ISRs a recursive ISR calls; none for measurable and observable ones.
fn operands(isr: &IntermediateStateRelation) -> &[RelationCall] {
    match &isr.kind {
        IsrKind::Recursive { operands, .. } => operands,
        _ => &[],
    }
}
