//! Red's exact best response to a mixed Blue at one step, under any physics
//! (SPEC §1.11). Against Blue's mixture y, joint action a earns
//!
//!   Σ_b y_b r_jam(t, a, b) = Σ_j g_j(U_j),   g_j(U) = Σ_b y_b ν_t(j, b, L_jb(U)),
//!
//! where U_j is the set of jammers on node j (the sets partition the
//! jammers), L_jb(U) = Σ_{i∈U} e_t(i, j, b) its load (`Game::jsr_terms`)
//! and ν the node's term (`Game::node_term`), nondecreasing in the load.
//! The best response is the partition that maximises Σ_j g_j. Two exact
//! methods:
//!
//! - [`Oracle::best_dp`]: a dynamic programme over nodes on jammer subsets,
//!   F_j(S) = max_{U⊆S} g_j(U) + F_{j−1}(S∖U); N·3^M additions and
//!   N·2^M·|supp y| products per response, with the N²·2^M node terms
//!   ν(j, b, L_jb(U)) computed once per step (they do not depend on y).
//!   For M ≤ [`DP_MAX_JAMMERS`], where it is the default.
//! - [`Oracle::best_search`]: depth-first branch and bound over jammers
//!   (strongest first), each jammer's targets tried best first. Each
//!   unplaced jammer i has a credit a_ij at node j: the exact marginal under
//!   `jsr` and `rate` (ν concave in the load ⇒ g_j submodular ⇒ marginals
//!   only shrink), and under `outage` (a step) the gain of ν's concave
//!   majorant from the present load, Σ_b y_b ω_jb·min(1, e_ijb / (θ − L_jb))
//!   over the heads still uncut and reachable. Each node j has a cap C_j,
//!   what all unplaced jammers together could add to it. For any set K of
//!   capped nodes, placed + Σ_i max_{j∉K} a_ij + Σ_{j∈K} C_j bounds every
//!   completion (the dual of the relaxation); K grows from ∅ by the nodes
//!   whose credits exceed their caps, and the least value is the bound.
//!   Subtrees whose bound does not beat the best found by more than
//!   [`PRUNE_SLACK`] (relative) are cut; past a node budget the search
//!   stops, and the largest bound left open is declared as the answer's
//!   slack, so the answer still certifies (more loosely). Work: M·N² under
//!   `jsr` (the bound is exact), N^M in the worst case; in practice too
//!   much beyond the DP's size on the line geometry, whose near-equivalent
//!   jammers defeat the bound (paper.md §6.8.1).
//!
//! A leaf's payoff is always recomputed with `Game::jam_targets`, the sum
//! the game itself uses, so the answer is the row's payoff to the bit.

use crate::error::Result;
use crate::game::{Game, Physics};
use crate::lp::rowgen::BestRow;

/// The subset DP's largest swarm: 3^14·N ≈ 4.8·10^6·N additions a response.
pub const DP_MAX_JAMMERS: usize = 14;

/// Relative slack below which a subtree's bound is not worth exploring: a
/// row better than the answer by less than this (times the answer's scale)
/// may be missed, and the answer declares it.
pub const PRUNE_SLACK: f64 = 1e-12;

/// Search nodes one branch-and-bound response visits at most; past it the
/// answer is certified by the bounds of the subtrees left open (its slack).
pub const SEARCH_BUDGET: u64 = 200_000;

/// Red's best-response oracle at step t of `game`.
pub struct Oracle<'a> {
    game: &'a Game,
    t: usize,
    m: usize,
    n: usize,
    /// e_t(i, j, b) at (i·N + j)·N + b.
    e: &'a [f64],
    physics: Physics,
    threshold: f64,
    /// ν(j, b, ∞): a node's full term (its weight under `outage`), index j·N + b.
    weight: Vec<f64>,
    /// For the subset DP (M ≤ [`DP_MAX_JAMMERS`]): ν(j, b, L_jb(U)) at
    /// (j·2^M + U)·N + b, which does not depend on Blue's mixture.
    nu: Vec<f64>,
}

