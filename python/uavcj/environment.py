"""The game as a PettingZoo ParallelEnv (SPEC §6).

Agents ``red_0 … red_{M-1}`` pick a target (Discrete(N)) and ``blue`` picks
the next cluster head (Discrete(N)). Every Red agent receives the reward r,
Blue receives -r. An episode starts at s_0 = (0, initial_head), or at the
(t, head) given by ``reset(options={"t": t, "head": h})``, and terminates
at t = T (terminations True for every agent, never truncated). Every agent
observes the same §1.3 features of the state (``Game.observe``).

The game is deterministic: nothing here draws random numbers, so ``seed``
only seeds the spaces' own samplers.
"""

from __future__ import annotations

import functools

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ._core import Game


class UavcjParallelEnv(ParallelEnv):
    metadata = {"name": "uavcj_v0", "render_modes": []}

    def __init__(self, scenario: str = "3v3", render_mode=None, **params):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: this env does not render")
        self.render_mode = None
        self.game = Game(scenario, **params)
        m, n = self.game.red_count, self.game.blue_count
        self.possible_agents = [f"red_{i}" for i in range(m)] + ["blue"]
        self.agents = []
        self.t, self.head = 0, self.game.initial_head
        # Each feature's range over every state (positions move; the
        # connectivity entries and t/T lie in [0, 1]).
        every = np.stack(
            [self.game.observe(t, h) for t in range(self.game.steps + 1) for h in range(n)]
        )
        self._obs_space = spaces.Box(
            low=np.minimum(every.min(axis=0), 0.0).astype(np.float32),
            high=np.maximum(every.max(axis=0), 1.0).astype(np.float32),
            dtype=np.float32,
        )
        self._seed = None

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        self._check_agent(agent)
        return self._obs_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        self._check_agent(agent)
        return spaces.Discrete(self.game.blue_count)

    @property
    def state_space(self):
        return self._obs_space

    def _check_agent(self, agent):
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; the agents are {self.possible_agents}")

    def _observations(self):
        obs = self.game.observe(self.t, self.head)
        return {a: obs.copy() for a in self.possible_agents}

    def _infos(self):
        return {a: {"t": self.t, "head": self.head} for a in self.possible_agents}

    def reset(self, seed=None, options=None):
        """Starts at s_0, or at options["t"], options["head"] (other keys are ignored)."""
        if seed is not None:
            self._seed = seed
            for i, agent in enumerate(self.possible_agents):
                self.action_space(agent).seed(seed + i)
                self.observation_space(agent).seed(seed)
        options = options or {}
        t = int(options.get("t", 0))
        head = int(options.get("head", self.game.initial_head))
        if not 0 <= t < self.game.steps:
            raise ValueError(f"options['t'] = {t}: expected 0 <= t < T = {self.game.steps}")
        if not 0 <= head < self.game.blue_count:
            raise ValueError(
                f"options['head'] = {head}: expected 0 <= head < N = {self.game.blue_count}"
            )
        self.t, self.head = t, head
        self.agents = self.possible_agents[:]
        return self._observations(), self._infos()

    def step(self, actions):
        if not self.agents:
            raise RuntimeError("the episode has ended: call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {missing}: every live agent acts each step")
        targets = [int(actions[a]) for a in self.possible_agents[:-1]]
        reward, self.t, self.head, done = self.game.step(
            self.t, self.head, targets, int(actions["blue"])
        )
        agents = self.possible_agents
        rewards = {a: (-reward if a == "blue" else reward) for a in agents}
        terminations = {a: done for a in agents}
        truncations = {a: False for a in agents}
        observations, infos = self._observations(), self._infos()
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self):
        return self.game.observe(self.t, self.head)

    def render(self):
        return None

    def close(self):
        pass


def parallel_env(scenario: str = "3v3", **params) -> UavcjParallelEnv:
    """The game of ``scenario`` (a built-in name or a TOML path) as a ParallelEnv."""
    return UavcjParallelEnv(scenario, **params)
