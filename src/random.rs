//! Seeded pseudo-random numbers: SplitMix64 (Steele, Lea & Flood 2014,
//! "Fast splittable pseudorandom number generators"), the one generator of
//! the crate. Everything random in octobeam (jitter, scene generators, the
//! Goldsmith–Salmon shuffle, test scenes) is a pure function of a seed, so
//! images and structures are reproducible.

use crate::math::Vec3;

/// The increment of SplitMix64's state.
const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's output function: a well-mixed 64-bit hash of `z`.
pub fn finalise(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A stateless hash of `x` through one SplitMix64 step.
pub fn mix(x: u64) -> u64 {
    finalise(x.wrapping_add(GOLDEN_GAMMA))
}

/// SplitMix64 (Steele, Lea & Flood 2014).
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN_GAMMA);
        finalise(self.0)
    }

    /// Uniform in `0..n` (multiply-and-shift; `n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in the cube `[-half, half]^3`.
    pub fn in_cube(&mut self, half: f64) -> Vec3 {
        Vec3::new(
            self.range(-half, half),
            self.range(-half, half),
            self.range(-half, half),
        )
    }

    /// Uniform in the ball of radius `r`.
    pub fn in_ball(&mut self, r: f64) -> Vec3 {
        loop {
            let p = self.in_cube(1.0);
            if p.length_squared() <= 1.0 {
                return p * r;
            }
        }
    }

    /// A uniform random unit vector.
    pub fn direction(&mut self) -> Vec3 {
        loop {
            let p = self.in_cube(1.0);
            let l = p.length();
            if l > 0.1 && l <= 1.0 {
                return p / l;
            }
        }
    }
}
