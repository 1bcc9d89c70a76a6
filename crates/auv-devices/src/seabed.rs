//! The seabed under the vehicle: a depth profile `d(x)` in the vertical
//! plane (earth x forward, z down, as the plant), built-in or from points,
//! and the first return of a sonar beam from it (`docs/sonar.md`).
//!
//! Every profile is evaluated as a polyline: the piecewise-linear ones
//! (flat, ramp, step, points) exactly, the smooth ones (sinusoid,
//! seamount) sampled on the fixed grid `x = k * GRID` plus their
//! breakpoints, so a beam sees the same polyline whatever its window.

use crate::DeviceError;

/// Grid spacing of the smooth profiles [m]: the chord error of a sinusoid
/// of amplitude `a` and wavelength `l` is `a (2 pi / l)^2 GRID^2 / 8`
/// (0.25 mm for 2 m over 50 m).
pub const GRID: f64 = 0.1;

/// Largest number of polyline vertices a beam's window may hold.
pub const MAX_VERTICES: usize = 1_000_000;

/// A seabed depth profile (depths positive down, in metres).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Profile {
    /// `d = depth`.
    Flat {
        /// Depth [m].
        depth: f64,
    },
    /// Flat at `depth` up to `x0`, then a constant slope rising by
    /// `tan(angle)` per metre (negative: falling) over `length`, then flat.
    Ramp {
        /// Depth before the ramp [m].
        depth: f64,
        /// Start of the ramp [m].
        x0: f64,
        /// Horizontal length of the ramp [m].
        length: f64,
        /// Slope angle, positive = the seabed rises ahead [rad].
        angle: f64,
    },
    /// `d = depth - height/2 sin(2 pi (x - x0) / length)`.
    Sinusoid {
        /// Mean depth [m].
        depth: f64,
        /// Phase origin [m].
        x0: f64,
        /// Wavelength [m].
        length: f64,
        /// Crest-to-trough height [m].
        height: f64,
    },
    /// Flat at `depth`, `height` shallower from `x0` on (a vertical wall).
    Step {
        /// Depth before the step [m].
        depth: f64,
        /// Position of the wall [m].
        x0: f64,
        /// Height of the step, positive = up [m].
        height: f64,
    },
    /// A raised-cosine mount `height` high and `length` wide at its base,
    /// centred at `x0`, on a flat seabed at `depth`.
    Seamount {
        /// Depth around the mount [m].
        depth: f64,
        /// Centre [m].
        x0: f64,
        /// Base width [m].
        length: f64,
        /// Height [m].
        height: f64,
    },
    /// Linear between points `(x, depth)` sorted by `x` (equal `x` twice
    /// makes a wall), constant beyond the first and the last.
    Points(Vec<(f64, f64)>),
}

/// Which built-in profile (the FMU's `seabed_profile`), or a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ProfileKind {
    /// [`Profile::Flat`].
    Flat = 0,
    /// [`Profile::Ramp`].
    Ramp = 1,
    /// [`Profile::Sinusoid`].
    Sinusoid = 2,
    /// [`Profile::Step`].
    Step = 3,
    /// [`Profile::Seamount`].
    Seamount = 4,
    /// [`Profile::Points`] read from a file.
    File = 5,
}

impl From<i32> for ProfileKind {
    /// 0-5 as listed; anything else (the FMU's range check admits 0-5) is
    /// `File`.
    fn from(index: i32) -> Self {
        match index {
            0 => ProfileKind::Flat,
            1 => ProfileKind::Ramp,
            2 => ProfileKind::Sinusoid,
            3 => ProfileKind::Step,
            4 => ProfileKind::Seamount,
            _ => ProfileKind::File,
        }
    }
}

