//! Plans and the IPC plan format: `(action arg ...)` per line and a `; cost = N` comment.

use crate::error::PlanError;
use crate::lexer::{Pos, SExpr, read_all};

/// One step: an action name and its object arguments, lower-cased.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Step {
    /// Action name.
    pub name: String,
    /// Object names.
    pub args: Vec<String>,
    /// Line of the step in the text it was read from (0 when built in memory).
    pub line: u32,
}

impl Step {
    /// `(name arg ...)`.
    pub fn display(&self) -> String {
        if self.args.is_empty() {
            format!("({})", self.name)
        } else {
            format!("({} {})", self.name, self.args.join(" "))
        }
    }
}

/// A sequential plan.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    /// The steps in order.
    pub steps: Vec<Step>,
    /// The cost as computed by the planner, or as the `; cost =` comment stated.
    pub cost: Option<f64>,
}

impl Plan {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Whether the plan has no step.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The plan in IPC format, one step per line and a cost comment.
    pub fn to_ipc(&self) -> String {
        let mut out = String::new();
        for s in &self.steps {
            out.push_str(&s.display());
            out.push('\n');
        }
        let cost = self.cost.unwrap_or(self.steps.len() as f64);
        let unit = if self.cost.is_none() || cost == self.steps.len() as f64 {
            " (unit cost)"
        } else {
            ""
        };
        out.push_str(&format!("; cost = {cost}{unit}\n"));
        out
    }

    /// Read an IPC plan. Accepts `(a b)` lines, temporal-style `0.000: (a b) [1.000]` lines,
    /// `;` comments (reading `; cost = N`), and blank lines.
    pub fn parse_ipc(label: &str, text: &str) -> Result<Plan, PlanError> {
        let mut plan = Plan::default();
        for line in text.lines() {
            let body = line.trim_start();
            if let Some(c) = body.strip_prefix(';') {
                let c = c.trim();
                if let Some(v) = c
                    .strip_prefix("cost")
                    .map(str::trim_start)
                    .and_then(|r| r.strip_prefix('='))
                {
                    plan.cost = v.split_whitespace().next().and_then(|n| n.parse().ok());
                }
            }
        }
        for e in read_all(label, &strip_timing(text))? {
            plan.steps.push(step(label, &e)?);
        }
        Ok(plan)
    }
}

/// Blank out `N.NNN:` prefixes and `[D]` durations, keeping columns for error positions.
fn strip_timing(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let (code, comment) = match line.find(';') {
            Some(i) => line.split_at(i),
            None => (line, ""),
        };
        let mut chars: Vec<char> = code.chars().collect();
        if let Some(colon) = chars.iter().position(|&c| c == ':') {
            let before: String = chars[..colon].iter().collect();
            if before.trim().parse::<f64>().is_ok() {
                for c in &mut chars[..=colon] {
                    if !c.is_whitespace() {
                        *c = ' ';
                    }
                }
            }
        }
        if let (Some(open), Some(close)) = (
            chars.iter().rposition(|&c| c == '['),
            chars.iter().rposition(|&c| c == ']'),
        ) && open < close
        {
            for c in &mut chars[open..=close] {
                *c = ' ';
            }
        }
        out.extend(chars);
        out.push_str(comment);
    }
    out
}

fn step(label: &str, e: &SExpr) -> Result<Step, PlanError> {
    let err = |pos: Pos, m: String| PlanError::syntax(label, pos, m);
    match e {
        SExpr::List(items, pos) => {
            let mut names = Vec::new();
            for it in items {
                match it.atom() {
                    Some(s) => names.push(s.to_string()),
                    None => {
                        return Err(err(
                            it.pos(),
                            "expected an object name, found a list".into(),
                        ));
                    }
                }
            }
            if names.is_empty() {
                return Err(err(*pos, "expected `(action arg ...)`, found `()`".into()));
            }
            let name = names.remove(0);
            Ok(Step {
                name,
                args: names,
                line: pos.line,
            })
        }
        SExpr::Atom(s, pos) => Err(err(
            *pos,
            format!("expected `(action arg ...)`, found `{s}`"),
        )),
    }
}
