//! The multilayer perceptron: batched forward and backward passes.
//!
//! Sizes d_0 (input), d_1 … d_{L−1} (hidden), d_L (output); layer l = 0…L−1
//! has weights W_l ∈ ℝ^{d_l × d_{l+1}} and bias b_l ∈ ℝ^{d_{l+1}}. With the
//! batch X ∈ ℝ^{B × d_0} as rows (A_0 = X):
//!
//! - forward: Z_l = A_l W_l + 1 b_lᵀ; A_{l+1} = f(Z_l) for hidden layers,
//!   and the output is Y = Z_{L−1} (linear).
//! - backward, given G_{L−1} = ∂ℒ/∂Y (the loss already averaged over the
//!   batch): ∂ℒ/∂W_l = A_lᵀ G_l, ∂ℒ/∂b_l = Σ_rows G_l,
//!   G_{l−1} = (G_l W_lᵀ) ⊙ f′(Z_{l−1}).
//! - f = ReLU: f′(z) = 1\[z > 0\], read off the cached A = f(Z) as 1\[a > 0\];
//!   f = tanh: f′(z) = 1 − a². So only the post-activations are cached.
//!
//! A [`Workspace`] holds the cached A_l and the G_l buffers for one batch
//! size, so a training step allocates nothing (all products go through
//! `general_mat_mul` into existing arrays).
//!
//! Init (SPEC: every random stream is passed in): hidden layers are He-uniform
//! for ReLU, U(±√(6/d_in)), and Xavier-uniform for tanh,
//! U(±√(6/(d_in+d_out))); the linear output layer is Xavier-uniform; biases
//! are 0. Weights are drawn layer by layer in row-major order, one `f64`
//! uniform each, then cast — so the same seed gives the same weights.

use ndarray::{Array1, Array2, ArrayView2, Zip, linalg::general_mat_mul};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::{NetConfig, Scalar, model_err};
use crate::Result;

/// Hidden-layer activation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// max(z, 0), He initialisation.
    #[default]
    Relu,
    /// tanh z, Xavier initialisation.
    Tanh,
}

/// max(v, 0), written `v < 0` rather than `max` so a NaN propagates instead
/// of vanishing.
fn relu<T: Scalar>(v: T) -> T {
    if v < T::zero() { T::zero() } else { v }
}

impl Activation {
    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            Activation::Relu => "relu",
            Activation::Tanh => "tanh",
        }
    }

    fn apply<T: Scalar>(self, z: &mut Array2<T>) {
        match self {
            Activation::Relu => z.mapv_inplace(relu),
            Activation::Tanh => z.mapv_inplace(|v| v.tanh()),
        }
    }

    /// [`apply`](Self::apply) on one row (the decision path).
    fn apply_slice<T: Scalar>(self, z: &mut [T]) {
        match self {
            Activation::Relu => z.iter_mut().for_each(|v| *v = relu(*v)),
            Activation::Tanh => z.iter_mut().for_each(|v| *v = v.tanh()),
        }
    }

    /// delta ← delta ⊙ f′(z), with f′ expressed through a = f(z).
    fn backprop<T: Scalar>(self, a: &Array2<T>, delta: &mut Array2<T>) {
        match self {
            Activation::Relu => Zip::from(delta).and(a).for_each(|d, &a| {
                if a <= T::zero() {
                    *d = T::zero();
                }
            }),
            Activation::Tanh => Zip::from(delta)
                .and(a)
                .for_each(|d, &a| *d *= T::one() - a * a),
        }
    }
}

/// Weights and biases of every layer (also used for gradients and Adam
/// moments, which have the same shapes). `w[l]` is d_l × d_{l+1}.
#[derive(Clone, Debug, PartialEq)]
pub struct Params<T> {
    pub w: Vec<Array2<T>>,
    pub b: Vec<Array1<T>>,
}

impl<T: Scalar> Params<T> {
    /// All-zero parameters for layer sizes `sizes` (input, hidden…, output).
    pub fn zeros(sizes: &[usize]) -> Self {
        let w = sizes
            .windows(2)
            .map(|p| Array2::zeros((p[0], p[1])))
            .collect();
        let b = sizes.windows(2).map(|p| Array1::zeros(p[1])).collect();
        Params { w, b }
    }

