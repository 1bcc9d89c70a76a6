//! The estimator's covariance between sample instants, at the cost its
//! structure allows (`docs/controller.md` §3, "Prediction").
//!
//! Over an interval where the Jacobian `A` is held, the covariance obeys
//! the Lyapunov equation `P' = A P + P A' + Q` (`Q` the diagonal white-noise
//! intensities), whose solution `P(h) = exp(A h) P exp(A' h) + Q_d(h)` is the
//! exact discrete prediction (`Q_d` Van Loan's integral). It is computed here
//! without forming `exp(A h)` or `Q_d`: the Taylor series of the solution
//! itself ([`predict_covariance`]), each term one application of the
//! operator `L(X) = A X + X A'` to a symmetric matrix. `A` has 29 non-zero
//! entries of 169 (the disturbance and model-error rows are zero or a
//! constant oscillator block, the rates do not depend on `z`), so `L` costs
//! 29 columns of 13 multiply-adds, not a dense 13x13 product.
//!
//! For a constant `A` (the design point, [`Transition`]) the transition
//! and the discrete noise of a gap are formed once and applied as sparse
//! products: what the stationary resolution's recursion uses.

use crate::estimator::{Matrix, N, Vector};

/// Largest piece [s] of an interval the series is summed over in one go;
/// longer intervals are split into equal pieces (also so that
/// `|A|_inf h <= 1` per piece, [`substeps`]).
pub const SERIES_SUBSTEP: f64 = 0.1;

/// The series stops at the first term whose largest entry is below this
/// fraction of the sum's largest variance ([`series`]).
pub const SERIES_TOLERANCE: f64 = 1e-9;

/// Largest number of terms summed (reached only for `|A| h` far beyond the
/// substep rule's bound of 1, which cannot happen).
pub const SERIES_TERMS: usize = 40;

// Entry indices and counts are kept in a `u8`.
const _: () = assert!(N * N <= u8::MAX as usize);

/// The non-zero entries of a state matrix `(row, column, value)`, row by
/// row and, within a row, by column.
#[derive(Clone, Copy, Debug)]
pub struct Sparse {
    entries: [(u8, u8, f64); N * N],
    /// `entries[row_end[i - 1]..row_end[i]]` are row `i`'s.
    row_end: [u8; N],
    len: usize,
    /// The largest absolute row sum (the infinity norm).
    norm_inf: f64,
}

impl Sparse {
    /// The non-zero entries of `m`.
    pub fn of(m: &Matrix) -> Sparse {
        let mut s = Sparse {
            entries: [(0, 0, 0.0); N * N],
            row_end: [0; N],
            len: 0,
            norm_inf: 0.0,
        };
        for i in 0..N {
            let mut row = 0.0f64;
            for j in 0..N {
                let v = m[(i, j)];
                if v != 0.0 {
                    s.entries[s.len] = (i as u8, j as u8, v);
                    s.len += 1;
                    row += v.abs();
                }
            }
            s.row_end[i] = s.len as u8;
            s.norm_inf = s.norm_inf.max(row);
        }
        s
    }

    /// The non-zero entries.
    pub fn entries(&self) -> &[(u8, u8, f64)] {
        &self.entries[..self.len]
    }

    /// Row `i`'s non-zero entries.
    fn row(&self, i: usize) -> &[(u8, u8, f64)] {
        let start = if i == 0 { 0 } else { self.row_end[i - 1] };
        &self.entries[usize::from(start)..usize::from(self.row_end[i])]
    }

    /// The infinity norm (largest absolute row sum).
    pub fn norm_inf(&self) -> f64 {
        self.norm_inf
    }

    /// `X S'`: column `i` is `sum_j S_ij X[:, j]` (contiguous columns).
    pub fn mul_transposed_right(&self, x: &Matrix) -> Matrix {
        let mut out = Matrix::zeros();
        self.mul_transposed_right_into(x, &mut out);
        out
    }

