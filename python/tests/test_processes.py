"""Forked workers, pickling and SuperSuit's vector envs: the tools that run
the game in several processes."""

import copy
import multiprocessing
import pickle
import weakref
import gc

import numpy as np
import pytest

import uavcj


def solve_and_judge(scenario, physics):
    s = uavcj.solve(scenario, physics=physics)
    j = uavcj.judge(scenario, s["red_support"], s["blue_strategy"], physics=physics)
    return s["value_s0"], j["exploitability"], j["blue_exploitability"]


def test_forked_workers_solve_and_judge_after_a_parallel_solve():
    # Both solves run on the binding's rayon pool in this process; a forked
    # child has none of its threads, so it must build its own.
    v10 = uavcj.solve("line-10v10")["value_s0"]
    v_outage = uavcj.solve("3v3", physics="outage")["value_s0"]
    jobs = [("line-10v10", "jsr"), ("3v3", "outage"), ("line-8v8", "rate")]
    with multiprocessing.get_context("fork").Pool(2) as pool:
        pending = [pool.apply_async(solve_and_judge, job) for job in jobs]
        # A worker that hangs fails the test (TimeoutError) instead of hanging it.
        got = [p.get(timeout=120) for p in pending]
    assert got[0][0] == pytest.approx(v10, rel=1e-12)
    assert got[1][0] == pytest.approx(v_outage, rel=1e-12)
    for value, red, blue in got:
        assert abs(red) <= 1e-9 * value and abs(blue) <= 1e-9 * value
    # And the parent still solves.
    assert uavcj.solve("line-10v10")["value_s0"] == pytest.approx(v10, rel=1e-12)


def test_games_pickle_and_copy_as_their_scenario_data(tmp_path):
    g = uavcj.Game("3v3", gamma=0.9, initial_head=np.int64(1))
    back = pickle.loads(pickle.dumps(g))
    assert back == g and hash(back) == hash(g) and back.params == g.params
    assert back.step(3, 1, [0, 1, 2], 2) == g.step(3, 1, [0, 1, 2], 2)
    assert copy.deepcopy(g) is g and copy.copy(g) is g  # immutable
    assert uavcj.Game("3v3") != g
    # A game from a file is rebuilt from its data, not from the file.
    p = tmp_path / "mine.toml"
    p.write_text(
        'name = "mine"\nred_start = [[0.0, 0.0]]\nred_end = [[0.5, 0.0]]\n'
        'blue_start = [[3.0, 0.0], [3.0, 0.8]]\nblue_end = [[2.5, 0.0], [2.5, 0.8]]\n'
    )
    mine = uavcj.Game(p, switch_cost=2.0)
    data = pickle.dumps(mine)
    p.unlink()
    again = pickle.loads(data)
    assert again.name == "mine" and again.params["switch_cost"] == 2.0
    assert again.step(0, 0, [1], 1) == mine.step(0, 0, [1], 1)


def test_envs_pickle_and_deepcopy_mid_episode():
    env = uavcj.parallel_env("3v3", switch_cost=2.0)
    env.reset(seed=3, options={"t": 10, "head": 2})
    env.step({a: 1 for a in env.agents})
    for twin in [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]:
        assert (twin.t, twin.head, twin.agents) == (env.t, env.head, env.agents)
        assert twin.game == env.game
        a = {"red_0": 0, "red_1": 2, "red_2": 1, "blue": 0}
        assert twin.step(a)[1] == copy.deepcopy(env).step(a)[1]
        # The spaces' samplers were copied with their state.
        assert twin.action_space("blue").sample() == copy.deepcopy(env).action_space("blue").sample()


@pytest.mark.parametrize("num_cpus", [0, 2])
def test_supersuit_vector_envs_step(num_cpus):
    ss = pytest.importorskip("supersuit")
    par = uavcj.parallel_env("3v3")
    agents = len(par.possible_agents)
    vec = ss.pettingzoo_env_to_vec_env_v1(par)
    vec = ss.concat_vec_envs_v1(vec, 3, num_cpus=num_cpus, base_class="gymnasium")
    try:
        obs, infos = vec.reset(seed=0)
        assert obs.shape == (3 * agents, par.game.obs_dim) and obs.dtype == np.float32
        rng = np.random.default_rng(0)
        ends = 0
        for step in range(120):  # past two episode ends (T = 50)
            actions = rng.integers(0, par.game.blue_count, size=3 * agents)
            obs, rewards, terms, truncs, infos = vec.step(actions)
            r = rewards.reshape(3, agents)
            np.testing.assert_allclose(r[:, :-1], r[:, :1].repeat(agents - 1, axis=1))
            np.testing.assert_allclose(r[:, -1], -r[:, 0], rtol=1e-6)
            assert not truncs.any()
            ends += int(terms.all())
            assert terms.all() == ((step + 1) % 50 == 0)
        assert ends == 2
    finally:
        vec.close()


def test_envs_are_collected():
    env = uavcj.parallel_env("3v3")
    env.reset()
    env.action_space("blue"), env.observation_space("red_0")
    ref = weakref.ref(env)
    del env
    gc.collect()
    assert ref() is None


def test_large_envs_compute_observations_instead_of_keeping_a_table():
    env = uavcj.parallel_env("line-48v48")  # (T+1)·N·obs_dim float32s: 45 MB
    assert env._obs_table is None
    obs, _ = env.reset(options={"t": 3, "head": 5})
    np.testing.assert_array_equal(obs["blue"], env.game.observe(3, 5))
    twin = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(twin.state(), env.state())
    small = pickle.loads(pickle.dumps(uavcj.parallel_env("3v3")))
    assert small._obs_table is not None and not small._obs_table.flags.writeable
