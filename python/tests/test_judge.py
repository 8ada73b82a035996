"""`uavcj.judge` and `uavcj.evaluate`: the referee's numbers from Python."""

import csv

import numpy as np
import pytest

import uavcj
from conftest import REPO


def uniform(t, n, m):
    return np.full((t, n, m, n), 1.0 / n), np.full((t, n, n), 1.0 / n)


def table4_row(size, algorithm):
    with open(REPO / "results" / "table4" / "quality.csv", newline="") as f:
        for row in csv.DictReader(f):
            if row["size"] == size and row["algorithm"] == algorithm:
                return {k: float(v) for k, v in row.items() if k.endswith(("_mean", "_s0"))}
    raise LookupError(f"no {algorithm} row for {size}")


@pytest.mark.parametrize("size, shown", [("3v3", 33.61), ("4v4", 29.21), ("5v5", 37.63)])
def test_uniform_matches_table4(size, shown):
    g = uavcj.Game(size)
    red, blue = uniform(g.steps, g.blue_count, g.red_count)
    got = uavcj.judge(size, red, blue)
    want = table4_row(size, "uniform")
    v = want["exact_value_s0"]
    assert got["value_s0"] == pytest.approx(v, rel=1e-9)
    # Table 4's "exploitability % of V*_0" column, to its rounding.
    assert round(100 * got["exploitability"] / got["value_s0"], 2) == shown
    for ours, theirs in [
        ("exploitability", "exploitability_mean"),
        ("blue_exploitability", "blue_exploitability_mean"),
        ("nash_conv", "nash_conv_mean"),
        ("j_vs_mpe", "j_vs_mpe_blue_mean"),
        ("j", "value_estimate_mean"),  # the uniform player's value is J(uniform, uniform)
    ]:
        assert got[ours] == pytest.approx(want[theirs], rel=1e-9, abs=1e-9 * v), ours


@pytest.mark.parametrize("scenario", ["2v2-toy", "3v3", "line-10v10"])
def test_the_equilibrium_is_not_exploitable(scenario):
    s = uavcj.solve(scenario)
    got = uavcj.judge(scenario, s["red_marginals"], s["blue_strategy"])
    v = s["value_s0"]
    assert got["value_s0"] == pytest.approx(v, rel=1e-12)
    assert abs(got["exploitability"]) <= 1e-9 * v
    assert abs(got["blue_exploitability"]) <= 1e-9 * v
    assert got["j_vs_mpe"] == pytest.approx(v, rel=1e-9)
    assert got["j"] == pytest.approx(v, rel=1e-9)


def random_product(rng, t, n, m):
    x = rng.random((t, n, m, n)) ** 3
    return x / x.sum(axis=-1, keepdims=True)


def to_joint(x):
    """(T, N, M, N) marginals → (T, N, N^M), a = Σ_i a_i·N^i."""
    t, n, m, _ = x.shape
    joint = np.ones((t, n, 1))
    for i in range(m):  # jammer i is digit i: it varies slowest among the first i+1
        joint = (x[:, :, i, :, None] * joint[:, :, None, :]).reshape(t, n, -1)
    return joint


def test_product_equals_its_joint_expansion():
    g = uavcj.Game("3v3")
    rng = np.random.default_rng(7)
    x = random_product(rng, g.steps, g.blue_count, g.red_count)
    y = rng.dirichlet(np.ones(g.blue_count), size=(g.steps, g.blue_count))
    joint = to_joint(x)
    # The index convention: a = 1 is jammer 0 on target 1, the others on 0.
    assert joint[3, 1, 1] == pytest.approx(x[3, 1, 0, 1] * x[3, 1, 1, 0] * x[3, 1, 2, 0])
    a, b = uavcj.judge("3v3", x, y), uavcj.judge("3v3", joint, y)
    assert (a["form"], b["form"]) == ("product", "joint")
    for k in ["exploitability", "blue_exploitability", "nash_conv", "j_vs_mpe", "j", "value_s0"]:
        assert a[k] == pytest.approx(b[k], rel=1e-9, abs=1e-9), k
    assert uavcj.evaluate("3v3", x, y) == pytest.approx(a["j"], rel=1e-12)


def episode_return(env, red_fn, blue_fn, rng):
    obs, infos = env.reset()
    total, discount = 0.0, 1.0
    while env.agents:
        t, h = env.t, env.head
        targets = red_fn(t, h, rng)
        actions = {f"red_{i}": k for i, k in enumerate(targets)}
        actions["blue"] = blue_fn(t, h, rng)
        obs, rewards, terms, truncs, infos = env.step(actions)
        assert rewards["blue"] == -rewards["red_0"]
        total += discount * rewards["red_0"]
        discount *= env.game.gamma
    return total


def test_a_deterministic_episode_returns_j():
    env = uavcj.parallel_env("3v3")
    g = env.game
    t_, n, m = g.steps, g.blue_count, g.red_count
    red = np.zeros((t_, n, m, n))
    blue = np.zeros((t_, n, n))
    for t in range(t_):
        for h in range(n):
            for i in range(m):
                red[t, h, i, (t + h + i) % n] = 1.0
            blue[t, h, (2 * t + h) % n] = 1.0
    ret = episode_return(
        env,
        lambda t, h, _: [int(np.argmax(red[t, h, i])) for i in range(m)],
        lambda t, h, _: int(np.argmax(blue[t, h])),
        None,
    )
    assert ret == pytest.approx(uavcj.evaluate("3v3", red, blue), rel=1e-9)


