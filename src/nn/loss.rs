//! Losses and their gradients with respect to the network output.
//!
//! Every function takes the B × d_L output (or logits) of a forward pass,
//! returns the batch-mean loss and **overwrites** `d_out` with ∂ℒ/∂Y (zero on
//! entries the loss does not touch), ready for [`Mlp::backward`]. All losses
//! are minimised; ascent objectives enter with a minus sign.
//!
//! - [`squared_error_selected`]: ℒ = (1/B) Σ_k w_k·½(Y_{k,j_k} − y_k)²,
//!   ∂ℒ/∂Y_{k,j_k} = w_k (Y_{k,j_k} − y_k)/B (w_k = 1 if no weights).
//!   M2DQN: j_k = a_k·N + b_k, y_k = r_k + γ·val[Q_target(s'_k)].
//! - [`squared_error_additive`]: the same loss on Q(s_k, a_k, b_k) read
//!   through the additive head, Q = u_b + Σ_i w_{i,a_i,b}; each of the M + 1
//!   summed outputs gets ∂ℒ/∂Q = (Q − y_k)/B.
//! - [`critic_loss`] (M2AC, SPEC §3.3): δ_k = y_k − V(s_k) with the target
//!   y_k = r_k + γV_target(s'_k) held constant; ℒ = (1/B) Σ_k ρ_k δ_k²/2,
//!   ∂ℒ/∂V(s_k) = −ρ_k δ_k / B.
//! - [`actor_loss`] (M2AC): the actor ascends ρ·δ·∇ln π(a|s) with δ constant,
//!   i.e. minimises ℒ = −(1/B) Σ_k c_k ln π(a_k|s_k), c_k = ρ_k δ_k, so
//!   ∂ℒ/∂z_{k,i,j} = −c_k (1\[j = a_{k,i}\] − π_i(j|s_k)) / B.
//! - [`add_entropy_bonus`]: adds −β·H to ℒ (optional exploration bonus),
//!   i.e. d_logits −= β ∂H/∂z / B.
//!
//! [`Mlp::backward`]: super::Mlp::backward

use ndarray::{Array2, ArrayView2};

use super::{AdditiveQ, FactorisedPolicy, Scalar, model_err};
use crate::Result;

fn check_batch<T>(
    what: &str,
    out: &ArrayView2<T>,
    d_out: &Array2<T>,
    lens: &[usize],
) -> Result<()> {
    let b = out.nrows();
    if d_out.dim() != out.dim() || lens.iter().any(|&l| l != b) {
        return Err(model_err(
            what,
            format!(
                "output {:?}, gradient buffer {:?}, per-sample lengths {lens:?}",
                out.dim(),
                d_out.dim()
            ),
        ));
    }
    if b == 0 {
        return Err(model_err(what, "empty batch"));
    }
    Ok(())
}

/// Weighted squared error on one selected output per sample (see module doc).
pub fn squared_error_selected<T: Scalar>(
    out: ArrayView2<T>,
    index: &[usize],
    target: &[T],
    weight: Option<&[T]>,
    d_out: &mut Array2<T>,
) -> Result<T> {
    let w_len = weight.map_or(index.len(), |w| w.len());
    check_batch(
        "squared-error loss",
        &out,
        d_out,
        &[index.len(), target.len(), w_len],
    )?;
    if let Some(&j) = index.iter().find(|&&j| j >= out.ncols()) {
        return Err(model_err(
            "squared-error loss",
            format!("output index {j} ≥ {}", out.ncols()),
        ));
    }
    let inv_b = T::one() / T::cast_from(out.nrows() as f64);
    let half = T::cast_from(0.5);
    d_out.fill(T::zero());
    let mut loss = T::zero();
    for (k, (&j, &y)) in index.iter().zip(target).enumerate() {
        let w = weight.map_or(T::one(), |w| w[k]);
        let e = out[[k, j]] - y;
        loss += w * half * e * e;
        d_out[[k, j]] = w * e * inv_b;
    }
    Ok(loss * inv_b)
}

/// Mean ½(Q(s_k, a_k, b_k) − y_k)² through the additive head (module doc).
pub fn squared_error_additive<T: Scalar>(
    head: &AdditiveQ,
    out: ArrayView2<T>,
    a: &[usize],
    b: &[usize],
    target: &[T],
    d_out: &mut Array2<T>,
) -> Result<T> {
    // The joint actions as their per-jammer targets (the same sums).
    let mut targets = Vec::with_capacity(a.len() * head.jammers());
    for &ak in a {
        if ak >= head.red_actions() {
            return Err(model_err(
                "additive squared-error loss",
                format!("joint action {ak} of {}", head.red_actions()),
            ));
        }
        let mut rest = ak;
        for _ in 0..head.jammers() {
            targets.push(rest % head.blue_actions());
            rest /= head.blue_actions();
        }
    }
    squared_error_additive_targets(head, out, &targets, b, target, d_out)
}

