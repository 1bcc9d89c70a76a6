//! The preview planner of the bottom follower (`docs/guidance.md` item 4):
//! the reference `(p, v) = (z_ref, z_ref')` as a double integrator
//! `p'' = a` whose acceleration, piecewise constant over [`BLOCKS`] blocks
//! of the horizon `[0, T]` and within `+/-accel_max`, minimises
//!
//! ```text
//! J = integral_0^T (p - r)^2 + (2 / w^2) (v - r')^2 dt + integral_0^T a^2 / w^4 dt
//! ```
//!
//! for the target `r(t + tau)` sampled over the horizon (from the seabed
//! profile): a box-constrained quadratic programme in the block
//! accelerations, solved exactly by an active-set method ([`solve_box_qp`]).
//! Without a horizon and without the bound this is the LQ problem whose
//! solution is the critically damped follower with rate feed-forward at
//! `w` (both closed-loop poles at `-w`, the Riccati feedback `[w^2, 2 w]`;
//! `docs/guidance.md` item 4 derives it and its preview kernel): the
//! weights keep that meaning. With the bound inside the optimisation the
//! planner knows it cannot turn faster than `accel_max` and starts a climb
//! or a pull-out early enough, where the first version clamped an
//! unbounded law after the fact and chased what it could not fly.
//!
//! The blocks grow along the horizon ([`BLOCK_ENDS`]): what is flown is
//! the first, one sample long, before the next plan. The positions and
//! rates at the samples are exact for piecewise-constant accelerations
//! ([`gain_position`], [`gain_rate`]); the integrals are sums over the
//! samples (rectangle rule at spacing `dt`), the target's rate only
//! through an integration by parts.

/// Samples of the target over the horizon, beyond the one at `tau = 0`.
pub const PREVIEW_SAMPLES: usize = 60;
/// Acceleration blocks over the horizon.
pub const BLOCKS: usize = 12;
/// The sample each block ends at: one sample long at first, where the plan
/// is flown (so that the flown acceleration is the instantaneous optimum,
/// not a block's average), twelve at the end of the horizon.
pub const BLOCK_ENDS: [usize; BLOCKS] = [1, 2, 4, 6, 9, 13, 18, 24, 31, 39, 48, 60];

/// Largest number of active-set iterations of [`solve_box_qp`] (each adds
/// or releases bounds); beyond it the last iterate is returned, clamped.
pub const MAX_QP_ITERATIONS: usize = 4 * BLOCKS;

/// A vector of block accelerations.
pub type Blocks = [f64; BLOCKS];

/// Which bound a block's acceleration is held at in the active set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Bound {
    /// Free.
    #[default]
    Free,
    /// At `-accel_max`.
    Lower,
    /// At `+accel_max`.
    Upper,
}

/// The planner's fixed quantities for one bandwidth and horizon.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PreviewPlanner {
    /// Bandwidth `w` [rad/s].
    w: f64,
    /// Sample spacing `T / PREVIEW_SAMPLES` [s].
    dt: f64,
    /// The cost's Hessian in the block accelerations.
    hessian: Hessian,
    /// The gradient as the linear map it is ([`PreviewPlanner::gradient`]):
    /// its coefficients of `p`, `v` and, per sample,
    /// of `r[k]` (a row of [`BLOCKS`] each, so that [`PreviewPlanner::plan`]
    /// forms it in `PREVIEW_SAMPLES + 3` vector updates).
    gradient_map: Vec<Blocks>,
}

/// The rate gained by sample time `tau` from a unit acceleration over the
/// block `[t0, t0 + tb]`: `clamp(tau - t0, 0, tb)` [s].
pub fn gain_rate(tau: f64, t0: f64, tb: f64) -> f64 {
    (tau - t0).clamp(0.0, tb)
}

/// The position gained by sample time `tau` from a unit acceleration over
/// the block `[t0, t0 + tb]` (the integral of [`gain_rate`]): 0 before it,
/// `(tau - t0)^2 / 2` within it, `tb^2 / 2 + tb (tau - t0 - tb)` after it
/// [s^2].
pub fn gain_position(tau: f64, t0: f64, tb: f64) -> f64 {
    let s = tau - t0;
    if s <= 0.0 {
        0.0
    } else if s <= tb {
        0.5 * s * s
    } else {
        tb * (s - 0.5 * tb)
    }
}