/// The one declaration of the built-in seabed profiles' settings, as an
/// X-macro (the grammar of the `parameter-tree` crate):
/// `seabed_parameter_table!(callback, { head })` expands to `callback! {
/// { head } tree }`, here into [`ProfileParams`] and
/// [`ProfileParams::DEFAULT`], in `fmu-tables` into AuvSonar's `seabed_*`
/// parameters. Adding a setting is one row.
#[macro_export]
#[rustfmt::skip]
macro_rules! seabed_parameter_table {
    ($callback:path, { $($head:tt)* }) => {
        $callback! { { $($head)* }
            /// The parameters of the built-in profiles (each profile uses some).
            #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
            pub struct ProfileParams {
                /// Which profile.
                kind: ProfileKind = ProfileKind::Flat => integer seabed_profile "0 flat, 1 ramp, 2 sinusoid, 3 step, 4 seamount, 5 points from seabed_file" .int_range(0, 5);
                /// Base depth [m].
                depth: f64 = 25.0 => real seabed_depth "Base depth of the built-in profile" .unit("m").range(-1e4, 1e5);
                /// Start (ramp, step), centre (seamount) or phase origin (sinusoid) [m].
                x0: f64 = 50.0 => real seabed_x0 "Start of a ramp or step, centre of a seamount, phase origin of a sinusoid" .unit("m").range(-1e7, 1e7);
                /// Ramp length, sinusoid wavelength, seamount base width [m].
                length: f64 = 100.0 => real seabed_length "Ramp length, sinusoid wavelength, seamount base width" .unit("m").range(1e-3, 1e7);
                /// Step or seamount height, sinusoid crest-to-trough [m].
                height: f64 = 3.0 => real seabed_height "Step or seamount height (positive: up), sinusoid crest-to-trough" .unit("m").range(-1e4, 1e4);
                /// Ramp slope angle, positive = rising ahead [rad].
                slope: f64 = 0.174_532_925_199_432_95 /* 10 deg */ => real seabed_slope "Ramp slope angle, positive = the seabed rises ahead" .unit("rad").display("deg").range(-1.5, 1.5);
            }
            /// A flat seabed at 25 m (the other settings for when another profile
            /// is chosen: features at x0 = 50 m, 100 m long, 3 m high, 10 deg).
            pub const DEFAULT;
        }
    };
}

seabed_parameter_table!(parameter_tree::parameter_structs, {});

impl ProfileParams {
    /// The built-in profile, or `None` for [`ProfileKind::File`].
    pub fn profile(&self) -> Option<Profile> {
        let ProfileParams {
            depth,
            x0,
            length,
            height,
            slope,
            ..
        } = *self;
        Some(match self.kind {
            ProfileKind::Flat => Profile::Flat { depth },
            ProfileKind::Ramp => Profile::Ramp {
                depth,
                x0,
                length,
                angle: slope,
            },
            ProfileKind::Sinusoid => Profile::Sinusoid {
                depth,
                x0,
                length,
                height,
            },
            ProfileKind::Step => Profile::Step { depth, x0, height },
            ProfileKind::Seamount => Profile::Seamount {
                depth,
                x0,
                length,
                height,
            },
            ProfileKind::File => return None,
        })
    }
}

impl Profile {
    /// The depth of the seabed at `x`.
    pub fn depth_at(&self, x: f64) -> f64 {
        match self {
            Profile::Flat { depth } => *depth,
            Profile::Ramp {
                depth,
                x0,
                length,
                angle,
            } => depth - (x - x0).clamp(0.0, *length) * angle.tan(),
            Profile::Sinusoid {
                depth,
                x0,
                length,
                height,
            } => depth - 0.5 * height * (std::f64::consts::TAU * (x - x0) / length).sin(),
            Profile::Step { depth, x0, height } => {
                if x < *x0 {
                    *depth
                } else {
                    depth - height
                }
            }
            Profile::Seamount {
                depth,
                x0,
                length,
                height,
            } => {
                let u = (x - x0) / length;
                if u.abs() < 0.5 {
                    depth - 0.5 * height * (1.0 + (std::f64::consts::TAU * u).cos())
                } else {
                    *depth
                }
            }
            Profile::Points(p) => points_depth_at(p, x),
        }
    }