def test_mixed_episodes_average_to_j():
    env = uavcj.parallel_env("3v3")
    g = env.game
    rng = np.random.default_rng(11)
    x = random_product(rng, g.steps, g.blue_count, g.red_count)
    y = rng.dirichlet(np.ones(g.blue_count), size=(g.steps, g.blue_count))
    j = uavcj.evaluate("3v3", x, y)
    n = g.blue_count
    returns = np.array([
        episode_return(
            env,
            lambda t, h, r: [r.choice(n, p=x[t, h, i]) for i in range(g.red_count)],
            lambda t, h, r: r.choice(n, p=y[t, h]),
            rng,
        )
        for _ in range(1500)
    ])
    half = 2.576 * returns.std(ddof=1) / np.sqrt(len(returns))
    assert abs(returns.mean() - j) <= half, (returns.mean(), j, half)


def test_line_20v20_judges_product_policies():
    g = uavcj.Game("line-20v20")
    red, blue = uniform(g.steps, g.blue_count, g.red_count)
    got = uavcj.judge("line-20v20", red, blue)
    assert got["exploitability"] > 0 and got["blue_exploitability"] > 0
    with pytest.raises(ValueError, match="joint"):
        uavcj.judge("line-20v20", np.zeros((g.steps, 20, 2)) + 0.5)


def test_other_physics_judge_products_in_the_joint_form():
    # Under `outage` a product policy is judged by expanding it to its
    # joint policy: the same numbers either way, and never below 0.
    rng = np.random.default_rng(5)
    s = uavcj.solve("3v3", physics="outage")
    x = random_product(rng, s["steps"], 3, 3)
    product = uavcj.judge("3v3", x, physics="outage")
    joint = uavcj.judge("3v3", to_joint(x), physics="outage")
    assert product["exploitability"] == pytest.approx(joint["exploitability"], rel=1e-12)
    assert product["exploitability"] > 0
    assert product["value_s0"] == pytest.approx(s["value_s0"], rel=1e-12)


def test_the_equilibrium_support_is_judged_as_a_joint_policy():
    # Under `outage` Red's equilibrium is a joint mixture: `solve` returns
    # it as its support, `judge` takes it back and finds it unexploitable,
    # while the product of its marginals is exploitable.
    s = uavcj.solve("line-6v6", physics="outage")
    assert s["lp_form"] == "partition" and not s["red_marginals_are_equilibrium"]
    got = uavcj.judge("line-6v6", s["red_support"], s["blue_strategy"], physics="outage")
    assert got["form"] == "support"
    assert abs(got["exploitability"]) <= 1e-9 * s["value_s0"]
    assert abs(got["blue_exploitability"]) <= 1e-9 * s["value_s0"]
    marginals = uavcj.judge("line-6v6", s["red_marginals"], physics="outage")
    assert marginals["exploitability"] > 0.01 * s["value_s0"]
    with pytest.raises(ValueError, match="support"):
        uavcj.judge("line-6v6", s["red_support"][:3], physics="outage")


def test_marginals_are_named_and_an_equilibrium_only_under_jsr():
    jsr = uavcj.solve("line-6v6")
    assert jsr["physics"] == "jsr" and jsr["red_marginals_are_equilibrium"]
    got = uavcj.judge("line-6v6", jsr["red_marginals"], jsr["blue_strategy"])
    assert got["form"] == "product" and abs(got["exploitability"]) <= 1e-9 * jsr["value_s0"]
    outage = uavcj.solve("line-6v6", physics="outage")
    assert not outage["red_marginals_are_equilibrium"]
    # Every joint action's probability in the support adds up to the marginals.
    s = outage["red_support"][0][outage["initial_head"]]
    marginals = np.zeros((6, 6))
    for action in s:
        for i, k in enumerate(action["targets"]):
            marginals[i, k] += action["probability"]
    np.testing.assert_allclose(marginals, outage["red_marginals"][0, outage["initial_head"]], atol=1e-9)
    assert "red_strategy" not in outage  # marginals are never called Red's strategy
    for doc in [uavcj.solve.__doc__, uavcj.judge.__doc__]:
        assert "marginals" in doc
    assert "only under\n``physics='jsr'``" in uavcj.solve.__doc__ or "only under ``physics='jsr'``" in uavcj.solve.__doc__


def test_a_game_or_env_is_judged_with_its_own_parameters():
    g = uavcj.Game("3v3", gamma=0.9, switch_cost=2.0)
    red, blue = uniform(g.steps, g.blue_count, g.red_count)
    want = uavcj.judge("3v3", red, blue, gamma=0.9, switch_cost=2.0)
    assert uavcj.judge(g, red, blue) == want
    env = uavcj.parallel_env(g)
    assert env.game == g
    assert uavcj.judge(env, red, blue) == want
    assert uavcj.judge(uavcj.env(g), red, blue) == want  # through PettingZoo's AEC wrappers
    assert uavcj.evaluate(env, red, blue) == pytest.approx(want["j"], rel=1e-12)
    assert uavcj.solve(g)["value_s0"] == pytest.approx(want["value_s0"], rel=1e-12)
    with pytest.raises(TypeError, match="carries its parameters; gamma"):
        uavcj.judge(g, red, blue, gamma=0.5)
    with pytest.raises(TypeError, match="carries its parameters"):
        uavcj.solve(env, switch_cost=1.0)
