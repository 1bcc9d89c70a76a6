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

/// The bin index of the track position `s` [m]: `floor(s / BIN_LENGTH)`
/// as an integer (saturating as `f64::floor(..) as i64`), by truncation and
/// one comparison, without the library call `f64::floor` is on a baseline
/// x86-64 (no SSE4.1).
fn index_of(s: f64) -> i64 {
    let x = s / BIN_LENGTH;
    let truncated = x as i64;
    if (truncated as f64) > x {
        truncated.saturating_sub(1)
    } else {
        truncated
    }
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
        window_mean(s, g, |i| window_entry(self.bin(i, t)))
    }

    /// The bins known at time `t` over the track positions `[from, to]`
    /// and [`SMOOTHING`] either side, each looked up once: for reading
    /// many depths of that stretch ([`Stretch::depth_at`]).
    pub fn stretch(&self, from: f64, to: f64, t: f64) -> Stretch<'_> {
        let first = index_of(from).saturating_sub(REACH);
        let last = index_of(to).saturating_add(REACH);
        let len = usize::try_from(last.saturating_sub(first).saturating_add(1))
            .map_or(0, |n| n.min(PROFILE_BINS));
        let mut stretch = Stretch {
            profile: self,
            t,
            first,
            len,
            position: [f64::NAN; PROFILE_BINS],
            depth: [0.0; PROFILE_BINS],
            weight: [0.0; PROFILE_BINS],
        };
        for (k, i) in (first..).take(len).enumerate() {
            if let Some(bin) = self.bin(i, t) {
                stretch.position[k] = bin.position;
                stretch.depth[k] = bin.depth;
                stretch.weight[k] = f64::from(bin.count);
            }
        }
        stretch
    }
}

/// Bins either side of a position's own that [`SMOOTHING`] reaches.
const REACH: i64 = (SMOOTHING / BIN_LENGTH).ceil() as i64;

/// [`SeabedProfile::depth_at`] at `s` along the slope `g` over the bins
/// `bin(i)` gives as `(position, depth, weight)` (an unknown bin as a NaN
/// position, which no window holds): the known bins within
/// [`SMOOTHING`] of `s`, in order of their index.
#[inline]
fn window_mean(s: f64, g: f64, bin: impl Fn(i64) -> (f64, f64, f64)) -> Option<f64> {
    let j = index_of(s);
    let (mut sum, mut weight) = (0.0, 0.0);
    for i in j - REACH..=j + REACH {
        let (position, depth, w) = bin(i);
        if (position - s).abs() <= SMOOTHING {
            sum += w * (depth + g * (position - s));
            weight += w;
        }
    }
    (weight > 0.0).then(|| sum / weight)
}

/// A bin as [`window_mean`] reads it.
fn window_entry(bin: Option<&Bin>) -> (f64, f64, f64) {
    bin.map_or((f64::NAN, 0.0, 0.0), |b| {
        (b.position, b.depth, f64::from(b.count))
    })
}

/// A stretch of the profile with its known bins gathered
/// ([`SeabedProfile::stretch`]) as `(position, depth, weight)` arrays, an
/// unknown bin's position NaN; a window reaching outside it is read from
/// the profile.
pub struct Stretch<'a> {
    profile: &'a SeabedProfile,
    t: f64,
    first: i64,
    len: usize,
    position: [f64; PROFILE_BINS],
    depth: [f64; PROFILE_BINS],
    weight: [f64; PROFILE_BINS],
}

impl Stretch<'_> {
    /// [`SeabedProfile::depth_at`] at `s` along the slope `g`, at the
    /// stretch's time: the same bins, summed in the same order.
    pub fn depth_at(&self, s: f64, g: f64) -> Option<f64> {
        let j = index_of(s);
        let start = usize::try_from(j.wrapping_sub(REACH).wrapping_sub(self.first)).ok();
        match start {
            Some(k0) if k0 + 2 * (REACH as usize) < self.len => window_mean(s, g, |i| {
                let k = k0 + (i - (j - REACH)) as usize;
                (self.position[k], self.depth[k], self.weight[k])
            }),
            _ => window_mean(s, g, |i| window_entry(self.profile.bin(i, self.t))),
        }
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

    /// A stretch reads the profile's depths bit for bit, inside it and
    /// beyond it, on a ragged profile with gaps, aged and reused bins.
    #[test]
    fn a_stretch_reads_what_the_profile_reads() {
        let mut pr = SeabedProfile::default();
        for k in 0..400 {
            let s = 0.37 * k as f64 - 30.0;
            if k % 7 != 3 && (k / 40) % 3 != 1 {
                pr.add(
                    s,
                    20.0 + (0.3 * s).sin() + 0.01 * (k % 5) as f64,
                    0.1 * k as f64,
                );
            }
        }
        let t = 40.0;
        for (from, to) in [(10.0, 22.0), (-40.0, 120.0), (95.0, 95.0), (80.0, 60.0)] {
            let stretch = pr.stretch(from, to, t);
            for k in 0..=400 {
                let s = -45.0 + 0.41 * k as f64;
                let (a, b) = (stretch.depth_at(s, 0.07), pr.depth_at(s, t, 0.07));
                assert_eq!(
                    a.map(f64::to_bits),
                    b.map(f64::to_bits),
                    "{from}..{to} at {s}"
                );
            }
        }
        for x in [
            -3.5,
            -3.0,
            -0.0,
            0.0,
            0.2,
            2.999_999_999,
            1e300,
            -1e300,
            f64::NAN,
        ] {
            assert_eq!(index_of(x), x.floor() as i64, "{x}");
        }
    }
}