/// Block `b`'s start and length in samples.
pub fn block_span(b: usize) -> (usize, usize) {
    let start = if b == 0 { 0 } else { BLOCK_ENDS[b - 1] };
    (start, BLOCK_ENDS[b] - start)
}

impl PreviewPlanner {
    /// The planner for bandwidth `w` [rad/s] and horizon `horizon` [s]: the
    /// Hessian `dt (S'S + (2/w^2) T'T) + (tb / w^4) I` of the cost in the
    /// block accelerations (`tb` each block's length), `S`, `T` the
    /// position and rate gains of [`gain_position`], [`gain_rate`] at the
    /// samples.
    pub fn new(w: f64, horizon: f64) -> PreviewPlanner {
        let dt = horizon / PREVIEW_SAMPLES as f64;
        let rate_weight = 2.0 / (w * w);
        let mut hessian = vec![0.0; BLOCKS * BLOCKS];
        let gains = |tau: f64, b: usize| {
            let (start, len) = block_span(b);
            let (t0, tb) = (start as f64 * dt, len as f64 * dt);
            (gain_position(tau, t0, tb), gain_rate(tau, t0, tb))
        };
        for j in 1..=PREVIEW_SAMPLES {
            let tau = j as f64 * dt;
            for b in 0..BLOCKS {
                let (sb, rb) = gains(tau, b);
                for c in 0..BLOCKS {
                    let (sc, rc) = gains(tau, c);
                    hessian[b * BLOCKS + c] += dt * (sb * sc + rate_weight * rb * rc);
                }
            }
        }
        for b in 0..BLOCKS {
            hessian[b * BLOCKS + b] += block_span(b).1 as f64 * dt / w.powi(4);
        }
        let mut pl = PreviewPlanner {
            w,
            dt,
            hessian: Hessian::new(hessian),
            gradient_map: Vec::new(),
        };
        pl.gradient_map = pl.linear_gradient();
        pl
    }

    /// The coefficients of [`PreviewPlanner::gradient`], which is linear in
    /// `p`, `v` and `r` with no constant term: row 0 multiplies `p`, row 1
    /// `v`, row `2 + k` the target sample `r[k]`. Read off its two sums
    /// term by term: `dt S_b (p + v tau - r_j)` and `dt (2/w^2) T_b v` per
    /// sample, `-(2/w^2) (tb r(T) - trapezoid of r over block b)` per block.
    // `b` is a column of several rows (p, v and a target's).
    #[allow(clippy::needless_range_loop)]
    fn linear_gradient(&self) -> Vec<Blocks> {
        let (dt, rate_weight) = (self.dt, 2.0 / (self.w * self.w));
        let mut map = vec![[0.0; BLOCKS]; PREVIEW_SAMPLES + 3];
        for j in 1..=PREVIEW_SAMPLES {
            let tau = j as f64 * dt;
            for b in 0..BLOCKS {
                let (start, len) = block_span(b);
                if start >= j {
                    break;
                }
                let (t0, tb) = (start as f64 * dt, len as f64 * dt);
                let s = dt * gain_position(tau, t0, tb);
                map[0][b] += s;
                map[1][b] += s * tau + dt * rate_weight * gain_rate(tau, t0, tb);
                map[2 + j][b] -= s;
            }
        }
        for b in 0..BLOCKS {
            let (start, len) = block_span(b);
            map[2 + PREVIEW_SAMPLES][b] -= rate_weight * len as f64 * dt;
            for k in start..=start + len {
                let end = k == start || k == start + len;
                map[2 + k][b] += rate_weight * dt * if end { 0.5 } else { 1.0 };
            }
        }
        map
    }

