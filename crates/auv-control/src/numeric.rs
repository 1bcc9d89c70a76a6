//! `floor` without the library call `f64::floor` is on a baseline x86-64
//! (no SSE4.1), for the sample clocks the estimator reads at every step and
//! at every step of its 30 s initial recursion. The same value as the
//! library's for every `f64`, NaN and the sign of a zero included
//! (`auv-devices`' sample clock has its own copy: it depends on nothing
//! here).

/// 2^52: from here on every `f64` is an integer.
const INTEGRAL: f64 = 4_503_599_627_370_496.0;

/// `x.floor()`: by truncation and one comparison below 2^52.
#[inline]
pub fn floor(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= INTEGRAL {
        return x;
    }
    let t = x as i64 as f64;
    let t = if t > x { t - 1.0 } else { t };
    t.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library's bits on integers, quarters, their neighbours, both
    /// zeros, the ends of the range, infinities and NaN.
    #[test]
    fn floor_is_the_librarys() {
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
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor {x:e}");
        }
        assert!(floor(f64::NAN).is_nan());
    }
}