    /// [`Sparse::mul_transposed_right`] into `out` (overwritten; no
    /// 13x13 temporary returned by value). Each column is summed in a
    /// local accumulator over row `i`'s entries in column order (the same
    /// additions, in the same order, as entry by entry into `out`).
    pub fn mul_transposed_right_into(&self, x: &Matrix, out: &mut Matrix) {
        let cols = &x.data.0;
        for (i, column) in out.data.0.iter_mut().enumerate() {
            *column = self.combination(i, cols);
        }
    }

    /// `sum_j S_ij cols[j]` over row `i`'s entries.
    #[inline(always)]
    fn combination(&self, i: usize, cols: &[[f64; N]; N]) -> [f64; N] {
        let mut acc = [0.0f64; N];
        for &(_, j, v) in self.row(i) {
            for (a, x) in acc.iter_mut().zip(&cols[usize::from(j)]) {
                *a += v * x;
            }
        }
        acc
    }
}

/// Most pieces summed one after the other; a longer interval is one
/// piece's transition composed by doubling ([`Transition`]).
pub const DIRECT_PIECES: usize = 8;

/// Largest number of doublings (`2^60` pieces: far beyond any step a
/// master can take; also where a non-finite norm ends).
pub const MAX_DOUBLINGS: i32 = 60;

/// Equal pieces an interval `h` is summed over: at most
/// [`SERIES_SUBSTEP`] long and with `|A|_inf h_s <= 1`, so that the terms
/// of the series fall at least as `2^k / k!` (a non-finite norm: one piece,
/// whose result is then not finite either).
pub fn substeps(a: &Sparse, h: f64) -> f64 {
    let n = (h / SERIES_SUBSTEP).ceil().max((h * a.norm_inf()).ceil());
    if n.is_nan() {
        1.0
    } else {
        n.clamp(1.0, 2f64.powi(MAX_DOUBLINGS))
    }
}

/// The covariance `P(h)` of `P' = A P + P A' + Q` from `P(0) = p` with `A`
/// held: the exact discrete prediction `exp(A h) p exp(A' h) + Q_d(h)`
/// (eq. 10-17 rebuilt, `docs/controller.md` §3), summed as the Taylor
/// series of the solution ([`series`]) over each of [`substeps`] pieces;
/// more than [`DIRECT_PIECES`] pieces: by one piece's [`Transition`]
/// composed by doubling.
pub fn predict_covariance(a: &Sparse, q: &Vector, p: &Matrix, h: f64) -> Matrix {
    let mut p = *p;
    predict_covariance_in_place(a, q, &mut p, h);
    p
}

/// [`predict_covariance`] of `p` in place.
pub fn predict_covariance_in_place(a: &Sparse, q: &Vector, p: &mut Matrix, h: f64) {
    let n = substeps(a, h);
    if n > DIRECT_PIECES as f64 {
        *p = Transition::new(a, q, h).apply(p);
        return;
    }
    let hs = h / n;
    for _ in 0..n as usize {
        series_in_place(a, q, p, hs);
    }
}

/// One piece `h` of [`predict_covariance`]: the Taylor series of the
/// solution,
///
/// ```text
/// T_0 = P,  T_1 = h (L(P) + Q),  T_k = (h / k) L(T_{k-1}) (k >= 2),  P(h) = sum_k T_k
/// ```
///
/// (`P^(k) = L^(k-1)(P')` as `Q` is constant), to the first term below
/// [`SERIES_TOLERANCE`] of the largest variance (the largest entry of a
/// positive semi-definite matrix is on its diagonal).
pub fn series(a: &Sparse, q: &Vector, p: &Matrix, h: f64) -> Matrix {
    let mut sum = *p;
    series_in_place(a, q, &mut sum, h);
    sum
}

/// [`series`] of `sum` in place (`sum` holds `P` on entry, `P(h)` on
/// return; the terms reuse two scratch matrices).
pub fn series_in_place(a: &Sparse, q: &Vector, sum: &mut Matrix, h: f64) {
    let (mut term, mut t) = (Matrix::zeros(), Matrix::zeros());
    a.mul_transposed_right_into(sum, &mut t);
    add_term(&t, h, &mut term, sum);
    let mut scale = 0.0f64;
    for k in 0..N {
        term[(k, k)] += h * q[k];
        sum[(k, k)] += h * q[k];
        scale = scale.max(sum[(k, k)].abs());
    }
    for k in 2..=SERIES_TERMS {
        a.mul_transposed_right_into(&term, &mut t);
        if add_term(&t, h / k as f64, &mut term, sum) <= SERIES_TOLERANCE * scale {
            break;
        }
    }
}

