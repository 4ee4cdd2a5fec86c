//! Simulated time: how long motions take on the wall clock, and the sim clock every timestamp,
//! fault time and vision blackout is measured on.
//!
//! With a factor `k`, a motion of `d` simulated seconds takes `d / k` wall seconds and the sim
//! clock runs `k` times faster than the wall. With `instant`, nothing waits: the sim clock is
//! virtual and advances only by the durations of the motions and dwells the sim performs, so a
//! test sees exactly the same times on every run.

use std::str::FromStr;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How fast simulated time runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeScale {
    /// Simulated seconds per wall second (1 = real time).
    Factor(f64),
    /// No waiting at all.
    Instant,
}

impl Default for TimeScale {
    fn default() -> Self {
        TimeScale::Factor(1.0)
    }
}

/// A time scale that is neither a positive number nor `instant`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "time scale `{0}`: expected a positive number (1 = real time, 10 = ten times faster) or `instant`"
)]
pub struct TimeScaleError(pub String);

impl FromStr for TimeScale {
    type Err = TimeScaleError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.eq_ignore_ascii_case("instant") {
            return Ok(TimeScale::Instant);
        }
        match s.parse::<f64>() {
            Ok(k) if k.is_finite() && k > 0.0 => Ok(TimeScale::Factor(k)),
            _ => Err(TimeScaleError(s.to_string())),
        }
    }
}

/// The sim clock.
#[derive(Debug)]
pub struct SimClock {
    scale: TimeScale,
    start: Instant,
    /// Virtual seconds (instant mode only).
    virtual_secs: Mutex<f64>,
}

impl SimClock {
    /// A clock at zero.
    pub fn new(scale: TimeScale) -> SimClock {
        SimClock {
            scale,
            start: Instant::now(),
            virtual_secs: Mutex::new(0.0),
        }
    }

    /// The time scale.
    pub fn scale(&self) -> TimeScale {
        self.scale
    }

    /// Simulated seconds since the sim started.
    pub fn now(&self) -> f64 {
        match self.scale {
            TimeScale::Factor(k) => self.start.elapsed().as_secs_f64() * k,
            TimeScale::Instant => *self.virtual_secs.lock().unwrap_or_else(|e| e.into_inner()),
        }
    }

    /// Account for `secs` simulated seconds having passed in instant mode (no-op otherwise).
    pub fn advance(&self, secs: f64) {
        if self.scale == TimeScale::Instant {
            *self.virtual_secs.lock().unwrap_or_else(|e| e.into_inner()) += secs.max(0.0);
        }
    }

    /// The wall time that `secs` simulated seconds take (zero in instant mode); a time too
    /// long for a `Duration` (a crawl at a speed of 1e-300 m/s) is the longest one.
    pub fn wall(&self, secs: f64) -> Duration {
        match self.scale {
            TimeScale::Factor(k) => {
                Duration::try_from_secs_f64((secs / k).max(0.0)).unwrap_or(Duration::MAX)
            }
            TimeScale::Instant => Duration::ZERO,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_parse() {
        assert_eq!("10".parse(), Ok(TimeScale::Factor(10.0)));
        assert_eq!("instant".parse(), Ok(TimeScale::Instant));
        assert!("0".parse::<TimeScale>().is_err());
        assert!("fast".parse::<TimeScale>().is_err());
    }

    #[test]
    fn an_instant_clock_moves_only_when_advanced() {
        let c = SimClock::new(TimeScale::Instant);
        assert_eq!(c.now(), 0.0);
        c.advance(2.5);
        assert_eq!(c.now(), 2.5);
        assert_eq!(c.wall(100.0), Duration::ZERO);
    }

    #[test]
    fn a_factor_divides_wall_time() {
        let c = SimClock::new(TimeScale::Factor(10.0));
        assert_eq!(c.wall(5.0), Duration::from_millis(500));
        assert_eq!(c.wall(f64::INFINITY), Duration::MAX);
        assert_eq!(c.wall(f64::NAN), Duration::ZERO);
    }
}