/// Search counters of one best response.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SearchStats {
    pub nodes: u64,
}

impl<'a> Oracle<'a> {
    pub fn new(game: &'a Game, t: usize) -> Oracle<'a> {
        let (m, n) = (game.red_count(), game.blue_count());
        let physics = game.physics();
        let threshold = game.params().jsr_threshold;
        let weight = (0..n * n)
            .map(|jb| game.node_term(t, jb / n, jb % n, f64::MAX))
            .collect();
        let mut oracle = Oracle {
            game,
            t,
            m,
            n,
            e: game.jsr_terms(t),
            physics,
            threshold,
            weight,
            nu: Vec::new(),
        };
        if m <= DP_MAX_JAMMERS {
            oracle.nu = oracle.node_terms();
        }
        oracle
    }

    /// ν(j, b, L_jb(U)) for every node, subset and head; loads built by
    /// adding the highest jammer last, so they sum in jammer order, as the
    /// game's own.
    fn node_terms(&self) -> Vec<f64> {
        let (m, n) = (self.m, self.n);
        let subsets = 1usize << m;
        let mut nu = vec![0.0; n * subsets * n];
        let mut loads = vec![0.0; subsets * n];
        for j in 0..n {
            for u in 1..subsets {
                let top = usize::BITS as usize - 1 - u.leading_zeros() as usize;
                let rest = u & !(1 << top);
                for b in 0..n {
                    loads[u * n + b] = loads[rest * n + b] + self.e(top, j, b);
                }
            }
            for u in 0..subsets {
                for b in 0..n {
                    nu[(j * subsets + u) * n + b] =
                        self.game.node_term(self.t, j, b, loads[u * n + b]);
                }
            }
        }
        nu
    }

    /// Red's exact best response against y: the subset DP where it applies
    /// (M ≤ [`DP_MAX_JAMMERS`]), else the branch and bound, which starts
    /// from the best of `seeds` (rows known to be good, may be empty).
    pub fn best(&self, y: &[f64], seeds: &[Vec<usize>]) -> Result<BestRow> {
        if self.m <= DP_MAX_JAMMERS {
            let (targets, payoff) = self.best_dp(y);
            return Ok(BestRow {
                targets,
                payoff,
                slack: 0.0,
            });
        }
        self.best_search(y, seeds, SEARCH_BUDGET).map(|(row, _)| row)
    }

    fn e(&self, i: usize, j: usize, b: usize) -> f64 {
        self.e[(i * self.n + j) * self.n + b]
    }

    /// Σ_b y_b r_jam(t, targets, b): the row's payoff without the
    /// head-dependent part, in the game's own sums.
    pub fn payoff(&self, y: &[f64], targets: &[usize]) -> f64 {
        (0..self.n)
            .map(|b| y[b] * self.game.jam_targets(self.t, targets, b))
            .sum()
    }

    /// g_j at the loads L_jb (N entries).
    fn node_value(&self, y: &[f64], j: usize, loads: &[f64]) -> f64 {
        (0..self.n)
            .filter(|&b| y[b] != 0.0)
            .map(|b| y[b] * self.game.node_term(self.t, j, b, loads[b]))
            .sum()
    }

    /// Every partition, for tests: N^M rows.
    pub fn best_brute_force(&self, y: &[f64]) -> (Vec<usize>, f64) {
        let (m, n) = (self.m, self.n);
        let total = n.pow(m as u32);
        let mut targets = vec![0; m];
        let mut best = (targets.clone(), f64::NEG_INFINITY);
        for a in 0..total {
            self.game.decode_into(a, &mut targets);
            let v = self.payoff(y, &targets);
            if v > best.1 {
                best = (targets.clone(), v);
            }
        }
        best
    }

    /// The subset dynamic programme (module doc); M ≤ [`DP_MAX_JAMMERS`].
    pub fn best_dp(&self, y: &[f64]) -> (Vec<usize>, f64) {
        let (m, n) = (self.m, self.n);
        assert!(m <= DP_MAX_JAMMERS, "the subset DP is for M ≤ {DP_MAX_JAMMERS}");
        let subsets = 1usize << m;
        let full = subsets - 1;
        let heads: Vec<usize> = (0..n).filter(|&b| y[b] != 0.0).collect();
        // g[j][U] = Σ_b y_b ν(j, b, L_jb(U)).
        let g: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                (0..subsets)
                    .map(|u| {
                        let row = &self.nu[(j * subsets + u) * n..][..n];
                        heads.iter().map(|&b| y[b] * row[b]).sum()
                    })
                    .collect()
            })
            .collect();
        // f[S] over nodes 0..=j, choice[j][S] = the U given to node j. The
        // last node needs S = full only.
        let mut f = g[0].clone();
        let mut next = vec![0.0; full + 1];
        let mut choice = vec![vec![0u32; full + 1]; n];
        choice[0] = (0..=full as u32).collect();
        for j in 1..n {
            let gj = &g[j][..];
            let cj = &mut choice[j][..];
            let first = if j + 1 == n { full } else { 0 };
            for s in first..=full {
                // Every U ⊆ S, U = S first; ties keep the first found.
                let mut u = s;
                let mut best = (f64::NEG_INFINITY, 0usize);
                loop {
                    let v = gj[u] + f[s ^ u];
                    if v > best.0 {
                        best = (v, u);
                    }
                    if u == 0 {
                        break;
                    }
                    u = (u - 1) & s;
                }
                next[s] = best.0;
                cj[s] = best.1 as u32;
            }
            std::mem::swap(&mut f, &mut next);
        }
        let mut targets = vec![0; m];
        let mut s = full;
        for j in (0..n).rev() {
            let u = choice[j][s] as usize;
            for (i, t) in targets.iter_mut().enumerate() {
                if u >> i & 1 == 1 {
                    *t = j;
                }
            }
            s &= !u;
        }
        let v = self.payoff(y, &targets);
        (targets, v)
    }

    /// Red's exact best response against y by branch and bound (module
    /// doc), from the best of `seeds`. Past `budget` search nodes the search
    /// stops and the answer's slack covers every subtree left open, so it
    /// is still a certified bound, only a looser one.
    pub fn best_search(
        &self,
        y: &[f64],
        seeds: &[Vec<usize>],
        budget: u64,
    ) -> Result<(BestRow, SearchStats)> {
        let (m, n) = (self.m, self.n);
        let heads: Vec<usize> = (0..n).filter(|&b| y[b] != 0.0).collect();
        // Jammers strongest first: by their best credit at empty nodes.
        let zero = vec![0.0; n];
        let strength = |i: usize| {
            (0..n)
                .map(|j| self.credit(y, &heads, i, j, &zero, 0.0, None))
                .fold(0.0, f64::max)
        };
        let mut order: Vec<usize> = (0..m).collect();
        let strengths: Vec<f64> = (0..m).map(strength).collect();
        order.sort_by(|&a, &b| strengths[b].total_cmp(&strengths[a]).then(a.cmp(&b)));
        // rest[d][j·N + b] = Σ_{i ∈ order[d..]} e_ijb: what the unplaced
        // jammers could still add to (j, b).
        let mut rest = vec![vec![0.0; n * n]; m + 1];
        for d in (0..m).rev() {
            let i = order[d];
            let (head, tail) = rest.split_at_mut(d + 1);
            for jb in 0..n * n {
                head[d][jb] = tail[0][jb] + self.e[i * n * n + jb];
            }
        }
        let base: Vec<f64> = (0..n).map(|j| self.node_value(y, j, &zero)).collect();
        let mut search = Search {
            oracle: self,
            y,
            heads,
            order,
            rest,
            loads: vec![0.0; n * n],
            values: base,
            targets: vec![0; m],
            best: seeds
                .iter()
                .map(|r| (r.clone(), self.payoff(y, r)))
                .max_by(|a, b| a.1.total_cmp(&b.1)),
            nodes: 0,
            budget,
            open: f64::NEG_INFINITY,
        };
        let root = search.bound(0);
        search.dfs(0, root);
        let (targets, payoff) = search.best.take().expect("the first path reaches a leaf");
        let prune = PRUNE_SLACK * payoff.abs().max(1.0);
        let slack = prune.max(search.open - payoff);
        Ok((
            BestRow {
                targets,
                payoff,
                slack,
            },
            SearchStats {
                nodes: search.nodes,
            },
        ))
    }

    /// What jammer i can add to g_j (module doc) when node j's loads are
    /// `loads` and its value `value`: the exact marginal under `jsr` and
    /// `rate`; under `outage` the concave majorant's gain over the heads
    /// still uncut and reachable (`rest`: what every unplaced jammer could
    /// add to node j, by head).
    #[allow(clippy::too_many_arguments)]
    fn credit(
        &self,
        y: &[f64],
        heads: &[usize],
        i: usize,
        j: usize,
        loads: &[f64],
        value: f64,
        rest: Option<&[f64]>,
    ) -> f64 {
        let n = self.n;
        match self.physics {
            Physics::Outage => heads
                .iter()
                .filter(|&&b| rest.map_or(loads[b] < self.threshold, |r| self.open_head(b, loads, r)))
                .map(|&b| {
                    let need = self.threshold - loads[b];
                    y[b] * self.weight[j * n + b] * (self.e(i, j, b) / need).min(1.0)
                })
                .sum(),
            Physics::Rate | Physics::Jsr => {
                let mut after = [0.0f64; 64];
                let mut heap = Vec::new();
                let after: &mut [f64] = if n <= after.len() {
                    &mut after[..n]
                } else {
                    heap.resize(n, 0.0);
                    &mut heap
                };
                for b in 0..n {
                    after[b] = loads[b] + self.e(i, j, b);
                }
                (self.node_value(y, j, after) - value).max(0.0)
            }
        }
    }

    /// Under `outage`: head b's threshold at a node is not yet reached by
    /// its `loads` and could be by what the unplaced jammers add (`rest`;
    /// a relative 1e-12 of slack keeps round-off from closing it).
    fn open_head(&self, b: usize, loads: &[f64], rest: &[f64]) -> bool {
        loads[b] < self.threshold && loads[b] + rest[b] >= self.threshold * (1.0 - 1e-12)
    }

    /// The most node j can still gain when every unplaced jammer joins it:
    /// its cap in the bound (`rest` by head, as in [`Oracle::credit`]).
    fn node_cap(&self, y: &[f64], heads: &[usize], j: usize, loads: &[f64], value: f64, rest: &[f64]) -> f64 {
        let n = self.n;
        match self.physics {
            Physics::Outage => heads
                .iter()
                .filter(|&&b| self.open_head(b, loads, rest))
                .map(|&b| y[b] * self.weight[j * n + b])
                .sum(),
            Physics::Rate | Physics::Jsr => {
                let after: Vec<f64> = (0..n).map(|b| loads[b] + rest[b]).collect();
                (self.node_value(y, j, &after) - value).max(0.0)
            }
        }
    }
}

