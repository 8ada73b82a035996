//! M2DQN's output head and the operator L on it: how one row of network
//! outputs becomes the state's matrix game (additive or dense head), and how
//! L solves that game (the joint |A| × N LP, or the additive head's
//! separable game by row generation with per-state warm rows).

use ndarray::Array2;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::game::Game;
use crate::learn::{LpForm, RedMix};
use crate::lp::separable::{Separable, solve_separable};
use crate::lp::{Backend, GameSolution};
use crate::nn::{AdditiveQ, QLayout, loss};
use crate::rng::{Rng64, sample_index};

/// The output head of the Q-network (`m2dqn.head`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QHeadKind {
    /// N·(1 + M·N) outputs read as Q(s, a, b) = u_b(s) + Σ_i w_{i,a_i,b}(s)
    /// ([`AdditiveQ`]): 130 outputs at 5v5 instead of 15 625. Lossless for
    /// this game — its reward is a sum over jammers plus a term in b
    /// (SPEC §1.4) and the continuation γ·V*_{t+1}(b) depends on b alone, so
    /// Q* has exactly this form — and every sample of (a, b) trains the
    /// M + 1 outputs it sums, which a dense head spreads over |A| separate
    /// units. The LP still solves the full |A| × N game.
    Additive,
    /// |A|·N outputs, Q(s, a, b) at index a·N + b ([`QLayout`]), the network
    /// of paper Algorithm 1. Each unit learns only from samples of its own
    /// (a, b), so val Q(s_0) overestimates V*_0 more (paper.md, Appendix A.2).
    Dense,
}

/// The head in use: how one output row becomes the state's matrix game.
#[derive(Debug, Clone, Copy)]
pub(super) enum QHead {
    Additive(AdditiveQ),
    Dense(QLayout),
}

impl QHead {
    pub(super) fn new(kind: QHeadKind, game: &Game) -> Result<Self> {
        Ok(match kind {
            QHeadKind::Additive => {
                QHead::Additive(AdditiveQ::new(game.red_count(), game.blue_count())?)
            }
            QHeadKind::Dense => QHead::Dense(QLayout::new(game.num_actions(), game.blue_count())?),
        })
    }
    pub(super) fn n_outputs(&self) -> usize {
        match self {
            QHead::Additive(h) => h.n_outputs(),
            QHead::Dense(l) => l.n_outputs(),
        }
    }
    pub(super) fn shape(&self) -> (usize, usize) {
        match self {
            QHead::Additive(h) => (h.red_actions(), h.blue_actions()),
            QHead::Dense(l) => (l.red_actions(), l.blue_actions()),
        }
    }
    /// Writes one output row (units of `value_scale`) into the |A| × N game `g`
    /// in reward units.
    pub(super) fn fill_game(
        &self,
        row: ndarray::ArrayView1<f32>,
        value_scale: f64,
        g: &mut Array2<f64>,
    ) -> Result<()> {
        match self {
            QHead::Additive(h) => h.matrix_into(row, value_scale, g),
            QHead::Dense(l) => {
                let m = l.matrix(row)?;
                ndarray::Zip::from(g)
                    .and(&m)
                    .for_each(|d, &q| *d = f64::from(q) * value_scale);
                Ok(())
            }
        }
    }
    /// Mean ½(Q(s_k, a_k, b_k) − y_k)², its gradient written to `d_out`.
    pub(super) fn loss(
        &self,
        q: ndarray::ArrayView2<f32>,
        a: &[usize],
        b: &[usize],
        y: &[f32],
        sel: &mut [usize],
        d_out: &mut Array2<f32>,
    ) -> Result<f32> {
        match self {
            QHead::Additive(h) => loss::squared_error_additive(h, q, a, b, y, d_out),
            QHead::Dense(l) => {
                for (k, j) in sel.iter_mut().enumerate() {
                    *j = l.index(a[k], b[k]);
                }
                loss::squared_error_selected(q, sel, y, None, d_out)
            }
        }
    }
}

/// What solves L(Q(s)): the joint |A| × N game, or the additive head's
/// separable game (the `m2dqn` module doc).
pub(super) enum LpWork {
    /// The |A| × N game in reward units.
    Joint(Array2<f64>),
    Factored(FactoredLp),
}

/// Buffers of the factored L: the additive head, its separable game, and
/// (for the training paths) each state's last joint rows.
pub(super) struct FactoredLp {
    head: AdditiveQ,
    c: Vec<f64>,
    d: Vec<f64>,
    pub(super) warm: Option<Vec<Vec<Vec<usize>>>>,
}

