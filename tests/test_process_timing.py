"""``process`` timing's path-speed bound: recorded speed where the gun sprays, free elsewhere."""
import numpy as np
import pytest

from trainer.files.program import MotionProgram
from trainer.playback.process_timing import film_gain, path_speed_bound, spray_on_intervals


def _program(spray, n=None):
    n = len(spray) if spray is not None else n
    t = 10.0 + np.arange(n) * 0.1
    return MotionProgram(t=t, position=np.zeros((n, 3)), quaternion=np.tile([0, 0, 0, 1.0], (n, 1)),
                         spray=None if spray is None else np.asarray(spray, dtype=float))


def test_spray_intervals_hold_the_trigger_from_each_sample_to_the_next():
    prog = _program([0, 1, 1, 0, 0, 1, 0])
    np.testing.assert_allclose(spray_on_intervals(prog), [[0.1, 0.3], [0.5, 0.6]])
    assert spray_on_intervals(_program([0, 0, 0])).shape == (0, 2)
    assert spray_on_intervals(_program(None, 4)) is None


def test_the_bound_is_the_recorded_speed_where_any_neighbouring_step_sprays():
    prog = _program([0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0])  # on over s ∈ [0.1, 0.3]
    g = np.linspace(0.0, 1.0, 21)  # 0.05 s steps
    bound = path_speed_bound(g, spray_on_intervals(prog), cap=100.0)
    on = (g >= 0.05 - 1e-9) & (g <= 0.35 + 1e-9)  # gridpoints whose neighbouring steps touch [0.1, 0.3]
    assert (bound[on] == 1.0).all() and (bound[~on] == 100.0).all()


def test_a_program_without_trigger_keeps_its_recorded_speed_everywhere():
    g = np.linspace(0.0, 0.6, 13)
    assert (path_speed_bound(g, spray_on_intervals(_program(None, 7)), cap=100.0) == 1.0).all()


def test_a_slowed_gun_on_stretch_costs_film_in_proportion_to_the_time_it_lost():
    # 0.2 s of recorded spraying that now takes 0.4 s: twice the film there
    assert film_gain({"start_s": 1.0, "end_s": 1.2, "lost_s": 0.2}) == pytest.approx(1.0)
    assert film_gain({"start_s": 1.0, "end_s": 1.0, "lost_s": 0.0}) == 0.0