/// The branch and bound's state: jammers order[..depth] are placed.
struct Search<'o, 'a> {
    oracle: &'o Oracle<'a>,
    y: &'o [f64],
    /// The heads Blue plays (y_b > 0).
    heads: Vec<usize>,
    order: Vec<usize>,
    /// Σ of e over the jammers order[d..], per depth d, at j·N + b.
    rest: Vec<Vec<f64>>,
    /// L_jb at j·N + b.
    loads: Vec<f64>,
    /// g_j at the present loads.
    values: Vec<f64>,
    targets: Vec<usize>,
    best: Option<(Vec<usize>, f64)>,
    nodes: u64,
    budget: u64,
    /// The largest bound of a subtree left unexplored when the budget ran out.
    open: f64,
}

impl Search<'_, '_> {
    /// An upper bound on every completion of the present placement (depth
    /// jammers placed): the placed value plus the dual bound of the
    /// relaxation in which each unplaced jammer earns its credit at one node
    /// and each node earns at most its cap — for any set K of capped nodes,
    /// Σ_i max_{j∉K} a_ij + Σ_{j∈K} C_j. K grows from ∅ by the nodes whose
    /// credits exceed their caps; the least value seen is the bound.
    fn bound(&self, depth: usize) -> f64 {
        let o = self.oracle;
        let n = o.n;
        let placed: f64 = self.values.iter().sum();
        let unplaced = &self.order[depth..];
        if unplaced.is_empty() {
            return placed;
        }
        let rest = &self.rest[depth];
        let mut credit = vec![0.0; unplaced.len() * n];
        let mut cap = vec![0.0; n];
        for j in 0..n {
            let loads = &self.loads[j * n..(j + 1) * n];
            let r = &rest[j * n..(j + 1) * n];
            cap[j] = o.node_cap(self.y, &self.heads, j, loads, self.values[j], r);
            for (k, &i) in unplaced.iter().enumerate() {
                credit[k * n + j] = if cap[j] > 0.0 {
                    o.credit(self.y, &self.heads, i, j, loads, self.values[j], Some(r))
                } else {
                    0.0
                };
            }
        }
        let mut capped = vec![false; n];
        let mut best = f64::INFINITY;
        for _ in 0..=n {
            let mut total: f64 = (0..n).filter(|&j| capped[j]).map(|j| cap[j]).sum();
            let mut into = vec![0.0; n];
            for k in 0..unplaced.len() {
                let (mut bj, mut bv) = (usize::MAX, 0.0);
                for j in (0..n).filter(|&j| !capped[j]) {
                    if credit[k * n + j] > bv {
                        (bj, bv) = (j, credit[k * n + j]);
                    }
                }
                if bj != usize::MAX {
                    into[bj] += bv;
                    total += bv;
                }
            }
            best = best.min(total);
            let over: Vec<usize> = (0..n).filter(|&j| !capped[j] && into[j] > cap[j]).collect();
            if over.is_empty() {
                break;
            }
            for j in over {
                capped[j] = true;
            }
        }
        placed + best
    }

