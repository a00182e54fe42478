//! A deterministic stream of numbers for the module's unit tests (seeded, the same on every run).

use nalgebra::{Matrix6, Vector3};

/// Numbers in (−1, 1): a 64-bit LCG's top bits.
pub(super) struct Numbers(pub(super) u64);

impl Numbers {
    pub(super) fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    pub(super) fn vec3(&mut self) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next())
    }

    /// A positive definite 6×6 covariance `A Aᵀ + 0.01 I`.
    pub(super) fn covariance(&mut self) -> Matrix6<f64> {
        let a = Matrix6::from_fn(|_, _| self.next());
        a * a.transpose() + Matrix6::identity() * 0.01
    }
}