    /// Zeros with the same shapes as `self`.
    pub fn zeros_like(&self) -> Self {
        Params {
            w: self.w.iter().map(|w| Array2::zeros(w.raw_dim())).collect(),
            b: self.b.iter().map(|b| Array1::zeros(b.raw_dim())).collect(),
        }
    }

    /// Number of layers.
    pub fn n_layers(&self) -> usize {
        self.w.len()
    }

    /// Total number of scalars.
    pub fn len(&self) -> usize {
        self.w.iter().map(|w| w.len()).sum::<usize>()
            + self.b.iter().map(|b| b.len()).sum::<usize>()
    }

    /// True if there are no scalars at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True if every array has the same shape as in `other`.
    pub fn same_shape(&self, other: &Params<T>) -> bool {
        self.w.len() == other.w.len()
            && self.b.len() == other.b.len()
            && self.w.iter().zip(&other.w).all(|(a, b)| a.dim() == b.dim())
            && self.b.iter().zip(&other.b).all(|(a, b)| a.dim() == b.dim())
    }

    /// Sets every entry to `x`.
    pub fn fill(&mut self, x: T) {
        self.w.iter_mut().for_each(|w| w.fill(x));
        self.b.iter_mut().for_each(|b| b.fill(x));
    }

    /// Global L2 norm over all entries, accumulated in `f64`.
    pub fn norm(&self) -> f64 {
        let w: f64 = self
            .w
            .iter()
            .map(|w| sum_sq(w.as_slice(), || w.iter()))
            .sum();
        let b: f64 = self
            .b
            .iter()
            .map(|b| sum_sq(b.as_slice(), || b.iter()))
            .sum();
        (w + b).sqrt()
    }

    /// Multiplies every entry by `s`.
    pub fn scale(&mut self, s: T) {
        self.w.iter_mut().for_each(|w| *w *= s);
        self.b.iter_mut().for_each(|b| *b *= s);
    }

    /// All entries in order w_0 (row-major), b_0, w_1, b_1, …
    pub fn to_vec(&self) -> Vec<T> {
        let mut out = Vec::with_capacity(self.len());
        for (w, b) in self.w.iter().zip(&self.b) {
            out.extend(w.iter().copied());
            out.extend(b.iter().copied());
        }
        out
    }

    /// Inverse of [`Params::to_vec`]; `Error::Model` if the length differs.
    pub fn assign_from_slice(&mut self, flat: &[T]) -> Result<()> {
        if flat.len() != self.len() {
            return Err(model_err(
                "parameters",
                format!("expected {} values, got {}", self.len(), flat.len()),
            ));
        }
        let mut it = flat.iter();
        for (w, b) in self.w.iter_mut().zip(self.b.iter_mut()) {
            w.iter_mut()
                .chain(b.iter_mut())
                .zip(&mut it)
                .for_each(|(d, &s)| *d = s);
        }
        Ok(())
    }

    /// Copies `other` into `self`; `Error::Model` if the shapes differ.
    pub fn assign(&mut self, other: &Params<T>) -> Result<()> {
        self.check_same(other, "parameters")?;
        self.w
            .iter_mut()
            .zip(&other.w)
            .for_each(|(d, s)| d.assign(s));
        self.b
            .iter_mut()
            .zip(&other.b)
            .for_each(|(d, s)| d.assign(s));
        Ok(())
    }

    pub(crate) fn check_same(&self, other: &Params<T>, what: &str) -> Result<()> {
        if self.same_shape(other) {
            Ok(())
        } else {
            Err(model_err(
                what,
                format!(
                    "shape mismatch: {:?} vs {:?}",
                    self.shapes(),
                    other.shapes()
                ),
            ))
        }
    }

    /// Shapes as (rows, cols) of each W_l followed by the layer sizes.
    fn shapes(&self) -> Vec<(usize, usize)> {
        self.w.iter().map(|w| w.dim()).collect()
    }
}

/// Σ v² in `f64`. Eight independent accumulators let the compiler vectorise
/// a contiguous slice (a single running sum is a serial dependency chain).
fn sum_sq<'a, T: Scalar, I: Iterator<Item = &'a T>>(
    slice: Option<&[T]>,
    iter: impl FnOnce() -> I,
) -> f64 {
    match slice {
        Some(s) => {
            let mut acc = [0.0f64; 8];
            let chunks = s.chunks_exact(8);
            let rest: f64 = chunks
                .remainder()
                .iter()
                .map(|v| v.as_f64() * v.as_f64())
                .sum();
            for c in chunks {
                for (a, v) in acc.iter_mut().zip(c) {
                    *a += v.as_f64() * v.as_f64();
                }
            }
            acc.iter().sum::<f64>() + rest
        }
        None => iter().map(|v| v.as_f64() * v.as_f64()).sum(),
    }
}

