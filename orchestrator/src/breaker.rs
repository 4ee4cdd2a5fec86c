//! A cell's circuit breaker: a cell whose kits keep failing is taken out of assignment for a
//! while. Pure: the caller passes the time (Unix milliseconds) to every call that needs it.
//!
//! - **Healthy** (closed): each FAILED kit counts, a BUILT kit resets the count; at
//!   [`BreakerConfig::threshold`] consecutive failures the cell is quarantined.
//! - **Quarantined** (open) until its cool-down ends: no kit is placed on it.
//! - **Probation** (half-open), once the cool-down is over ([`Breaker::tick`]): one probe kit at a
//!   time. A built probe makes it healthy; a failed one quarantines it again for twice the
//!   last cool-down, capped at [`BreakerConfig::max_cool_down_ms`].
//! - An operator's [`Breaker::reset`] makes it healthy at once.

/// When a cell is quarantined, and for how long.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BreakerConfig {
    /// Consecutive FAILED kits that quarantine a cell; 0 never does.
    pub threshold: u32,
    /// The first quarantine's length, in milliseconds.
    pub cool_down_ms: i64,
    /// The longest quarantine, however often the probes fail.
    pub max_cool_down_ms: i64,
}

impl Default for BreakerConfig {
    fn default() -> Self {
        BreakerConfig {
            threshold: 2,
            cool_down_ms: 30_000,
            max_cool_down_ms: 600_000,
        }
    }
}

/// Where a cell stands with the breaker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Health {
    /// Takes kits; `failures` FAILED kits in a row so far.
    Healthy {
        /// Consecutive failures since the last built kit.
        failures: u32,
    },
    /// Takes no kit until `until_ms`.
    Quarantined {
        /// When the cool-down ends, Unix milliseconds.
        until_ms: i64,
    },
    /// Cool-down over: takes one probe kit at a time.
    Probation,
}

/// One cell's breaker.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Breaker {
    health: Health,
    /// The length of the last quarantine; 0 when none since the last healthy spell.
    last_cool_down_ms: i64,
}

impl Default for Breaker {
    fn default() -> Self {
        Breaker {
            health: Health::Healthy { failures: 0 },
            last_cool_down_ms: 0,
        }
    }
}

impl Breaker {
    /// Where the cell stands.
    pub fn health(&self) -> Health {
        self.health
    }

    /// A kit of the cell failed at `now_ms`; true when this quarantines the cell.
    pub fn failed(&mut self, config: &BreakerConfig, now_ms: i64) -> bool {
        let cool_down = match self.health {
            Health::Healthy { failures } => {
                let failures = failures + 1;
                if config.threshold == 0 || failures < config.threshold {
                    self.health = Health::Healthy { failures };
                    return false;
                }
                config.cool_down_ms
            }
            // A kit dispatched before the quarantine may still fail: it changes nothing.
            Health::Quarantined { .. } => return false,
            Health::Probation => self
                .last_cool_down_ms
                .max(config.cool_down_ms)
                .saturating_mul(2)
                .min(config.max_cool_down_ms.max(config.cool_down_ms)),
        };
        self.last_cool_down_ms = cool_down;
        self.health = Health::Quarantined {
            until_ms: now_ms.saturating_add(cool_down),
        };
        true
    }

    /// A kit of the cell was built: the cell is healthy, its count starts again.
    pub fn built(&mut self) {
        *self = Breaker::default();
    }

    /// Let the time pass; true when a quarantine ended (the cell is now on probation).
    pub fn tick(&mut self, now_ms: i64) -> bool {
        match self.health {
            Health::Quarantined { until_ms } if now_ms >= until_ms => {
                self.health = Health::Probation;
                true
            }
            _ => false,
        }
    }

    /// An operator's reset: healthy at once, as after a built kit.
    pub fn reset(&mut self) {
        *self = Breaker::default();
    }
}

/// `HH:MM:SS UTC` of a Unix-millisecond time, for reasons operators read.
pub fn clock(ms: i64) -> String {
    let secs = ms.div_euclid(1000).rem_euclid(86_400);
    format!(
        "{:02}:{:02}:{:02} UTC",
        secs / 3600,
        secs % 3600 / 60,
        secs % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const CONFIG: BreakerConfig = BreakerConfig {
        threshold: 2,
        cool_down_ms: 30_000,
        max_cool_down_ms: 100_000,
    };

    fn quarantined(now: i64) -> Breaker {
        let mut b = Breaker::default();
        b.failed(&CONFIG, now);
        assert!(b.failed(&CONFIG, now));
        b
    }

    #[test]
    fn one_failure_short_of_the_threshold_keeps_the_cell_healthy() {
        let mut b = Breaker::default();
        assert!(!b.failed(&CONFIG, 0));
        assert_eq!(b.health(), Health::Healthy { failures: 1 });
    }

    #[test]
    fn the_threshold_quarantines_for_the_cool_down() {
        let b = quarantined(1_000);
        assert_eq!(b.health(), Health::Quarantined { until_ms: 31_000 });
    }

    #[test]
    fn a_built_kit_resets_the_count() {
        let mut b = Breaker::default();
        b.failed(&CONFIG, 0);
        b.built();
        assert!(!b.failed(&CONFIG, 0));
        assert_eq!(b.health(), Health::Healthy { failures: 1 });
    }

    #[test]
    fn the_cool_down_ends_in_probation_not_before() {
        let mut b = quarantined(0);
        assert!(!b.tick(29_999));
        assert!(b.tick(30_000));
        assert_eq!(b.health(), Health::Probation);
        assert!(!b.tick(40_000), "already on probation");
    }

    #[test]
    fn a_built_probe_makes_the_cell_healthy() {
        let mut b = quarantined(0);
        b.tick(30_000);
        b.built();
        assert_eq!(b.health(), Health::Healthy { failures: 0 });
        // The next quarantine is the first again: the base cool-down.
        b.failed(&CONFIG, 50_000);
        b.failed(&CONFIG, 50_000);
        assert_eq!(b.health(), Health::Quarantined { until_ms: 80_000 });
    }

    #[test]
    fn a_failed_probe_doubles_the_cool_down_up_to_the_cap() {
        let mut b = quarantined(0);
        let mut now = 30_000;
        let mut lengths = Vec::new();
        for _ in 0..3 {
            assert!(b.tick(now));
            assert!(b.failed(&CONFIG, now));
            let Health::Quarantined { until_ms } = b.health() else {
                panic!("{b:?}")
            };
            lengths.push(until_ms - now);
            now = until_ms;
        }
        assert_eq!(lengths, [60_000, 100_000, 100_000]);
    }

    #[test]
    fn a_reset_ends_a_quarantine_at_once() {
        let mut b = quarantined(0);
        b.reset();
        assert_eq!(b.health(), Health::Healthy { failures: 0 });
    }

    #[test]
    fn a_late_failure_while_quarantined_changes_nothing() {
        let mut b = quarantined(0);
        assert!(!b.failed(&CONFIG, 10_000));
        assert_eq!(b.health(), Health::Quarantined { until_ms: 30_000 });
    }

    #[test]
    fn threshold_zero_never_quarantines() {
        let config = BreakerConfig {
            threshold: 0,
            ..CONFIG
        };
        let mut b = Breaker::default();
        for _ in 0..10 {
            assert!(!b.failed(&config, 0));
        }
    }

    #[test]
    fn clock_shows_the_time_of_day() {
        assert_eq!(clock(0), "00:00:00 UTC");
        assert_eq!(clock(((13 * 60 + 4) * 60 + 5) * 1000 + 999), "13:04:05 UTC");
    }
}
