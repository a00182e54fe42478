//! The measurement updates in Joseph form: a batch of rows (Cholesky of `S`), the heading-only
//! row, and the covariance's conditioning (parent module docs, "Measurements").

use super::*;

/// Smallest attitude error variance kept in `P` (rad²): (0.0006°)².
pub const ATT_VAR_MIN: f64 = 1e-10;

/// Largest attitude error variance kept in `P` (rad²): a heading never seen is
/// about uniform on (−π, π] (variance π²/3); beyond this the linearization means nothing.
pub const ATT_VAR_MAX: f64 = 4.0;

/// Smallest gyro-bias variance kept in `P` ((rad/s)²): (0.0006 °/s)².
pub const BIAS_VAR_MIN: f64 = 1e-10;

/// Largest gyro-bias variance kept in `P` ((rad/s)²): (5.7 °/s)².
pub const BIAS_VAR_MAX: f64 = 1e-2;

/// `a b` for 3×3 matrices, written out (nalgebra's generic product loops are slower at this size).
#[inline(always)]
pub(super) fn mul3<T: Float>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)])
}

/// `a v` for a 3×3 matrix and a vector, written out.
#[inline(always)]
pub(super) fn mul3v<T: Float>(a: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        a[(0, 0)] * v.x + a[(0, 1)] * v.y + a[(0, 2)] * v.z,
        a[(1, 0)] * v.x + a[(1, 1)] * v.y + a[(1, 2)] * v.z,
        a[(2, 0)] * v.x + a[(2, 1)] * v.y + a[(2, 2)] * v.z,
    )
}

/// `a bᵀ` for 3×3 matrices, written out.
#[inline(always)]
pub(super) fn mul3_bt<T: Float>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| a[(i, 0)] * b[(j, 0)] + a[(i, 1)] * b[(j, 1)] + a[(i, 2)] * b[(j, 2)])
}

/// Up to three scalar measurement rows `yₐ = hₐᵀ δx_block + vₐ`, `vₐ ~ N(0, rₐ)`, independent.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rows<T: Float> {
    pub(super) h: [Vector3<T>; 3],
    pub(super) y: [T; 3],
    pub(super) r: [T; 3],
    pub(super) n: usize,
}

impl<T: Float> Rows<T> {
    pub(super) fn new() -> Self {
        Self {
            h: [Vector3::zeros(); 3],
            y: [T::zero(); 3],
            r: [T::zero(); 3],
            n: 0,
        }
    }
    pub(super) fn push(&mut self, h: Vector3<T>, y: T, r: T) {
        debug_assert!(self.n < 3, "more than 3 measurement rows");
        if self.n < 3 {
            self.h[self.n] = h;
            self.y[self.n] = y;
            self.r[self.n] = r;
            self.n += 1;
        }
    }
}

/// Fuse the collected rows (on the 3 error states from `BLOCK`) in one update.
pub(super) fn fuse_rows<T: Float, const BLOCK: usize>(p: &mut Matrix6<T>, dx: &mut Vector6<T>, rows: &Rows<T>) {
    let (h, y, r) = (&rows.h, &rows.y, &rows.r);
    match rows.n {
        1 => fuse_batch::<T, BLOCK, 1>(p, dx, &[h[0]], &[y[0]], &[r[0]]),
        2 => fuse_batch::<T, BLOCK, 2>(p, dx, &[h[0], h[1]], &[y[0], y[1]], &[r[0], r[1]]),
        3 => fuse_batch::<T, BLOCK, 3>(p, dx, h, y, r),
        _ => true,
    };
}

