//! The environment the LP-free learners learn on: a finite-horizon zero-sum
//! Markov game with states (t, h), seen only through its transitions. The
//! UAV game is one ([`Game`]); a one-step matrix game ([`MatrixGame`]) is
//! another, on which tests check a learner against a known equilibrium.

use ndarray::Array2;

use super::{Decision, Learner, RedMix, ViewAt};
use crate::error::{Error, Result};
use crate::game::{Game, State};
use crate::rng::{Rng64, sample_index};

/// A finite-horizon zero-sum Markov game with states (t, h): Red is M agents
/// ("jammers") choosing one of K options each, Blue chooses one of N
/// actions, h ∈ [0, N). The learner sees only what [`step`](Env::step)
/// returns.
pub trait Env {
    /// M.
    fn jammers(&self) -> usize;
    /// K, each jammer's options.
    fn options(&self) -> usize;
    /// N, Blue's actions (and the number of heads h).
    fn blue_actions(&self) -> usize;
    /// T: decisions at t = 0..T−1.
    fn steps(&self) -> usize;
    fn gamma(&self) -> f64;
    /// One transition from a non-terminal state: Red's reward and the next
    /// state (terminal when its t is T).
    fn step(&self, s: State, choices: &[usize], b: usize) -> (f64, State);
}

impl Env for Game {
    fn jammers(&self) -> usize {
        self.red_count()
    }
    fn options(&self) -> usize {
        self.blue_count()
    }
    fn blue_actions(&self) -> usize {
        self.blue_count()
    }
    fn steps(&self) -> usize {
        Game::steps(self)
    }
    fn gamma(&self) -> f64 {
        Game::gamma(self)
    }
    fn step(&self, s: State, choices: &[usize], b: usize) -> (f64, State) {
        let st = Game::step_targets(self, s, choices, b);
        (st.reward, st.next)
    }
}

/// A one-step zero-sum matrix game as an [`Env`]: one jammer choosing row
/// k, Blue choosing column b, reward `payoff[[k, b]]` to Red, T = 1.
#[derive(Debug, Clone)]
pub struct MatrixGame {
    payoff: Array2<f64>,
}

impl MatrixGame {
    /// A game of the payoff matrix (rows Red, columns Blue).
    pub fn new(payoff: Array2<f64>) -> Result<Self> {
        if payoff.is_empty() || payoff.iter().any(|v| !v.is_finite()) {
            return Err(Error::Internal {
                what: "matrix game".into(),
                message: "a matrix game needs a non-empty finite payoff".into(),
            });
        }
        Ok(MatrixGame { payoff })
    }
}

impl Env for MatrixGame {
    fn jammers(&self) -> usize {
        1
    }
    fn options(&self) -> usize {
        self.payoff.nrows()
    }
    fn blue_actions(&self) -> usize {
        self.payoff.ncols()
    }
    fn steps(&self) -> usize {
        1
    }
    fn gamma(&self) -> f64 {
        1.0
    }
    fn step(&self, s: State, choices: &[usize], b: usize) -> (f64, State) {
        (
            self.payoff[[choices[0], b]],
            State {
                t: s.t + 1,
                head: b,
            },
        )
    }
}

/// Policies kept as tables over the states (t, h): per-jammer marginals for
/// Red (entry i·N + k), a distribution over heads for Blue, and a value.
pub trait PolicyTables: Send {
    /// Red's per-jammer marginals at s.
    fn marginals(&self, s: State) -> Result<&[f64]>;
    /// Blue's distribution at s.
    fn blue(&self, s: State) -> Result<&[f64]>;
    /// The value the tables give s.
    fn value(&mut self, s: State) -> Result<f64>;
}

/// A learner whose policies are [`PolicyTables`] on a game with N Blue
/// nodes: one view, Red judged as the product of its marginals, a decision
/// a lookup and one draw per jammer.
pub struct TableLearner<C> {
    pub n: usize,
    pub core: C,
}

impl<C: PolicyTables> Learner for TableLearner<C> {
    fn views(&self) -> usize {
        1
    }
    fn view_thread(&self, _k: usize) -> Option<usize> {
        None
    }
    fn view(&mut self, _k: usize, s: State) -> Result<ViewAt> {
        Ok(ViewAt {
            red: RedMix::Product(self.core.marginals(s)?.to_vec()),
            blue: self.core.blue(s)?.to_vec(),
            value: self.core.value(s)?,
        })
    }
    fn decision(&mut self, s: State) -> Result<Decision> {
        Ok(Decision {
            red: RedMix::Product(self.core.marginals(s)?.to_vec()),
            value: self.core.value(s)?,
            view: 0,
        })
    }
    /// One lookup of the state's marginals, one draw per jammer.
    fn decide(&mut self, s: State, rng: &mut Rng64, targets: &mut [usize]) -> Result<()> {
        let x = self.core.marginals(s)?;
        let n = self.n;
        for (i, t) in targets.iter_mut().enumerate() {
            *t = sample_index(&x[i * n..(i + 1) * n], rng);
        }
        Ok(())
    }
    fn value_estimate(&mut self, s: State) -> Result<f64> {
        self.core.value(s)
    }
    fn blue_decision(&mut self, s: State) -> Result<Option<Vec<f64>>> {
        Ok(Some(self.core.blue(s)?.to_vec()))
    }
}
