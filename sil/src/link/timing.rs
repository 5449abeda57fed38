//! Host timing of the controller step: a fixed-size log-linear histogram (< 1 % error) so
//! tens of millions of steps cost no memory, merged in a fixed order.

use serde::{Deserialize, Serialize};

/// Values below this are counted exactly (ns).
const EXACT: u64 = 256;
/// Sub-buckets per power of two above `EXACT`.
const SUB: u64 = 128;
/// Powers of two covered above `EXACT` (up to 2^(8+48) ns).
const OCTAVES: u64 = 48;
const BUCKETS: usize = (EXACT + SUB * OCTAVES) as usize;

/// Step durations in nanoseconds.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    counts: Vec<u64>,
    total: u64,
    max: u64,
    over_budget: u64,
    budget: u64,
    /// Time one step in `every`; `tick` counts the steps offered since this histogram was made.
    every: u64,
    tick: u64,
}

fn bucket(v: u64) -> usize {
    if v < EXACT {
        return v as usize;
    }
    let octave = 63 - v.leading_zeros() as u64; // ≥ 8
    let sub = (v >> (octave - 7)) - SUB; // 0…127
    (EXACT + (octave - 8) * SUB + sub).min(BUCKETS as u64 - 1) as usize
}

fn bucket_floor(i: usize) -> u64 {
    let i = i as u64;
    if i < EXACT {
        return i;
    }
    let octave = (i - EXACT) / SUB + 8;
    let sub = (i - EXACT) % SUB;
    (SUB + sub) << (octave - 7)
}

impl Histogram {
    /// Empty, counting steps longer than `budget` ns as violations; every step is timed.
    pub fn new(budget: u64) -> Histogram {
        Histogram::sampling(budget, 1)
    }

    /// Empty, timing one step in `every` (a systematic sample: the 1st, the `every`+1-th, …
    /// step offered to [`Histogram::due`]); `every` = 0 is taken as 1.
    pub fn sampling(budget: u64, every: u32) -> Histogram {
        Histogram {
            counts: vec![0; BUCKETS],
            total: 0,
            max: 0,
            over_budget: 0,
            budget,
            every: u64::from(every.max(1)),
            tick: 0,
        }
    }

    /// Whether the step now offered is one to time (counts the offer).
    pub fn due(&mut self) -> bool {
        let due = self.tick % self.every == 0;
        self.tick += 1;
        due
    }

    /// Counts one step.
    pub fn record(&mut self, ns: u64) {
        self.counts[bucket(ns)] += 1;
        self.total += 1;
        self.max = self.max.max(ns);
        self.over_budget += u64::from(ns > self.budget);
    }

    /// Adds another histogram's counts.
    pub fn merge(&mut self, other: &Histogram) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        self.total += other.total;
        self.tick += other.tick;
        self.max = self.max.max(other.max);
        self.over_budget += other.over_budget;
    }

    /// The value below which a fraction `q` of the steps lie (bucket floor, < 1 % low).
    pub fn quantile(&self, q: f64) -> u64 {
        if self.total == 0 {
            return 0;
        }
        let rank = ((q * self.total as f64).ceil() as u64).clamp(1, self.total);
        let mut seen = 0;
        for (i, c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return bucket_floor(i);
            }
        }
        self.max
    }

    /// The summary the report prints.
    pub fn summary(&self) -> TimingSummary {
        TimingSummary {
            steps: self.total,
            step_ns_p50: self.quantile(0.5),
            step_ns_p99: self.quantile(0.99),
            step_ns_max: self.max,
            budget_ns: self.budget,
            budget_violations: self.over_budget,
            sample_every: self.every,
            stepped: self.tick,
        }
    }
}

/// Step-time figures of one configuration or of all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TimingSummary {
    /// Steps timed.
    pub steps: u64,
    /// Median (ns).
    pub step_ns_p50: u64,
    /// 99th percentile (ns).
    pub step_ns_p99: u64,
    /// Longest (ns).
    pub step_ns_max: u64,
    /// Budget (ns).
    pub budget_ns: u64,
    /// Steps over the budget.
    pub budget_violations: u64,
    /// One step in this many was timed: the figures are those of that sample.
    pub sample_every: u64,
    /// Controller steps run (timed or not; slots skipped as idle are not steps).
    pub stepped: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_exact_low_and_within_one_percent_high() {
        for v in [
            0,
            1,
            255,
            256,
            300,
            1000,
            49_999,
            50_000,
            1_000_000,
            123_456_789,
        ] {
            let f = bucket_floor(bucket(v));
            assert!(f <= v && (v - f) as f64 <= 0.01 * v as f64, "{v} -> {f}");
        }
        assert_eq!(bucket_floor(bucket(100)), 100);
    }

    #[test]
    fn quantiles_budget_and_merge() {
        let mut a = Histogram::new(150);
        for v in 1..=100 {
            a.record(v);
        }
        let mut b = Histogram::new(150);
        for v in 101..=200 {
            b.record(v);
        }
        a.merge(&b);
        let s = a.summary();
        assert_eq!(
            (s.steps, s.step_ns_p50, s.step_ns_p99, s.step_ns_max),
            (200, 100, 198, 200)
        );
        assert_eq!(s.budget_violations, 50);
    }

    #[test]
    fn sampling_times_one_step_in_every_starting_with_the_first() {
        let mut h = Histogram::sampling(100, 4);
        let due: Vec<bool> = (0..9).map(|_| h.due()).collect();
        assert_eq!(
            due,
            [true, false, false, false, true, false, false, false, true]
        );
        let mut all = Histogram::sampling(100, 0);
        assert!((0..5).all(|_| all.due()), "0 is taken as every step");
        assert_eq!(all.summary().sample_every, 1);
        h.merge(&all);
        assert_eq!(h.summary().stepped, 14, "steps offered, timed or not");
    }
}
