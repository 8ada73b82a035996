//! Output heads: how the learners read an MLP's linear output.
//!
//! - **Value** (M2AC critic): one output, V(s) = y_0; see [`values`].
//! - **Q-values** (M2DQN): |A|·N outputs, |A| = N^M joint Red actions, N Blue
//!   actions; Q(s, a, b) is output index a·N + b, so one output row reshaped
//!   row-major to |A| × N is the matrix game G_ab of SPEC §2 ([`QLayout`]).
//! - **Additive Q-values** (M2DQN `head = "additive"`): N·(1 + M·N) outputs,
//!   u_b at index b and w_{i,k,b} (jammer i on target k, head b) at index
//!   N + (i·N + k)·N + b, read as Q(s, a, b) = u_b + Σ_i w_{i,a_i,b}
//!   ([`AdditiveQ`]). This is the shape of the game's Q* exactly: the reward
//!   is Σ_i c_t(i, a_i, b) + switch(h, b) (SPEC §1.4) and the rest of
//!   Q*(s, a, b) = r + γ·V*_{t+1}(b) depends on b alone, so nothing is lost,
//!   while every sample of (a, b) now trains the M + 1 outputs it sums.
//! - **Factorised policy** (M2AC actor): M·N logits, jammer i's logits at
//!   indices i·N … i·N+N−1. Each jammer has its own softmax,
//!   π_i(k|s) = exp(z_{i,k}) / Σ_j exp(z_{i,j}), and the joint Red action
//!   a = Σ_i a_i·N^i (jammer 0 is the least significant digit, SPEC §1.3) has
//!   π(a|s) = Π_i π_i(a_i|s). Hence
//!   ln π(a|s) = Σ_i (z_{i,a_i} − lse_i), lse_i = ln Σ_j exp z_{i,j},
//!   ∂ln π(a|s)/∂z_{i,k} = 1\[k = a_i\] − π_i(k|s),
//!   H(π(·|s)) = Σ_i H_i = −Σ_i Σ_k π_i(k) ln π_i(k)  (the jammers are independent),
//!   ∂H/∂z_{i,k} = −π_i(k)·(ln π_i(k) + H_i).
//!   lse_i is computed as m + ln Σ exp(z − m) with m = max_j z_{i,j}, so
//!   logits of ±1e4 give finite log-probabilities (exp underflows to 0 for
//!   the losers, never overflows).

use ndarray::{Array1, ArrayView1, ArrayView2, ArrayViewMut1, Axis};
use rand::Rng;

use super::{Scalar, model_err};
use crate::Result;

/// The critic's value column V(s_k) of a B × 1 output.
pub fn values<'a, T>(out: ArrayView2<'a, T>) -> ArrayView1<'a, T> {
    out.index_axis_move(Axis(1), 0)
}

/// Layout of the M2DQN Q-network output: index a·N + b.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QLayout {
    red: usize,
    blue: usize,
}