/// One term of [`predict_covariance`]'s series from `t = X A'`: `term =
/// f (t + t')` (that is `f L(X)`, symmetric: each pair of entries computed
/// once), added to `sum`, in one pass; returns the largest magnitude of the
/// term.
fn add_term(t: &Matrix, f: f64, term: &mut Matrix, sum: &mut Matrix) -> f64 {
    let t = &t.data.0;
    let (out, acc) = (&mut term.data.0, &mut sum.data.0);
    let mut largest = 0.0f64;
    for c in 0..N {
        for r in 0..=c {
            let v = (t[c][r] + t[r][c]) * f;
            let s = acc[c][r] + v;
            (out[c][r], out[r][c], acc[c][r], acc[r][c]) = (v, v, s, s);
            if v.abs() > largest {
                largest = v.abs();
            }
        }
    }
    largest
}

/// The transition `exp(A h)` of one piece: its Taylor series to the first
/// term below [`SERIES_TOLERANCE`] of the sum, summed transposed (`T_k' =
/// (h / k) T_{k-1}' A'`, the contiguous product).
fn piece_transition(a: &Sparse, h: f64) -> Matrix {
    let mut term = Matrix::identity();
    let mut sum = term;
    for k in 1..=SERIES_TERMS {
        term = a.mul_transposed_right(&term) * (h / k as f64);
        sum += term;
        if term.amax() <= SERIES_TOLERANCE * sum.amax() {
            break;
        }
    }
    sum.transpose()
}

/// The discrete model of a gap `h` with `A` constant: `P -> Phi P Phi' +
/// Q_d`, `Phi` kept sparse (its lower-left block, the disturbance rows and
/// the `z` column are structurally zero: 73 entries of 169). Formed from a
/// piece `h / 2^k` ([`substeps`] rounded up to a power of two) by `k`
/// doublings `Q_d <- Phi Q_d Phi' + Q_d`, `Phi <- Phi Phi` (exact
/// compositions).
#[derive(Clone, Copy, Debug)]
pub struct Transition {
    /// The gap [s].
    pub h: f64,
    phi: Sparse,
    qd: Matrix,
}

impl Transition {
    /// The transition of `A` (`a`) with noise intensities `q` over `h`.
    pub fn new(a: &Sparse, q: &Vector, h: f64) -> Transition {
        let doublings = substeps(a, h).log2().ceil() as i32;
        let hs = h / 2f64.powi(doublings);
        let mut phi = piece_transition(a, hs);
        let mut qd = series(a, q, &Matrix::zeros(), hs);
        for _ in 0..doublings {
            qd += phi * qd * phi.transpose();
            qd = (qd + qd.transpose()) * 0.5;
            phi *= phi;
        }
        Transition {
            h,
            phi: Sparse::of(&phi),
            qd,
        }
    }

    /// `Phi P Phi' + Q_d` for a symmetric `P`.
    pub fn apply(&self, p: &Matrix) -> Matrix {
        let mut out = *p;
        self.apply_in_place(&mut out);
        out
    }

    /// [`Transition::apply`] in place: `T = Phi P` (as `(P Phi')'`), `R =
    /// T Phi' + Q_d` (two contiguous sparse products into scratch and
    /// `p`), returned symmetrised as `(R + R') / 2`.
    pub fn apply_in_place(&self, p: &mut Matrix) {
        let mut t = Matrix::zeros();
        self.phi.mul_transposed_right_into(p, &mut t);
        t.transpose_mut();
        self.phi.mul_transposed_right_into(&t, p);
        let (out, q) = (&mut p.data.0, &self.qd.data.0);
        for c in 0..N {
            for r in 0..=c {
                let v = ((out[c][r] + q[c][r]) + (out[r][c] + q[r][c])) * 0.5;
                (out[c][r], out[r][c]) = (v, v);
            }
        }
    }
}
