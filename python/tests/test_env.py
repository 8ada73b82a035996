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


@pytest.mark.parametrize("scenario", ["2v2-toy", "3v3"])
def test_aec_api(scenario):
    from pettingzoo.test import api_test

    env = uavcj.env(scenario)
    api_test(env, num_cycles=200)


def test_aec_env_plays_the_same_game():
    aec, par = uavcj.env("3v3"), uavcj.parallel_env("3v3")
    aec.reset(seed=0)
    par.reset(seed=0)
    actions = {"red_0": 2, "red_1": 0, "red_2": 1, "blue": 2}
    for agent in aec.agent_iter(max_iter=len(actions)):
        aec.step(actions[agent])
    _, rewards, _, _, _ = par.step(actions)
    assert aec.rewards == pytest.approx(rewards)


def test_batched_steps_equal_single_steps():
    g = uavcj.Game("3v3", switch_cost=1.5)
    rng = np.random.default_rng(0)
    b = 1000
    t = rng.integers(0, g.steps, b)
    head = rng.integers(0, 3, b).astype(np.int32)
    targets = rng.integers(0, 3, (b, 3))
    nxt = rng.integers(0, 3, b).astype(np.uint8)
    reward, t2, head2, done = g.step_batch(t, head, targets, nxt)
    assert reward.dtype == np.float64 and t2.dtype == np.int64 and done.dtype == np.bool_
    for k in range(0, b, 37):
        assert (reward[k], t2[k], head2[k], done[k]) == g.step(t[k], head[k], targets[k], nxt[k])
    obs = g.observe_batch(t2, head2)
    assert obs.shape == (b, g.obs_dim) and obs.dtype == np.float32
    for k in range(0, b, 37):
        np.testing.assert_array_equal(obs[k], g.observe(t2[k], head2[k]))
    # Lists work; bad entries name the argument and the index.
    assert g.step_batch([0], [0], [[0, 1, 2]], [1])[0][0] == g.step(0, 0, [0, 1, 2], 1)[0]
    with pytest.raises(ValueError, match=r"`targets`\[5\] = 3"):
        bad = targets.copy()
        bad[5, 1] = 3
        g.step_batch(t, head, bad, nxt)
    with pytest.raises(ValueError, match=r"`t`\[0\] = 50"):
        g.step_batch([50], [0], [[0, 1, 2]], [0])
    with pytest.raises(TypeError, match="`b` must be an integer array"):
        g.step_batch(t, head, targets, nxt + 0.5)
    with pytest.raises(ValueError, match="shapes"):
        g.step_batch(t, head, targets[:, :2], nxt)