/// A fully connected network with a linear output layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp<T> {
    sizes: Vec<usize>,
    activation: Activation,
    params: Params<T>,
}

/// Reusable buffers of [`Mlp::forward_row`] (any network, any width).
#[derive(Debug, Clone, Default)]
pub struct RowScratch<T> {
    a: Vec<T>,
    z: Vec<T>,
}

/// Cached activations and backward buffers for one batch size.
///
/// `acts[0]` is a copy of the input, `acts[l]` (0 < l < L) the hidden
/// post-activations, `acts[L]` the output; `deltas[l]` holds ∂ℒ/∂Z_l for the
/// hidden layers. Keep one workspace per batch size you use (e.g. 1 for
/// acting, 32 for training): a batch of another size reallocates it.
#[derive(Clone, Debug)]
pub struct Workspace<T> {
    acts: Vec<Array2<T>>,
    deltas: Vec<Array2<T>>,
    /// A forward pass has filled `acts` for the current shapes.
    ready: bool,
}

impl<T: Scalar> Workspace<T> {
    /// Buffers for `net` at batch size `batch`.
    pub fn new(net: &Mlp<T>, batch: usize) -> Self {
        let acts = net
            .sizes
            .iter()
            .map(|&d| Array2::zeros((batch, d)))
            .collect();
        let l = net.sizes.len() - 1;
        let deltas = net.sizes[1..l]
            .iter()
            .map(|&d| Array2::zeros((batch, d)))
            .collect();
        Workspace {
            acts,
            deltas,
            ready: false,
        }
    }

    /// The batch size the buffers are for.
    pub fn batch(&self) -> usize {
        self.acts.first().map_or(0, |a| a.nrows())
    }

    /// The output buffer (the last forward pass's output).
    pub fn output(&self) -> ArrayView2<'_, T> {
        // `new` always builds at least the input and output buffers.
        self.acts[self.acts.len() - 1].view()
    }

    fn fits(&self, net: &Mlp<T>, batch: usize) -> bool {
        self.acts.len() == net.sizes.len()
            && self
                .acts
                .iter()
                .zip(&net.sizes)
                .all(|(a, &d)| a.dim() == (batch, d))
    }
}

impl<T: Scalar> Mlp<T> {
    /// A freshly initialised network `input → hidden… → output`.
    pub fn new<R: Rng + ?Sized>(
        input: usize,
        hidden: &[usize],
        output: usize,
        activation: Activation,
        rng: &mut R,
    ) -> Result<Self> {
        let mut sizes = Vec::with_capacity(hidden.len() + 2);
        sizes.push(input);
        sizes.extend_from_slice(hidden);
        sizes.push(output);
        if let Some(p) = sizes.iter().position(|&d| d == 0) {
            return Err(model_err(
                "MLP",
                format!("layer sizes {sizes:?}: size at position {p} is 0"),
            ));
        }
        let mut params = Params::zeros(&sizes);
        let n_layers = params.n_layers();
        for (l, w) in params.w.iter_mut().enumerate() {
            let (fan_in, fan_out) = w.dim();
            let hidden_layer = l + 1 < n_layers;
            let limit = if hidden_layer && activation == Activation::Relu {
                (6.0 / fan_in as f64).sqrt()
            } else {
                (6.0 / (fan_in + fan_out) as f64).sqrt()
            };
            for v in w.iter_mut() {
                let u: f64 = rng.random();
                *v = T::cast_from((2.0 * u - 1.0) * limit);
            }
        }
        Ok(Mlp {
            sizes,
            activation,
            params,
        })
    }

    /// A network with the widths and activation of `cfg`.
    pub fn from_config<R: Rng + ?Sized>(
        input: usize,
        output: usize,
        cfg: &NetConfig,
        rng: &mut R,
    ) -> Result<Self> {
        Self::new(input, &cfg.hidden, output, cfg.activation, rng)
    }

