//! The sample schedule of a sampled device: samples at `t0 + k / rate` (or
//! at every communication point for rate 0), each taken from the true
//! value `latency` earlier, held at step ends (zero-order hold of the
//! values the master delivered). Shared by the sensor channels and the
//! sonar beams, whose true values are a number and a vehicle pose.

use std::collections::VecDeque;

use crate::DeviceError;

/// Largest number of buffered true values a device keeps (bounds memory
/// for a long latency at a small step: a step that would exceed it fails).
pub const MAX_HISTORY: usize = 1_000_000;

/// Largest sample index (2^53: beyond it sample times are not exact).
pub const MAX_SAMPLE_INDEX: f64 = 9_007_199_254_740_992.0;

/// The schedule and the buffered true values.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SampleClock<T> {
    t0: f64,
    rate: f64,
    latency: f64,
    /// True values `(t, x)` at step ends, oldest first.
    history: VecDeque<(f64, T)>,
    /// Index of the next sample.
    next: u64,
}

impl<T: Copy> SampleClock<T> {
    /// A schedule started at `t0` with true value `x0`; sample 0 is due at
    /// `t0` and taken by the caller from [`SampleClock::value_at`]`(t0)`.
    pub fn new(t0: f64, rate: f64, latency: f64, x0: T) -> SampleClock<T> {
        SampleClock {
            t0,
            rate,
            latency,
            history: VecDeque::from([(t0, x0)]),
            next: 1,
        }
    }

    /// Index of the next sample.
    pub fn next(&self) -> u64 {
        self.next
    }

    /// Buffered true values.
    pub fn history_len(&self) -> usize {
        self.history.len()
    }

    /// The true value a sample at `t` sees: the value delivered at the
    /// last step end at or before `t - latency` (the first one before it).
    pub fn value_at(&self, t: f64) -> Option<T> {
        let t = t - self.latency;
        let eps = 1e-9 * t.abs().max(1.0);
        self.history
            .iter()
            .rev()
            .find(|(ti, _)| *ti <= t + eps)
            .or(self.history.front())
            .map(|(_, x)| *x)
    }

    /// Whether a step ending at `t_end` can be taken; checked before
    /// anything changes, so that a refused step leaves the device as it was.
    pub fn check_step(&self, t_end: f64) -> Result<(), DeviceError> {
        if self.history.len() >= MAX_HISTORY {
            return Err(DeviceError::HistoryFull {
                latency: self.latency,
                capacity: MAX_HISTORY,
            });
        }
        let index = (t_end - self.t0) * self.rate;
        if index.is_nan() || index >= MAX_SAMPLE_INDEX {
            return Err(DeviceError::SampleIndex {
                t_end,
                index,
                rate: self.rate,
                max: MAX_SAMPLE_INDEX,
            });
        }
        Ok(())
    }

    /// The sample a step ending at `t_end` with the true value `x_end`
    /// would take, `(k, true value it sees)`, if one is due in it (the last
    /// one: earlier ones in a long step are superseded), without taking the
    /// step ([`SampleClock::check_step`] first).
    pub fn due(&self, t_end: f64, x_end: T) -> Result<Option<(u64, T)>, DeviceError> {
        self.check_step(t_end)?;
        let last = if self.rate > 0.0 {
            let k = floor((t_end - self.t0) * self.rate + 1e-9);
            (k >= self.next as f64).then_some((self.t0 + k / self.rate, k as u64))
        } else {
            Some((t_end, self.next))
        };
        Ok(last.and_then(|(t_k, k)| {
            let t = t_k - self.latency;
            let eps = 1e-9 * t.abs().max(1.0);
            let seen = if t_end <= t + eps {
                Some(x_end)
            } else {
                self.value_at(t_k)
            };
            seen.map(|x| (k, x))
        }))
    }

    /// The step ending at `t_end` delivered the true value `x_end`
    /// ([`SampleClock::check_step`] first; nothing changes when it
    /// refuses). Returns the sample of [`SampleClock::due`].
    pub fn step(&mut self, t_end: f64, x_end: T) -> Result<Option<(u64, T)>, DeviceError> {
        let sample = self.due(t_end, x_end)?;
        self.history.push_back((t_end, x_end));
        if let Some((k, _)) = sample {
            self.next = k + 1;
        }
        // Keep what the next sample can still need: the last value at or
        // before (next sample time - latency), and everything after it.
        let next_time = if self.rate > 0.0 {
            self.t0 + self.next as f64 / self.rate
        } else {
            t_end
        };
        let needed = next_time - self.latency;
        while self.history.len() > 1 && self.history[1].0 <= needed {
            self.history.pop_front();
        }
        Ok(sample)
    }
}

/// `x.floor()` without the library call `f64::floor` is on a baseline
/// x86-64 (no SSE4.1), which a sample clock makes every step: by
/// truncation and one comparison below 2^52 (above it every `f64` is an
/// integer), the same value for every `x`, NaN and the sign of a zero
/// included.
#[inline]
fn floor(x: f64) -> f64 {
    const INTEGRAL: f64 = 4_503_599_627_370_496.0; // 2^52
    if x.is_nan() || x.abs() >= INTEGRAL {
        return x;
    }
    let t = x as i64 as f64;
    let t = if t > x { t - 1.0 } else { t };
    t.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::floor;

    /// The same bits as `f64::floor` on integers, halves, values next to
    /// integers, both zeros, the ends of the range, infinities and NaN.
    #[test]
    fn floor_is_the_library_floor() {
        let mut xs = vec![
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN,
        ];
        for k in -2000..=2000 {
            let x = f64::from(k) * 0.25;
            xs.extend([x, x.next_up(), x.next_down(), x * 1e10, x * 1e-300]);
        }
        for e in 50..=54 {
            let p = 2f64.powi(e);
            xs.extend([p, p.next_down(), -p, (-p).next_up(), p + 0.5, -p - 0.5]);
        }
        for x in xs {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "{x:e}");
        }
        assert!(floor(f64::NAN).is_nan());
    }
}