impl QLayout {
    /// `red_joint` = |A| = N^M joint Red actions, `blue` = N Blue actions.
    pub fn new(red_joint: usize, blue: usize) -> Result<Self> {
        if red_joint == 0 || blue == 0 || red_joint.checked_mul(blue).is_none() {
            return Err(model_err(
                "Q layout",
                format!("|A| = {red_joint}, N = {blue}"),
            ));
        }
        Ok(QLayout {
            red: red_joint,
            blue,
        })
    }
    pub fn red_actions(&self) -> usize {
        self.red
    }
    pub fn blue_actions(&self) -> usize {
        self.blue
    }
    /// Network output size |A|·N.
    pub fn n_outputs(&self) -> usize {
        self.red * self.blue
    }
    /// Output index of Q(s, a, b). Panics if a ≥ |A| or b ≥ N (a logic error).
    pub fn index(&self, a: usize, b: usize) -> usize {
        assert!(
            a < self.red && b < self.blue,
            "Q index ({a}, {b}) outside {}×{}",
            self.red,
            self.blue
        );
        a * self.blue + b
    }
    /// One output row as the |A| × N matrix game (a view, no copy).
    pub fn matrix<'a, T>(&self, row: ArrayView1<'a, T>) -> Result<ArrayView2<'a, T>> {
        row.into_shape_with_order((self.red, self.blue))
            .map_err(|e| {
                model_err(
                    "Q layout",
                    format!(
                        "row of {} outputs as {}×{}: {e}",
                        self.n_outputs(),
                        self.red,
                        self.blue
                    ),
                )
            })
    }
    /// `out[k] = Q(s_k, a[k], b[k])` for every row k of the B × |A|·N output.
    pub fn gather<T: Scalar>(
        &self,
        q: ArrayView2<T>,
        a: &[usize],
        b: &[usize],
        out: &mut [T],
    ) -> Result<()> {
        let bsz = q.nrows();
        if q.ncols() != self.n_outputs() || a.len() != bsz || b.len() != bsz || out.len() != bsz {
            return Err(model_err(
                "Q gather",
                format!(
                    "Q is {:?}, {} a, {} b, {} out slots",
                    q.dim(),
                    a.len(),
                    b.len(),
                    out.len()
                ),
            ));
        }
        for k in 0..bsz {
            if a[k] >= self.red || b[k] >= self.blue {
                return Err(model_err(
                    "Q gather",
                    format!("action ({}, {}) out of range", a[k], b[k]),
                ));
            }
            out[k] = q[[k, a[k] * self.blue + b[k]]];
        }
        Ok(())
    }
}

/// Layout of the additive Q head (module doc): Q(s, a, b) = u_b + Σ_i w_{i,a_i,b}.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AdditiveQ {
    m: usize,
    n: usize,
    n_joint: usize,
}

impl AdditiveQ {
    /// `jammers` = M, `targets` = N (Blue's nodes, also Blue's N actions).
    pub fn new(jammers: usize, targets: usize) -> Result<Self> {
        let p = FactorisedPolicy::new(jammers, targets)?;
        Ok(AdditiveQ {
            m: jammers,
            n: targets,
            n_joint: p.n_joint(),
        })
    }
    /// |A| = N^M.
    pub fn red_actions(&self) -> usize {
        self.n_joint
    }
    /// N.
    pub fn blue_actions(&self) -> usize {
        self.n
    }
    /// M.
    pub fn jammers(&self) -> usize {
        self.m
    }
    /// Network output size N·(1 + M·N).
    pub fn n_outputs(&self) -> usize {
        self.n * (1 + self.m * self.n)
    }
    /// Output index of w_{i,k,b}.
    fn term(&self, i: usize, k: usize, b: usize) -> usize {
        self.n + (i * self.n + k) * self.n + b
    }

    fn check_row(&self, len: usize, what: &str) -> Result<()> {
        if len != self.n_outputs() {
            return Err(model_err(
                what,
                format!("row of {len} outputs, expected {}", self.n_outputs()),
            ));
        }
        Ok(())
    }

    fn check_action(&self, a: usize, b: usize, what: &str) -> Result<()> {
        if a >= self.n_joint || b >= self.n {
            return Err(model_err(
                what,
                format!("action ({a}, {b}) outside {}×{}", self.n_joint, self.n),
            ));
        }
        Ok(())
    }

    /// Q(s, a, b) from one output row.
    pub fn entry<T: Scalar>(&self, row: ArrayView1<T>, a: usize, b: usize) -> Result<T> {
        self.check_row(row.len(), "additive Q entry")?;
        self.check_action(a, b, "additive Q entry")?;
        let mut rest = a;
        let mut q = row[b];
        for i in 0..self.m {
            q += row[self.term(i, rest % self.n, b)];
            rest /= self.n;
        }
        Ok(q)
    }

    /// Adds `g` = ∂ℒ/∂Q(s, a, b) to the M + 1 outputs that Q(s, a, b) sums
    /// (each has ∂Q/∂output = 1).
    pub fn add_entry_grad<T: Scalar>(
        &self,
        a: usize,
        b: usize,
        g: T,
        mut d_row: ArrayViewMut1<T>,
    ) -> Result<()> {
        self.check_row(d_row.len(), "additive Q gradient")?;
        self.check_action(a, b, "additive Q gradient")?;
        let mut rest = a;
        d_row[b] += g;
        for i in 0..self.m {
            d_row[self.term(i, rest % self.n, b)] += g;
            rest /= self.n;
        }
        Ok(())
    }

