//! Frame-time statistics for `--fps`: the mean hides the frames a participant feels, so the
//! summary gives percentiles, the worst frame and the frames slower than 33 ms (under 30 fps),
//! with and without the first second (shader compilation and the first uploads).

use serde::Serialize;

/// The interval a frame may take before a participant sees a hitch (30 fps).
pub const SLOW_MS: f64 = 33.0;

/// Intervals between presented frames, in order.
#[derive(Clone, Debug, Default)]
pub struct FrameTimes {
    /// (seconds since the first frame at this frame's end, interval in ms).
    intervals: Vec<(f64, f32)>,
}

/// What `--fps` prints about frame times (milliseconds).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FrameTimeSummary {
    pub mean_ms: f64,
    pub p50_ms: f64,
    pub p95_ms: f64,
    pub p99_ms: f64,
    pub worst_ms: f64,
    /// Frames slower than [`SLOW_MS`].
    pub over_33ms: usize,
    /// The same after the first second.
    pub over_33ms_after_1s: usize,
    /// p99 after the first second.
    pub p99_after_1s_ms: f64,
}

/// The nearest-rank percentile (the smallest value with at least q of the data at or below it)
/// of sorted data.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

impl FrameTimes {
    /// A frame ended `at` seconds after the first one, `interval_s` after the frame before.
    pub fn record(&mut self, at: f64, interval_s: f64) {
        self.intervals.push((at, (interval_s * 1000.0) as f32));
    }

    pub fn summary(&self) -> FrameTimeSummary {
        let sorted = |after: f64| {
            let mut v: Vec<f64> = self
                .intervals
                .iter()
                .filter(|(t, _)| *t > after)
                .map(|(_, ms)| f64::from(*ms))
                .collect();
            v.sort_by(f64::total_cmp);
            v
        };
        let all = sorted(f64::NEG_INFINITY);
        let late = sorted(1.0);
        // Microseconds are all a frame time needs; more digits would only be noise in the JSON.
        let us = |ms: f64| (ms * 1000.0).round() / 1000.0;
        FrameTimeSummary {
            mean_ms: us(if all.is_empty() {
                0.0
            } else {
                all.iter().sum::<f64>() / all.len() as f64
            }),
            p50_ms: us(percentile(&all, 0.50)),
            p95_ms: us(percentile(&all, 0.95)),
            p99_ms: us(percentile(&all, 0.99)),
            worst_ms: us(all.last().copied().unwrap_or(0.0)),
            over_33ms: all.iter().filter(|ms| **ms > SLOW_MS).count(),
            over_33ms_after_1s: late.iter().filter(|ms| **ms > SLOW_MS).count(),
            p99_after_1s_ms: us(percentile(&late, 0.99)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 50.0);
        assert_eq!(percentile(&v, 0.95), 95.0);
        assert_eq!(percentile(&v, 0.99), 99.0);
        assert_eq!(percentile(&[7.0], 0.99), 7.0);
        assert_eq!(percentile(&[], 0.5), 0.0);
    }

    #[test]
    fn a_slow_first_second_is_counted_apart() {
        let mut f = FrameTimes::default();
        // Two 200 ms frames while shaders compile, then 16 ms frames for 2 s, one 40 ms hitch.
        f.record(0.2, 0.2);
        f.record(0.4, 0.2);
        let mut t = 0.4;
        for i in 0..125 {
            let dt = if i == 100 { 0.040 } else { 0.016 };
            t += dt;
            f.record(t, dt);
        }
        let s = f.summary();
        assert_eq!(s.over_33ms, 3);
        assert_eq!(s.over_33ms_after_1s, 1);
        assert!((s.worst_ms - 200.0).abs() < 1e-3, "{s:?}");
        assert!((s.p50_ms - 16.0).abs() < 1e-3, "{s:?}");
        assert!(s.p99_after_1s_ms < 41.0, "{s:?}");
    }
}