    /// Check the settings (names are the FMU's parameter names).
    pub fn validate(&self) -> Result<(), DeviceError> {
        let finite = |name: &str, value: f64| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(DeviceError::NotFinite {
                    name: name.into(),
                    value,
                })
            }
        };
        let positive = |name: &str, value: f64| {
            finite(name, value)?;
            if value > 0.0 {
                Ok(())
            } else {
                Err(DeviceError::NotPositive {
                    name: name.into(),
                    value,
                })
            }
        };
        match self {
            Profile::Flat { depth } => finite("seabed_depth", *depth),
            Profile::Ramp {
                depth,
                x0,
                length,
                angle,
            } => {
                finite("seabed_depth", *depth)?;
                finite("seabed_x0", *x0)?;
                positive("seabed_length", *length)?;
                finite("seabed_slope", *angle)?;
                if angle.abs() < 1.5 {
                    Ok(())
                } else {
                    Err(DeviceError::Range {
                        name: "seabed_slope".into(),
                        value: *angle,
                        range: (-1.5, 1.5),
                    })
                }
            }
            Profile::Sinusoid {
                depth,
                x0,
                length,
                height,
            }
            | Profile::Seamount {
                depth,
                x0,
                length,
                height,
            } => {
                finite("seabed_depth", *depth)?;
                finite("seabed_x0", *x0)?;
                positive("seabed_length", *length)?;
                finite("seabed_height", *height)
            }
            Profile::Step { depth, x0, height } => {
                finite("seabed_depth", *depth)?;
                finite("seabed_x0", *x0)?;
                finite("seabed_height", *height)
            }
            Profile::Points(p) => {
                if p.is_empty() {
                    return Err(DeviceError::NoPoints);
                }
                Ok(())
            }
        }
    }

    /// The depth at `x` of the polyline the beams see (for the smooth
    /// profiles the grid's chord, else [`Profile::depth_at`]).
    pub fn surface_at(&self, x: f64) -> Result<f64, DeviceError> {
        let mut before = None;
        for v in self.polyline(x - GRID, x + GRID)? {
            if v.0 > x {
                return Ok(match before {
                    Some((x0, d0)) if v.0 > x0 => d0 + (v.1 - d0) * (x - x0) / (v.0 - x0),
                    _ => v.1,
                });
            }
            before = Some(v);
        }
        Ok(before.map_or(f64::NAN, |v| v.1))
    }

    /// The polyline of the profile over `[a, b]`, sorted by `x`, as a
    /// vector (tests and tools; the beams use [`Profile::polyline`]).
    pub fn vertices(&self, a: f64, b: f64) -> Result<Vec<Point>, DeviceError> {
        Ok(self.polyline(a, b)?.collect())
    }

    /// The vertices of the polyline the beams see over at least `[a, b]`,
    /// in increasing `x` (a wall's two vertices in the profile's order),
    /// without allocating: the piecewise-linear profiles cut exactly at `a`
    /// and `b` (their ends there, their breakpoints between; a file's by
    /// binary search), the smooth ones on the grid from `floor(a / GRID)`
    /// to `ceil(b / GRID)` with their breakpoints, so that every window
    /// sees the same chord. Errors if a smooth profile's window holds more
    /// than [`MAX_VERTICES`] grid points.
    pub fn polyline(&self, a: f64, b: f64) -> Result<Polyline<'_>, DeviceError> {
        let mut line = Polyline {
            profile: self,
            ends: [Some((a, self.depth_at(a))), Some((b, self.depth_at(b)))],
            breaks: [(0.0, 0.0); 2],
            n_breaks: 0,
            next_break: 0,
            grid: None,
            points: &[],
        };
        match self {
            Profile::Flat { .. } => {}
            Profile::Ramp {
                depth,
                x0,
                length,
                angle,
            } => {
                line.add_break(*x0, *depth, a, b);
                line.add_break(x0 + length, depth - length * angle.tan(), a, b);
            }
            Profile::Step { depth, x0, height } => {
                line.add_break(*x0, *depth, a, b);
                line.add_break(*x0, depth - height, a, b);
            }
            Profile::Sinusoid { .. } | Profile::Seamount { .. } => {
                let (k0, k1) = ((a / GRID).floor(), (b / GRID).ceil());
                if k1 - k0 > MAX_VERTICES as f64 {
                    return Err(DeviceError::Window { a, b });
                }
                line.ends = [None, None];
                line.grid = Some((k0, k1));
                if let Profile::Seamount { x0, length, .. } = self {
                    let (lo, hi) = (k0 * GRID, k1 * GRID);
                    for x in [x0 - 0.5 * length, x0 + 0.5 * length] {
                        line.add_break(x, self.depth_at(x), lo, hi);
                    }
                }
            }
            Profile::Points(p) => {
                let first = p.partition_point(|q| q.0 <= a);
                let last = p.partition_point(|q| q.0 < b).max(first);
                line.points = &p[first..last];
            }
        }
        Ok(line)
    }
}