/// The Kalman update for `N` independent rows `yₐ = hₐᵀ δx_block + vₐ` acting on the 3
/// error states from `BLOCK` ([`ATT`] or [`BIAS`]): updates the accumulated error
/// estimate `dx` (the innovation is taken about it, `ν = y − H dx`) and `P` in the
/// Joseph form `P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ`, computed as
///
/// ```text
/// U = P Hᵀ                 (6×N)
/// S = H U + R = L Lᵀ       (N×N, Cholesky)
/// K = U S⁻¹                (6×N, two triangular solves per row)
/// P = (I − K H) P (I − K H)ᵀ + K R Kᵀ = P − K Uᵀ − U Kᵀ + K S Kᵀ      (HP = Uᵀ, P symmetric)
///   = P − K Uᵀ + D Kᵀ,  D = K S − U      (6×N; the identity holds for any K)
/// ```
///
/// The upper triangle of the last line is computed and mirrored, so `P` comes out
/// exactly symmetric. When `S` is not positive definite (impossible with `R > 0`
/// and `P` positive semi-definite; a NaN would do it) nothing is changed and
/// `false` is returned.
// index loops read like the formulas above
#[allow(clippy::needless_range_loop)]
#[inline]
pub(super) fn fuse_batch<T: Float, const BLOCK: usize, const N: usize>(
    p: &mut Matrix6<T>,
    dx: &mut Vector6<T>,
    h: &[Vector3<T>; N],
    y: &[T; N],
    r: &[T; N],
) -> bool {
    let (b0, b1, b2) = (BLOCK, BLOCK + 1, BLOCK + 2);
    // U = P Hᵀ
    let mut u = [[T::zero(); N]; 6];
    for (i, ui) in u.iter_mut().enumerate() {
        let (p0, p1, p2) = (p[(i, b0)], p[(i, b1)], p[(i, b2)]);
        for (a, uia) in ui.iter_mut().enumerate() {
            *uia = p0 * h[a].x + p1 * h[a].y + p2 * h[a].z;
        }
    }
    // S = H U + R (lower triangle), then its Cholesky factor L in place
    let mut l = [[T::zero(); N]; N];
    for a in 0..N {
        for b in 0..=a {
            l[a][b] = h[a].x * u[b0][b] + h[a].y * u[b1][b] + h[a].z * u[b2][b];
        }
        l[a][a] += r[a];
    }
    // S in full (symmetric), kept for the covariance update
    let mut s = [[T::zero(); N]; N];
    for a in 0..N {
        for b in 0..=a {
            s[a][b] = l[a][b];
            s[b][a] = l[a][b];
        }
    }
    let mut inv_diag = [T::zero(); N];
    for j in 0..N {
        let mut d = l[j][j];
        for c in 0..j {
            d -= l[j][c] * l[j][c];
        }
        let positive = d > T::zero();
        if !positive {
            return false;
        }
        let dj = d.sqrt();
        l[j][j] = dj;
        inv_diag[j] = T::one() / dj;
        for i in (j + 1)..N {
            let mut v = l[i][j];
            for c in 0..j {
                v -= l[i][c] * l[j][c];
            }
            l[i][j] = v * inv_diag[j];
        }
    }
    // K = U S⁻¹: row i solves S kᵢ = uᵢ (L z = uᵢ, then Lᵀ kᵢ = z)
    let mut k = [[T::zero(); N]; 6];
    for (ki, ui) in k.iter_mut().zip(&u) {
        let mut z = *ui;
        for a in 0..N {
            for c in 0..a {
                z[a] -= l[a][c] * z[c];
            }
            z[a] *= inv_diag[a];
        }
        for a in (0..N).rev() {
            for c in (a + 1)..N {
                z[a] -= l[c][a] * z[c];
            }
            z[a] *= inv_diag[a];
        }
        *ki = z;
    }
    // innovation about the error estimate so far, and the new error estimate
    let mut nu = [T::zero(); N];
    for a in 0..N {
        nu[a] = y[a] - (h[a].x * dx[b0] + h[a].y * dx[b1] + h[a].z * dx[b2]);
    }
    for (i, ki) in k.iter().enumerate() {
        for a in 0..N {
            dx[i] += ki[a] * nu[a];
        }
    }
    // Joseph, expanded: P − K Uᵀ − U Kᵀ + K S Kᵀ = P − K Uᵀ + D Kᵀ with D = K S − U
    // (identical to (I − K H) P (I − K H)ᵀ + K R Kᵀ for any K), upper triangle, mirrored
    let mut d = [[T::zero(); N]; 6];
    for i in 0..6 {
        for a in 0..N {
            let mut v = -u[i][a];
            for b in 0..N {
                v += k[i][b] * s[b][a];
            }
            d[i][a] = v;
        }
    }
    for i in 0..6 {
        for j in i..6 {
            let mut v = p[(i, j)];
            for a in 0..N {
                v += d[i][a] * k[j][a] - k[i][a] * u[j][a];
            }
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
    true
}

/// A scalar heading update (the magnetometer's) `y = hᵀ δθ + v`, `v ~ N(0, r)`, whose full Jacobian `h` (tilt
/// part included, so the innovation variance `s = hᵀ P h + r` knows how much of `y` the
/// tilt uncertainty explains) is used for the gain, but whose attitude correction is
/// projected on the rotation about world down `u` (body frame): `K_θ ← u uᵀ K_θ`. The
/// Joseph form holds for any gain: `P ← P − K Uᵀ − U Kᵀ + s K Kᵀ` with `U = P h`.
// index loops read like the formulas above
#[allow(clippy::needless_range_loop)]
#[inline]
pub(super) fn fuse_heading<T: Float>(
    p: &mut Matrix6<T>,
    dx: &mut Vector6<T>,
    h: &Vector3<T>,
    y: T,
    r: T,
    u: &Vector3<T>,
) {
    let mut uu = [T::zero(); 6];
    for (i, ui) in uu.iter_mut().enumerate() {
        *ui = p[(i, ATT)] * h.x + p[(i, ATT + 1)] * h.y + p[(i, ATT + 2)] * h.z;
    }
    let s = h.x * uu[ATT] + h.y * uu[ATT + 1] + h.z * uu[ATT + 2] + r;
    // written so that a NaN fails too
    let positive = s > T::zero();
    if !positive {
        return;
    }
    // K = u uᵀ (U/s) per block, projected before the division (which then runs alongside)
    let inv = T::one() / s;
    let ut = u * u.dot(&Vector3::new(uu[ATT], uu[ATT + 1], uu[ATT + 2]));
    let ub = u * u.dot(&Vector3::new(uu[BIAS], uu[BIAS + 1], uu[BIAS + 2]));
    let mut k = [T::zero(); 6];
    for i in 0..3 {
        k[ATT + i] = ut[i] * inv;
        k[BIAS + i] = ub[i] * inv;
    }
    let nu = y - (h.x * dx[ATT] + h.y * dx[ATT + 1] + h.z * dx[ATT + 2]);
    for i in 0..6 {
        dx[i] += k[i] * nu;
    }
    // P − k uuᵀ − uu kᵀ + s k kᵀ = P − k uuᵀ + d kᵀ with d = s k − uu
    let mut d = [T::zero(); 6];
    for i in 0..6 {
        d[i] = s * k[i] - uu[i];
    }
    for i in 0..6 {
        for j in i..6 {
            let v = p[(i, j)] + d[i] * k[j] - k[i] * uu[j];
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
}

/// Re-symmetrize `P` and keep its variances in `[min, max]`: a variance above its
/// maximum scales its row and column (`P ← D P D`, which keeps `P` positive
/// semi-definite); one below its minimum is raised.
#[inline]
pub(super) fn condition_covariance<T: Float>(p: &mut Matrix6<T>) {
    // every step writes `P` exactly symmetric (upper triangles mirrored, `Pbθ = Pθbᵀ`), so
    // the re-symmetrization `(P + Pᵀ)/2` would change nothing: only the clamps are applied
    for i in 0..6 {
        let (lo, hi) = if i < BIAS {
            (c::<T>(ATT_VAR_MIN), c::<T>(ATT_VAR_MAX))
        } else {
            (c::<T>(BIAS_VAR_MIN), c::<T>(BIAS_VAR_MAX))
        };
        let v = p[(i, i)];
        if v > hi {
            let s = (hi / v).sqrt();
            for j in 0..6 {
                p[(i, j)] *= s;
                p[(j, i)] *= s;
            }
        } else if v < lo || !v.is_finite() {
            p[(i, i)] = lo;
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use std::vec::Vec;

    use super::super::test_numbers::Numbers;

    /// The textbook Kalman update with gain `k` (any gain: Joseph form), dense, by nalgebra:
    /// `dx + K (y − H dx)` and `(I − K H) P (I − K H)ᵀ + K R Kᵀ`.
    fn joseph(
        p: &Matrix6<f64>,
        dx: &Vector6<f64>,
        h: &DMatrix<f64>,
        y: &DVector<f64>,
        r: &DMatrix<f64>,
        k: &DMatrix<f64>,
    ) -> (Matrix6<f64>, Vector6<f64>) {
        let pd = DMatrix::from_column_slice(6, 6, p.as_slice());
        let dxd = DVector::from_column_slice(dx.as_slice());
        let dx_new = &dxd + k * (y - h * &dxd);
        let ikh = DMatrix::identity(6, 6) - k * h;
        let p_new = &ikh * pd * ikh.transpose() + k * r * k.transpose();
        (
            Matrix6::from_column_slice(p_new.as_slice()),
            Vector6::from_column_slice(dx_new.as_slice()),
        )
    }

    /// `fuse_batch` on either block, with 1–3 rows and an error estimate already accumulated
    /// (the rest update follows the accelerometer's in the same step), matches the textbook
    /// update `K = P Hᵀ (H P Hᵀ + R)⁻¹` computed with a general inverse, to 1e-12.
    #[test]
    fn batch_update_matches_the_textbook_kalman_update() {
        let mut g = Numbers(7);
        let mut checked = 0;
        for trial in 0..40 {
            let n = 1 + trial % 3;
            let block = if trial % 2 == 0 { ATT } else { BIAS };
            let p0 = g.covariance();
            let dx0 = Vector6::from_fn(|_, _| 0.3 * g.next());
            let rows: Vec<(Vector3<f64>, f64, f64)> =
                (0..n).map(|_| (g.vec3(), g.next(), 0.05 + g.next().abs())).collect();
            let mut hd = DMatrix::zeros(n, 6);
            let mut rd = DMatrix::zeros(n, n);
            for (a, (h, _, r)) in rows.iter().enumerate() {
                for j in 0..3 {
                    hd[(a, block + j)] = h[j];
                }
                rd[(a, a)] = *r;
            }
            let yd = DVector::from_iterator(n, rows.iter().map(|x| x.1));
            let pd = DMatrix::from_column_slice(6, 6, p0.as_slice());
            let s = &hd * &pd * hd.transpose() + &rd;
            let k = &pd * hd.transpose() * s.try_inverse().expect("S is positive definite");
            let (p_ref, dx_ref) = joseph(&p0, &dx0, &hd, &yd, &rd, &k);

            let (mut p, mut dx) = (p0, dx0);
            let mut batch = Rows::new();
            for (h, y, r) in &rows {
                batch.push(*h, *y, *r);
            }
            if block == ATT {
                fuse_rows::<f64, ATT>(&mut p, &mut dx, &batch);
            } else {
                fuse_rows::<f64, BIAS>(&mut p, &mut dx, &batch);
            }
            assert!((dx - dx_ref).amax() < 1e-12, "trial {trial}: dx {dx} vs {dx_ref}");
            assert!((p - p_ref).amax() < 1e-12, "trial {trial}: P {p} vs {p_ref}");
            checked += 1;
        }
        assert_eq!(checked, 40);
    }

    /// `fuse_heading` is the Joseph update with the gain `K = [u uᵀ (P hᵀ)_θ; u uᵀ (P hᵀ)_b] / s`,
    /// `s = h P hᵀ + r`: the attitude and bias corrections lie along `u` only, and `P` is the
    /// textbook `(I − K H) P (I − K H)ᵀ + K r Kᵀ` for that gain, to 1e-12.
    #[test]
    fn heading_update_is_the_joseph_update_of_the_projected_gain() {
        let mut g = Numbers(11);
        for trial in 0..30 {
            let p0 = g.covariance();
            let dx0 = Vector6::from_fn(|_, _| 0.3 * g.next());
            let h = g.vec3();
            let u = g.vec3().normalize();
            let (y, r) = (g.next(), 0.05 + g.next().abs());
            let mut hd = DMatrix::zeros(1, 6);
            for j in 0..3 {
                hd[(0, ATT + j)] = h[j];
            }
            let pd = DMatrix::from_column_slice(6, 6, p0.as_slice());
            let ph = &pd * hd.transpose();
            let s = (&hd * &ph)[(0, 0)] + r;
            let proj = u * u.transpose();
            let mut k = DMatrix::zeros(6, 1);
            for off in [ATT, BIAS] {
                let v = proj * Vector3::new(ph[(off, 0)], ph[(off + 1, 0)], ph[(off + 2, 0)]) / s;
                for j in 0..3 {
                    k[(off + j, 0)] = v[j];
                }
            }
            let (p_ref, dx_ref) = joseph(
                &p0,
                &dx0,
                &hd,
                &DVector::from_element(1, y),
                &DMatrix::from_element(1, 1, r),
                &k,
            );
            let (mut p, mut dx) = (p0, dx0);
            fuse_heading(&mut p, &mut dx, &h, y, r, &u);
            assert!((dx - dx_ref).amax() < 1e-12, "trial {trial}: dx {dx} vs {dx_ref}");
            assert!((p - p_ref).amax() < 1e-12, "trial {trial}: P {p} vs {p_ref}");
            // the corrections are along u
            for off in [ATT, BIAS] {
                let c = Vector3::new(
                    dx[off] - dx0[off],
                    dx[off + 1] - dx0[off + 1],
                    dx[off + 2] - dx0[off + 2],
                );
                assert!(
                    (c - u * u.dot(&c)).amax() < 1e-12,
                    "trial {trial}: correction {c} not along {u}"
                );
            }
        }
    }
    /// An innovation covariance that is not positive definite (here exactly singular: no
    /// uncertainty in `P`'s block and `R = 0`) is refused: `false`, `P` and `dx` unchanged; the
    /// same for the heading update.
    #[test]
    fn a_singular_innovation_covariance_is_refused() {
        let mut p = Matrix6::<f64>::zeros();
        p[(3, 3)] = 1.0; // uncertainty outside the block only
        let mut dx = Vector6::zeros();
        let before = p;
        let h = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0)];
        assert!(!fuse_batch::<f64, ATT, 2>(
            &mut p,
            &mut dx,
            &h,
            &[0.1, -0.2],
            &[0.0, 0.0]
        ));
        assert_eq!((p, dx), (before, Vector6::zeros()));
        // one row: its pivot is the first and only one
        assert!(!fuse_batch::<f64, ATT, 1>(&mut p, &mut dx, &[h[0]], &[0.1], &[0.0]));
        assert_eq!((p, dx), (before, Vector6::zeros()));
        // the heading update likewise (s = hᵀ P h + r = 0)
        fuse_heading(&mut p, &mut dx, &h[0], 0.1, 0.0, &Vector3::z());
        assert_eq!((p, dx), (before, Vector6::zeros()));
    }
    /// `condition_covariance` keeps each variance in its block's range: above the maximum the
    /// row and column scale by `√(max/v)` (the diagonal becomes the maximum, `P` stays positive
    /// semi-definite), below the minimum or not finite the diagonal is raised to the minimum,
    /// within the range nothing changes; the attitude's limits for indices 0–2, the bias's for 3–5.
    #[test]
    fn the_covariance_is_kept_in_its_ranges_by_the_documented_rule() {
        let diag = [9.0, 0.5, 1e-12, 0.5, 1e-3, f64::NAN];
        let mut p = Matrix6::from_diagonal(&Vector6::from_row_slice(&diag));
        p[(0, 3)] = 0.3;
        p[(3, 0)] = 0.3;
        p[(1, 4)] = 0.01;
        p[(4, 1)] = 0.01;
        condition_covariance(&mut p);
        let (s0, s3) = ((ATT_VAR_MAX / 9.0f64).sqrt(), (BIAS_VAR_MAX / 0.5f64).sqrt());
        let want_diag = [ATT_VAR_MAX, 0.5, ATT_VAR_MIN, BIAS_VAR_MAX, 1e-3, BIAS_VAR_MIN];
        for (i, w) in want_diag.iter().enumerate() {
            assert!((p[(i, i)] - w).abs() <= 1e-15 * w, "P[{i},{i}] = {} vs {w}", p[(i, i)]);
        }
        assert!(
            (p[(0, 3)] - 0.3 * s0 * s3).abs() < 1e-15 && p[(0, 3)] == p[(3, 0)],
            "{}",
            p[(0, 3)]
        );
        assert_eq!((p[(1, 4)], p[(4, 1)]), (0.01, 0.01));
    }
}