    /// Q(s, a, b) for per-jammer targets a (the same sum, in the same
    /// order, as [`entry`](Self::entry) of the joint index).
    pub fn entry_targets<T: Scalar>(&self, row: ArrayView1<T>, a: &[usize], b: usize) -> Result<T> {
        self.check_row(row.len(), "additive Q entry")?;
        self.check_targets(a, b, "additive Q entry")?;
        let mut q = row[b];
        for (i, &k) in a.iter().enumerate() {
            q += row[self.term(i, k, b)];
        }
        Ok(q)
    }

    /// [`add_entry_grad`](Self::add_entry_grad) for per-jammer targets.
    pub fn add_entry_grad_targets<T: Scalar>(
        &self,
        a: &[usize],
        b: usize,
        g: T,
        mut d_row: ArrayViewMut1<T>,
    ) -> Result<()> {
        self.check_row(d_row.len(), "additive Q gradient")?;
        self.check_targets(a, b, "additive Q gradient")?;
        d_row[b] += g;
        for (i, &k) in a.iter().enumerate() {
            d_row[self.term(i, k, b)] += g;
        }
        Ok(())
    }

    fn check_targets(&self, a: &[usize], b: usize, what: &str) -> Result<()> {
        if a.len() != self.m || a.iter().any(|&k| k >= self.n) || b >= self.n {
            return Err(model_err(
                what,
                format!(
                    "targets {a:?} and head {b} outside {} jammers × {} nodes",
                    self.m, self.n
                ),
            ));
        }
        Ok(())
    }

    /// The separable form of one output row's game, times `scale` (SPEC
    /// §1.8): `c`[(i·N + k)·N + b] = w_{i,k,b}, `d`[b] = u_b. No joint space.
    pub fn separable_into<T: Scalar>(
        &self,
        row: ArrayView1<T>,
        scale: f64,
        c: &mut [f64],
        d: &mut [f64],
    ) -> Result<()> {
        self.check_row(row.len(), "additive Q game")?;
        let (m, n) = (self.m, self.n);
        if c.len() != m * n * n || d.len() != n {
            return Err(model_err(
                "additive Q game",
                format!("buffers of {} and {} entries", c.len(), d.len()),
            ));
        }
        for (b, v) in d.iter_mut().enumerate() {
            *v = row[b].as_f64() * scale;
        }
        for (j, v) in c.iter_mut().enumerate() {
            *v = row[n + j].as_f64() * scale;
        }
        Ok(())
    }

    /// Writes the whole |A| × N game of one output row, times `scale`, into
    /// `out`, row a = Σ_i a_i·N^i as in the dense layout.
    pub fn matrix_into<T: Scalar>(
        &self,
        row: ArrayView1<T>,
        scale: f64,
        out: &mut ndarray::Array2<f64>,
    ) -> Result<()> {
        self.check_row(row.len(), "additive Q matrix")?;
        if out.dim() != (self.n_joint, self.n) {
            return Err(model_err(
                "additive Q matrix",
                format!(
                    "output is {:?}, expected {}×{}",
                    out.dim(),
                    self.n_joint,
                    self.n
                ),
            ));
        }
        let (m, n) = (self.m, self.n);
        let w = |j: usize| row[j].as_f64() * scale;
        // partial[i·N + b] = u_b + Σ_{j ≥ i} w_{j,a_j,b}: when the base-N
        // counter of targets increments, only the digits that changed (and
        // the sums below them) are recomputed.
        let mut digits = vec![0usize; m];
        let mut partial = vec![0.0f64; m * n];
        let rebuild = |partial: &mut [f64], digits: &[usize], from: usize| {
            for i in (0..=from).rev() {
                for b in 0..n {
                    let above = if i + 1 < m {
                        partial[(i + 1) * n + b]
                    } else {
                        w(b)
                    };
                    partial[i * n + b] = above + w(self.term(i, digits[i], b));
                }
            }
        };
        rebuild(&mut partial, &digits, m - 1);
        for (a, mut q) in out.rows_mut().into_iter().enumerate() {
            if a > 0 {
                let mut top = 0;
                for (i, d) in digits.iter_mut().enumerate() {
                    top = i;
                    *d += 1;
                    if *d < n {
                        break;
                    }
                    *d = 0;
                }
                rebuild(&mut partial, &digits, top);
            }
            for b in 0..n {
                q[b] = partial[b];
            }
        }
        Ok(())
    }
}