/// The vertices of a window of a [`Profile`]'s polyline, in increasing `x`
/// ([`Profile::polyline`]): its start, then the grid points, breakpoints
/// or file points in order, then its end.
#[derive(Clone, Debug)]
pub struct Polyline<'a> {
    profile: &'a Profile,
    /// The window's first and last vertex (piecewise-linear profiles),
    /// taken when yielded.
    ends: [Option<Point>; 2],
    /// Breakpoints inside the window, in order.
    breaks: [Point; 2],
    n_breaks: usize,
    next_break: usize,
    /// The grid indices still to yield, `k..=k_end` (smooth profiles).
    grid: Option<(f64, f64)>,
    /// The file's points inside the window still to yield.
    points: &'a [Point],
}

impl Polyline<'_> {
    /// Keep the breakpoint `(x, d)` if `lo < x < hi`.
    fn add_break(&mut self, x: f64, d: f64, lo: f64, hi: f64) {
        if x > lo && x < hi {
            self.breaks[self.n_breaks] = (x, d);
            self.n_breaks += 1;
        }
    }
}

impl Iterator for Polyline<'_> {
    type Item = Point;

    fn next(&mut self) -> Option<Point> {
        if let Some(start) = self.ends[0].take() {
            return Some(start);
        }
        if let Some((&p, rest)) = self.points.split_first() {
            self.points = rest;
            return Some(p);
        }
        let brk = (self.next_break < self.n_breaks).then(|| self.breaks[self.next_break]);
        match (self.grid, brk) {
            (Some((k, k_end)), _) if k <= k_end && brk.is_none_or(|b| k * GRID <= b.0) => {
                self.grid = Some((k + 1.0, k_end));
                let x = k * GRID;
                Some((x, self.profile.depth_at(x)))
            }
            (_, Some(b)) => {
                self.next_break += 1;
                Some(b)
            }
            _ => self.ends[1].take(),
        }
    }
}

/// Largest seabed file read [bytes].
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// Read a seabed profile from a CSV file of `x, depth` lines (metres;
/// `#` starts a comment; an optional first line of column names; comma,
/// semicolon, tab or blanks between the two numbers). `x` must not
/// decrease; one `x` twice makes a wall, three times is refused.
pub fn read_profile(path: &std::path::Path) -> Result<Profile, DeviceError> {
    let file = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| DeviceError::SeabedFile {
        file: file.clone(),
        line: 0,
        what: e.to_string(),
    })?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(DeviceError::SeabedFile {
            file,
            line: 0,
            what: format!("{} bytes, more than {MAX_FILE_BYTES}", meta.len()),
        });
    }
    let bytes = std::fs::read(path).map_err(|e| DeviceError::SeabedFile {
        file: file.clone(),
        line: 0,
        what: e.to_string(),
    })?;
    let text = String::from_utf8(bytes).map_err(|_| DeviceError::SeabedFile {
        file: file.clone(),
        line: 0,
        what: "not UTF-8 text".into(),
    })?;
    parse_profile(&text).map_err(|(line, what)| DeviceError::SeabedFile { file, line, what })
}

