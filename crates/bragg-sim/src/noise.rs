//! Seeded Gaussian interrogator noise.
//!
//! ChaCha8 (`rand_chacha`) is reproducible across platforms and versions of this crate's
//! dependencies that keep its stream format; one seed drives several independent streams
//! ([`FRAME_STREAM`], [`REFERENCE_STREAM`], and the shapes' `SHAPE_STREAM`), so adding
//! noise never changes the random shapes and the reference never shifts the frames' noise.

use std::fmt;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The ChaCha8 stream of the frames' noise.
pub const FRAME_STREAM: u64 = 1;

/// The ChaCha8 stream of the straight reference's noise.
pub const REFERENCE_STREAM: u64 = 2;

/// A standard deviation that is negative or not finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BadSigma(pub f64);

impl fmt::Display for BadSigma {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the noise standard deviation {} pm is not a finite non-negative number",
            self.0
        )
    }
}

impl std::error::Error for BadSigma {}

/// Gaussian noise of standard deviation σ added to wavelengths.
#[derive(Debug, Clone)]
pub struct Noise {
    rng: ChaCha8Rng,
    normal: Option<Normal<f64>>,
}

impl Noise {
    /// Noise of σ = `sigma_pm` picometres from `seed` on `stream`. σ = 0 draws nothing.
    pub fn new(sigma_pm: f64, seed: u64, stream: u64) -> Result<Noise, BadSigma> {
        if !(sigma_pm >= 0.0 && sigma_pm.is_finite()) {
            return Err(BadSigma(sigma_pm));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        let normal = if sigma_pm > 0.0 {
            Normal::new(0.0, sigma_pm * 1e-3).ok()
        } else {
            None
        };
        Ok(Noise { rng, normal })
    }

    /// Add one draw to each wavelength (nm), in order.
    pub fn apply(&mut self, wavelengths_nm: &mut [f64]) {
        if let Some(normal) = &self.normal {
            for w in wavelengths_nm {
                *w += normal.sample(&mut self.rng);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproducible_and_of_the_requested_sigma() {
        let draw = |seed, stream| {
            let mut noise = Noise::new(2.5, seed, stream).expect("valid");
            let mut values = vec![1550.0; 20_000];
            noise.apply(&mut values);
            values
        };
        let a = draw(7, FRAME_STREAM);
        assert_eq!(a, draw(7, FRAME_STREAM));
        assert_ne!(a, draw(8, FRAME_STREAM));
        assert_ne!(a, draw(7, REFERENCE_STREAM));
        let n = a.len() as f64;
        let mean = a.iter().map(|v| v - 1550.0).sum::<f64>() / n;
        let var = a.iter().map(|v| (v - 1550.0 - mean).powi(2)).sum::<f64>() / (n - 1.0);
        // σ = 2.5 pm = 2.5e-3 nm; the sample std of 20 000 draws is within ~1 % (1σ 0.5 %).
        assert!((var.sqrt() / 2.5e-3 - 1.0).abs() < 0.02, "{}", var.sqrt());
        assert!(mean.abs() < 4.0 * 2.5e-3 / n.sqrt(), "{mean}");
    }

    #[test]
    fn zero_sigma_is_silent_and_bad_sigma_an_error() {
        let mut noise = Noise::new(0.0, 1, FRAME_STREAM).expect("valid");
        let mut values = [1.0, 2.0];
        noise.apply(&mut values);
        assert_eq!(values, [1.0, 2.0]);
        assert!(Noise::new(-1.0, 1, 0).is_err());
        assert!(Noise::new(f64::NAN, 1, 0).is_err());
    }
}
