//! Hand-written neural networks on `ndarray`: the MLP, its value / Q / policy
//! heads, the losses M2DQN and M2AC need, Adam, target-network updates, and
//! checkpoints (SPEC §3; paper §4.1: two hidden layers, softmax policy output,
//! Adam with learning rate 0.0005, batch 32).
//!
//! | file | implements |
//! |---|---|
//! | [`config`] | [`NetConfig`]: hidden widths, activation, learning rate, clip norm; `validate()` |
//! | [`mlp`] | [`Mlp`], [`Params`], [`Workspace`], [`Activation`]: batched forward/backward, Xavier/He init, hard/soft target updates |
//! | [`heads`] | [`QLayout`] (N^M·N Q-values, gather), [`FactorisedPolicy`] (M softmax groups), value head |
//! | [`loss`] | squared error on selected outputs (optionally weighted), the M2AC critic and actor losses, entropy bonus |
//! | [`adam`] | [`Adam`] with optional global-norm clipping, [`clip_global_norm`] |
//! | [`checkpoint`] | atomic JSON save/load of weights and optimiser state, bit-exact |
//!
//! # Float type
//!
//! Everything is generic over [`Scalar`] (`f32` or `f64`). The learners use
//! `f32`: a SIMD register holds twice as many `f32` as `f64` values, so the
//! matrix products (`matrixmultiply`'s sgemm) and the element-wise Adam loop
//! do twice the work per instruction; the 5v5 Q-network has a million output
//! weights whose parameters and Adam moments are streamed every step, at half
//! the memory traffic; and the noise of stochastic RL updates dwarfs `f32`
//! rounding. The gradient checks run in `f64`, where
//! central differences reach ~1e-10 accuracy and a relative tolerance of
//! 1e-5 is meaningful; `f32` cannot resolve a finite difference that finely.
//! The same seed gives the same weights in both types (up to `f32` rounding):
//! initial weights are drawn in `f64` and then cast.
//!
//! # A training step (the pattern every learner follows)
//!
//! ```
//! use ndarray::Array2;
//! use rand::SeedableRng;
//! use rand_xoshiro::Xoshiro256PlusPlus;
//! use uavcj::nn::{loss, Adam, Mlp, NetConfig};
//!
//! let cfg = NetConfig::default();
//! let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
//! let mut net = Mlp::<f32>::from_config(31, 1, &cfg, &mut rng)?;
//! let mut adam = Adam::from_config(&net, &cfg);
//! let mut ws = net.workspace(32);          // activation cache, reused
//! let mut grads = net.zero_grads();        // gradient buffers, reused
//! let mut d_out = Array2::<f32>::zeros((32, 1));
//! let x = Array2::<f32>::zeros((32, 31));
//! let targets = vec![1.0f32; 32];
//! let rho = vec![1.0f32; 32];
//! let v = net.forward(x.view(), &mut ws)?;
//! let _l = loss::critic_loss(v, &targets, &rho, &mut d_out)?;
//! net.backward(&mut ws, d_out.view(), &mut grads)?;
//! adam.step(&mut net, &mut grads)?;
//! # Ok::<(), uavcj::Error>(())
//! ```

pub mod adam;
pub mod checkpoint;
pub mod config;
pub mod heads;
pub mod loss;
pub mod mlp;

pub use adam::{Adam, AdamHyper, clip_global_norm};
pub use checkpoint::{load, load_matching, save};
pub use config::NetConfig;
pub use heads::{AdditiveQ, FactorisedPolicy, QLayout, values};
pub use mlp::{Activation, Mlp, Params, RowScratch, Workspace};

use ndarray::NdFloat;
use std::str::FromStr;

/// The float types networks are generic over: `f32` (training, decisions)
/// and `f64` (gradient checks).
pub trait Scalar: NdFloat + FromStr + Default + 'static {
    /// `"f32"` or `"f64"`, recorded in checkpoints.
    const NAME: &'static str;
    /// Nearest value of this type (rounds for `f32`).
    fn cast_from(x: f64) -> Self;
    /// Exact widening to `f64`.
    fn as_f64(self) -> f64;
}

impl Scalar for f32 {
    const NAME: &'static str = "f32";
    fn cast_from(x: f64) -> Self {
        x as f32
    }
    fn as_f64(self) -> f64 {
        self as f64
    }
}

impl Scalar for f64 {
    const NAME: &'static str = "f64";
    fn cast_from(x: f64) -> Self {
        x
    }
    fn as_f64(self) -> f64 {
        self
    }
}

/// Shorthand for shape errors.
pub(crate) fn model_err(what: impl Into<String>, message: impl Into<String>) -> crate::Error {
    crate::Error::Model {
        what: what.into(),
        message: message.into(),
    }
}
