"""The (8.2)/(8.1) ratio of servo 3's Ziegler–Nichols figures is fixed by the Section 7 model.

At φ = 0 the two servos decouple (7.16). ωx_fb/ωx = (1 + 3.6)(1 + 1/20) and
ωφ_fb/ωφ = √21 for servo 3, and (1 + 2)(1 + 1/10) and √11 for servo 2, whatever ks and β
are. The dissertation's printed servo-2 pairs obey this; its servo-3 pairs (78, 87) and
(345, 384) do not. That is why (8.1)'s servo-3 rows sit 4–9 % below the seed while (8.2)'s
match (see servo_linear.critical_values).
"""
import math
from dataclasses import replace

import pytest

from robot_models import servo_linear
from robot_models.hydraulics import HydraulicsParams
from robot_models.tr400 import TR400Params


@pytest.mark.parametrize("ks, beta", [(500e3, 1e9), (615e3, 1e9), (500e3, 5e8)])
def test_feedback_to_scaling_ratios_are_parameter_free(ks, beta):
    arm, hyd = replace(TR400Params(), ks=ks), replace(HydraulicsParams(), beta=beta)
    a = servo_linear.critical_values(hyd, arm, feedback=False)
    b = servo_linear.critical_values(hyd, arm, feedback=True)
    rx, rphi = b["omega_x"] / a["omega_x"], b["omega_phi"] / a["omega_phi"]
    assert rx[0] == pytest.approx(3.0 * 1.1, rel=1e-6) and rx[1] == pytest.approx(4.6 * 1.05, rel=1e-6)
    assert rphi[0] == pytest.approx(math.sqrt(11), rel=1e-6) and rphi[1] == pytest.approx(math.sqrt(21), rel=1e-6)


def test_printed_servo_2_obeys_the_ratios_and_printed_servo_3_does_not():
    a = servo_linear.critical_values()
    b = servo_linear.critical_values(feedback=True)
    model_rx, model_rphi = b["omega_x"] / a["omega_x"], b["omega_phi"] / a["omega_phi"]
    seed_rx = (400 / 121, 345 / 78)     # Sec. 8.2 / Sec. 8.1
    seed_rphi = (421 / 127, 384 / 87)
    assert seed_rx[0] == pytest.approx(model_rx[0], rel=0.01)
    assert seed_rphi[0] == pytest.approx(model_rphi[0], rel=0.01)
    assert seed_rx[1] < 0.93 * model_rx[1] and seed_rphi[1] < 0.97 * model_rphi[1]