/// M independent softmax groups of N logits each (one per jammer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FactorisedPolicy {
    m: usize,
    n: usize,
    n_joint: usize,
}

/// ln Σ_j exp z_j, stable: m + ln Σ exp(z_j − m).
fn log_sum_exp<T: Scalar>(z: ArrayView1<T>) -> T {
    let m = z
        .iter()
        .fold(T::neg_infinity(), |m, &v| if v > m { v } else { m });
    let s = z.iter().fold(T::zero(), |s, &v| s + (v - m).exp());
    m + s.ln()
}

impl FactorisedPolicy {
    /// `jammers` = M softmax groups over `targets` = N choices each.
    pub fn new(jammers: usize, targets: usize) -> Result<Self> {
        let n_joint = u32::try_from(jammers)
            .ok()
            .and_then(|m| targets.checked_pow(m));
        if jammers == 0 || targets == 0 {
            return Err(model_err(
                "policy head",
                format!("M = {jammers}, N = {targets} (need ≥ 1 each)"),
            ));
        }
        // Beyond usize the joint-index methods refuse; the per-jammer ones
        // (`*_targets`) work at any size.
        Ok(FactorisedPolicy {
            m: jammers,
            n: targets,
            n_joint: n_joint.unwrap_or(0),
        })
    }
    pub fn jammers(&self) -> usize {
        self.m
    }
    pub fn targets(&self) -> usize {
        self.n
    }
    /// Network output size M·N.
    pub fn n_logits(&self) -> usize {
        self.m * self.n
    }
    /// Number of joint Red actions N^M (0 where it does not fit a usize).
    pub fn n_joint(&self) -> usize {
        self.n_joint
    }

    fn check_joint(&self, what: &str) -> Result<()> {
        if self.n_joint > 0 {
            Ok(())
        } else {
            Err(model_err(
                what,
                format!(
                    "{}^{} joint actions do not fit an index; use the per-jammer methods",
                    self.n, self.m
                ),
            ))
        }
    }

    fn check_targets(&self, targets: &[usize], what: &str) -> Result<()> {
        if targets.len() != self.m || targets.iter().any(|&t| t >= self.n) {
            return Err(model_err(
                what,
                format!(
                    "{} targets, expected {} targets < {}",
                    targets.len(),
                    self.m,
                    self.n
                ),
            ));
        }
        Ok(())
    }

    /// ln π(a|s) = Σ_i (z_{i,a_i} − lse_i) for per-jammer targets a.
    pub fn log_prob_targets<T: Scalar>(
        &self,
        logits: ArrayView1<T>,
        targets: &[usize],
    ) -> Result<T> {
        self.check_row(&logits)?;
        self.check_targets(targets, "policy head")?;
        let mut lp = T::zero();
        for (i, &ai) in targets.iter().enumerate() {
            let z = self.group(&logits, i);
            lp += z[ai] - log_sum_exp(z);
        }
        Ok(lp)
    }

