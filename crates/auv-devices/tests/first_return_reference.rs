//! The sonar's first return (`true_range`: growing windows, membership by
//! cross products, the polyline streamed) against a brute-force reference
//! written independently here: the whole polyline within the maximum range
//! built as a vector, every segment's candidates (ends, perpendicular foot,
//! edge crossings) tested for membership by `atan2` (the model's first
//! version). 10,000 random poses per seabed: every shipped profile, the
//! shipped seabed file, and a rough random polyline with walls.

use auv_devices::seabed::{GRID, Profile, read_profile};
use auv_devices::sonar::{BeamParams, Pose, true_range};

type Point = (f64, f64);

/// A small counter-based generator (splitmix64), uniform in `[0, 1)`.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// The polyline over `[a, b]` from the profile's definition: the exact
/// chord of the smooth profiles on the grid (with the seamount's base
/// ends), the breakpoints of the piecewise-linear ones, sorted (stable, so
/// a wall keeps its order).
fn reference_polyline(p: &Profile, a: f64, b: f64) -> Vec<Point> {
    let mut v = Vec::new();
    match p {
        Profile::Sinusoid { .. } | Profile::Seamount { .. } => {
            let (k0, k1) = ((a / GRID).floor() as i64, (b / GRID).ceil() as i64);
            for k in k0..=k1 {
                let x = k as f64 * GRID;
                v.push((x, p.depth_at(x)));
            }
            if let Profile::Seamount { x0, length, .. } = p {
                for x in [x0 - 0.5 * length, x0 + 0.5 * length] {
                    if x > v[0].0 && x < v[v.len() - 1].0 {
                        v.push((x, p.depth_at(x)));
                    }
                }
            }
        }
        _ => {
            v.push((a, p.depth_at(a)));
            let inner: Vec<Point> = match p {
                Profile::Ramp {
                    depth,
                    x0,
                    length,
                    angle,
                } => vec![(*x0, *depth), (x0 + length, depth - length * angle.tan())],
                Profile::Step { depth, x0, height } => vec![(*x0, *depth), (*x0, depth - height)],
                Profile::Points(pts) => pts.clone(),
                _ => vec![],
            };
            v.extend(inner.into_iter().filter(|q| q.0 > a && q.0 < b));
            v.push((b, p.depth_at(b)));
        }
    }
    v.sort_by(|p, q| p.0.total_cmp(&q.0));
    v
}

/// The first return by brute force over `poly`.
fn reference_first_return(poly: &[Point], s: Point, axis: f64, hw: f64, max: f64) -> Option<f64> {
    let inside = |p: Point| {
        let (dx, dz) = (p.0 - s.0, p.1 - s.1);
        let psi = dx.atan2(dz);
        (dx != 0.0 || dz != 0.0) && psi >= axis - hw - 1e-12 && psi <= axis + hw + 1e-12
    };
    let mut best = f64::INFINITY;
    let mut consider = |p: Point| {
        if inside(p) {
            best = best.min(((p.0 - s.0).powi(2) + (p.1 - s.1).powi(2)).sqrt());
        }
    };
    for seg in poly.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        consider(a);
        consider(b);
        let (ex, ez) = (b.0 - a.0, b.1 - a.1);
        let len2 = ex * ex + ez * ez;
        if len2 > 0.0 {
            let t = ((s.0 - a.0) * ex + (s.1 - a.1) * ez) / len2;
            if (0.0..=1.0).contains(&t) {
                consider((a.0 + t * ex, a.1 + t * ez));
            }
        }
        for psi in [axis - hw, axis + hw] {
            let (dx, dz) = (psi.sin(), psi.cos());
            let den = dx * ez - dz * ex;
            if den.abs() < 1e-15 {
                continue;
            }
            let (wx, wz) = (a.0 - s.0, a.1 - s.1);
            let t = (wx * ez - wz * ex) / den;
            let u = (wx * dz - wz * dx) / den;
            if t >= 0.0 && (0.0..=1.0).contains(&u) {
                consider((s.0 + t * dx, s.1 + t * dz));
            }
        }
    }
    (best <= max).then_some(best)
}

/// A rough random seabed: 400 points 0.5-3 m apart, slopes up to 40 deg,
/// a wall every 25 points or so.
fn rough_points(rng: &mut Rng) -> Profile {
    let (mut x, mut d) = (0.0, 25.0);
    let mut pts = vec![(x, d)];
    for i in 0..400 {
        if i % 25 == 12 {
            d += rng.range(-3.0, 3.0);
        } else {
            let dx = rng.range(0.5, 3.0);
            x += dx;
            d += dx * rng.range(-0.84, 0.84);
        }
        pts.push((x, d));
    }
    Profile::Points(pts)
}

/// `n` random poses over `[x0, x1]`, 0.5-30 m above the seabed, pitch
/// within +/-35 deg, with random beams (tilt +/-60 deg, half-width 0-20
/// deg, maximum range 3-60 m): each return equal to the reference's to
/// 1e-12 m, and present in both or in neither. Returns how many had one.
fn check(p: &Profile, x0: f64, x1: f64, n: usize, rng: &mut Rng) -> usize {
    let mut hits = 0;
    for _ in 0..n {
        let x = rng.range(x0, x1);
        let z = p.depth_at(x) - rng.range(0.5, 30.0);
        let theta = rng.range(-35.0, 35.0).to_radians();
        let beam = BeamParams {
            angle: rng.range(-60.0, 60.0).to_radians(),
            half_width: rng.range(0.0, 20.0).to_radians(),
        };
        let range_max = rng.range(3.0, 60.0);
        let pose = Pose { x, z, theta };
        let got = true_range(p, &beam, range_max, &pose).unwrap();
        let poly = reference_polyline(p, x - range_max - 1.0, x + range_max + 1.0);
        let want = reference_first_return(
            &poly,
            (x, z),
            beam.angle + theta,
            beam.half_width,
            range_max,
        );
        match (got, want) {
            (Some(g), Some(w)) => {
                assert!(
                    (g - w).abs() <= 1e-12,
                    "{p:?} at {pose:?}, {beam:?}: {g} vs {w}"
                );
                hits += 1;
            }
            (None, None) => {}
            _ => panic!("{pose:?}, {beam:?}, range_max {range_max}: {got:?} vs {want:?}"),
        }
    }
    hits
}

#[test]
fn first_returns_equal_the_brute_force_on_every_seabed() {
    let mut rng = Rng(20);
    let ramp10 = read_profile(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fmu-sonar/resources/ramp10.csv"),
    )
    .unwrap();
    let seabeds = [
        Profile::Flat { depth: 25.0 },
        Profile::Ramp {
            depth: 25.0,
            x0: 100.0,
            length: 100.0,
            angle: 10f64.to_radians(),
        },
        Profile::Ramp {
            depth: 25.0,
            x0: 100.0,
            length: 100.0,
            angle: -10f64.to_radians(),
        },
        Profile::Sinusoid {
            depth: 25.0,
            x0: 50.0,
            length: 100.0,
            height: 3.0,
        },
        Profile::Step {
            depth: 25.0,
            x0: 120.0,
            height: 3.0,
        },
        Profile::Seamount {
            depth: 25.0,
            x0: 130.0,
            length: 60.0,
            height: 8.0,
        },
        ramp10,
        rough_points(&mut rng),
    ];
    for p in &seabeds {
        let hits = check(p, 0.0, 250.0, 10_000, &mut rng);
        // Most poses see the seabed (the test is not vacuous).
        assert!(hits > 6_000, "{p:?}: {hits} returns of 10000");
    }
}
