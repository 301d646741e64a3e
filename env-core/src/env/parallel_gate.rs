//! Whether the batch's next call runs on its worker pool or on the calling thread alone.
//!
//! A fork–join step waits for its slowest thread. Where the host's other work holds the cores, the
//! scheduler parks a worker for a whole time slice (milliseconds, against a step of ~0.2 ms), and on the
//! 2-core machine two threads then stepped a batch of 8 at 0.2–0.5 times the speed of one. The gate
//! watches each parallel call against what the calling thread alone would have taken (its own time per
//! item in that call, times the items) and, while parallel calls are slower on average, steps the batch
//! on the calling thread for a spell of calls, then tries the pool again. Spells that end in slow
//! calls again double, up to [`MAX_SPELL`]. Which thread steps an env never changes its result, so the
//! gate changes timing only.

/// Serial calls after the first slow streak.
pub(crate) const FIRST_SPELL: u32 = 64;
/// Longest serial spell (calls): a probe of the pool at least this often.
pub(crate) const MAX_SPELL: u32 = 4096;
/// Weight of the newest call in the running mean of parallel time over serial estimate.
const NEW_WEIGHT: f64 = 0.1;
/// A call counts at most this many times the estimate, so that one hiccup (a page fault, a reset)
/// cannot start a spell: four slow calls in a row from the start value can.
const MAX_COUNTED_RATIO: f64 = 2.0;
/// The running mean's value at the start and after each spell: about what two free cores give.
const START_RATIO: f64 = 0.55;
/// Parallel calls after a spell within which falling back again doubles the next spell.
const RELAPSE_CALLS: u32 = 16;

/// The gate's state: a running mean of how parallel calls compare with the serial estimate.
#[derive(Debug, Clone)]
pub(crate) struct ParallelGate {
    /// Running mean of (parallel call time) / (the caller's time per item × items).
    ratio: f64,
    /// Serial calls left in the current spell.
    serial_left: u32,
    /// Length of the next spell.
    spell: u32,
    /// Parallel calls since the last spell ended.
    since_spell: u32,
}

impl Default for ParallelGate {
    fn default() -> Self {
        Self {
            ratio: START_RATIO,
            serial_left: 0,
            spell: FIRST_SPELL,
            since_spell: u32::MAX,
        }
    }
}

impl ParallelGate {
    /// Whether the next call may use the pool (else it runs on the calling thread; counts the call).
    pub(crate) fn parallel(&mut self) -> bool {
        if self.serial_left > 0 {
            self.serial_left -= 1;
            false
        } else {
            true
        }
    }

    /// Records a parallel call that took `wall` seconds where the calling thread alone would have taken
    /// about `serial_estimate` (`None`: the caller stepped nothing, so there is no estimate).
    pub(crate) fn record(&mut self, wall: f64, serial_estimate: Option<f64>) {
        let Some(estimate) = serial_estimate.filter(|e| *e > 0.0) else {
            return;
        };
        self.since_spell = self.since_spell.saturating_add(1);
        let ratio = (wall / estimate).min(MAX_COUNTED_RATIO);
        self.ratio += NEW_WEIGHT * (ratio - self.ratio);
        if self.ratio > 1.0 {
            self.spell = if self.since_spell <= RELAPSE_CALLS {
                (self.spell * 2).min(MAX_SPELL)
            } else {
                FIRST_SPELL
            };
            self.serial_left = self.spell;
            self.ratio = START_RATIO;
            self.since_spell = 0;
        }
    }
}

#[cfg(test)]
impl ParallelGate {
    /// Starts a serial spell of `calls` calls (tests of the serial path).
    pub(crate) fn force_spell(&mut self, calls: u32) {
        self.serial_left = calls;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calls(gate: &mut ParallelGate, n: usize, ratio: f64) -> usize {
        (0..n)
            .filter(|_| {
                let parallel = gate.parallel();
                if parallel {
                    gate.record(ratio, Some(1.0));
                }
                parallel
            })
            .count()
    }

    #[test]
    fn fast_parallel_calls_stay_parallel() {
        let mut gate = ParallelGate::default();
        assert_eq!(calls(&mut gate, 10_000, 0.6), 10_000);
        // Isolated slow calls among fast ones (one in five, each 10x) do not switch.
        for _ in 0..1_000 {
            calls(&mut gate, 4, 0.6);
            gate.record(10.0, Some(1.0));
            assert_eq!(gate.serial_left, 0);
        }
    }

    #[test]
    fn slow_parallel_calls_fall_back_and_probe_with_doubling_spells() {
        let mut gate = ParallelGate::default();
        // Four calls at 3x the serial estimate lift the mean above 1; three do not.
        assert_eq!(calls(&mut gate, 3, 3.0), 3);
        assert_eq!(gate.serial_left, 0);
        assert_eq!(calls(&mut gate, 1, 3.0), 1);
        assert_eq!(gate.serial_left, FIRST_SPELL);
        assert_eq!(calls(&mut gate, FIRST_SPELL as usize, 3.0), 0);
        // Each probe that is slow again doubles the spell; over many calls few are parallel.
        let parallel = calls(&mut gate, 40_000, 3.0);
        assert!(parallel < 40_000 / 200, "{parallel} parallel calls");
        assert_eq!(gate.spell, MAX_SPELL);
    }

    #[test]
    fn recovery_resets_the_spell() {
        let mut gate = ParallelGate::default();
        calls(&mut gate, 20_000, 3.0);
        assert_eq!(gate.spell, MAX_SPELL);
        // The host frees its cores: after the spell, parallel calls stay parallel.
        calls(&mut gate, MAX_SPELL as usize, 0.6);
        assert_eq!(gate.serial_left, 0);
        assert_eq!(calls(&mut gate, 1_000, 0.6), 1_000);
        // A later slowdown starts again with the first spell.
        assert_eq!(calls(&mut gate, 4, 3.0), 4);
        assert_eq!(gate.serial_left, FIRST_SPELL);
    }

    #[test]
    fn calls_without_an_estimate_change_nothing() {
        let mut gate = ParallelGate::default();
        for _ in 0..100 {
            gate.record(10.0, None);
            gate.record(10.0, Some(0.0));
        }
        assert_eq!(gate.serial_left, 0);
        assert_eq!(gate.ratio, START_RATIO);
    }
}