    /// [`log_prob_grad`](Self::log_prob_grad) for per-jammer targets.
    pub fn log_prob_grad_targets<T: Scalar>(
        &self,
        logits: ArrayView1<T>,
        targets: &[usize],
        mut grad: ArrayViewMut1<T>,
    ) -> Result<T> {
        self.check_row(&logits)?;
        self.check_targets(targets, "policy head")?;
        if grad.len() != self.n_logits() {
            return Err(model_err(
                "policy head",
                format!(
                    "{} gradient slots, expected {}",
                    grad.len(),
                    self.n_logits()
                ),
            ));
        }
        let mut lp = T::zero();
        for (i, &ai) in targets.iter().enumerate() {
            let z = self.group(&logits, i);
            let lse = log_sum_exp(z);
            lp += z[ai] - lse;
            for k in 0..self.n {
                grad[i * self.n + k] = -(z[k] - lse).exp();
            }
            grad[i * self.n + ai] += T::one();
        }
        Ok(lp)
    }

    /// [`sample`](Self::sample) into per-jammer targets (the same draws:
    /// one `f64` uniform per jammer, jammer 0 first).
    pub fn sample_targets<T: Scalar, R: Rng + ?Sized>(
        &self,
        logits: ArrayView1<T>,
        rng: &mut R,
        targets: &mut [usize],
    ) -> Result<()> {
        self.check_row(&logits)?;
        if targets.len() != self.m {
            return Err(model_err(
                "policy head",
                format!("{} target slots", targets.len()),
            ));
        }
        for (i, target) in targets.iter_mut().enumerate() {
            *target = self.draw(&logits, i, rng);
        }
        Ok(())
    }

    /// Jammer i's target drawn from its softmax with one `f64` uniform.
    fn draw<T: Scalar, R: Rng + ?Sized>(
        &self,
        logits: &ArrayView1<T>,
        i: usize,
        rng: &mut R,
    ) -> usize {
        let z = self.group(logits, i);
        let lse = log_sum_exp(z).as_f64();
        let u: f64 = rng.random();
        let mut cum = 0.0;
        for k in 0..self.n {
            cum += (z[k].as_f64() - lse).exp();
            if u < cum {
                return k;
            }
        }
        self.n - 1 // rounding left cum < u
    }

    /// [`sample_behaviour`](Self::sample_behaviour) into per-jammer targets;
    /// returns β(a|s). Where N^M fits an index the draws are those of
    /// `sample_behaviour` (a uniform joint index when exploring); beyond it
    /// an exploring step draws each jammer's target uniformly (the same
    /// distribution).
    pub fn sample_behaviour_targets<T: Scalar, R: Rng + ?Sized>(
        &self,
        logits: ArrayView1<T>,
        epsilon: f64,
        rng: &mut R,
        targets: &mut [usize],
    ) -> Result<f64> {
        if !(0.0..=1.0).contains(&epsilon) {
            return Err(model_err(
                "behaviour policy",
                format!("epsilon = {epsilon} outside [0, 1]"),
            ));
        }
        let explore = rng.random::<f64>() < epsilon;
        if explore && self.n_joint > 0 {
            self.decode_into(rng.random_range(0..self.n_joint), targets)?;
        } else if explore {
            targets
                .iter_mut()
                .for_each(|t| *t = rng.random_range(0..self.n));
        } else {
            self.sample_targets(logits.view(), rng, targets)?;
        }
        let pi = self.log_prob_targets(logits, targets)?.as_f64().exp();
        let explore_mass = if self.n_joint > 0 {
            epsilon / self.n_joint as f64
        } else {
            epsilon * (-(self.m as f64) * (self.n as f64).ln()).exp()
        };
        Ok((1.0 - epsilon) * pi + explore_mass)
    }

    /// a = Σ_i a_i·N^i.
    pub fn encode(&self, targets: &[usize]) -> Result<usize> {
        if targets.len() != self.m || targets.iter().any(|&t| t >= self.n) {
            return Err(model_err(
                "policy encode",
                format!("{targets:?} is not {} targets < {}", self.m, self.n),
            ));
        }
        Ok(targets.iter().rev().fold(0, |a, &t| a * self.n + t))
    }

    /// Writes the per-jammer targets a_i of joint action `a` into `out` (len M).
    pub fn decode_into(&self, a: usize, out: &mut [usize]) -> Result<()> {
        if a >= self.n_joint || out.len() != self.m {
            return Err(model_err(
                "policy decode",
                format!("action {a} of {}, {} slots", self.n_joint, out.len()),
            ));
        }
        let mut rest = a;
        for t in out.iter_mut() {
            *t = rest % self.n;
            rest /= self.n;
        }
        Ok(())
    }

