"""The session loop hands its reference source a narrow LoopContext, not itself (issue 18 item 3)."""
from __future__ import annotations

import numpy as np
import pytest

from robot_models import tr400
from trainer.config import make_config
from trainer.engine.loop import LoopContext
from trainer.engine.session import Session
from trainer.studies.step import StepReference


class _Spy(StepReference):
    """The step experiment's reference, keeping what the loop handed it."""

    def __init__(self, C, duration):
        super().__init__(C, duration)
        self.seen = []

    def error(self, ctx, t, theta):
        self.seen.append(ctx)
        return super().error(ctx, t, theta)


def test_a_reference_sees_the_loop_only_through_its_context():
    cfg = make_config()
    ref = _Spy(tr400.sensor_pose(tr400.home_theta(cfg.arm), cfg.arm), 0.02)
    s = Session(cfg, ref)
    try:
        s.run(0.02)
    finally:
        s.close()
    assert ref.seen and all(ctx is s.context for ctx in ref.seen)  # one object, built once
    ctx = ref.seen[0]
    assert type(ctx) is LoopContext
    for name in ("sim", "bank", "ctrl", "cfg", "supervisor", "recorder", "reference", "_sensor_rows"):
        assert not hasattr(ctx, name), name
    with pytest.raises(AttributeError):
        ctx.sim = s.sim  # no new way in: the context's entries are declared (__slots__)
    th, dth = ctx.joint_state()
    assert th == s.joint_state()[0] and len(dth) == 5
    np.testing.assert_allclose(ctx.true_sensor_pose(), s.true_sensor_pose())
    assert ctx.arm is cfg.arm and ctx.n_sub * ctx.dt == pytest.approx(cfg.sim.control_period)
    assert not ctx.faulted and ctx.modify_measurement(0.0, [1.0, 2.0]) == [1.0, 2.0]
