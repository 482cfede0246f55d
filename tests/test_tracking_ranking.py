"""The dissertation's ranking of the presets (Sections 5.2, 8.3): P control alone is slow; pressure and
velocity feedback make tracking an order of magnitude faster; for P control the speed at which tracking
is lost is of the order of (a1 − a2)·kp — the sensor's radial range times the positional gain."""
import pytest

from robot_models.hydraulics import HydraulicsParams
from robot_models.sensor import SensorGeometry
from robot_models.tr400 import TR400Params
from trainer.config import make_config
from trainer.engine.control import ServoController
from trainer.record.operators import Line
from trainer.record.run import record_run

pytestmark = pytest.mark.slow


def _holds(preset: str, speed: float) -> bool:
    # a lateral stroke: mostly the base joint (servo 1) follows it
    res = record_run(make_config([f"control.preset={preset}"]), Line(speed_mps=speed, length=0.2, passes=1))
    return res.report["stop_reason"] is None


@pytest.mark.parametrize("preset", ["1", "zn-p", "fb-p"])
def test_p_control_loses_tracking_near_range_times_gain(preset):
    kp1 = ServoController.from_preset(preset, HydraulicsParams(), TR400Params()).describe()["servos"][0]["kp"]
    v_star = SensorGeometry().radial_limit * kp1  # (a1 − a2)·kp, m/s
    assert _holds(preset, 0.5 * v_star)
    assert not _holds(preset, 2.0 * v_star)


def test_feedback_presets_track_an_order_of_magnitude_faster_than_p_alone():
    assert _holds("fb-pi", 0.9)        # fb-pi holds 0.9 m/s ...
    assert not _holds("1", 0.09)       # ... ten times what preset 1 (P only, kp = 3.3 1/s) loses
    assert _holds("zn-pi", 0.3) and not _holds("zn-pi", 0.9)
