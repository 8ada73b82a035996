"""The dicts ``solve`` and ``judge`` return, as TypedDicts (for type
checkers; at run time they are plain dicts)."""

from typing import Any, List, Optional, TypedDict

import numpy as np

__all__ = ["JudgeResult", "SolveResult", "SupportAction"]


class SupportAction(TypedDict):
    """One joint Red action of a support: a target per jammer, its
    probability, and its joint index a = sum_i a_i N^i (None beyond the
    joint form)."""

    action: Optional[int]
    targets: List[int]
    probability: float


class SolveResult(TypedDict):
    """What ``solve`` returns."""

    scenario: str
    red_jammers: int
    blue_nodes: int
    steps: int
    actions: Optional[int]
    initial_head: int
    physics: str
    value_s0: float
    values: List[List[float]]
    blue_strategy_s0: List[float]
    red_marginals_s0: List[List[float]]
    red_marginals_are_equilibrium: bool
    red_top_actions_s0: List[SupportAction]
    red_support: List[List[List[SupportAction]]]
    lp_form: str
    lp_method: str
    lp_solver: str
    lp_solves: int
    row_generation_rounds: Optional[int]
    value_error_bound: Optional[float]
    solve_seconds: float
    params: dict[str, Any]
    red_marginals: "np.ndarray[Any, np.dtype[np.float64]]"
    blue_strategy: "np.ndarray[Any, np.dtype[np.float64]]"


class _JudgeAlways(TypedDict):
    value_s0: float
    exploitability: float
    j_vs_mpe: float
    form: str


class JudgeResult(_JudgeAlways, total=False):
    """What ``judge`` returns; the last three only when ``blue`` is given."""

    blue_exploitability: float
    nash_conv: float
    j: float
