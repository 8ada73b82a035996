//! Seeded random streams and sampling helpers shared by every layer.
//!
//! One seed per run; every random stream is derived from it by name
//! ([`rng_stream`]), so the same (seed, name) always gives the same numbers
//! whatever the thread count. Never seed from time or the OS.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The random-number generator of the whole harness.
pub type Rng64 = Xoshiro256PlusPlus;

/// 64-bit FNV-1a of `bytes`: stable across platforms and builds, unlike
/// `std`'s hasher. Names random streams and hashes resolved configs.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &byte in bytes {
        h ^= u64::from(byte);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A named random stream derived from `seed`: the same (seed, name) always
/// gives the same stream, and different names give independent ones (the
/// name's FNV-1a, mixed with the seed by SplitMix64 inside `seed_from_u64`).
pub fn rng_stream(seed: u64, name: &str) -> Rng64 {
    Rng64::seed_from_u64(seed ^ fnv1a64(name.as_bytes()).rotate_left(17))
}

/// Samples an index from a probability vector (the last index absorbs
/// rounding).
pub fn sample_index<R: Rng + ?Sized>(probs: &[f64], rng: &mut R) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (i, p) in probs.iter().enumerate() {
        acc += p;
        if u < acc {
            return i;
        }
    }
    probs.len() - 1
}

/// Index of the largest entry; ties go to the lowest index.
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}
