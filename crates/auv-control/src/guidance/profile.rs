//! The seabed seen so far, as a short along-track profile
//! (`docs/guidance.md` item 3): depth against the distance `s` the vehicle
//! has travelled along its track, in bins of [`BIN_LENGTH`], each the
//! running mean of the positions and depths of the accepted returns that
//! landed in it (the latest [`BIN_MEMORY`] weigh most), with the time of
//! its last return (its age) and how many returns it holds (its quality).
//! A ring of
//! [`PROFILE_BINS`] bins: a bin is reused when the track has moved a whole
//! ring past it, and a bin older than [`BIN_MAX_AGE`] is unknown.

/// Length of a bin along the track [m].
pub const BIN_LENGTH: f64 = 1.0;
/// Bins in the ring: 64 m of track, enough for a forward beam 60 deg
/// ahead from 25 m up and what lies 20 m behind.
pub const PROFILE_BINS: usize = 64;
/// A bin's mean gives its newest return at least `1 / BIN_MEMORY` weight.
pub const BIN_MEMORY: u32 = 4;
/// Half-width of the window a depth is read over [m].
pub const SMOOTHING: f64 = 2.0;
/// A bin that has had no return for this long is unknown [s].
pub const BIN_MAX_AGE: f64 = 30.0;

/// One bin: the returns that landed in `[index, index + 1) BIN_LENGTH`.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Bin {
    /// Which stretch of the track (`floor(s / BIN_LENGTH)`).
    pub index: i64,
    /// Mean track position of its returns [m].
    pub position: f64,
    /// Mean depth of its returns [m].
    pub depth: f64,
    /// Returns it holds, at most `BIN_MEMORY`; 0 = empty.
    pub count: u32,
    /// Time of its last return [s].
    pub time: f64,
}

/// The along-track profile.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeabedProfile {
    bins: Vec<Bin>,
}

impl Default for SeabedProfile {
    fn default() -> SeabedProfile {
        SeabedProfile {
            bins: vec![Bin::default(); PROFILE_BINS],
        }
    }
}

/// The bin index of the track position `s` [m].
fn index_of(s: f64) -> i64 {
    (s / BIN_LENGTH).floor() as i64
}

/// The ring slot of bin `index`.
fn slot(index: i64) -> usize {
    index.rem_euclid(PROFILE_BINS as i64) as usize
}

impl SeabedProfile {
    /// Add a return at track position `s` with seabed depth `depth`, seen at
    /// time `t`.
    pub fn add(&mut self, s: f64, depth: f64, t: f64) {
        let index = index_of(s);
        let bin = &mut self.bins[slot(index)];
        if bin.index != index || bin.count == 0 || t - bin.time > BIN_MAX_AGE {
            *bin = Bin {
                index,
                position: s,
                depth,
                count: 1,
                time: t,
            };
            return;
        }
        bin.count = (bin.count + 1).min(BIN_MEMORY);
        let weight = 1.0 / f64::from(bin.count);
        bin.position += (s - bin.position) * weight;
        bin.depth += (depth - bin.depth) * weight;
        bin.time = t;
    }

    /// The bin `index` if it is known at time `t`.
    pub fn bin(&self, index: i64, t: f64) -> Option<&Bin> {
        let bin = &self.bins[slot(index)];
        (bin.index == index && bin.count > 0 && t - bin.time <= BIN_MAX_AGE).then_some(bin)
    }

    /// The depth at track position `s` at time `t`, seen along the slope
    /// `g` (rise per metre): the mean of the known bins within
    /// [`SMOOTHING`] of `s`, each carried to `s` along the slope (`depth +
    /// g (position - s)`) and weighted by its returns; unknown if none is.
    /// Unbiased on a plane of slope `g`; on a seabed of curvature `c` off
    /// by at most `c SMOOTHING^2 / 2`; the noise of one return divided by
    /// the root of the returns in the window.
    pub fn depth_at(&self, s: f64, t: f64, g: f64) -> Option<f64> {
        let j = index_of(s);
        let (mut sum, mut weight) = (0.0, 0.0);
        let reach = (SMOOTHING / BIN_LENGTH).ceil() as i64;
        for i in j - reach..=j + reach {
            if let Some(bin) = self.bin(i, t)
                && (bin.position - s).abs() <= SMOOTHING
            {
                let w = f64::from(bin.count);
                sum += w * (bin.depth + g * (bin.position - s));
                weight += w;
            }
        }
        (weight > 0.0).then(|| sum / weight)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Returns on a line are read back on the line; a bin's mean
    /// forgets old returns; the ring reuses a bin a whole ring later and
    /// ages bins out.
    #[test]
    fn bins_interpolate_remember_and_forget() {
        let mut pr = SeabedProfile::default();
        let line = |s: f64| 25.0 - 0.2 * s;
        for k in 0..50 {
            let s = 0.4 * k as f64; // a ping every 0.4 m: not the bins' centres
            pr.add(s, line(s), 0.0);
        }
        for s in [1.0, 3.3, 7.77, 15.0] {
            let d = pr.depth_at(s, 1.0, 0.2).unwrap();
            assert!((d - line(s)).abs() < 1e-12, "{s}: {d}");
        }
        assert_eq!(pr.depth_at(30.0, 1.0, 0.2), None, "nothing seen there");
        // A bin's mean: the newest of many returns weighs 1 / BIN_MEMORY.
        for _ in 0..10 {
            pr.add(0.25, 30.0, 0.0);
        }
        let before = pr.bin(0, 0.0).unwrap().depth;
        pr.add(0.25, 34.0, 0.0);
        let after = pr.bin(0, 0.0).unwrap().depth;
        assert!((after - (before + (34.0 - before) / f64::from(BIN_MEMORY))).abs() < 1e-12);
        // A whole ring later the same slot holds another stretch.
        pr.add(0.25 + BIN_LENGTH * PROFILE_BINS as f64, 20.0, 0.0);
        assert!(pr.bin(0, 0.0).is_none());
        assert!(pr.bin(1, BIN_MAX_AGE + 1.0).is_none(), "aged out");
    }
}