/// [`squared_error_additive`] for per-jammer targets: `a` holds each
/// sample's M targets, sample after sample.
pub fn squared_error_additive_targets<T: Scalar>(
    head: &AdditiveQ,
    out: ArrayView2<T>,
    a: &[usize],
    b: &[usize],
    target: &[T],
    d_out: &mut Array2<T>,
) -> Result<T> {
    check_batch(
        "additive squared-error loss",
        &out,
        d_out,
        &[b.len(), target.len()],
    )?;
    let m = a.len() / out.nrows().max(1);
    if a.len() != m * out.nrows() {
        return Err(model_err(
            "additive squared-error loss",
            format!("{} targets for {} samples", a.len(), out.nrows()),
        ));
    }
    let inv_b = T::one() / T::cast_from(out.nrows() as f64);
    let half = T::cast_from(0.5);
    d_out.fill(T::zero());
    let mut loss = T::zero();
    for k in 0..out.nrows() {
        let ak = &a[k * m..(k + 1) * m];
        let e = head.entry_targets(out.row(k), ak, b[k])? - target[k];
        loss += half * e * e;
        head.add_entry_grad_targets(ak, b[k], e * inv_b, d_out.row_mut(k))?;
    }
    Ok(loss * inv_b)
}

/// M2AC critic loss (1/B) Σ ρ_k δ_k²/2 on a B × 1 value output.
pub fn critic_loss<T: Scalar>(
    values: ArrayView2<T>,
    target: &[T],
    rho: &[T],
    d_out: &mut Array2<T>,
) -> Result<T> {
    if values.ncols() != 1 {
        return Err(model_err(
            "critic loss",
            format!("value output has {} columns, expected 1", values.ncols()),
        ));
    }
    check_batch("critic loss", &values, d_out, &[target.len(), rho.len()])?;
    let inv_b = T::one() / T::cast_from(values.nrows() as f64);
    let half = T::cast_from(0.5);
    let mut loss = T::zero();
    for (k, (&y, &r)) in target.iter().zip(rho).enumerate() {
        let delta = y - values[[k, 0]];
        loss += r * half * delta * delta;
        d_out[[k, 0]] = -r * delta * inv_b;
    }
    Ok(loss * inv_b)
}

/// M2AC actor loss −(1/B) Σ c_k ln π(a_k|s_k), c_k = ρ_k δ_k (see module doc);
/// `targets` holds each a_k as its M per-jammer targets, sample after sample.
pub fn actor_loss<T: Scalar>(
    policy: &FactorisedPolicy,
    logits: ArrayView2<T>,
    targets: &[usize],
    coef: &[T],
    d_logits: &mut Array2<T>,
) -> Result<T> {
    let m = policy.jammers();
    if targets.len() != coef.len() * m {
        return Err(model_err(
            "actor loss",
            format!(
                "{} targets for {} samples of {m} jammers",
                targets.len(),
                coef.len()
            ),
        ));
    }
    check_batch("actor loss", &logits, d_logits, &[coef.len()])?;
    if logits.ncols() != policy.n_logits() {
        return Err(model_err(
            "actor loss",
            format!("{} logits, expected {}", logits.ncols(), policy.n_logits()),
        ));
    }
    let inv_b = T::one() / T::cast_from(logits.nrows() as f64);
    let mut loss = T::zero();
    for (k, (a, &c)) in targets.chunks(m).zip(coef).enumerate() {
        let mut g = d_logits.row_mut(k);
        let lp = policy.log_prob_grad_targets(logits.row(k), a, g.view_mut())?;
        let s = -c * inv_b;
        g.mapv_inplace(|v| v * s);
        loss -= c * lp;
    }
    Ok(loss * inv_b)
}

/// Adds −β·H(π(·|s_k)) averaged over the batch to an already-filled
/// `d_logits`; returns the mean entropy (for logging).
pub fn add_entropy_bonus<T: Scalar>(
    policy: &FactorisedPolicy,
    logits: ArrayView2<T>,
    beta: T,
    d_logits: &mut Array2<T>,
) -> Result<T> {
    check_batch("entropy bonus", &logits, d_logits, &[])?;
    let inv_b = T::one() / T::cast_from(logits.nrows() as f64);
    let s = -beta * inv_b;
    let mut total = T::zero();
    // One M·N scratch row per call (≤ 25 values), not per sample.
    let mut scratch = ndarray::Array1::zeros(policy.n_logits());
    for k in 0..logits.nrows() {
        total += policy.entropy_grad(logits.row(k), scratch.view_mut())?;
        d_logits.row_mut(k).scaled_add(s, &scratch);
    }
    Ok(total * inv_b)
}
