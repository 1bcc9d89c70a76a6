//! The hard clearance over the previewed seabed (`docs/guidance.md` item
//! 4): the largest acceleration that, held from the reference's state,
//! keeps it `margin` (`altitude_ref - altitude_min`) shallower than every
//! target sample of the last plan,
//!
//! ```text
//! a <= min_k 2 (r[k] + margin - z - v tau_k) / tau_k^2,   tau_k = k dt - age > 0,
//! ```
//!
//! checked at every step over the plan's [`PREVIEW_SAMPLES`] samples. A
//! group of [`GROUP`] samples cannot bound `a` below what its shallowest
//! target would at the worst of the group's times ([`least_bound_on`]), so
//! a group whose least is not below the bound found so far is skipped
//! ([`Clearance::bound`]), and when no sample ahead can, none is read. The
//! samples that are read are read in the same order with the same
//! arithmetic as by [`Clearance::exhaustive`], so the two give the same
//! bits; away from the seabed's constraint the check is one test instead of
//! sixty divisions.

use super::planner::PREVIEW_SAMPLES;

/// Samples per group of the pruning.
pub const GROUP: usize = 6;
/// Groups over the horizon (samples `1..=PREVIEW_SAMPLES`).
pub const GROUPS: usize = PREVIEW_SAMPLES / GROUP;
const _: () = assert!(GROUPS * GROUP == PREVIEW_SAMPLES);

/// Relative slack of the pruning test against rounding: a group is read
/// unless it lies deeper than the parabola by more than this fraction of
/// the magnitudes compared (the bound's own rounding is ~1e-16 of them).
const SLACK: f64 = 1e-9;

/// The shallowest target of each group: `floors[g] = min r[k]` over
/// `k = 1 + g GROUP ..= (g + 1) GROUP` (of `r[0..=PREVIEW_SAMPLES]`).
pub fn group_floors(r: &[f64]) -> [f64; GROUPS] {
    let mut floors = [f64::INFINITY; GROUPS];
    for (g, floor) in floors.iter_mut().enumerate() {
        for &rk in &r[1 + g * GROUP..=(g + 1) * GROUP] {
            if rk < *floor {
                *floor = rk;
            }
        }
    }
    floors
}

/// The least of `f(tau) = 2 (above - v tau) / tau^2` over `[t1, t2]`
/// (`0 < t1 <= t2`): the bound a sample `above` metres below the reference
/// would set at `tau`. `f' = (2 v tau - 4 above) / tau^3`, so its one
/// stationary point is `tau* = 2 above / v`, a minimum (`f'' = 4 above /
/// tau^4`) where `above > 0` and `v > 0`, of `-v^2 / (2 above)`; elsewhere
/// the least is at an end.
pub fn least_bound_on(above: f64, v: f64, t1: f64, t2: f64) -> f64 {
    let f = |tau: f64| 2.0 * (above - v * tau) / (tau * tau);
    let ends = f(t1).min(f(t2));
    if above > 0.0 && v > 0.0 {
        let stationary = 2.0 * above / v;
        if stationary > t1 && stationary < t2 {
            return ends.min(-v * v / (2.0 * above));
        }
    }
    ends
}

/// One step's clearance check of a plan.
pub struct Clearance<'a> {
    /// The plan's targets `r[0..=PREVIEW_SAMPLES]` [m].
    pub targets: &'a [f64],
    /// Their [`group_floors`].
    pub floors: &'a [f64; GROUPS],
    /// Sample spacing [s].
    pub dt: f64,
    /// `altitude_ref - altitude_min` [m].
    pub margin: f64,
}

