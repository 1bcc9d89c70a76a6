//! Reproducible Gaussian noise, counter-based: sample `k` of stream `s`
//! under seed `seed` is a pure function of `(seed, s, k)`, so a noisy run is
//! the same whatever the communication step, the master, or a save/restore
//! of the FMU state in between (nothing but the sample index is state).
//!
//! Bits: SplitMix64 (Steele, Lea, Flood 2014) of a mix of the three keys;
//! two 53-bit uniforms; Box-Muller.

/// SplitMix64 finaliser: a bijective 64-bit mix.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in (0, 1] from 64 bits (53 significant bits).
fn unit(bits: u64) -> f64 {
    ((bits >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number for sample `k` of stream `stream` under `seed`.
pub fn gaussian(seed: u64, stream: u64, k: u64) -> f64 {
    let key = splitmix64(seed ^ splitmix64(stream.wrapping_mul(0x2545_f491_4f6c_dd1d)));
    let b1 = splitmix64(key ^ k.wrapping_mul(2));
    let b2 = splitmix64(key ^ k.wrapping_mul(2).wrapping_add(1));
    let (u1, u2) = (unit(b1), unit(b2));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A uniform number in (0, 1] for sample `k` of stream `stream` under
/// `seed` (the same keys as [`gaussian`], other bits).
pub fn uniform(seed: u64, stream: u64, k: u64) -> f64 {
    let key = splitmix64(seed ^ splitmix64(stream.wrapping_mul(0x9e6c_63d0_676a_9a99)));
    unit(splitmix64(key ^ k))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean 0, variance 1, no lag-1 correlation, and the two streams and
    /// two seeds independent (|r| < 4/sqrt(N) each).
    #[test]
    fn gaussian_moments_and_independence() {
        let n = 200_000u64;
        let x: Vec<f64> = (0..n).map(|k| gaussian(7, 1, k)).collect();
        let y: Vec<f64> = (0..n).map(|k| gaussian(7, 2, k)).collect();
        let z: Vec<f64> = (0..n).map(|k| gaussian(8, 1, k)).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let corr = |a: &[f64], b: &[f64]| {
            a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>() / a.len() as f64
        };
        let bound = 4.0 / (n as f64).sqrt();
        assert!(mean.abs() < bound, "mean {mean}");
        assert!(
            (var - 1.0).abs() < 4.0 * 2f64.sqrt() / (n as f64).sqrt(),
            "variance {var}"
        );
        assert!(corr(&x[1..], &x[..x.len() - 1]).abs() < bound);
        assert!(corr(&x, &y).abs() < bound && corr(&x, &z).abs() < bound);
        // Tails: P(|x| > 3) = 0.27 %.
        let tail = x.iter().filter(|v| v.abs() > 3.0).count() as f64 / n as f64;
        assert!((tail - 0.0027).abs() < 0.0006, "tail {tail}");
    }

    #[test]
    fn same_keys_same_number() {
        assert_eq!(gaussian(1, 2, 3).to_bits(), gaussian(1, 2, 3).to_bits());
        assert_ne!(gaussian(1, 2, 3).to_bits(), gaussian(1, 2, 4).to_bits());
    }
}
