//! A fixed-size latency histogram for long-running processes: constant memory
//! however many samples (articd sees 3.6 million frames an hour at 1 kHz), with
//! quantiles accurate to one bucket (buckets grow by 2^(1/8), about 9 %).

/// Buckets of width 2^(1/8) from 1 µs; the last one holds everything from ≈ 1 h up.
const BUCKETS: usize = 8 * 32;

#[derive(Clone, Debug)]
pub struct Histogram {
    counts: Vec<u64>,
    count: u64,
    max_us: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self {
            counts: vec![0; BUCKETS],
            count: 0,
            max_us: 0,
        }
    }
}

fn bucket(us: u64) -> usize {
    if us <= 1 {
        return 0;
    }
    ((us as f64).log2() * 8.0).floor().min((BUCKETS - 1) as f64) as usize
}

/// The upper edge of bucket `i`, µs.
fn upper(i: usize) -> f64 {
    2f64.powf((i + 1) as f64 / 8.0)
}

impl Histogram {
    pub fn record(&mut self, us: u64) {
        self.counts[bucket(us)] += 1;
        self.count += 1;
        self.max_us = self.max_us.max(us);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max_us(&self) -> u64 {
        self.max_us
    }

    /// The `q`-quantile, µs: the upper edge of the bucket holding it (never above
    /// the maximum seen); `None` without samples.
    pub fn quantile_us(&self, q: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return Some(upper(i).min(self.max_us as f64));
            }
        }
        Some(self.max_us as f64)
    }
}

impl std::fmt::Display for Histogram {
    /// `p50 / p99 / max` in µs, e.g. `42 / 180 / 2300 µs (n 1000)`.
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match (self.quantile_us(0.5), self.quantile_us(0.99)) {
            (Some(a), Some(b)) => write!(f, "{a:.0} / {b:.0} / {} µs (n {})", self.max_us, self.count),
            _ => write!(f, "no samples"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Against the exact nearest-rank quantile of the sorted samples: the
        /// histogram's value is within one bucket above it, never below.
        #[test]
        fn quantiles_are_within_one_bucket_of_the_exact_ones(
            xs in proptest::collection::vec(0u64..10_000_000, 1..400),
            q in 0.0f64..1.0,
        ) {
            let mut h = Histogram::default();
            for &x in &xs {
                h.record(x);
            }
            let mut s = xs.clone();
            s.sort_unstable();
            let rank = ((q * s.len() as f64).ceil() as usize).max(1);
            let exact = s[rank - 1] as f64;
            let got = h.quantile_us(q).unwrap();
            prop_assert!(got >= exact - 1e-9, "{got} < {exact}");
            prop_assert!(got <= (exact.max(1.0) * 2f64.powf(1.0 / 8.0)) + 1e-9, "{got} ≫ {exact}");
            prop_assert_eq!(h.max_us(), *s.last().unwrap());
            prop_assert_eq!(h.count(), xs.len() as u64);
        }
    }

    #[test]
    fn empty_has_no_quantile() {
        assert_eq!(Histogram::default().quantile_us(0.5), None);
        assert_eq!(Histogram::default().to_string(), "no samples");
    }
}