/// Parse the text of a seabed CSV file ([`read_profile`]); an error is the
/// 1-based line and what is wrong there.
pub fn parse_profile(text: &str) -> Result<Profile, (usize, String)> {
    let mut points: Vec<(f64, f64)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let body = raw.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        let fields: Vec<&str> = body
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let numbers: Option<Vec<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        let Some(numbers) = numbers else {
            if points.is_empty() && fields.iter().all(|f| f.parse::<f64>().is_err()) {
                continue; // column names
            }
            return Err((line, format!("'{body}' is not two numbers x, depth")));
        };
        let &[x, d] = numbers.as_slice() else {
            return Err((
                line,
                format!("{} values, expected two (x, depth)", numbers.len()),
            ));
        };
        if !(x.is_finite() && d.is_finite()) {
            return Err((line, format!("x = {x}, depth = {d} must be finite")));
        }
        let n = points.len();
        if let Some(&(x_prev, _)) = points.last() {
            if x < x_prev {
                return Err((
                    line,
                    format!("x = {x} is less than the previous x = {x_prev}"),
                ));
            }
            if n >= 2 && points[n - 2].0 == x {
                return Err((
                    line,
                    format!("x = {x} a third time (a wall has two points)"),
                ));
            }
        }
        points.push((x, d));
    }
    if points.is_empty() {
        return Err((text.lines().count(), "no points (x, depth)".into()));
    }
    Ok(Profile::Points(points))
}

/// Linear interpolation in sorted points, constant beyond the ends; at a
/// wall (two points at one `x`) the deeper side is the one before it.
fn points_depth_at(p: &[(f64, f64)], x: f64) -> f64 {
    let Some(&(x_first, d_first)) = p.first() else {
        return f64::NAN;
    };
    if x < x_first {
        return d_first;
    }
    // The last point at or before x, and the one after it.
    let i = p.partition_point(|&(xi, _)| xi <= x);
    match (p.get(i - 1), p.get(i)) {
        (Some(&(x0, d0)), Some(&(x1, d1))) if x1 > x0 => d0 + (d1 - d0) * (x - x0) / (x1 - x0),
        (Some(&(_, d0)), _) => d0,
        _ => d_first,
    }
}

/// A point in the vertical plane: `(x, z)`, z down [m].
pub type Point = (f64, f64);

/// A beam's cone in the vertical plane: the wedge from `s` between the
/// edges at `axis -/+ half_width` from the downward vertical (positive
/// toward +x), held as the edges' unit vectors so that membership is two
/// cross products (the wedge is narrower than pi: `half_width < pi / 2`).
#[derive(Clone, Copy, Debug)]
pub struct Wedge {
    s: Point,
    /// `(sin, cos)` of the edges at `axis - half_width` and `axis + half_width`.
    lo: Point,
    hi: Point,
}

/// Slack of [`Wedge::contains`], as an angle [rad]: a point computed on an
/// edge is inside despite rounding.
const EDGE_SLACK: f64 = 1e-12;

impl Wedge {
    /// The wedge of a cone of half-width `half_width` around `axis` from `s`.
    pub fn new(s: Point, axis: f64, half_width: f64) -> Wedge {
        let (lo, hi) = (axis - half_width, axis + half_width);
        Wedge {
            s,
            lo: lo.sin_cos(),
            hi: hi.sin_cos(),
        }
    }

    /// Whether `p`, at distance `dist` from the apex, is inside: at an
    /// angle from the downward vertical within the edges', by the signs of
    /// `sin(psi - lo)` and `sin(hi - psi)` times `dist`, each within
    /// `EDGE_SLACK dist`. The apex itself is not.
    pub fn contains(&self, p: Point, dist: f64) -> bool {
        let (dx, dz) = (p.0 - self.s.0, p.1 - self.s.1);
        let slack = -EDGE_SLACK * dist;
        dist > 0.0
            && dx * self.lo.1 - dz * self.lo.0 >= slack
            && self.hi.0 * dz - self.hi.1 * dx >= slack
    }

