//! The single-beam seabed estimate at any pitch (`docs/guidance.md` item
//! 2): a hull-fixed narrow beam tilted `mount` from the body's z axis
//! tilts with the vehicle, so its return lands `r sin(mount + theta)`
//! ahead of (or behind) the vehicle. A kinematic vehicle flies the
//! steepest dive the guidance asks for (0.8 m/s at 2 m/s, pitch -23.6 deg)
//! from the surface and then follows the seabed at 5 m, over a 10 deg ramp
//! and over a sinusoid; the beam's range is the exact ray-seabed
//! intersection (not the guidance's own geometry), pinged at 5 Hz and
//! held. At every step after the first echo the estimated seabed depth
//! under the vehicle must be within the stated bound of the truth, for
//! mounting tilts of 0, +/-10 and +/-20 deg.

use auv_control::guidance::{BeamGeometry, Guidance, GuidanceInputs, GuidanceParams};

/// The seabeds: depth at `x` [m].
fn ramp(x: f64) -> f64 {
    25.0 - 10f64.to_radians().tan() * (x - 40.0).clamp(0.0, 160.0)
}

fn sinusoid(x: f64) -> f64 {
    30.0 - 3.0 * (2.0 * std::f64::consts::PI * (x - 40.0).max(0.0) / 80.0).sin()
}

/// The first intersection of the ray from `(x, z)` at `psi` from the
/// downward vertical (positive toward +x) with the seabed, by marching in
/// 0.25 m and bisecting.
fn ray_range(seabed: fn(f64) -> f64, x: f64, z: f64, psi: f64) -> Option<f64> {
    let below = |r: f64| seabed(x + r * psi.sin()) - (z + r * psi.cos());
    let (mut lo, mut hi) = (0.0, 0.25);
    while below(hi) > 0.0 {
        (lo, hi) = (hi, hi + 0.25);
        if hi > 80.0 {
            return None;
        }
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if below(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    Some(0.5 * (lo + hi))
}

/// Fly the dive and the following with one beam tilted `mount`: the
/// largest excess of the estimate error over 1.5 times what the beam
/// cannot see (the seabed between its hit point and the vehicle beyond
/// the tangent at the hit point, largest over the last 2-4 s), the largest
/// error, and the largest pitch magnitude flown.
fn largest_error(seabed: fn(f64) -> f64, mount: f64) -> (f64, f64, f64) {
    let (h, u, rate, accel): (f64, f64, f64, f64) = (0.01, 2.0, 0.8, 0.15);
    let mut beams = GuidanceParams::DEFAULT.beams;
    beams[0] = BeamGeometry {
        angle: mount,
        half_width: 0.0,
    };
    // The pitch given is exact here: no down-weighting of far returns.
    let p = GuidanceParams {
        use_forward: false,
        beams,
        pitch_uncertainty: 0.0,
        ..GuidanceParams::DEFAULT
    };
    let mut g = Guidance::new(p, 0.0).unwrap();
    let (mut x, mut z, mut v) = (0.0_f64, 0.0_f64, 0.0_f64);
    let (mut range, mut worst, mut largest, mut pitch) =
        (None, f64::NEG_INFINITY, 0.0_f64, 0.0_f64);
    let (mut unseen, mut unseen_recent) = (0.0_f64, 0.0_f64);
    for k in 0..12_000 {
        // The vehicle: dive at the rate bound with bounded acceleration to
        // 5 m above the seabed, then follow it (critically damped, 0.5 1/s,
        // the seabed's rate fed forward), its pitch the path angle.
        let x_dot = (u * u - v * v).sqrt();
        let theta = -(v / u).asin();
        let slope_rate = (seabed(x + 0.01) - seabed(x - 0.01)) / 0.02 * x_dot;
        let e = seabed(x) - 5.0 - z;
        let a = (0.25 * e + 1.0 * (slope_rate - v)).clamp(-accel, accel);
        if k % 20 == 0 {
            range = ray_range(seabed, x, z, mount + theta);
        }
        g.step(
            h,
            &GuidanceInputs {
                down: range.map_or((0.0, false), |r| (r, true)),
                forward: (0.0, false),
                z,
                theta,
                u,
            },
        );
        x += x_dot * h;
        let v1 = (v + a * h).clamp(-rate, rate);
        z += 0.5 * (v + v1) * h;
        v = v1;
        pitch = pitch.max(theta.abs());
        // What one beam cannot know: the seabed between its hit point and
        // the vehicle, beyond the tangent at the hit point.
        if let Some(r) = range {
            let xh = x + r * (mount + theta).sin();
            let slope = (seabed(xh + 0.01) - seabed(xh - 0.01)) / 0.02;
            unseen = unseen.max((seabed(x) - seabed(xh) - slope * (x - xh)).abs());
        }
        if k % 200 == 0 {
            unseen_recent = unseen;
            unseen = 0.0;
        }
        if g.output().seabed_depth != 0.0 {
            let err = (g.output().seabed_depth - seabed(x)).abs();
            worst = worst.max(err - 1.5 * unseen.max(unseen_recent));
            largest = largest.max(err);
        }
    }
    (worst, largest, pitch)
}

/// The bound at every step, with 0, +/-10 and +/-20 deg of mounting tilt
/// through the steepest dive: the error is at most 1.5 times what the
/// beam cannot see plus 0.3 m.
fn check(name: &str, seabed: fn(f64) -> f64) {
    for deg in [0.0, 10.0, -10.0, 20.0, -20.0] {
        let (excess, largest, pitch) = largest_error(seabed, f64::to_radians(deg));
        assert!(pitch > 23f64.to_radians(), "the steepest dive: {pitch}");
        println!("{name}, tilt {deg} deg: largest error {largest:.3} m, excess {excess:.3} m");
        assert!(
            excess <= 0.3,
            "{name}, tilt {deg} deg: {excess} m over the bound"
        );
    }
}

#[test]
fn the_single_beam_estimate_is_bounded_over_a_ramp_at_any_tilt() {
    check("ramp", ramp);
}

/// The sinusoid: 3 m, 80 m wavelength from x = 40 m (slopes up to 13 deg,
/// curvature up to 0.0185 1/m).
#[test]
fn the_single_beam_estimate_is_bounded_over_a_sinusoid_at_any_tilt() {
    check("sinusoid", sinusoid);
}
