"""The UAV swarm confrontation-jamming Markov game and its exact referee.

- ``solve(scenario, form=None, **params)``: the exact Markov perfect
  equilibrium: values, Red's equilibrium support, the per-jammer marginals
  ``red_marginals`` (T, N, M, N) and Blue's ``blue_strategy`` (T, N, N) at
  every state;
- ``judge(scenario, red, blue=None, *, normalize=False, tol=1e-9,
  **params)``: exploitability of a Red policy (per-jammer marginals
  (T, N, M, N), joint (T, N, N^M) or a support) and of a Blue policy
  (T, N, N), by the referee the harness's runs use;
- ``evaluate(scenario, red, blue, **params)``: the exact J(pi, mu) from s_0;
- ``Game(scenario, **params)``: transitions, rewards and observations, one
  at a time or batched over numpy arrays (``step_batch``, ``observe_batch``);
- ``parallel_env(scenario, **params)`` and ``env(scenario, **params)``: the
  game as a PettingZoo ParallelEnv and AECEnv (the ``env`` extra:
  pettingzoo and gymnasium; the rest needs only numpy).

``scenario`` is a built-in name (3v3, 4v4, 5v5, 2v2-toy, line-MvN), a
scenario TOML file (str or os.PathLike), or a ``Game`` or env (then without
``params``, so that the judged game is the trained one); ``params`` are
the game's keys: speed_mps, step_s, power_ratio, alpha, w_head, w_member,
switch_cost, gamma, initial_head, physics ('jsr', 'outage', 'rate'),
jsr_threshold, snr_1km.
"""

from typing import TYPE_CHECKING, Any

from ._core import DEFAULT_TOL, Game, __version__, evaluate, judge, solve
from ._types import JudgeResult, SolveResult, SupportAction

if TYPE_CHECKING:
    from .environment import UavcjParallelEnv, env, parallel_env

__all__ = [
    "DEFAULT_TOL",
    "Game",
    "JudgeResult",
    "SolveResult",
    "SupportAction",
    "UavcjParallelEnv",
    "__version__",
    "env",
    "evaluate",
    "judge",
    "parallel_env",
    "solve",
]

_ENV_NAMES = ("UavcjParallelEnv", "env", "parallel_env")


def __getattr__(name: str) -> Any:
    # The PettingZoo env is imported on first use: the referee needs only
    # numpy, and pettingzoo and gymnasium are the optional `env` extra.
    if name in _ENV_NAMES:
        try:
            from . import environment
        except ImportError as e:
            raise ImportError(
                f"uavcj.{name} needs pettingzoo and gymnasium: pip install 'uavcj[env]' ({e})"
            ) from e
        return getattr(environment, name)
    raise AttributeError(f"module 'uavcj' has no attribute {name!r}")
