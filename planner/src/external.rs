//! External planners: a command template run in its own process group, killed as a whole
//! group on timeout, with its plan read back in IPC format.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::Outcome;
use crate::error::PlanError;
use crate::plan_format::Plan;

/// What running one process tree cost.
#[derive(Debug, Clone, PartialEq)]
pub struct RunStats {
    /// Wall-clock time until exit (or kill).
    pub wall: Duration,
    /// Peak resident memory of the largest waited-for process, in KiB (from `wait4`).
    pub max_rss_kib: i64,
    /// Exit code, when it exited normally.
    pub exit_code: Option<i32>,
    /// Whether it was killed for running past the timeout.
    pub timed_out: bool,
    /// The end of its standard output and error.
    pub output_tail: String,
}

/// Run a command in a new process group; on timeout, SIGKILL the whole group.
pub fn run_command(cmd: &mut Command, timeout: Option<Duration>) -> Result<RunStats, PlanError> {
    use std::os::unix::process::CommandExt;
    let shown = format!("{cmd:?}");
    let log = tempfile::NamedTempFile::new().map_err(|e| PlanError::External {
        command: shown.clone(),
        message: format!("cannot create a log file: {e}"),
    })?;
    let out = log.reopen().map_err(|e| PlanError::External {
        command: shown.clone(),
        message: e.to_string(),
    })?;
    let err = log.reopen().map_err(|e| PlanError::External {
        command: shown.clone(),
        message: e.to_string(),
    })?;
    let start = Instant::now();
    let child = cmd
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .process_group(0)
        .spawn()
        .map_err(|e| PlanError::External {
            command: shown.clone(),
            message: format!("cannot start: {e}"),
        })?;
    let pid = child.id() as libc::pid_t;
    // Read once the child has exec'd (spawn returns then): no later than its exec, so at
    // least the part of its `wait4` peak that is this process's, see `peak_kib`.
    let spawner_kib = hwm_kib("self").unwrap_or(0);
    let mut polled_kib = 0;
    let mut status: libc::c_int = 0;
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let mut timed_out = false;
    loop {
        // Before reaping: a zombie's status has no memory lines.
        polled_kib = polled_kib.max(hwm_kib(&pid.to_string()).unwrap_or(0));
        // SAFETY: `pid` is our child; `status` and `usage` are valid for writes.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            break;
        }
        if r < 0 {
            return Err(PlanError::External {
                command: shown,
                message: format!("wait4 failed: {}", std::io::Error::last_os_error()),
            });
        }
        if !timed_out && timeout.is_some_and(|t| start.elapsed() >= t) {
            // SAFETY: signalling our own process group; the child leads it (process_group(0)).
            unsafe { libc::killpg(pid, libc::SIGKILL) };
            timed_out = true;
        }
        std::thread::sleep(Duration::from_millis(
            if start.elapsed() < Duration::from_millis(200) {
                1
            } else {
                10
            },
        ));
    }
    // Grandchildren may outlive the leader; the group goes with it either way.
    // SAFETY: as above; ESRCH when the group is already gone is harmless.
    unsafe { libc::killpg(pid, libc::SIGKILL) };
    let wall = start.elapsed();
    let text = std::fs::read_to_string(log.path()).unwrap_or_default();
    let tail: String = text
        .chars()
        .rev()
        .take(2000)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    let exit_code = if libc::WIFEXITED(status) {
        Some(libc::WEXITSTATUS(status))
    } else {
        None
    };
    Ok(RunStats {
        wall,
        max_rss_kib: peak_kib(usage.ru_maxrss, spawner_kib, polled_kib),
        exit_code,
        timed_out,
        output_tail: tail,
    })
}

/// The peak resident memory of a child, in KiB. Linux carries the spawner's peak into the
/// child's `ru_maxrss` at exec, so a child smaller than this process read as this process's
/// size (a 100-cell bench's 126 MiB for a 28 MiB agent). A `ru_maxrss` above the spawner's
/// own peak is the child's (its descendants included); otherwise the child's own `VmHWM`, as
/// last polled before it exited, is; a child gone before its first poll keeps `ru_maxrss`,
/// an upper bound.
fn peak_kib(ru_maxrss: i64, spawner_kib: i64, polled_kib: i64) -> i64 {
    if ru_maxrss > spawner_kib || polled_kib == 0 {
        ru_maxrss
    } else {
        polled_kib
    }
}