    /// The cost's gradient at zero acceleration for the reference `(p, v)`
    /// and the target samples `r[k]` at `tau = k dt` (`PREVIEW_SAMPLES + 1`
    /// of them): `dt S' (p + v tau - r)` and the rate term `(2/w^2)
    /// integral_0^T T_b(tau) (v - r'(tau)) d tau`, its `r'` part integrated
    /// by parts (`T_b` rises by 1 per second over block `b` only):
    /// `integral T_b r' = tb r(T) - integral_block r` (trapezoid over the
    /// block's samples), so that the targets' noise is never differentiated.
    /// Formed by the map [`PreviewPlanner::linear_gradient`] tabulated at
    /// construction (the same value as the sums up to rounding: a test
    /// compares them).
    fn gradient(&self, p: f64, v: f64, r: &[f64]) -> Blocks {
        let (rows, targets) = self.gradient_map.split_at(2);
        let mut g = [0.0; BLOCKS];
        for (x, row) in [p, v].iter().chain(r).zip(rows.iter().chain(targets)) {
            for (gb, c) in g.iter_mut().zip(row) {
                *gb += c * x;
            }
        }
        g
    }

    /// Sample spacing [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The block that is flown at `age` seconds after the plan (the last
    /// beyond the horizon).
    pub fn block_at(&self, age: f64) -> usize {
        let sample = (age / self.dt + 1e-9).floor() as usize;
        BLOCK_ENDS
            .iter()
            .position(|end| sample < *end)
            .unwrap_or(BLOCKS - 1)
    }

    /// [`PreviewPlanner::gradient`] summed over the horizon as written
    /// there (the reference the tabulated map is tested against).
    #[cfg(test)]
    fn gradient_by_sums(&self, p: f64, v: f64, r: &[f64]) -> Blocks {
        let dt = self.dt;
        let rate_weight = 2.0 / (self.w * self.w);
        let mut g = [0.0; BLOCKS];
        // `j` is the sample's time and the blocks' bound as well as r's index.
        #[allow(clippy::needless_range_loop)]
        for j in 1..=PREVIEW_SAMPLES {
            let tau = j as f64 * dt;
            let ep = p + v * tau - r[j];
            // Blocks starting at or after sample j gain nothing by it.
            for (b, gb) in g.iter_mut().enumerate() {
                let (start, len) = block_span(b);
                if start >= j {
                    break;
                }
                let (t0, tb) = (start as f64 * dt, len as f64 * dt);
                *gb += dt
                    * (gain_position(tau, t0, tb) * ep + rate_weight * gain_rate(tau, t0, tb) * v);
            }
        }
        for (b, gb) in g.iter_mut().enumerate() {
            let (start, len) = block_span(b);
            let block_integral = dt
                * (0.5 * (r[start] + r[start + len])
                    + r[start + 1..start + len].iter().sum::<f64>());
            *gb -= rate_weight * (len as f64 * dt * r[PREVIEW_SAMPLES] - block_integral);
        }
        g
    }

    /// The planned block accelerations from `(p, v)` for the target `r`
    /// (as [`PreviewPlanner::gradient`]) within `+/-accel_max`, the active
    /// set `active` warm-starting the solver and updated by it.
    pub fn plan(
        &self,
        p: f64,
        v: f64,
        r: &[f64],
        accel_max: f64,
        active: &mut [Bound; BLOCKS],
    ) -> Blocks {
        let g = self.gradient(p, v, r);
        solve_box_qp(&self.hessian, &g, accel_max, active)
    }
}

