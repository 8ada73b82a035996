"""The UAV swarm confrontation-jamming Markov game and its exact referee (SPEC §6).

- ``solve(scenario, **params)``: the exact Markov perfect equilibrium, the
  object ``uavcj solve --json`` prints plus both sides' strategies at every
  state (``red_marginals`` (T, N, M, N), ``blue_strategy`` (T, N, N));
- ``judge(scenario, red, blue=None, **params)``: exploitability of a Red
  policy (per-jammer marginals (T, N, M, N) or joint (T, N, N^M)) and of a
  Blue policy (T, N, N), by the referee the harness's runs use;
- ``evaluate(scenario, red, blue, **params)``: the exact J(pi, mu) from s_0;
- ``parallel_env(scenario, **params)``: the game as a PettingZoo ParallelEnv.

``scenario`` is a built-in name (3v3, 4v4, 5v5, 2v2-toy, line-MvN) or a
scenario TOML file; ``params`` are the game's keys (power_ratio, alpha,
w_head, w_member, switch_cost, gamma, speed_mps, step_s, initial_head).
"""

from ._core import Game, evaluate, judge, solve
from .env import UavcjParallelEnv, parallel_env

__all__ = ["Game", "UavcjParallelEnv", "evaluate", "judge", "parallel_env", "solve"]
