"""Bad inputs raise the named Python exceptions, never a panic."""

import numpy as np
import pytest

import uavcj


def good(scenario="3v3"):
    g = uavcj.Game(scenario)
    t, n, m = g.steps, g.blue_count, g.red_count
    return np.full((t, n, m, n), 1.0 / n), np.full((t, n, n), 1.0 / n)


def test_wrong_shapes_name_the_expected_shape():
    red, blue = good()
    with pytest.raises(ValueError, match=r"`red` has shape \(50, 3, 3\).*\(50, 3, 3, 3\).*\(50, 3, 27\)"):
        uavcj.judge("3v3", red[..., 0])
    with pytest.raises(ValueError, match=r"`blue` has shape \(50, 3\); expected \(50, 3, 3\)"):
        uavcj.judge("3v3", red, blue[..., 0])
    with pytest.raises(ValueError, match=r"`red` has shape \(49, 3, 3, 3\)"):
        uavcj.judge("3v3", red[1:])


def test_arrays_are_read_as_float64_and_non_arrays_are_type_errors():
    red, blue = good()
    want = uavcj.judge("3v3", red, blue)
    # Lists and float32 arrays are converted by numpy.asarray(..., float64).
    assert uavcj.judge("3v3", red.tolist(), blue.tolist()) == want
    # 1/3 in float32 sums to 1 + 3e-8: outside the default tolerance.
    with pytest.raises(ValueError, match=r"sums to .*tol = 1e-9.*normalize=True"):
        uavcj.judge("3v3", red.astype(np.float32))
    for got in [
        uavcj.judge("3v3", red.astype(np.float32), blue.astype(np.float32), normalize=True),
        uavcj.judge("3v3", red.astype(np.float32), blue.astype(np.float32), tol=1e-6),
    ]:
        assert got["form"] == want["form"]
        for k, v in want.items():
            if k != "form":
                assert got[k] == pytest.approx(v, rel=1e-6, abs=1e-6), k
    # Integer arrays are numbers too: ones sum to 3.
    with pytest.raises(ValueError, match=r"`red`\[0, 0, 0, :\].*sums to 3"):
        uavcj.judge("3v3", np.ones((50, 3, 3, 3), dtype=np.int64))
    with pytest.raises(TypeError, match="`blue` must be an array of probabilities.*str"):
        uavcj.judge("3v3", red, "uniform")
    with pytest.raises(TypeError, match="`normalize` must be a bool"):
        uavcj.judge("3v3", red, normalize="yes")
    with pytest.raises(ValueError, match="`tol`"):
        uavcj.judge("3v3", red, tol=-1.0)