/// The minimiser of `a' H a / 2 + g' a` subject to `|a_b| <= bound`, `H`
/// symmetric positive definite (row-major): an active-set method on the
/// bounds. With the bounds of `active` held, the free accelerations solve
/// their normal equations (Cholesky); free ones beyond a bound join it; a
/// held one whose multiplier has the wrong sign (the cost falls inward) is
/// released, the largest first; it stops when neither happens (the KKT
/// conditions hold: the exact optimum). `active` starts from the previous
/// plan's and is left at this one's. After [`MAX_QP_ITERATIONS`] the last
/// iterate, clamped, is returned (feasible; not met in the tests).
pub fn solve_box_qp(h: &Hessian, g: &Blocks, bound: f64, active: &mut [Bound; BLOCKS]) -> Blocks {
    let mut a = [0.0; BLOCKS];
    for _ in 0..MAX_QP_ITERATIONS {
        solve_free(h, g, bound, active, &mut a);
        let mut beyond = false;
        for (ab, act) in a.iter().zip(active.iter_mut()) {
            if *act == Bound::Free && ab.abs() > bound {
                *act = if *ab > 0.0 {
                    Bound::Upper
                } else {
                    Bound::Lower
                };
                beyond = true;
            }
        }
        if beyond {
            continue;
        }
        // The multipliers: the cost's slope at a held bound, pointing inward.
        let mut worst = None;
        let mut worst_slope = 1e-12 * (1.0 + g.iter().map(|x| x.abs()).fold(0.0, f64::max));
        for b in 0..BLOCKS {
            let slope: f64 = (0..BLOCKS).map(|c| h.at(b, c) * a[c]).sum::<f64>() + g[b];
            let inward = match active[b] {
                Bound::Upper => slope,
                Bound::Lower => -slope,
                Bound::Free => continue,
            };
            if inward > worst_slope {
                worst_slope = inward;
                worst = Some(b);
            }
        }
        match worst {
            Some(b) => active[b] = Bound::Free,
            None => return a,
        }
    }
    a.map(|x| x.clamp(-bound, bound))
}

/// The accelerations with the bounds of `active` held and the free ones
/// solving `H_FF a_F = -(g_F + H_FB a_B)` (Cholesky of the free block;
/// the whole `H`'s, kept by [`Hessian`], when no bound is held: the same
/// factor the free block's would be).
fn solve_free(h: &Hessian, g: &Blocks, bound: f64, active: &[Bound; BLOCKS], a: &mut Blocks) {
    let (all_free, h) = (&h.all_free, &h.entries[..]);
    let mut free = [0usize; BLOCKS];
    let mut n = 0;
    for b in 0..BLOCKS {
        match active[b] {
            Bound::Upper => a[b] = bound,
            Bound::Lower => a[b] = -bound,
            Bound::Free => {
                free[n] = b;
                n += 1;
            }
        }
    }
    // The reduced system, then its Cholesky factor in place (lower).
    let mut m = [[0.0; BLOCKS]; BLOCKS];
    let mut rhs = [0.0; BLOCKS];
    for i in 0..n {
        let bi = free[i];
        rhs[i] = -g[bi]
            - (0..BLOCKS)
                .filter(|c| active[*c] != Bound::Free)
                .map(|c| h[bi * BLOCKS + c] * a[c])
                .sum::<f64>();
        if n < BLOCKS {
            for j in 0..=i {
                m[i][j] = h[bi * BLOCKS + free[j]];
            }
        }
    }
    let m = if n < BLOCKS {
        cholesky_in_place(&mut m, n);
        &m
    } else {
        all_free
    };
    // Forward, then back substitution.
    for i in 0..n {
        rhs[i] = (rhs[i] - (0..i).map(|k| m[i][k] * rhs[k]).sum::<f64>()) / m[i][i];
    }
    for i in (0..n).rev() {
        rhs[i] = (rhs[i] - (i + 1..n).map(|k| m[k][i] * rhs[k]).sum::<f64>()) / m[i][i];
    }
    for i in 0..n {
        a[free[i]] = rhs[i];
    }
}

/// A lower-triangular factor of [`BLOCKS`] rows (of which the first `n`
/// are used).
pub type Factor = [[f64; BLOCKS]; BLOCKS];

/// The QP's Hessian in the block accelerations (row-major) with the
/// Cholesky factor of the whole matrix, the free block's when no bound is
/// held (the common plan), factorised once with it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Hessian {
    entries: Vec<f64>,
    all_free: Factor,
}

impl Hessian {
    /// `entries` (`BLOCKS x BLOCKS`, row-major, symmetric positive
    /// definite) and their factor.
    pub fn new(entries: Vec<f64>) -> Hessian {
        let mut all_free = [[0.0; BLOCKS]; BLOCKS];
        for (i, row) in all_free.iter_mut().enumerate() {
            row[..=i].copy_from_slice(&entries[i * BLOCKS..=i * BLOCKS + i]);
        }
        cholesky_in_place(&mut all_free, BLOCKS);
        Hessian { entries, all_free }
    }