impl LpWork {
    /// `warm`: start each state's factored solve from its last one.
    pub(super) fn new(form: LpForm, head: &QHead, game: &Game, warm: bool) -> LpWork {
        match (form, head) {
            (LpForm::Factored, QHead::Additive(h)) => {
                let (m, n) = (game.red_count(), game.blue_count());
                LpWork::Factored(FactoredLp {
                    head: *h,
                    c: vec![0.0; m * n * n],
                    d: vec![0.0; n],
                    warm: warm.then(|| vec![Vec::new(); game.steps() * n]),
                })
            }
            _ => LpWork::Joint(Array2::zeros(head.shape())),
        }
    }

    /// L of one output row at state slot `slot` (t·N + h): (val, x, y), x
    /// over joint actions or per-jammer marginals.
    pub(super) fn solve(
        &mut self,
        head: &QHead,
        row: ndarray::ArrayView1<f32>,
        value_scale: f64,
        backend: Backend,
        slot: usize,
    ) -> Result<GameSolution> {
        self.solve_from(head, row, value_scale, backend, slot, None)
    }

    /// [`solve`](Self::solve), starting from `rows` where given (read only)
    /// instead of this buffer's own warm rows.
    pub(super) fn solve_from(
        &mut self,
        head: &QHead,
        row: ndarray::ArrayView1<f32>,
        value_scale: f64,
        backend: Backend,
        slot: usize,
        rows: Option<&[Vec<usize>]>,
    ) -> Result<GameSolution> {
        match self {
            LpWork::Joint(g) => {
                head.fill_game(row, value_scale, g)?;
                backend.solve(g.view())
            }
            LpWork::Factored(f) => {
                f.head
                    .separable_into(row, value_scale, &mut f.c, &mut f.d)?;
                let game = Separable {
                    m: f.head.jammers(),
                    n: f.head.blue_actions(),
                    c: &f.c,
                    d: &f.d,
                };
                let where_ = || format!("M2DQN's factored L at state slot {slot}");
                let backend = crate::lp::separable::restricted_backend(game.n, backend);
                let rows =
                    rows.unwrap_or_else(|| f.warm.as_ref().map_or(&[][..], |w| &w[slot][..]));
                let sol = solve_separable(game, game.c_spread(), backend, rows, &where_)?;
                if let Some(w) = &mut f.warm {
                    w[slot] = sol.support.into_iter().map(|(r, _)| r).collect();
                }
                Ok(GameSolution {
                    value: sol.value,
                    x: sol.marginals,
                    y: sol.y,
                })
            }
        }
    }

    /// val of one output row's game (the joint form reads only the value).
    pub(super) fn value(
        &mut self,
        head: &QHead,
        row: ndarray::ArrayView1<f32>,
        value_scale: f64,
        backend: Backend,
        slot: usize,
    ) -> Result<f64> {
        match self {
            LpWork::Joint(g) => {
                head.fill_game(row, value_scale, g)?;
                backend.value(g.view())
            }
            LpWork::Factored(_) => Ok(self.solve(head, row, value_scale, backend, slot)?.value),
        }
    }

    /// xᵀ G y for a solution (x, y) of this form, G one output row's game.
    pub(super) fn value_of(
        &mut self,
        head: &QHead,
        row: ndarray::ArrayView1<f32>,
        value_scale: f64,
        sol: &GameSolution,
    ) -> Result<f64> {
        match self {
            LpWork::Joint(g) => {
                head.fill_game(row, value_scale, g)?;
                // (The committed m2dqn-variants runs were made with this
                // summation order.)
                let xg = ndarray::ArrayView1::from(&sol.x[..]).dot(&*g);
                Ok(xg.iter().zip(&sol.y).map(|(v, y)| v * y).sum())
            }
            LpWork::Factored(f) => {
                f.head
                    .separable_into(row, value_scale, &mut f.c, &mut f.d)?;
                let n = f.head.blue_actions();
                let mut total = 0.0;
                for (b, &yb) in sol.y.iter().enumerate() {
                    let mut g = f.d[b];
                    for (ik, &p) in sol.x.iter().enumerate() {
                        g += p * f.c[ik * n + b];
                    }
                    total += yb * g;
                }
                Ok(total)
            }
        }
    }

    pub(super) fn is_factored(&self) -> bool {
        matches!(self, LpWork::Factored(_))
    }

    /// Red's strategy of a solution in this form.
    pub(super) fn red(&self, x: &[f64]) -> RedMix {
        if self.is_factored() {
            RedMix::Product(x.to_vec())
        } else {
            RedMix::Joint(x.to_vec())
        }
    }

    /// Draws Red's per-jammer targets from a solution's x.
    pub(super) fn sample_red(
        &self,
        game: &Game,
        x: &[f64],
        rng: &mut Rng64,
        targets: &mut [usize],
    ) {
        if self.is_factored() {
            let n = game.blue_count();
            for (t, xi) in targets.iter_mut().zip(x.chunks(n)) {
                *t = sample_index(xi, rng);
            }
        } else {
            game.decode_into(sample_index(x, rng), targets);
        }
    }
}