    /// The per-jammer targets of joint action `a`.
    pub fn decode(&self, a: usize) -> Result<Vec<usize>> {
        let mut out = vec![0; self.m];
        self.decode_into(a, &mut out)?;
        Ok(out)
    }

    fn check_row<T>(&self, logits: &ArrayView1<T>) -> Result<()> {
        if logits.len() == self.n_logits() {
            Ok(())
        } else {
            Err(model_err(
                "policy head",
                format!(
                    "{} logits, expected M·N = {}",
                    logits.len(),
                    self.n_logits()
                ),
            ))
        }
    }

    fn group<'a, T>(&self, logits: &ArrayView1<'a, T>, i: usize) -> ArrayView1<'a, T> {
        logits.slice_move(ndarray::s![i * self.n..(i + 1) * self.n])
    }

    /// Per-jammer log-probabilities ln π_i(k) at index i·N + k.
    pub fn log_marginals<T: Scalar>(
        &self,
        logits: ArrayView1<T>,
        mut out: ArrayViewMut1<T>,
    ) -> Result<()> {
        self.check_row(&logits)?;
        if out.len() != self.n_logits() {
            return Err(model_err(
                "policy head",
                format!("output has {} slots", out.len()),
            ));
        }
        for i in 0..self.m {
            let z = self.group(&logits, i);
            let lse = log_sum_exp(z);
            for k in 0..self.n {
                out[i * self.n + k] = z[k] - lse;
            }
        }
        Ok(())
    }

    /// Per-jammer probabilities π_i(k) at index i·N + k (each group sums to 1).
    pub fn marginals<T: Scalar>(
        &self,
        logits: ArrayView1<T>,
        mut out: ArrayViewMut1<T>,
    ) -> Result<()> {
        self.log_marginals(logits, out.view_mut())?;
        out.mapv_inplace(|v| v.exp());
        Ok(())
    }

    /// ln π(a|s) = Σ_i (z_{i,a_i} − lse_i).
    pub fn log_prob<T: Scalar>(&self, logits: ArrayView1<T>, a: usize) -> Result<T> {
        self.check_row(&logits)?;
        if a >= self.n_joint {
            return Err(model_err(
                "policy head",
                format!("joint action {a} ≥ {}", self.n_joint),
            ));
        }
        let mut rest = a;
        let mut lp = T::zero();
        for i in 0..self.m {
            let z = self.group(&logits, i);
            lp += z[rest % self.n] - log_sum_exp(z);
            rest /= self.n;
        }
        Ok(lp)
    }

    /// Writes ∂ln π(a|s)/∂z_{i,k} = 1\[k = a_i\] − π_i(k) into `grad`; returns ln π(a|s).
    pub fn log_prob_grad<T: Scalar>(
        &self,
        logits: ArrayView1<T>,
        a: usize,
        mut grad: ArrayViewMut1<T>,
    ) -> Result<T> {
        self.check_row(&logits)?;
        if a >= self.n_joint || grad.len() != self.n_logits() {
            return Err(model_err(
                "policy head",
                format!(
                    "joint action {a} of {}, {} gradient slots",
                    self.n_joint,
                    grad.len()
                ),
            ));
        }
        // One log-sum-exp per group serves both ln π and π (the actor's hot loop).
        let (mut rest, mut lp) = (a, T::zero());
        for i in 0..self.m {
            let z = self.group(&logits, i);
            let lse = log_sum_exp(z);
            let ai = rest % self.n;
            rest /= self.n;
            lp += z[ai] - lse;
            for k in 0..self.n {
                grad[i * self.n + k] = -(z[k] - lse).exp();
            }
            grad[i * self.n + ai] += T::one();
        }
        Ok(lp)
    }

    /// Entropy of the joint policy, Σ_i H_i (natural log).
    pub fn entropy<T: Scalar>(&self, logits: ArrayView1<T>) -> Result<T> {
        self.check_row(&logits)?;
        let mut h = T::zero();
        for i in 0..self.m {
            let z = self.group(&logits, i);
            let lse = log_sum_exp(z);
            for &v in z.iter() {
                let lp = v - lse;
                h -= lp.exp() * lp; // exp(−2e4)·(−2e4) = 0·finite: no NaN
            }
        }
        Ok(h)
    }

    /// Writes ∂H/∂z_{i,k} = −π_i(k)(ln π_i(k) + H_i) into `grad`; returns H.
    pub fn entropy_grad<T: Scalar>(
        &self,
        logits: ArrayView1<T>,
        mut grad: ArrayViewMut1<T>,
    ) -> Result<T> {
        self.log_marginals(logits, grad.view_mut())?;
        let mut total = T::zero();
        for i in 0..self.m {
            let mut g = grad.slice_mut(ndarray::s![i * self.n..(i + 1) * self.n]);
            let h_i = g.iter().fold(T::zero(), |h, &lp| h - lp.exp() * lp);
            g.mapv_inplace(|lp| -lp.exp() * (lp + h_i));
            total += h_i;
        }
        Ok(total)
    }

    /// The full joint distribution π(a|s) over all N^M actions (small M only).
    pub fn joint_probs<T: Scalar>(&self, logits: ArrayView1<T>) -> Result<Array1<T>> {
        self.check_joint("policy head")?;
        let mut p = Array1::zeros(self.n_logits());
        self.marginals(logits, p.view_mut())?;
        let mut out = Array1::zeros(self.n_joint);
        out[0] = T::one();
        // Extend the distribution over jammers 0..i by jammer i: index a + k·N^i.
        // k descends so out[0..len] is read before k = 0 overwrites it in place.
        let mut len = 1;
        for i in 0..self.m {
            for k in (0..self.n).rev() {
                let pk = p[i * self.n + k];
                for a in 0..len {
                    out[k * len + a] = out[a] * pk;
                }
            }
            len *= self.n;
        }
        Ok(out)
    }

    /// The joint action taking every jammer's most probable target (ties: lowest index).
    pub fn greedy<T: Scalar>(&self, logits: ArrayView1<T>) -> Result<usize> {
        self.check_joint("policy head")?;
        self.check_row(&logits)?;
        let mut a = 0;
        for i in (0..self.m).rev() {
            let z = self.group(&logits, i);
            let best = (0..self.n).fold(0, |b, k| if z[k] > z[b] { k } else { b });
            a = a * self.n + best;
        }
        Ok(a)
    }

    /// Samples a ~ π(·|s): each jammer draws its target independently (one
    /// `f64` uniform per jammer, jammer 0 first).
    pub fn sample<T: Scalar, R: Rng + ?Sized>(
        &self,
        logits: ArrayView1<T>,
        rng: &mut R,
    ) -> Result<usize> {
        self.check_row(&logits)?;
        self.check_joint("policy head")?;
        let mut a = 0;
        let mut place = 1;
        for i in 0..self.m {
            a += self.draw(&logits, i, rng) * place;
            place *= self.n;
        }
        Ok(a)
    }

    /// Samples from the behaviour policy β = (1−ε)π + ε·uniform over the N^M
    /// joint actions and returns (a, β(a|s)) for the importance ratio.
    pub fn sample_behaviour<T: Scalar, R: Rng + ?Sized>(
        &self,
        logits: ArrayView1<T>,
        epsilon: f64,
        rng: &mut R,
    ) -> Result<(usize, f64)> {
        if !(0.0..=1.0).contains(&epsilon) {
            return Err(model_err(
                "behaviour policy",
                format!("epsilon = {epsilon} outside [0, 1]"),
            ));
        }
        let explore = rng.random::<f64>() < epsilon;
        let a = if explore {
            rng.random_range(0..self.n_joint)
        } else {
            self.sample(logits.view(), rng)?
        };
        let pi = self.log_prob(logits, a)?.as_f64().exp();
        Ok((a, (1.0 - epsilon) * pi + epsilon / self.n_joint as f64))
    }
}