    /// A network from explicit parameters; `Error::Model` unless consecutive
    /// layers chain (W_l is d_l × d_{l+1}, b_l has d_{l+1} entries).
    pub fn from_params(activation: Activation, params: Params<T>) -> Result<Self> {
        if params.w.is_empty() || params.w.len() != params.b.len() {
            return Err(model_err(
                "MLP",
                format!(
                    "{} weight matrices and {} bias vectors",
                    params.w.len(),
                    params.b.len()
                ),
            ));
        }
        let mut sizes = vec![params.w[0].nrows()];
        for (l, (w, b)) in params.w.iter().zip(&params.b).enumerate() {
            let (r, c) = w.dim();
            if r != sizes[l] || b.len() != c || r == 0 || c == 0 {
                return Err(model_err(
                    "MLP",
                    format!(
                        "layer {l}: W is {r}×{c}, b has {} entries, input size {}",
                        b.len(),
                        sizes[l]
                    ),
                ));
            }
            sizes.push(c);
        }
        Ok(Mlp {
            sizes,
            activation,
            params,
        })
    }

    /// Layer sizes: input, hidden…, output.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }
    pub fn output_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }
    pub fn activation(&self) -> Activation {
        self.activation
    }
    pub fn params(&self) -> &Params<T> {
        &self.params
    }
    /// Direct access (finite-difference checks, custom updates).
    pub fn params_mut(&mut self) -> &mut Params<T> {
        &mut self.params
    }
    /// Number of trainable scalars.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }
    /// Zeroed gradient buffers shaped like the parameters.
    pub fn zero_grads(&self) -> Params<T> {
        self.params.zeros_like()
    }
    /// A workspace for batch size `batch`.
    pub fn workspace(&self, batch: usize) -> Workspace<T> {
        Workspace::new(self, batch)
    }

    /// Forward pass of the batch `x` (B × d_0), caching activations in `ws`
    /// (reallocated only if B or the shapes changed). Returns the B × d_L output.
    pub fn forward<'w>(
        &self,
        x: ArrayView2<T>,
        ws: &'w mut Workspace<T>,
    ) -> Result<ArrayView2<'w, T>> {
        if x.ncols() != self.input_dim() {
            return Err(model_err(
                "MLP forward",
                format!(
                    "input has {} features, network expects {}",
                    x.ncols(),
                    self.input_dim()
                ),
            ));
        }
        let batch = x.nrows();
        if !ws.fits(self, batch) {
            *ws = Workspace::new(self, batch);
        }
        ws.acts[0].assign(&x);
        let n_layers = self.params.n_layers();
        for l in 0..n_layers {
            let (inp, out) = ws.acts.split_at_mut(l + 1);
            let (a, z) = (&inp[l], &mut out[0]);
            z.assign(&self.params.b[l]); // broadcast the bias over rows, then Z += A W
            general_mat_mul(T::one(), a, &self.params.w[l], T::one(), z);
            if l + 1 < n_layers {
                self.activation.apply(z);
            }
        }
        ws.ready = true;
        Ok(ws.output())
    }

    /// Forward pass of a single input row with plain loops, for the
    /// decision path: at batch 1 the packing inside a general matrix
    /// product costs more than its arithmetic. The same function as
    /// [`forward`](Self::forward); the summation order, hence the last
    /// bits, may differ, so training keeps using `forward`.
    pub fn forward_row<'s>(&self, x: &[T], scratch: &'s mut RowScratch<T>) -> Result<&'s [T]> {
        if x.len() != self.input_dim() {
            return Err(model_err(
                "MLP forward_row",
                format!(
                    "input has {} features, network expects {}",
                    x.len(),
                    self.input_dim()
                ),
            ));
        }
        let RowScratch { a, z } = scratch;
        a.clear();
        a.extend_from_slice(x);
        let n_layers = self.params.n_layers();
        for l in 0..n_layers {
            let w = &self.params.w[l];
            z.clear();
            z.extend(self.params.b[l].iter().copied());
            // z_j = b_j + Σ_i a_i W_ij, one contiguous row of W per input.
            for (i, &ai) in a.iter().enumerate() {
                let row = w.row(i);
                match row.as_slice() {
                    Some(r) => z.iter_mut().zip(r).for_each(|(zj, &wij)| *zj += ai * wij),
                    None => z.iter_mut().zip(row).for_each(|(zj, &wij)| *zj += ai * wij),
                }
            }
            if l + 1 < n_layers {
                self.activation.apply_slice(z);
            }
            std::mem::swap(a, z);
        }
        Ok(a)
    }

    /// Backward pass for the last forward pass in `ws`: given `d_out` =
    /// ∂ℒ/∂Y (B × d_L), overwrites `grads` with ∂ℒ/∂W_l and ∂ℒ/∂b_l.
    pub fn backward(
        &self,
        ws: &mut Workspace<T>,
        d_out: ArrayView2<T>,
        grads: &mut Params<T>,
    ) -> Result<()> {
        let batch = ws.batch();
        if !ws.ready || !ws.fits(self, batch) {
            return Err(model_err(
                "MLP backward",
                "no forward pass of this network in the workspace",
            ));
        }
        if d_out.dim() != (batch, self.output_dim()) {
            return Err(model_err(
                "MLP backward",
                format!(
                    "output gradient is {:?}, expected {:?}",
                    d_out.dim(),
                    (batch, self.output_dim())
                ),
            ));
        }
        grads.check_same(&self.params, "MLP backward gradients")?;
        let n_layers = self.params.n_layers();
        for l in (0..n_layers).rev() {
            // G_l = ∂ℒ/∂Z_l: the caller's d_out for the last layer, else deltas[l];
            // this layer writes G_{l−1} into deltas[l−1].
            let (lower, upper) = ws.deltas.split_at_mut(l);
            let g: ArrayView2<T> = if l + 1 == n_layers {
                d_out.view()
            } else {
                upper[0].view()
            };
            let a = &ws.acts[l];
            general_mat_mul(T::one(), &a.t(), &g, T::zero(), &mut grads.w[l]);
            let db = &mut grads.b[l];
            db.fill(T::zero());
            for row in g.rows() {
                *db += &row;
            }
            if l > 0 {
                let prev = &mut lower[l - 1];
                general_mat_mul(T::one(), &g, &self.params.w[l].t(), T::zero(), prev);
                self.activation.backprop(a, prev);
            }
        }
        Ok(())
    }

    /// Allocating forward pass (tests, one-off evaluation).
    pub fn predict(&self, x: ArrayView2<T>) -> Result<Array2<T>> {
        let mut ws = self.workspace(x.nrows());
        Ok(self.forward(x, &mut ws)?.to_owned())
    }

    /// Hard target update: φ' ← φ. `Error::Model` if the architectures differ.
    pub fn copy_from(&mut self, online: &Mlp<T>) -> Result<()> {
        self.check_compatible(online)?;
        self.params.assign(&online.params)
    }

    /// Soft target update φ' ← τφ + (1−τ)φ' with `self` = φ', `online` = φ.
    /// τ must be in [0, 1].
    pub fn soft_update_from(&mut self, online: &Mlp<T>, tau: f64) -> Result<()> {
        self.check_compatible(online)?;
        if !(0.0..=1.0).contains(&tau) {
            return Err(model_err(
                "soft update",
                format!("tau = {tau} is outside [0, 1]"),
            ));
        }
        let (t, k) = (T::cast_from(tau), T::cast_from(1.0 - tau));
        let mix = |d: &mut T, &s: &T| *d = t * s + k * *d;
        for (d, s) in self.params.w.iter_mut().zip(&online.params.w) {
            Zip::from(d).and(s).for_each(mix);
        }
        for (d, s) in self.params.b.iter_mut().zip(&online.params.b) {
            Zip::from(d).and(s).for_each(mix);
        }
        Ok(())
    }

    /// The same network in another float type (rounding to `f32` if needed).
    pub fn cast<U: Scalar>(&self) -> Mlp<U> {
        let c = |v: &T| U::cast_from(v.as_f64());
        Mlp {
            sizes: self.sizes.clone(),
            activation: self.activation,
            params: Params {
                w: self.params.w.iter().map(|w| w.map(c)).collect(),
                b: self.params.b.iter().map(|b| b.map(c)).collect(),
            },
        }
    }

    fn check_compatible(&self, other: &Mlp<T>) -> Result<()> {
        if self.sizes != other.sizes || self.activation != other.activation {
            return Err(model_err(
                "target update",
                format!(
                    "networks differ: {:?} {} vs {:?} {}",
                    self.sizes,
                    self.activation.name(),
                    other.sizes,
                    other.activation.name()
                ),
            ));
        }
        Ok(())
    }
}