    /// Entry `(b, c)`.
    pub fn at(&self, b: usize, c: usize) -> f64 {
        self.entries[b * BLOCKS + c]
    }
}

/// The Cholesky factor (lower) of the symmetric matrix whose lower
/// triangle is `m`'s first `n` rows, in place.
fn cholesky_in_place(m: &mut Factor, n: usize) {
    for i in 0..n {
        for j in 0..=i {
            let s = m[i][j] - (0..j).map(|k| m[i][k] * m[j][k]).sum::<f64>();
            m[i][j] = if i == j {
                s.max(1e-300).sqrt()
            } else {
                s / m[j][j]
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrate the first block of each plan over `h`, re-planning every
    /// step, from rest at 0: the positions.
    fn fly(pl: &PreviewPlanner, target: impl Fn(f64) -> f64, bound: f64, steps: usize) -> Vec<f64> {
        let h = 0.01;
        let (mut p, mut v) = (0.0, 0.0);
        let mut active = [Bound::Free; BLOCKS];
        let mut out = Vec::with_capacity(steps);
        for k in 0..steps {
            let t = k as f64 * h;
            let r: Vec<f64> = (0..=PREVIEW_SAMPLES)
                .map(|i| target(t + i as f64 * pl.dt()))
                .collect();
            let a = pl.plan(p, v, &r, bound, &mut active)[0];
            let v1 = v + a * h;
            p += 0.5 * (v + v1) * h;
            v = v1;
            out.push(p);
        }
        out
    }

    /// The gains are the exact integrals of a block's unit acceleration.
    #[test]
    fn gains_integrate_a_block() {
        let (t0, tb) = (1.0, 0.5);
        for tau in [0.5, 1.0, 1.2, 1.5, 3.0] {
            let n = 200_000;
            let dt = tau / n as f64;
            let (mut v, mut p) = (0.0, 0.0);
            for k in 0..n {
                let s = (k as f64 + 0.5) * dt;
                let a = if s > t0 && s < t0 + tb { 1.0 } else { 0.0 };
                p += (v + 0.5 * a * dt) * dt;
                v += a * dt;
            }
            // Within a cell of the block's ends (dt = tau / n).
            assert!((v - gain_rate(tau, t0, tb)).abs() < 2.0 * dt, "{tau}");
            assert!((p - gain_position(tau, t0, tb)).abs() < 2.0 * dt, "{tau}");
        }
    }

    /// Uniform numbers in `[-0.5, 0.5)` from `seed` (a linear congruential
    /// generator: the random cases are the same on every run).
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The gradient's linear map gives the direct sums' value on random
    /// references and targets, to rounding.
    #[test]
    fn the_linear_gradient_is_the_gradient() {
        let pl = PreviewPlanner::new(0.7, 6.0);
        let mut next = uniform(11);
        for case in 0..200 {
            let r: Vec<f64> = (0..=PREVIEW_SAMPLES).map(|_| 20.0 + 6.0 * next()).collect();
            let (p, v) = (20.0 + 4.0 * next(), next());
            let (direct, fast) = (pl.gradient_by_sums(p, v, &r), pl.gradient(p, v, &r));
            let scale = direct.iter().map(|x| x.abs()).fold(0.0, f64::max);
            for (d, f) in direct.iter().zip(fast) {
                assert!((d - f).abs() <= 1e-12 * scale, "case {case}: {d} vs {f}");
            }
        }
    }

    /// Random problems: the result keeps the bound and meets the KKT
    /// conditions (free: zero slope; at a bound: the cost rises inward), the
    /// independent certificate of the optimum of a convex QP; and a warm
    /// start from the answer's active set returns it at once.
    #[test]
    fn box_qp_meets_the_kkt_conditions() {
        let pl = PreviewPlanner::new(0.7, 6.0);
        let mut next = uniform(7);
        for case in 0..200 {
            let r: Vec<f64> = (0..=PREVIEW_SAMPLES).map(|_| 20.0 + 6.0 * next()).collect();
            let (p, v, bound) = (20.0 + 4.0 * next(), next(), 0.05 + 0.2 * (next() + 0.5));
            let mut active = [Bound::Free; BLOCKS];
            let a = pl.plan(p, v, &r, bound, &mut active);
            let g = pl.gradient(p, v, &r);
            for b in 0..BLOCKS {
                assert!(a[b].abs() <= bound * (1.0 + 1e-12), "case {case}");
                let slope: f64 =
                    (0..BLOCKS).map(|c| pl.hessian.at(b, c) * a[c]).sum::<f64>() + g[b];
                let scale = 1e-9 * (1.0 + g.iter().map(|x| x.abs()).fold(0.0, f64::max));
                match active[b] {
                    Bound::Free => assert!(slope.abs() <= scale, "case {case}: {slope}"),
                    Bound::Upper => assert!(a[b] == bound && slope <= scale, "case {case}"),
                    Bound::Lower => assert!(a[b] == -bound && slope >= -scale, "case {case}"),
                }
            }
            let again = pl.plan(p, v, &r, bound, &mut active);
            for (x, y) in a.iter().zip(again) {
                assert!((x - y).abs() <= 1e-12 * (1.0 + x.abs()), "case {case}");
            }
        }
    }

    /// A constant target with the bound far away: the plan's first block
    /// (one sample, `dt` = 0.1 s) is the critically damped follower's mean
    /// acceleration over it, `(e'(dt) - v) / dt` with `e'(t) = (v - w (v +
    /// w e) t) e^(-w t)`, `e = p - r`, within 3 % (the finite horizon), and
    /// the re-planned step response settles without overshooting by more
    /// than 2 %.
    #[test]
    fn unbounded_it_is_the_critically_damped_follower() {
        let w = 0.7;
        let pl = PreviewPlanner::new(w, 6.0);
        let r = vec![1.0; PREVIEW_SAMPLES + 1];
        let dt = pl.dt();
        for (p, v) in [(0.0, 0.0), (0.5, 0.2), (0.9, -0.1), (1.5, 0.0)] {
            let a = pl.plan(p, v, &r, 100.0, &mut [Bound::Free; BLOCKS])[0];
            let e = p - 1.0;
            let rate_after = (v - w * (v + w * e) * dt) * (-w * dt).exp();
            let law = (rate_after - v) / dt;
            assert!(
                (a - law).abs() <= 0.03 * law.abs().max(0.05),
                "{p} {v}: {a} vs {law}"
            );
        }
        let path = fly(&pl, |_| 1.0, 100.0, 2000);
        assert!(
            path.iter().all(|p| *p < 1.02),
            "{:?}",
            path.iter().cloned().fold(0.0, f64::max)
        );
        assert!((path[1999] - 1.0).abs() < 0.02);
    }

    /// A target step 3 s ahead: the previewed reference starts moving
    /// before the step arrives and is closer to it overall than the one
    /// that sees the step only when it happens; with the bound binding it
    /// keeps it.
    #[test]
    fn a_previewed_step_is_met_early_and_better() {
        let pl = PreviewPlanner::new(0.7, 6.0);
        let t_step = 3.0;
        let step = |t: f64| if t >= t_step { 1.0 } else { 0.0 };
        let seen = fly(&pl, step, 0.15, 2000);
        let cost = |path: &[f64]| {
            path.iter()
                .enumerate()
                .map(|(k, p)| (p - step((k + 1) as f64 * 0.01)).powi(2))
                .sum::<f64>()
        };
        let moved = seen.iter().position(|p| *p > 1e-3).unwrap() as f64 * 0.01;
        assert!(moved < t_step, "{moved}");
        // Without preview: the target of each step held over the horizon.
        let h = 0.01;
        let (mut p, mut v) = (0.0, 0.0);
        let mut active = [Bound::Free; BLOCKS];
        let mut blind = Vec::new();
        for k in 0..2000 {
            let r = vec![step(k as f64 * h); PREVIEW_SAMPLES + 1];
            let a = pl.plan(p, v, &r, 0.15, &mut active)[0];
            assert!(a.abs() <= 0.15);
            let v1 = v + a * h;
            p += 0.5 * (v + v1) * h;
            v = v1;
            blind.push(p);
        }
        assert!(
            cost(&seen) < 0.6 * cost(&blind),
            "{} vs {}",
            cost(&seen),
            cost(&blind)
        );
    }
}
