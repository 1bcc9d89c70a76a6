//! The estimator's stationary resolution: what the estimate can resolve
//! at the design point in the periodic regime of the sample pattern, for
//! the funnel floors and boundary layers of the laws (`docs/controller.md`
//! §5-6), by the covariance recursion from sample step to sample step.

use std::collections::VecDeque;

use super::{Estimator, Matrix, Sensor, Vector, apply, initial_covariance};
use crate::covariance::{Sparse, Transition};
use crate::numeric;

impl Estimator {
    /// The standard deviations of the linear functions `rows` of the
    /// current estimate in the stationary (periodic) regime of the sample
    /// pattern at step `h`: the largest over the last second of a
    /// `duration`-second run of the covariance recursion from the initial
    /// covariance, each sample applied as soon as it is taken and then
    /// predicted over the longest latency before it counts (conservative
    /// when the latencies differ). What the estimate can resolve, for the
    /// funnel floors and boundary layers of the laws. The covariance is
    /// predicted from sample step to sample step (and through the steps of
    /// the last second), by the transitions of the design point's model
    /// over those gaps, each formed once.
    pub fn stationary_std<const R: usize>(
        &self,
        rows: &[Vector; R],
        h: f64,
        duration: f64,
    ) -> [f64; R] {
        let a = Sparse::of(&self.a);
        let mut gaps = Gaps::new(a, self.noise, h);
        let delay = (self.params.max_latency() / h).round() as usize;
        let steps = (duration / h).ceil().max(1.0) as usize;
        let tail = ((1.0 / h).ceil() as usize).min(steps);
        // The covariance after the samples of step `at`.
        let mut p = initial_covariance(&self.params.disturbance);
        let mut at = 0;
        // Recent sample steps and their posteriors, oldest first.
        let mut samples: VecDeque<(usize, Matrix)> = VecDeque::new();
        let mut clocks = [-1.0f64; 4];
        let mut worst = [0.0f64; R];
        let mut x = Vector::zeros();
        // The last step's delayed covariance and the sample it came from.
        let mut known: Option<(usize, Matrix)> = None;
        for k in 0..steps {
            let t = k as f64 * h;
            let mut taken = false;
            for sensor in Sensor::ALL {
                if !self.params.uses(sensor) {
                    continue;
                }
                let ch = self.params.channel(sensor);
                let due = if ch.rate <= 0.0 {
                    true
                } else {
                    let i = numeric::floor(t * ch.rate + 1e-9);
                    let new = i > clocks[sensor as usize];
                    clocks[sensor as usize] = i;
                    new
                };
                if due {
                    if !taken && k > at {
                        gaps.get(k - at).apply_in_place(&mut p);
                        at = k;
                    }
                    taken = true;
                    let r = ch.variance(sensor.floor());
                    apply(&mut x, &mut p, sensor.state() as usize, 0.0, r);
                }
            }
            if taken {
                samples.push_back((k, p));
            }
            while samples.len() > 1 && samples[1].0 + delay <= k {
                samples.pop_front();
            }
            if k + tail >= steps {
                // What the delayed filter knows now: the posterior `delay`
                // steps ago (the newest sample step at or before it,
                // predicted), predicted to now: one step on from the last
                // step's while that sample stays the newest.
                let (s, ps) = &samples[0];
                let pd = match known {
                    Some((from, ref prev)) if from == *s && k > *s => gaps.get(1).apply(prev),
                    _ if k > *s => gaps.get(k - s).apply(ps),
                    _ => *ps,
                };
                for (w, row) in worst.iter_mut().zip(rows) {
                    *w = w.max((row.transpose() * pd * row)[(0, 0)].max(0.0).sqrt());
                }
                known = Some((*s, pd));
            }
        }
        worst
    }
}

/// The transitions of a constant model over gaps of whole steps, each
/// formed once when first asked for.
struct Gaps {
    a: Sparse,
    q: Vector,
    h: f64,
    formed: Vec<(usize, Transition)>,
}

impl Gaps {
    fn new(a: Sparse, q: Vector, h: f64) -> Gaps {
        Gaps {
            a,
            q,
            h,
            formed: Vec::new(),
        }
    }

    /// The transition over `steps` steps.
    fn get(&mut self, steps: usize) -> &Transition {
        let i = match self.formed.iter().position(|(s, _)| *s == steps) {
            Some(i) => i,
            None => {
                let tr = Transition::new(&self.a, &self.q, steps as f64 * self.h);
                self.formed.push((steps, tr));
                self.formed.len() - 1
            }
        };
        &self.formed[i].1
    }
}
