//! Assignment policies: which of the cells that can take a kit now gets it. Both are policies
//! of the one [`crate::Schedule`], which keeps eligibility, stock, queues, attempts and
//! breakers to itself; a policy only chooses.

use std::fmt;

/// A cell that can take the kit now, as the schedule sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The cell's place in the schedule (the order cells first reported in).
    pub cell: usize,
    /// The kit failed on this cell before: it goes back there only if no other cell can take it.
    pub failed_here: bool,
    /// When the kit would finish there: the work queued ahead of it plus its own estimate.
    pub finish_secs: f64,
}

/// How a kit chooses among its candidate cells.
pub trait AssignPolicy: Send + Sync + fmt::Debug {
    /// The name `orchestrator serve --policy` takes.
    fn name(&self) -> &'static str;

    /// The index into `candidates` (never empty) of the cell that takes the kit.
    fn choose(&mut self, candidates: &[Candidate]) -> usize;

    /// Whether the schedule levels the cells' finish times after a burst of orders
    /// ([`crate::Schedule::rebalance`]): only a policy that places by finish time wants that.
    fn levels_finish_times(&self) -> bool;
}

/// The policies by name, for the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PolicyName {
    /// [`QuickestFinish`].
    #[default]
    QuickestFinish,
    /// [`RoundRobin`].
    RoundRobin,
}

impl PolicyName {
    /// Every policy, in the order `--help` lists them.
    pub const ALL: [PolicyName; 2] = [PolicyName::QuickestFinish, PolicyName::RoundRobin];

    /// A fresh policy of this kind.
    pub fn build(self) -> Box<dyn AssignPolicy> {
        match self {
            PolicyName::QuickestFinish => Box::new(QuickestFinish),
            PolicyName::RoundRobin => Box::new(RoundRobin::default()),
        }
    }

    /// The name as written on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            PolicyName::QuickestFinish => "quickest-finish",
            PolicyName::RoundRobin => "round-robin",
        }
    }

    /// The policy a command line names, if any.
    pub fn from_name(name: &str) -> Option<PolicyName> {
        PolicyName::ALL.into_iter().find(|p| p.as_str() == name)
    }
}

impl fmt::Display for PolicyName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The cell where the kit finishes first (the paper's cost function, [`crate::cost`]); a cell
/// the kit failed on counts only when no other can take it. Ties go to the earlier cell.
#[derive(Debug, Default, Clone, Copy)]
pub struct QuickestFinish;

impl AssignPolicy for QuickestFinish {
    fn name(&self) -> &'static str {
        PolicyName::QuickestFinish.as_str()
    }

    fn choose(&mut self, candidates: &[Candidate]) -> usize {
        let mut best = 0;
        for (i, c) in candidates.iter().enumerate().skip(1) {
            let b = &candidates[best];
            if (c.failed_here, c.finish_secs) < (b.failed_here, b.finish_secs) {
                best = i;
            }
        }
        best
    }

    fn levels_finish_times(&self) -> bool {
        true
    }
}

/// Each kit to the next candidate cell after the one that took the last kit, in the schedule's
/// cell order: the baseline a hand-written cell program would use. A cell the kit failed on
/// counts only when no other can take it.
#[derive(Debug, Default, Clone, Copy)]
pub struct RoundRobin {
    /// The cell after the last one chosen.
    next: usize,
}

impl AssignPolicy for RoundRobin {
    fn name(&self) -> &'static str {
        PolicyName::RoundRobin.as_str()
    }

    fn choose(&mut self, candidates: &[Candidate]) -> usize {
        let next = self.next;
        // Cells at or after `next` come first, then the ones before it (wrapping around).
        let turn = |c: &Candidate| (c.failed_here, c.cell < next, c.cell);
        let mut best = 0;
        for (i, c) in candidates.iter().enumerate().skip(1) {
            if turn(c) < turn(&candidates[best]) {
                best = i;
            }
        }
        self.next = candidates[best].cell + 1;
        best
    }

    fn levels_finish_times(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(cell: usize, finish_secs: f64) -> Candidate {
        Candidate {
            cell,
            failed_here: false,
            finish_secs,
        }
    }

    #[test]
    fn quickest_finish_takes_the_earliest_finish_and_avoids_a_cell_that_failed_the_kit() {
        let mut p = QuickestFinish;
        assert_eq!(p.choose(&[at(0, 30.0), at(1, 10.0), at(2, 20.0)]), 1);
        let failed = Candidate {
            failed_here: true,
            ..at(1, 10.0)
        };
        assert_eq!(p.choose(&[at(0, 30.0), failed, at(2, 20.0)]), 2);
        assert_eq!(p.choose(&[failed]), 0);
    }

    #[test]
    fn round_robin_takes_the_cells_in_turn_skipping_those_that_cannot_take_the_kit() {
        let mut p = RoundRobin::default();
        let all = [at(0, 90.0), at(1, 1.0), at(2, 5.0)];
        let picks: Vec<usize> = (0..4).map(|_| all[p.choose(&all)].cell).collect();
        assert_eq!(picks, [0, 1, 2, 0]);
        // Cell 1 cannot take this one: its turn passes to cell 2.
        assert_eq!(p.choose(&[at(0, 1.0), at(2, 1.0)]), 1);
        assert_eq!(p.next, 3);
        assert_eq!(p.choose(&[at(0, 1.0), at(1, 1.0)]), 0);
    }

    #[test]
    fn every_policy_is_named_once_and_builds_itself() {
        for name in PolicyName::ALL {
            assert_eq!(PolicyName::from_name(name.as_str()), Some(name));
            assert_eq!(name.build().name(), name.as_str());
        }
        assert_eq!(PolicyName::from_name("fastest"), None);
    }
}