    fn incumbent(&self) -> f64 {
        self.best.as_ref().map_or(f64::NEG_INFINITY, |b| b.1)
    }

    /// Explores the subtree at `depth` whose bound is `bound`.
    fn dfs(&mut self, depth: usize, bound: f64) {
        let o = self.oracle;
        let n = o.n;
        if self.nodes >= self.budget {
            self.open = self.open.max(bound);
            return;
        }
        self.nodes += 1;
        if depth == o.m {
            let v = o.payoff(self.y, &self.targets);
            if v > self.incumbent() {
                self.best = Some((self.targets.clone(), v));
            }
            return;
        }
        let i = self.order[depth];
        // Children best first, by the jammer's exact gain at each node.
        let mut children: Vec<(usize, f64)> = (0..n)
            .map(|j| {
                let loads = &self.loads[j * n..(j + 1) * n];
                let after: Vec<f64> = (0..n).map(|b| loads[b] + o.e(i, j, b)).collect();
                (j, o.node_value(self.y, j, &after) - self.values[j])
            })
            .collect();
        children.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let mut saved = vec![0.0; n];
        for (j, _) in children {
            let saved_value = self.values[j];
            saved.copy_from_slice(&self.loads[j * n..(j + 1) * n]);
            for b in 0..n {
                self.loads[j * n + b] += o.e(i, j, b);
            }
            self.values[j] = o.node_value(self.y, j, &self.loads[j * n..(j + 1) * n]);
            self.targets[i] = j;
            let child = self.bound(depth + 1);
            let slack = PRUNE_SLACK * self.incumbent().abs().max(1.0);
            if self.best.is_none() || child > self.incumbent() + slack {
                self.dfs(depth + 1, child);
            }
            self.loads[j * n..(j + 1) * n].copy_from_slice(&saved);
            self.values[j] = saved_value;
        }
    }
}