impl Clearance<'_> {
    /// Sample `k`'s bound folded into `clear` (a plain comparison, not
    /// `f64::min`, whose NaN handling costs a branch per point: the targets
    /// are clamped, so finite).
    #[inline]
    fn fold(&self, k: usize, z: f64, v: f64, age: f64, clear: &mut f64) {
        let tau = k as f64 * self.dt - age;
        if tau > 0.0 {
            let bound = 2.0 * (self.targets[k] + self.margin - z - v * tau) / (tau * tau);
            if bound < *clear {
                *clear = bound;
            }
        }
    }

    /// The bound for the reference at `(z, v)`, `age` seconds after the
    /// plan, starting from the acceleration `a`: the least of `a` and every
    /// sample's bound. The samples ahead (`tau > 0`) bound at least what
    /// their shallowest target would at the worst of their times
    /// ([`least_bound_on`]): when that is not below `a`, none is read (the
    /// common case); else each group is read unless its own floor shows it
    /// cannot lower the bound found so far.
    pub fn bound(&self, z: f64, v: f64, age: f64, a: f64) -> f64 {
        let Some((g0, k0)) = (0..GROUPS).find_map(|g| self.first_ahead(g, age).map(|k| (g, k)))
        else {
            return a;
        };
        let t_end = PREVIEW_SAMPLES as f64 * self.dt - age;
        let floor = self.floors[g0..]
            .iter()
            .fold(f64::INFINITY, |m, &f| m.min(f));
        if self.least(floor, z, v, k0 as f64 * self.dt - age, t_end) >= a {
            return a;
        }
        let mut clear = a;
        for g in g0..GROUPS {
            let first = if g == g0 { k0 } else { 1 + g * GROUP };
            let last = (g + 1) * GROUP;
            let (t1, t2) = (first as f64 * self.dt - age, last as f64 * self.dt - age);
            if self.least(self.floors[g], z, v, t1, t2) < clear {
                for k in first..=last {
                    self.fold(k, z, v, age, &mut clear);
                }
            }
        }
        clear
    }

    /// The first sample of group `g` ahead of the reference (`tau > 0`)
    /// `age` after the plan, if any.
    fn first_ahead(&self, g: usize, age: f64) -> Option<usize> {
        (1 + g * GROUP..=(g + 1) * GROUP).find(|&k| k as f64 * self.dt - age > 0.0)
    }

    /// [`least_bound_on`] `[t1, t2]` (`t1 > 0`) for targets no shallower
    /// than `floor`, less the rounding slack: no sample of theirs bounds
    /// below it.
    fn least(&self, floor: f64, z: f64, v: f64, t1: f64, t2: f64) -> f64 {
        let above = floor + self.margin - z;
        let scale = 2.0 * (above.abs() + z.abs() + v.abs() * t2) / (t1 * t1);
        least_bound_on(above, v, t1, t2) - SLACK * scale
    }

    /// [`Clearance::bound`] reading every sample (its reference).
    pub fn exhaustive(&self, z: f64, v: f64, age: f64, a: f64) -> f64 {
        let mut clear = a;
        for k in 1..=PREVIEW_SAMPLES {
            self.fold(k, z, v, age, &mut clear);
        }
        clear
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over random targets (flat, rough, a wall rising into the horizon),
    /// states, ages and starting accelerations, the pruned bound gives the
    /// exhaustive one's bits, and both bind in a good share of the cases.
    #[test]
    fn the_pruned_bound_is_the_exhaustive_one() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut binding, mut skipped_all) = (0, 0);
        for case in 0..50_000 {
            let base = 5.0 + 40.0 * uniform();
            let rough = 3.0 * uniform();
            let wall = if case % 3 == 0 {
                60.0 * uniform()
            } else {
                f64::INFINITY
            };
            let r: Vec<f64> = (0..=PREVIEW_SAMPLES)
                .map(|k| {
                    let rise = if (k as f64) > wall {
                        -8.0 * uniform()
                    } else {
                        0.0
                    };
                    base + rough * (uniform() - 0.5) + rise
                })
                .collect();
            let floors = group_floors(&r);
            let c = Clearance {
                targets: &r,
                floors: &floors,
                dt: 0.05 + 0.1 * uniform(),
                margin: 3.0 * uniform(),
            };
            let z = base - 6.0 * uniform();
            let v = 2.0 * (uniform() - 0.5);
            let age = 0.2 * uniform();
            let a = 0.3 * (uniform() - 0.5);
            let pruned = c.bound(z, v, age, a);
            let full = c.exhaustive(z, v, age, a);
            assert_eq!(
                pruned.to_bits(),
                full.to_bits(),
                "case {case}: {pruned} vs {full}"
            );
            binding += usize::from(full < a);
            skipped_all += usize::from(full == a);
        }
        assert!(
            binding > 5_000 && skipped_all > 5_000,
            "{binding} binding, {skipped_all} not"
        );
    }

    /// The least bound over an interval against a fine scan of it.
    #[test]
    fn the_least_bound_is_the_scans_least() {
        for (above, v) in [
            (2.0, 1.0),
            (2.0, -1.0),
            (-1.0, 1.0),
            (-1.0, -2.0),
            (0.5, 3.0),
        ] {
            for (t1, t2) in [(0.1, 0.6), (0.5, 1.5), (2.0, 6.0), (3.9, 4.1)] {
                let scan = (0..=100_000)
                    .map(|i| t1 + (t2 - t1) * f64::from(i) / 1e5)
                    .map(|tau| 2.0 * (above - v * tau) / (tau * tau))
                    .fold(f64::INFINITY, f64::min);
                let least = least_bound_on(above, v, t1, t2);
                assert!(
                    least <= scan && scan - least < 1e-6,
                    "{above} {v} {t1} {t2}: {least} {scan}"
                );
            }
        }
    }
}
