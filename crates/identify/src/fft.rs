//! A small iterative radix-2 FFT, for the Welch PSD of the sensor noise
//! (paper section II-C: the gyro, accelerometer and compass noise spectral
//! powers). Power-of-two lengths only: Welch segments are chosen that way.

use nalgebra::Complex;

/// The length given to [`fft`] was not a power of two (paper section II-C noise PSD).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotPowerOfTwo(pub usize);

impl std::fmt::Display for NotPowerOfTwo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FFT length {} is not a power of two", self.0)
    }
}

impl std::error::Error for NotPowerOfTwo {}

/// In-place forward DFT `X_k = Σ_n x_n exp(−2πi kn/N)` (no scaling), N a power of two (paper section II-C noise PSD).
///
/// # Example
/// ```
/// use nalgebra::Complex;
/// let mut x = vec![Complex::new(1.0, 0.0); 4];
/// hoverlab_identify::fft::fft(&mut x).unwrap();
/// assert!((x[0].re - 4.0).abs() < 1e-12 && x[1].norm() < 1e-12);
/// ```
pub fn fft(x: &mut [Complex<f64>]) -> Result<(), NotPowerOfTwo> {
    let n = x.len();
    if !n.is_power_of_two() {
        return Err(NotPowerOfTwo(n));
    }
    // bit-reversal permutation
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            x.swap(i, j);
        }
    }
    // butterflies
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * std::f64::consts::PI / len as f64;
        let w_len = Complex::new(ang.cos(), ang.sin());
        for start in (0..n).step_by(len) {
            let mut w = Complex::new(1.0, 0.0);
            for k in 0..len / 2 {
                let u = x[start + k];
                let v = x[start + k + len / 2] * w;
                x[start + k] = u + v;
                x[start + k + len / 2] = u - v;
                w *= w_len;
            }
        }
        len <<= 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_direct_dft() {
        let n = 64;
        let x: Vec<Complex<f64>> = (0..n)
            .map(|i| Complex::new((i as f64 * 0.37).sin() + 0.1 * i as f64, (i as f64 * 1.3).cos()))
            .collect();
        let mut y = x.clone();
        fft(&mut y).unwrap();
        for (k, yk) in y.iter().enumerate() {
            let direct: Complex<f64> = x
                .iter()
                .enumerate()
                .map(|(i, xi)| {
                    let a = -2.0 * std::f64::consts::PI * (k * i) as f64 / n as f64;
                    xi * Complex::new(a.cos(), a.sin())
                })
                .sum();
            assert!((yk - direct).norm() < 1e-10, "bin {k}: {yk} vs {direct}");
        }
        assert_eq!(fft(&mut [Complex::new(0.0, 0.0); 6]), Err(NotPowerOfTwo(6)));
    }
}
