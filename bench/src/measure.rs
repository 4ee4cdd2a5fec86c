//! What the benches measure with, kept once: latency percentiles, medians of repeated runs,
//! a process's memory from `/proc`, the machine's load, and a free loopback port.

use std::time::{Duration, Instant};

use anyhow::Context;

/// Latencies of one path, read as nearest-rank percentiles in milliseconds.
#[derive(Debug, Default, Clone)]
pub struct Series(Vec<Duration>);

impl Series {
    /// Add one latency.
    pub fn push(&mut self, d: Duration) {
        self.0.push(d);
    }

    /// How many latencies it holds.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The `q` quantile (0 to 1) in milliseconds; NaN when empty.
    pub fn ms(&self, q: f64) -> f64 {
        let mut v = self.0.clone();
        v.sort();
        if v.is_empty() {
            return f64::NAN;
        }
        // Nearest rank: the smallest sample with at least q of them at or below it.
        let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
        v[rank - 1].as_secs_f64() * 1e3
    }

    /// The median in milliseconds.
    pub fn p50(&self) -> f64 {
        self.ms(0.50)
    }

    /// The 99th percentile in milliseconds.
    pub fn p99(&self) -> f64 {
        self.ms(0.99)
    }

    /// The largest in milliseconds.
    pub fn max(&self) -> f64 {
        self.ms(1.0)
    }
}

/// Runs of [`median`]: odd, so the median is one run's time.
const MEDIAN_RUNS: usize = 21;

/// The median wall time of 21 runs of `f`.
pub fn median(mut f: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<Duration> {
    let mut times = Vec::with_capacity(MEDIAN_RUNS);
    for _ in 0..MEDIAN_RUNS {
        let start = Instant::now();
        f()?;
        times.push(start.elapsed());
    }
    times.sort();
    Ok(times[MEDIAN_RUNS / 2])
}

/// A `/proc/<pid>/status` field in KiB (`VmRSS:`, `VmHWM:`, ...).
pub fn proc_status_kib(pid: u32, field: &str) -> anyhow::Result<u64> {
    let path = format!("/proc/{pid}/status");
    let status = std::fs::read_to_string(&path).with_context(|| format!("reading {path}"))?;
    status
        .lines()
        .find_map(|l| l.strip_prefix(field))
        .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse().ok())
        .with_context(|| format!("no {field} in {path}"))
}

/// The machine's one-minute load average, or `unknown`: others' load moves the p99s most.
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into())
}

/// The multi-threaded tokio runtime the Zenoh benches run on.
pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let mut s = Series::default();
        for ms in 1..=100 {
            s.push(Duration::from_millis(ms));
        }
        assert_eq!(s.p50(), 50.0);
        assert_eq!(s.p99(), 99.0);
        assert_eq!(s.max(), 100.0);
        assert!(Series::default().p50().is_nan());
    }
}
