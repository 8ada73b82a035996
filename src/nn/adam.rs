//! Adam (Kingma & Ba 2015, Algorithm 1) with optional global-norm clipping.
//!
//! With gradient g_t at step t = 1, 2, … (after clipping):
//!
//! - m_t = β1·m_{t−1} + (1−β1)·g_t,  v_t = β2·v_{t−1} + (1−β2)·g_t²
//! - m̂_t = m_t/(1−β1^t),  v̂_t = v_t/(1−β2^t)
//! - θ_t = θ_{t−1} − lr·m̂_t/(√v̂_t + ε)
//!
//! β1 = 0.9, β2 = 0.999, ε = 1e-8 (the paper's Adam; its defaults);
//! lr from the config (paper: 0.0005).
//!
//! Moments that fall below the smallest normal float are stored as 0 (see
//! the comment in [`Adam::step`]: subnormals are slow and that small a
//! moment changes no weight).
//!
//! Clipping (if `clip_norm = c`): with ‖g‖ the L2 norm over *all* parameters,
//! g ← g·c/‖g‖ when ‖g‖ > c, so the direction is kept and the norm becomes c.

use ndarray::Zip;
use serde::{Deserialize, Serialize};

use super::{Mlp, NetConfig, Params, Scalar, model_err};
use crate::Result;

/// Adam's first-moment decay.
pub const BETA1: f64 = 0.9;
/// Adam's second-moment decay.
pub const BETA2: f64 = 0.999;
/// Adam's denominator guard.
pub const EPSILON: f64 = 1e-8;

/// Rescales `grads` so their global L2 norm is at most `max_norm`; returns
/// the norm before clipping.
pub fn clip_global_norm<T: Scalar>(grads: &mut Params<T>, max_norm: f64) -> f64 {
    let norm = grads.norm();
    if norm > max_norm && norm.is_finite() {
        grads.scale(T::cast_from(max_norm / norm));
    }
    norm
}

/// Scalar hyper-parameters of an [`Adam`] (kept apart for checkpoints).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdamHyper {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    pub clip_norm: Option<f64>,
}

/// Adam state for one network: moments m, v and the step count t.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam<T> {
    pub hyper: AdamHyper,
    t: u64,
    m: Params<T>,
    v: Params<T>,
}

impl<T: Scalar> Adam<T> {
    /// Fresh state (t = 0, zero moments) for `net`.
    pub fn new(net: &Mlp<T>, lr: f64, clip_norm: Option<f64>) -> Self {
        let hyper = AdamHyper {
            lr,
            beta1: BETA1,
            beta2: BETA2,
            eps: EPSILON,
            clip_norm,
        };
        Adam {
            hyper,
            t: 0,
            m: net.zero_grads(),
            v: net.zero_grads(),
        }
    }

    /// Learning rate and clipping from `cfg`.
    pub fn from_config(net: &Mlp<T>, cfg: &NetConfig) -> Self {
        Self::new(net, cfg.lr, cfg.clip_norm)
    }

    /// Restores saved state; `Error::Model` if m and v differ in shape.
    pub fn from_state(hyper: AdamHyper, t: u64, m: Params<T>, v: Params<T>) -> Result<Self> {
        m.check_same(&v, "Adam moments")?;
        Ok(Adam { hyper, t, m, v })
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.t
    }
    /// First moments m.
    pub fn first_moment(&self) -> &Params<T> {
        &self.m
    }
    /// Second moments v.
    pub fn second_moment(&self) -> &Params<T> {
        &self.v
    }

    /// One update of `net` from `grads` (clipped in place if configured).
    /// Returns the global gradient norm before clipping. A non-finite
    /// gradient is an `Error::Model` and leaves net and state untouched.
    pub fn step(&mut self, net: &mut Mlp<T>, grads: &mut Params<T>) -> Result<f64> {
        grads.check_same(&self.m, "Adam gradients")?;
        net.params().check_same(&self.m, "Adam parameters")?;
        let norm = grads.norm();
        if !norm.is_finite() {
            return Err(model_err(
                "Adam",
                format!("gradient norm is {norm}; update skipped"),
            ));
        }
        if let Some(c) = self.hyper.clip_norm
            && norm > c
        {
            grads.scale(T::cast_from(c / norm));
        }
        self.t += 1;
        let h = self.hyper;
        let t = i32::try_from(self.t).unwrap_or(i32::MAX);
        let (b1, b2) = (T::cast_from(h.beta1), T::cast_from(h.beta2));
        let (k1, k2) = (T::cast_from(1.0 - h.beta1), T::cast_from(1.0 - h.beta2));
        // Bias corrections in f64: 1 − β2^t is ~1e-3 at t = 1 and must not lose digits.
        let c1 = T::cast_from(1.0 / (1.0 - h.beta1.powi(t)));
        let c2 = T::cast_from(1.0 / (1.0 - h.beta2.powi(t)));
        let (lr, eps) = (T::cast_from(h.lr), T::cast_from(h.eps));
        // Moments below the smallest normal float are flushed to zero: the
        // moments of dead ReLU units decay geometrically through the subnormal
        // range, where x86 arithmetic is far slower. The change is < 1.2e-38
        // in f32.
        let tiny = T::min_positive_value();
        let update = |p: &mut T, m: &mut T, v: &mut T, &g: &T| {
            let m_new = b1 * *m + k1 * g;
            let v_new = b2 * *v + k2 * g * g;
            *m = if m_new.abs() < tiny { T::zero() } else { m_new };
            *v = if v_new < tiny { T::zero() } else { v_new };
            *p -= lr * (*m * c1) / ((*v * c2).sqrt() + eps);
        };
        // Plain zipped slices vectorise; `Zip` over the (always contiguous)
        // arrays is the fallback for any other layout.
        fn apply<T: Scalar, D: ndarray::Dimension>(
            p: &mut ndarray::Array<T, D>,
            m: &mut ndarray::Array<T, D>,
            v: &mut ndarray::Array<T, D>,
            g: &ndarray::Array<T, D>,
            f: impl Fn(&mut T, &mut T, &mut T, &T),
        ) {
            match (
                p.as_slice_mut(),
                m.as_slice_mut(),
                v.as_slice_mut(),
                g.as_slice(),
            ) {
                (Some(p), Some(m), Some(v), Some(g)) => {
                    for (((p, m), v), g) in p.iter_mut().zip(m).zip(v).zip(g) {
                        f(p, m, v, g);
                    }
                }
                _ => Zip::from(p).and(m).and(v).and(g).for_each(f),
            }
        }
        let params = net.params_mut();
        for l in 0..params.w.len() {
            apply(
                &mut params.w[l],
                &mut self.m.w[l],
                &mut self.v.w[l],
                &grads.w[l],
                update,
            );
            apply(
                &mut params.b[l],
                &mut self.m.b[l],
                &mut self.v.b[l],
                &grads.b[l],
                update,
            );
        }
        Ok(norm)
    }
}
