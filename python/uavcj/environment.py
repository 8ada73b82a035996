"""The game as a PettingZoo environment (needs the ``env`` extra:
``pip install "uavcj[env]"``, i.e. pettingzoo and gymnasium).

Agents ``red_0 … red_{M-1}`` pick a target (Discrete(N)) and ``blue`` picks
the next cluster head (Discrete(N)). Every Red agent receives the reward r,
Blue receives -r. An episode starts at s_0 = (0, initial_head), or at the
(t, head) given by ``reset(options={"t": t, "head": h})``, and terminates
at t = T (terminations True for every agent, never truncated); every agent
is alive throughout. Every agent observes the same features of the state
(``Game.observe``); ``infos[agent]`` is ``{"t": t, "head": h}``.

The game is deterministic: nothing here draws random numbers, so ``seed``
only seeds the spaces' own samplers. An env pickles and deep-copies (its
``Game`` is rebuilt from its scenario data and parameters), so it runs in
SuperSuit's and Gymnasium's subprocess vector envs.
"""

from __future__ import annotations

import operator
import os
from typing import Any, Optional, Union

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv  # type: ignore[import-untyped]
from pettingzoo.utils import parallel_to_aec  # type: ignore[import-untyped]

from ._core import Game

Scenario = Union[str, "os.PathLike[str]", Game]


def _option_index(options: dict[str, Any], key: str, default: int) -> int:
    """An integer option: an int, a numpy integer, or a float with no fraction."""
    value = options.get(key, default)
    if isinstance(value, (float, np.floating)) and float(value).is_integer():
        return int(value)
    try:
        return operator.index(value)
    except TypeError:
        raise TypeError(
            f"options[{key!r}] must be an int, got {type(value).__name__} {value!r}"
        ) from None


# Observation tables up to this size are kept (step reads them); beyond,
# every observation is computed when asked (line-64v64's would be 110 MB).
OBS_TABLE_MAX_BYTES = 32 << 20


def _observations(game: Game) -> tuple[Optional[np.ndarray], np.ndarray, np.ndarray]:
    """Every state's observation as a read-only (T+1, N, obs_dim) table, or
    None when larger than OBS_TABLE_MAX_BYTES, and each feature's range
    over every state (positions move; the connectivity entries and t/T lie
    in [0, 1])."""
    n = game.blue_count
    heads = np.arange(n)
    keep = (game.steps + 1) * n * game.obs_dim * 4 <= OBS_TABLE_MAX_BYTES
    rows = []
    low = np.zeros(game.obs_dim, dtype=np.float32)
    high = np.ones(game.obs_dim, dtype=np.float32)
    for t in range(game.steps + 1):
        obs = game.observe_batch(np.full(n, t), heads)
        np.minimum(low, obs.min(axis=0), out=low)
        np.maximum(high, obs.max(axis=0), out=high)
        if keep:
            rows.append(obs)
    table = np.stack(rows) if keep else None
    if table is not None:
        table.setflags(write=False)
    return table, low, high


