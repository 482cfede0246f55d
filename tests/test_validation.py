"""Bad values are bad input: exit 2 (or 3 for an unplayable program) with one line naming the field,
the value and the range — never an internal error, a RuntimeWarning or a numpy repr on stderr."""
import numpy as np
import pytest

from trainer.cli import main
from trainer.config import make_config
from trainer.errors import ConfigError
from trainer.files.motion_file import save_program
from trainer.files.program import MotionProgram


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for n, name in ((2, "two"), (1, "one")):
        save_program(MotionProgram(t=np.arange(n) / 80.0, position=np.tile([0.0, 0.5, 1.3], (n, 1)),
                                   quaternion=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))), tmp_path / f"{name}.motion.json")
    from trainer.record.operators import make_operator

    hold = make_operator("hold")  # a reachable pose, held: the approach is most of its plan
    save_program(MotionProgram.from_poses(np.arange(3) / 80.0, [hold.pose(0.0)] * 3), tmp_path / "hold.motion.json")
    (tmp_path / "far.csv").write_text("t,x,y,z,qx,qy,qz,qw\n0,5,5,5,0,0,0,1\n1,5,5,5.1,0,0,0,1\n")
    (tmp_path / "huge.csv").write_text("t,x,y,z,qx,qy,qz,qw\n0,1e308,0,0,0,0,0,1\n1,1e308,0,0,0,0,0,1\n")
    return tmp_path


REC = ["record", "--operator", "hold", "--duration", "0.1"]


@pytest.mark.parametrize("argv,code,words", [
    (REC + ["--set", "sim.dt=1e-9"], 2, ["sim.dt", "1e-09", "[1e-05, 0.01]"]),
    (REC + ["--set", "sim.dt=0"], 2, ["sim.dt", "outside"]),
    (REC + ["--set", "sim.dt=-0.001"], 2, ["sim.dt", "-0.001"]),
    (REC + ["--set", "sim.seed=-1"], 2, ["sim.seed", "-1", "outside"]),
    (REC + ["--set", "sim.control_period=0.0047"], 2, ["sim.control_period", "whole number"]),
    (REC + ["--set", "sim.record_rate_hz=5000"], 2, ["sim.record_rate_hz", "above the physics rate"]),
    (REC + ["--set", "hydraulics.beta=1e308"], 2, ["hydraulics.beta", "1e+308", "outside"]),
    (REC + ["--set", "hydraulics.beta=1e-300"], 2, ["hydraulics.beta", "outside"]),
    (REC + ["--set", "sensor.leakage=1e308"], 2, ["sensor.leakage", "outside"]),
    (REC + ["--set", "arm.home=3,3,3,3,3"], 2, ["arm.home", "joint 1 = 3 rad", "joint limits"]),
    (["record", "--operator", "far.csv", "--duration", "0.1"], 2, ["first pose cannot be reached"]),
    (["record", "--operator", "huge.csv", "--duration", "0.1"], 2, ["first pose cannot be reached"]),
    (REC + ["--fault", "pressure-sensor-bias@0.05:servo=2,bias=nan"], 2, ["bias", "finite"]),
    (["record", "--duration", "1e9"], 2, ["--duration", "a week", "1e+09"]),
    (["record", "--duration", "600000", "--rate", "1000"], 2, ["600000000 samples", "at most"]),
    (["step", "--duration", "1e7"], 2, ["--duration", "a week"]),
    (["step", "--duration", "1e-9", "--plot", "s.png"], 2, ["shorter than one control period"]),
    (["record", "--duration", "1e-9", "--out", "r.motion.json"], 2, ["shorter than one control period"]),
    (["step", "--plot", "x.json"], 2, ["--plot x.json", "not an image"]),
    (["step", "--seed", "-1"], 2, ["--seed -1", "sim.seed = -1", "outside"]),
    (["sweep", "--seed", "-1", "--grid", "duration=0.02"], 2, ["--seed must be >= 0"]),
    (["playback", "one.motion.json"], 3, ["one.motion.json", "1 sample(s)", "at least 2"]),
    (["playback", "two.motion.json", "--time-factor", "2"], 2, ["--time-factor 2", "--timing scaled"]),
    (["playback", "hold.motion.json", "--velocity-scale", "1e-9"], 3, ["more than a week", "velocity_scale 1e-09"]),
    (["playback", "hold.motion.json", "--timing", "scaled", "--time-factor", "1e12"], 3,
     ["more than a week", "time_factor 1e+12"]),
])
def test_bad_values_are_one_line_and_the_right_exit(folder, capsys, argv, code, words):
    got = main(argv)
    out, err = capsys.readouterr()
    assert got == code, (got, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    for bad in ("internal error", "Warning", "np.float", "Traceback", ".tmp"):
        assert bad not in err


def test_cross_section_order_of_sim_overrides():
    cfg = make_config(["sim.dt=0.0005", "sim.control_period=0.005"])
    assert cfg.sim.dt == 0.0005
    with pytest.raises(ConfigError, match="outside"):
        make_config(["analysis.omega0=1e9"])
    make_config(["sensor.noise_std=0", "hydraulics.pressure_noise_std=0"])  # zero where a model allows it
