"""The PettingZoo ParallelEnv: PettingZoo's own conformance tests and the game's rules."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import uavcj

SCENARIOS = ["2v2-toy", "3v3", "line-8v8"]


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_parallel_api(scenario):
    parallel_api_test(uavcj.parallel_env(scenario), num_cycles=200)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_parallel_seed(scenario):
    parallel_seed_test(lambda: uavcj.parallel_env(scenario), num_cycles=200)


def test_agents_spaces_and_episode():
    env = uavcj.parallel_env("3v3")
    assert env.metadata["name"] == "uavcj_v0"
    assert env.possible_agents == ["red_0", "red_1", "red_2", "blue"]
    assert all(env.action_space(a).n == 3 for a in env.possible_agents)
    obs, infos = env.reset(seed=1)
    assert env.agents == env.possible_agents
    assert obs["red_0"].dtype == np.float32 and obs["red_0"].shape == (env.game.obs_dim,)
    assert all(np.array_equal(obs[a], obs["blue"]) for a in env.possible_agents)
    assert env.observation_space("blue").contains(obs["blue"])
    np.testing.assert_array_equal(env.state(), obs["blue"])
    steps = 0
    while env.agents:
        obs, rew, term, trunc, infos = env.step({a: 1 for a in env.agents})
        steps += 1
        assert all(rew[a] == rew["red_0"] for a in env.possible_agents[:-1])
        assert rew["blue"] == -rew["red_0"]
        assert not any(trunc.values())
        assert all(term[a] == (steps == 50) for a in env.possible_agents)
        assert env.observation_space("red_1").contains(obs["red_1"])
    assert steps == 50 and env.agents == []
    assert env.render() is None
    env.close()


def test_reset_options_and_rewards():
    env = uavcj.parallel_env("2v2-toy")
    obs, infos = env.reset(options={"t": 3, "head": 1})
    assert (env.t, env.head) == (3, 1) and infos["blue"] == {"t": 3, "head": 1}
    np.testing.assert_array_equal(obs["red_0"], env.game.observe(3, 1))
    _, rew, term, _, _ = env.step({"red_0": 0, "red_1": 0, "blue": 1})
    assert not any(term.values())
    _, _, term, _, _ = env.step({"red_0": 0, "red_1": 0, "blue": 1})
    assert all(term.values()) and env.agents == []
    # SPEC §1.7: r(0, 0, a, b), a = Σ_i a_i·2^i.
    env.reset()
    want = [[13.511111, 7.255556], [9.719502, 10.339004], [10.650934, 11.135202], [6.859325, 14.218650]]
    for a in range(4):
        for b in range(2):
            env.reset()
            _, rew, _, _, _ = env.step({"red_0": a % 2, "red_1": a // 2, "blue": b})
            assert rew["red_0"] == pytest.approx(want[a][b], abs=1e-5)


def test_parameters_reach_the_env():
    env = uavcj.parallel_env("2v2-toy", switch_cost=10.0, initial_head=1)
    env.reset()
    assert env.head == 1
    _, stay, _, _, _ = env.step({"red_0": 0, "red_1": 0, "blue": 1})
    env.reset()
    _, move, _, _, _ = env.step({"red_0": 0, "red_1": 0, "blue": 0})
    base = uavcj.parallel_env("2v2-toy", initial_head=1)
    base.reset()
    _, move0, _, _, _ = base.step({"red_0": 0, "red_1": 0, "blue": 0})
    assert move["red_0"] - move0["red_0"] == pytest.approx(9.5)
    assert env.game.params["switch_cost"] == 10.0 and stay["red_0"] > 0