def test_normalize_divides_rows_by_their_sums():
    red, blue = good()
    want = uavcj.judge("3v3", red, blue)
    got = uavcj.judge("3v3", 7 * red, 2.5 * blue, normalize=True)
    assert got["form"] == want["form"]
    for k, v in want.items():
        if k != "form":
            assert got[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
    bad = red.copy()
    bad[1, 2, 0] = 0.0
    with pytest.raises(ValueError, match=r"`red`\[1, 2, 0, :\].*sums to 0"):
        uavcj.judge("3v3", bad, normalize=True)
    bad[1, 2, 0] = [-1.0, 1.0, 1.0]
    with pytest.raises(ValueError, match=r"entry 0 is -1"):
        uavcj.judge("3v3", bad, normalize=True)


def test_rows_must_be_distributions():
    red, blue = good()
    bad = red.copy()
    bad[7, 2, 1, 0] += 1e-6
    with pytest.raises(ValueError, match=r"`red`\[7, 2, 1, :\] is not a probability distribution: it sums to"):
        uavcj.judge("3v3", bad)
    bad = red.copy()
    bad[0, 0, 0] = [np.nan, 0.5, 0.5]
    with pytest.raises(ValueError, match=r"`red`\[0, 0, 0, :\].*entry 0 is NaN"):
        uavcj.judge("3v3", bad)
    bad = blue.copy()
    bad[3, 1] = [1.5, -0.5, 0.0]
    with pytest.raises(ValueError, match=r"`blue`\[3, 1, :\].*entry 1 is -0.5"):
        uavcj.judge("3v3", red, bad)
    # A row within 1e-9 of summing to 1 is accepted.
    ok = red.copy()
    ok[0, 0, 0, 0] += 1e-12
    uavcj.judge("3v3", ok)


def test_non_contiguous_arrays_are_read_in_index_order():
    red, blue = good()
    rng = np.random.default_rng(3)
    x = rng.dirichlet(np.ones(3), size=(50, 3, 3))
    strided = np.ascontiguousarray(np.swapaxes(x, 0, 1)).swapaxes(0, 1)
    assert not strided.flags.c_contiguous
    assert uavcj.judge("3v3", strided, blue) == uavcj.judge("3v3", x, blue)


def test_unknown_keywords_and_wrong_types_are_type_errors():
    red, _ = good()
    with pytest.raises(TypeError, match="solve\\(\\) got an unexpected keyword argument 'gama'"):
        uavcj.solve("3v3", gama=0.9)
    with pytest.raises(TypeError, match="judge\\(\\) got an unexpected keyword argument 'bleu'"):
        uavcj.judge("3v3", red, bleu=red)
    with pytest.raises(TypeError, match="unexpected keyword argument 'speed'"):
        uavcj.judge("3v3", red, speed=3.0)
    with pytest.raises(TypeError, match="unexpected keyword argument 'temperature'"):
        uavcj.parallel_env("3v3", temperature=1.0)
    with pytest.raises(TypeError, match="`physics` must be a str.*got NoneType"):
        uavcj.solve("3v3", physics=None)
    with pytest.raises(TypeError, match="`gamma` must be a float, got str"):
        uavcj.solve("3v3", gamma="high")
    with pytest.raises(TypeError, match="`gamma` must be a float, got bool"):
        uavcj.solve("3v3", gamma=True)
    with pytest.raises(TypeError, match="`initial_head` must be an int, got float"):
        uavcj.solve("3v3", initial_head=1.0)
    with pytest.raises(TypeError, match="`form` must be a str or None, got int"):
        uavcj.solve("3v3", form=1)
    with pytest.raises(TypeError, match="`scenario` must be a scenario name.*got int"):
        uavcj.solve(3)


def test_bad_values_are_value_errors_naming_the_key():
    with pytest.raises(ValueError, match="gamma"):
        uavcj.solve("3v3", gamma=1.5)
    with pytest.raises(ValueError, match="gamma"):
        uavcj.solve("3v3", gamma=float("nan"))
    with pytest.raises(ValueError, match="initial_head"):
        uavcj.solve("3v3", initial_head=5)
    with pytest.raises(ValueError, match="`initial_head` = 1180591620717411303424 is out of range"):
        uavcj.solve("3v3", initial_head=2**70)
    with pytest.raises(ValueError, match="physics"):
        uavcj.solve("3v3", physics="loud")
    with pytest.raises(ValueError, match="form"):
        uavcj.solve("3v3", form="dense")


def test_numpy_scalars_and_paths_are_accepted(tmp_path):
    a = uavcj.solve("2v2-toy", initial_head=np.int64(1), gamma=np.float32(0.5), switch_cost=np.int32(2))
    b = uavcj.solve("2v2-toy", initial_head=1, gamma=0.5, switch_cost=2.0)
    assert a["value_s0"] == b["value_s0"] and a["initial_head"] == 1
    p = tmp_path / "mine.toml"
    p.write_text(
        'name = "mine"\nred_start = [[0.0, 0.0]]\nred_end = [[0.5, 0.0]]\n'
        'blue_start = [[3.0, 0.0], [3.0, 0.8]]\nblue_end = [[2.5, 0.0], [2.5, 0.8]]\n'
    )
    assert uavcj.solve(p)["value_s0"] == uavcj.solve(str(p))["value_s0"]
    assert uavcj.Game(p).name == "mine" and uavcj.parallel_env(p).game.name == "mine"
    with pytest.raises(FileNotFoundError):
        uavcj.solve(tmp_path / "3v3")  # a PathLike is always a file


def test_messages_name_arguments_not_command_line_flags():
    g = uavcj.Game("line-20v20")
    calls = [
        lambda: uavcj.solve("6v6"),
        lambda: uavcj.solve("line-0v3"),
        lambda: uavcj.solve("line-20v20", form="joint"),
        lambda: uavcj.solve("3v3", form="factored", physics="rate"),
        lambda: uavcj.judge("line-20v20", np.full((g.steps, 20, 20), 0.05)),
        lambda: uavcj.solve("3v3", gamma=2.0),
    ]
    for call in calls:
        with pytest.raises(ValueError) as e:
            call()
        assert "--" not in str(e.value), str(e.value)
    with pytest.raises(ValueError, match="form='factored'"):
        uavcj.solve("line-20v20", form="joint")
    with pytest.raises(ValueError, match="scenario \"6v6\": unknown scenario"):
        uavcj.solve("6v6")


def test_missing_files_and_unknown_scenarios():
    with pytest.raises(FileNotFoundError, match="no-such.toml") as e:
        uavcj.solve("no-such.toml")
    assert e.value.filename == "no-such.toml"
    with pytest.raises(FileNotFoundError):
        uavcj.parallel_env("missing/dir/3v3.toml")
    with pytest.raises(ValueError, match="unknown scenario"):
        uavcj.solve("6v6")
    with pytest.raises(ValueError, match="line-MvN"):
        uavcj.solve("line-0v3")


def test_bad_scenario_files_name_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text('name = "x"\nred_start = [[0.0, 0.0]]\n')
    with pytest.raises(ValueError, match="broken.toml"):
        uavcj.solve(str(p))
    ok = tmp_path / "mine.toml"
    ok.write_text(
        'name = "mine"\nred_start = [[0.0, 0.0]]\nred_end = [[0.5, 0.0]]\n'
        'blue_start = [[3.0, 0.0], [3.0, 0.8]]\nblue_end = [[2.5, 0.0], [2.5, 0.8]]\n'
        "[params]\ngamma = 0.9\n"
    )
    s = uavcj.solve(str(ok))
    assert s["scenario"] == "mine" and s["params"]["gamma"] == 0.9
    assert uavcj.solve(str(ok), gamma=0.5)["params"]["gamma"] == 0.5


def test_joint_arrays_beyond_the_joint_form_are_refused():
    g = uavcj.Game("line-20v20")
    # 20^20 joint actions: no array of that shape can exist; any 3-d array is refused.
    with pytest.raises(ValueError, match=r"\(50, 20, 20\^20\)"):
        uavcj.judge("line-20v20", np.full((g.steps, 20, 20), 0.05))


def test_game_steps_check_their_arguments():
    g = uavcj.Game("3v3")
    with pytest.raises(ValueError, match="targets"):
        g.step(0, 0, [0, 1], 0)
    with pytest.raises(ValueError, match="red_1's target 3"):
        g.step(0, 0, [0, 3, 0], 0)
    with pytest.raises(ValueError, match="blue's head -1"):
        g.step(0, 0, [0, 1, 2], -1)
    with pytest.raises(ValueError, match="terminal"):
        g.step(50, 0, [0, 1, 2], 0)
    with pytest.raises(ValueError, match="t = 51"):
        g.observe(51, 0)
    with pytest.raises(ValueError, match="`t` = 1180591620717411303424 is out of range"):
        g.step(2**70, 0, [0, 1, 2], 0)
    with pytest.raises(ValueError, match="`b` = .* is out of range"):
        g.step(0, 0, [0, 1, 2], -(2**70))
    with pytest.raises(TypeError, match="`head` must be an int, got float"):
        g.step(0, 1.0, [0, 1, 2], 0)
    with pytest.raises(TypeError, match="`targets` must be an int, got str"):
        g.step(0, 0, [0, "1", 2], 0)
    assert g.step(np.int64(0), np.uint8(1), np.array([0, 1, 2]), np.int32(2)) == g.step(0, 1, [0, 1, 2], 2)


def test_env_checks_actions_agents_and_options():
    env = uavcj.parallel_env("3v3")
    env.reset()
    with pytest.raises(ValueError, match="no action for"):
        env.step({"red_0": 0})
    ok = {"red_0": 0, "red_1": 1, "red_2": 2, "blue": 1}
    for bad in [1.7, "1", 3, -1, True, 1.0]:
        with pytest.raises(ValueError, match="not in its action space"):
            env.step({**ok, "red_1": bad})
    with pytest.raises(ValueError, match="unknown agents \\['red_3'\\]"):
        env.step({**ok, "red_3": 0})
    with pytest.raises(ValueError, match="unknown agent 'green'"):
        env.action_space("green")
    assert (env.t, env.head) == (0, env.game.initial_head)  # nothing was stepped
    env.step({**ok, "red_1": np.int64(1)})
    assert env.t == 1
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"t": 50})
    with pytest.raises(TypeError, match="options\\['t'\\] must be an int, got float 1.5"):
        env.reset(options={"t": 1.5})
    with pytest.raises(TypeError, match="options\\['head'\\] must be an int, got str"):
        env.reset(options={"head": "1"})
    env.reset(options={"t": 2.0, "head": np.int64(1)})
    assert (env.t, env.head) == (2, 1)
