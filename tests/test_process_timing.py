"""``process`` timing's path-speed bound: recorded speed where the gun sprays, free elsewhere."""
import numpy as np
import pytest

from trainer.files.program import MotionProgram
from trainer.playback.process_timing import path_speed_bound, slowed_stretches, spray_on_intervals


def _program(spray, n=None):
    n = len(spray) if spray is not None else n
    t = 10.0 + np.arange(n) * 0.1
    return MotionProgram(t=t, position=np.zeros((n, 3)), quaternion=np.tile([0, 0, 0, 1.0], (n, 1)),
                         spray=None if spray is None else np.asarray(spray, dtype=float))


def test_spray_intervals_hold_the_trigger_from_each_sample_to_the_next():
    prog = _program([0, 1, 1, 0, 0, 1, 0])
    np.testing.assert_allclose(spray_on_intervals(prog), [[0.1, 0.3], [0.5, 0.6]])
    assert spray_on_intervals(_program([0, 0, 0])).shape == (0, 2)


def test_the_bound_is_the_recorded_speed_where_any_neighbouring_step_sprays():
    prog = _program([0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0])  # on over s ∈ [0.1, 0.3]
    g = np.linspace(0.0, 1.0, 21)  # 0.05 s steps
    bound = path_speed_bound(g, prog, cap=100.0)
    on = (g >= 0.05 - 1e-9) & (g <= 0.35 + 1e-9)  # gridpoints whose neighbouring steps touch [0.1, 0.3]
    assert (bound[on] == 1.0).all() and (bound[~on] == 100.0).all()


def test_a_program_without_trigger_keeps_its_recorded_speed_everywhere():
    g = np.linspace(0.0, 0.6, 13)
    assert (path_speed_bound(g, _program(None, 7), cap=100.0) == 1.0).all()


def test_a_gun_on_stretch_slowed_by_a_limit_is_reported_with_its_factor_and_film_cost():
    prog = _program([1] * 11)
    s = np.linspace(0.0, 1.0, 101)
    sd = np.ones_like(s)
    sd[40:61] = 0.5  # the limit halves the speed over s ∈ [0.4, 0.6]
    (st,) = slowed_stretches(s, sd, prog)
    assert st["start_s"] == pytest.approx(0.4) and st["end_s"] == pytest.approx(0.6)
    assert st["factor"] == pytest.approx(0.5)
    assert st["duration_s"] == pytest.approx(0.4)
    assert st["film_gain"] == pytest.approx(1.0)  # twice the film there
    sd_off = sd.copy()
    assert slowed_stretches(s, sd_off, _program([0] * 11)) == []  # gun off: nothing to report