    /// Where the edge of unit vector `(dx, dz)` crosses the segment
    /// `a`-`b`, if it does.
    fn edge_crossing(&self, (dx, dz): Point, a: Point, b: Point) -> Option<Point> {
        let (ex, ez) = (b.0 - a.0, b.1 - a.1);
        let den = dx * ez - dz * ex;
        if den.abs() < 1e-15 {
            return None;
        }
        let (wx, wz) = (a.0 - self.s.0, a.1 - self.s.1);
        let t = (wx * ez - wz * ex) / den;
        let u = (wx * dz - wz * dx) / den;
        (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some((self.s.0 + t * dx, self.s.1 + t * dz))
    }
}

/// The first return of a beam from `s` whose axis makes `axis` with the
/// downward vertical (positive toward +x) and whose cone has half-width
/// `half_width` (below pi / 2): the distance to the nearest point of
/// `polyline` inside the cone, if one is within `max_range`.
///
/// Exact for a polyline: on each segment the nearest point inside the
/// (convex) wedge is the foot of the perpendicular from `s`, a segment end,
/// or where an edge of the wedge crosses the segment. Candidates no nearer
/// than the best so far are not tested for membership.
pub fn first_return(
    polyline: impl IntoIterator<Item = Point>,
    s: Point,
    axis: f64,
    half_width: f64,
    max_range: f64,
) -> Option<f64> {
    let wedge = Wedge::new(s, axis, half_width);
    // Squared distances; not f64::hypot: it links glibc 2.35's hypot,
    // above the FMUs' 2.34.
    let mut best2 = f64::INFINITY;
    let mut consider = |p: Point| {
        let d2 = (p.0 - s.0).powi(2) + (p.1 - s.1).powi(2);
        if d2 < best2 && wedge.contains(p, d2.sqrt()) {
            best2 = d2;
        }
    };
    let mut vertices = polyline.into_iter();
    let mut a = vertices.next()?;
    consider(a);
    for b in vertices {
        consider(b);
        let (ex, ez) = (b.0 - a.0, b.1 - a.1);
        let len2 = ex * ex + ez * ez;
        if len2 > 0.0 {
            let t = ((s.0 - a.0) * ex + (s.1 - a.1) * ez) / len2;
            if (0.0..=1.0).contains(&t) {
                consider((a.0 + t * ex, a.1 + t * ez));
            }
        }
        for edge in [wedge.lo, wedge.hi] {
            if let Some(p) = wedge.edge_crossing(edge, a, b) {
                consider(p);
            }
        }
        a = b;
    }
    let best = best2.sqrt();
    (best <= max_range).then_some(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(depth: f64) -> Profile {
        Profile::Flat { depth }
    }

    /// Over a flat seabed at altitude h, a beam tilted by phi with
    /// half-width beta returns h / cos(|phi| - beta) (the cone's edge
    /// nearest the vertical), h when the cone holds the vertical.
    #[test]
    fn flat_seabed_slant_ranges() {
        let h = 5.0;
        let beta = 3f64.to_radians();
        let poly = flat(25.0).vertices(-100.0, 100.0).unwrap();
        let s = (0.0, 20.0);
        let r = first_return(poly.iter().copied(), s, 0.0, beta, 50.0).unwrap();
        assert!((r - h).abs() < 1e-12, "{r}");
        for phi in [10f64, 30.0, 45.0, -20.0] {
            let phi = phi.to_radians();
            let r = first_return(poly.iter().copied(), s, phi, beta, 50.0).unwrap();
            let want = h / (phi.abs() - beta).cos();
            assert!((r - want).abs() < 1e-12, "{phi}: {r} vs {want}");
        }
        assert_eq!(first_return(poly.iter().copied(), s, 0.0, beta, 4.0), None);
    }

    /// On a slope rising at angle a, the nearest point inside a wide cone
    /// is the foot of the perpendicular: range = altitude * cos(a).
    #[test]
    fn slope_returns_the_perpendicular_foot() {
        let a = 10f64.to_radians();
        let p = Profile::Ramp {
            depth: 25.0 + 1000.0 * a.tan(),
            x0: -1000.0,
            length: 2000.0,
            angle: a,
        };
        let poly = p.vertices(-60.0, 60.0).unwrap();
        let s = (0.0, 20.0);
        let alt = p.depth_at(0.0) - 20.0;
        let r = first_return(poly.iter().copied(), s, 0.0, 15f64.to_radians(), 50.0).unwrap();
        assert!((r - alt * a.cos()).abs() < 1e-9, "{r} vs {}", alt * a.cos());
        // A narrow cone (3 deg < 10 deg) sees the edge ray nearest the foot.
        let beta = 3f64.to_radians();
        let r = first_return(poly.iter().copied(), s, 0.0, beta, 50.0).unwrap();
        // The edge at +beta (toward the rising seabed): law of sines.
        let want = alt * a.cos() / (a - beta).cos();
        assert!((r - want).abs() < 1e-9, "{r} vs {want}");
    }

    #[test]
    fn csv_files_parse_and_errors_name_the_line() {
        let text = "# a ramp\nx, depth\n0, 25\n10;24\n20\t23 # comment\n20 21\n";
        assert_eq!(
            parse_profile(text),
            Ok(Profile::Points(vec![
                (0.0, 25.0),
                (10.0, 24.0),
                (20.0, 23.0),
                (20.0, 21.0)
            ]))
        );
        let bad = |t: &str| parse_profile(t).unwrap_err();
        assert_eq!(bad("0,25\n-1,20\n").0, 2);
        assert!(bad("0,25\n-1,20\n").1.contains("less than"));
        assert_eq!(bad("0,25\n1,2,3\n").0, 2);
        assert_eq!(bad("0,25\nabc,1\n").0, 2);
        assert_eq!(bad("0,25\n5,1\n5,2\n5,3\n").0, 4);
        assert_eq!(bad("0,nan\n").0, 1);
        assert!(bad("# nothing\n").1.contains("no points"));
        let e = read_profile(std::path::Path::new("/nonexistent/seabed.csv")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/seabed.csv"), "{e}");
    }

    #[test]
    fn profiles_have_their_shapes() {
        let m = Profile::Seamount {
            depth: 25.0,
            x0: 100.0,
            length: 60.0,
            height: 8.0,
        };
        assert_eq!(m.depth_at(100.0), 17.0);
        assert_eq!(m.depth_at(69.0), 25.0);
        assert!((m.depth_at(85.0) - 21.0).abs() < 1e-12);
        let st = Profile::Step {
            depth: 25.0,
            x0: 50.0,
            height: 3.0,
        };
        assert_eq!((st.depth_at(49.99), st.depth_at(50.0)), (25.0, 22.0));
        let v = st.vertices(0.0, 100.0).unwrap();
        assert_eq!(
            v,
            vec![(0.0, 25.0), (50.0, 25.0), (50.0, 22.0), (100.0, 22.0)]
        );
        // A forward beam at 45 deg aimed at the wall's foot: the cone's
        // upper edge meets the wall and its lower edge the floor at the
        // same range, 5 m / sin(45 deg + half-width).
        let r = first_return(
            v.iter().copied(),
            (45.0, 20.0),
            45f64.to_radians(),
            0.05,
            50.0,
        )
        .unwrap();
        let want = 5.0 / (45f64.to_radians() + 0.05).sin();
        assert!((r - want).abs() < 1e-9, "{r} vs {want}");
        let pts = Profile::Points(vec![(0.0, 25.0), (10.0, 20.0), (10.0, 18.0), (20.0, 18.0)]);
        assert_eq!(pts.depth_at(-5.0), 25.0);
        assert_eq!(pts.depth_at(5.0), 22.5);
        assert_eq!(pts.depth_at(10.0), 18.0);
        assert_eq!(pts.depth_at(30.0), 18.0);
    }

    /// The smooth profiles' polyline is the profile within the chord error.
    #[test]
    fn sampled_profiles_follow_the_function() {
        let p = Profile::Sinusoid {
            depth: 25.0,
            x0: 0.0,
            length: 50.0,
            height: 4.0,
        };
        let v = p.vertices(-3.33, 47.1).unwrap();
        for w in v.windows(2) {
            let mid = 0.5 * (w[0].0 + w[1].0);
            let lin = 0.5 * (w[0].1 + w[1].1);
            assert!((lin - p.depth_at(mid)).abs() < 3e-4);
        }
    }
}