/// `VmHWM` of `/proc/<pid>/status` (`self` for this process), in KiB.
fn hwm_kib(pid: &str) -> Option<i64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// An external planner given as a shell command template with `{domain}`, `{problem}` and
/// `{plan}` placeholders, e.g. `python3 fast-downward.py --plan-file {plan} {domain} {problem} --search "astar(lmcut())"`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExternalPlanner {
    /// The command template.
    pub template: String,
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

impl ExternalPlanner {
    /// A planner from a template.
    pub fn new(template: impl Into<String>) -> Self {
        ExternalPlanner {
            template: template.into(),
        }
    }

    /// The command line with the placeholders filled in (paths shell-quoted).
    pub fn command_line(&self, domain: &Path, problem: &Path, plan: &Path) -> String {
        self.template
            .replace("{domain}", &quote(domain))
            .replace("{problem}", &quote(problem))
            .replace("{plan}", &quote(plan))
    }

    /// Run on files; the plan is read from `{plan}` (or `{plan}.1`, as anytime planners name it).
    pub fn solve(
        &self,
        domain: &Path,
        problem: &Path,
        timeout: Option<Duration>,
    ) -> Result<(Outcome, RunStats), PlanError> {
        let dir = tempfile::tempdir().map_err(|e| PlanError::External {
            command: self.template.clone(),
            message: format!("cannot create a work directory: {e}"),
        })?;
        let plan_path = dir.path().join("plan.txt");
        let line = self.command_line(domain, problem, &plan_path);
        let stats = run_command(
            Command::new("sh")
                .arg("-c")
                .arg(&line)
                .current_dir(dir.path()),
            timeout,
        )?;
        if stats.timed_out {
            return Ok((
                Outcome::Timeout(format!("killed after {:?}", stats.wall)),
                stats,
            ));
        }
        let candidates: [PathBuf; 3] = [
            plan_path.clone(),
            dir.path().join("plan.txt.1"),
            dir.path().join("sas_plan"),
        ];
        if let Some(found) = candidates.iter().find(|p| p.is_file()) {
            let text = std::fs::read_to_string(found).map_err(|e| PlanError::Io {
                path: found.clone(),
                source: e,
            })?;
            let plan = Plan::parse_ipc(&found.display().to_string(), &text)?;
            return Ok((Outcome::Plan(plan), stats));
        }
        let lower = stats.output_tail.to_lowercase();
        // Fast Downward exits 10 (translator) or 11 (search) when it proves unsolvability.
        let fd_proof =
            matches!(stats.exit_code, Some(10) | Some(11)) && lower.contains("unsolvable");
        if fd_proof
            || lower.contains("problem unsolvable")
            || lower.contains("detected as unsolvable")
        {
            return Ok((
                Outcome::Unsolvable(format!(
                    "the external planner says so: {}",
                    last_line(&stats.output_tail)
                )),
                stats,
            ));
        }
        Err(PlanError::External {
            command: line,
            message: format!(
                "no plan written (exit code {:?}); output ends with:\n{}",
                stats.exit_code, stats.output_tail
            ),
        })
    }
}

fn last_line(s: &str) -> &str {
    s.lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .trim()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_child_of_a_large_process_is_measured_at_its_own_size() {
        // This process's peak grows by 256 MiB of touched pages, which Linux would carry
        // into a child's `ru_maxrss` at exec.
        let big = vec![1u8; 256 << 20];
        std::hint::black_box(&big);
        let mut sleep = Command::new("sleep");
        sleep.arg("0.3");
        let stats = run_command(&mut sleep, None).unwrap();
        assert_eq!(stats.exit_code, Some(0));
        assert!(
            (1..64 << 10).contains(&stats.max_rss_kib),
            "`sleep` measured at {} KiB",
            stats.max_rss_kib
        );
    }

    #[test]
    fn a_child_larger_than_its_spawner_keeps_its_wait4_peak() {
        assert_eq!(peak_kib(90_000, 20_000, 30_000), 90_000);
        assert_eq!(peak_kib(20_000, 20_000, 3_000), 3_000);
        assert_eq!(peak_kib(20_000, 20_000, 0), 20_000);
    }
}
