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


def test_wrong_dtypes_are_type_errors():
    red, blue = good()
    with pytest.raises(TypeError, match="`red` must have dtype float64, got float32"):
        uavcj.judge("3v3", red.astype(np.float32))
    with pytest.raises(TypeError, match="`blue` must be a numpy float64 array, got list"):
        uavcj.judge("3v3", red, blue.tolist())
    with pytest.raises(TypeError, match="`red`"):
        uavcj.judge("3v3", np.ones((50, 3, 3, 3), dtype=np.int64))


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


def test_unknown_keys_and_bad_values_name_the_key():
    red, _ = good()
    with pytest.raises(ValueError, match="unknown key `gama`"):
        uavcj.solve("3v3", gama=0.9)
    with pytest.raises(ValueError, match="unknown key `speed`"):
        uavcj.judge("3v3", red, speed=3.0)
    with pytest.raises(ValueError, match="unknown key `temperature`"):
        uavcj.parallel_env("3v3", temperature=1.0)
    with pytest.raises(ValueError, match="gamma"):
        uavcj.solve("3v3", gamma=1.5)
    with pytest.raises(ValueError, match="gamma"):
        uavcj.solve("3v3", gamma=float("nan"))
    with pytest.raises(ValueError, match="initial_head"):
        uavcj.solve("3v3", initial_head=5)
    with pytest.raises(ValueError, match="gamma"):
        uavcj.solve("3v3", gamma="high")
    with pytest.raises(ValueError, match="form"):
        uavcj.solve("3v3", form="dense")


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
    env = uavcj.parallel_env("3v3")
    env.reset()
    with pytest.raises(ValueError, match="no action for"):
        env.step({"red_0": 0})
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"t": 50})