class UavcjParallelEnv(ParallelEnv):  # type: ignore[misc]
    """The game of a scenario (a built-in name, a TOML path or a ``Game``)
    as a PettingZoo ParallelEnv; ``params`` are the game's keys."""

    metadata = {"name": "uavcj_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, scenario: Scenario = "3v3", render_mode: Optional[str] = None, **params: Any):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: this env does not render")
        self.render_mode = None
        self.game = scenario if isinstance(scenario, Game) and not params else Game(scenario, **params)
        m, n, steps = self.game.red_count, self.game.blue_count, self.game.steps
        self.possible_agents = [f"red_{i}" for i in range(m)] + ["blue"]
        self.agents: list[str] = []
        self.t, self.head = 0, self.game.initial_head
        table, low, high = _observations(self.game)
        self._obs_table = table
        obs_space = spaces.Box(low=low, high=high, dtype=np.float32)
        # One space object per agent, so that seeding one seeds only it.
        self.observation_spaces = {a: spaces.Box(obs_space.low, obs_space.high, dtype=np.float32) for a in self.possible_agents}
        self.action_spaces = {a: spaces.Discrete(n) for a in self.possible_agents}
        self._state_space = obs_space

    def observation_space(self, agent: str) -> spaces.Box:
        self._check_agent(agent)
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        self._check_agent(agent)
        return self.action_spaces[agent]

    @property
    def state_space(self) -> spaces.Box:
        return self._state_space

    def _check_agent(self, agent: str) -> None:
        if agent not in self.action_spaces:
            raise ValueError(f"unknown agent {agent!r}; the agents are {self.possible_agents}")

    def _check_keys(self, actions: dict[str, Any]) -> None:
        unknown = [a for a in actions if a not in self.action_spaces]
        if unknown:
            raise ValueError(f"actions for unknown agents {unknown}; the agents are {self.possible_agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {missing}: every live agent acts each step")

    def _check_action(self, agent: str, action: Any) -> None:
        space = self.action_spaces[agent]
        if isinstance(action, (bool, np.bool_)) or not space.contains(action):
            raise ValueError(
                f"action {action!r} of {agent} is not in its action space {space} "
                "(an integer 0 <= a < N)"
            )

    def _observation(self) -> np.ndarray:
        if self._obs_table is not None:
            row: np.ndarray = self._obs_table[self.t, self.head].copy()
            return row
        return self.game.observe(self.t, self.head)

    def _observations(self) -> dict[str, np.ndarray]:
        if self._obs_table is not None:
            row = self._obs_table[self.t, self.head]
        else:
            row = self.game.observe(self.t, self.head)
        return {a: row.copy() for a in self.possible_agents}

    def __getstate__(self) -> dict[str, Any]:
        # The observation table is rebuilt from the game, not pickled.
        state = self.__dict__.copy()
        state["_obs_table"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._obs_table = _observations(self.game)[0]

    def _infos(self) -> dict[str, dict[str, int]]:
        return {a: {"t": self.t, "head": self.head} for a in self.possible_agents}

    def reset(
        self, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, int]]]:
        """Starts at s_0, or at options["t"], options["head"] (integers;
        other keys are ignored, as PettingZoo's wrappers may pass their own)."""
        if seed is not None:
            for i, agent in enumerate(self.possible_agents):
                self.action_spaces[agent].seed(seed + i)
                self.observation_spaces[agent].seed(seed + i)
        options = options or {}
        t = _option_index(options, "t", 0)
        head = _option_index(options, "head", self.game.initial_head)
        if not 0 <= t < self.game.steps:
            raise ValueError(f"options['t'] = {t}: expected 0 <= t < T = {self.game.steps}")
        if not 0 <= head < self.game.blue_count:
            raise ValueError(
                f"options['head'] = {head}: expected 0 <= head < N = {self.game.blue_count}"
            )
        self.t, self.head = t, head
        self.agents = self.possible_agents[:]
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Any]) -> tuple[
        dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, int]]
    ]:
        if not self.agents:
            raise RuntimeError("the episode has ended: call reset()")
        # Every agent is alive until the end, so exactly the agents' keys
        # are expected.
        if len(actions) != len(self.agents) or not all(a in actions for a in self.agents):
            self._check_keys(actions)
        n = self.game.blue_count
        picked = []
        for agent in self.agents:
            action = actions[agent]
            # A plain int in range is in the space; anything else is asked.
            if not (type(action) is int and 0 <= action < n):
                self._check_action(agent, action)
            picked.append(int(action))
        reward, self.t, self.head, done = self.game.step(self.t, self.head, picked[:-1], picked[-1])
        agents = self.possible_agents
        rewards = dict.fromkeys(agents, reward)
        rewards["blue"] = -reward
        terminations = dict.fromkeys(agents, done)
        truncations = dict.fromkeys(agents, False)
        observations, infos = self._observations(), self._infos()
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        return self._observation()

    def render(self) -> None:
        return None

    def close(self) -> None:
        pass


def parallel_env(scenario: Scenario = "3v3", **params: Any) -> UavcjParallelEnv:
    """The game of ``scenario`` (a built-in name, a TOML path or a ``Game``)
    as a PettingZoo ParallelEnv; ``params`` are the game's keys."""
    return UavcjParallelEnv(scenario, **params)


def env(scenario: Scenario = "3v3", **params: Any) -> AECEnv:
    """The same game as a PettingZoo AECEnv (agents act in turn, ``red_0``
    first and ``blue`` last; the step happens when ``blue`` has acted)."""
    return parallel_to_aec(parallel_env(scenario, **params))
