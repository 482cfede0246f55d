"""Every writer of a motion file writes a sample_rate_hz its sample times agree with (issue 16):
the loader refuses any other, so each writer's output must load. The bag import and the
journal recovery are covered where they are tested (test_ros2_interop, test_journal)."""
import numpy as np
import pytest

from trainer.config import make_config
from trainer.files import motion_file as mf
from trainer.playback import plan_playback
from trainer.playback.run import playback_run
from trainer.playback.synthetic import zigzag_program
from trainer.record.operators import make_operator
from trainer.record.run import record_run


@pytest.mark.parametrize("rate", [80.0, 900.0])  # 900 Hz on 1 ms physics steps: intervals of 1 and 2 ms
def test_the_recorders_program_loads_at_its_rate(tmp_path, rate):
    res = record_run(make_config(), make_operator("step"), duration=0.4, rate_hz=rate)
    path = tmp_path / "r.motion.json"
    mf.save_program(res.program, path)  # a verified save: it reads the file back with the loader
    assert mf.load_program(path).sample_rate_hz == rate
    assert mf.rate_problem(res.program.t, rate) is None


@pytest.mark.parametrize("rate,duration", [(80.0, 0.02), (900.0, 0.004), (666.0, 0.004), (80.0, 0.1)])
def test_a_short_recording_saves_and_loads_at_its_rate(tmp_path, rate, duration):
    # two samples 13 ms apart at 80 Hz (found by the CLI fuzz: 'record --duration 0.02' was refused
    # by its own verified save and left in the journal)
    res = record_run(make_config(), make_operator("hold"), duration=duration, rate_hz=rate)
    path = tmp_path / "r.motion.json"
    mf.save_program(res.program, path)
    assert mf.load_program(path).sample_rate_hz == rate


def test_a_csv_import_with_jittered_stamps_saves_a_file_that_loads(tmp_path):
    rng = np.random.default_rng(3)
    t = np.arange(200) / 50.0 + rng.uniform(-0.002, 0.002, 200)
    rows = "\n".join(f"{x:.6f},0.1,0.2,1.2,0,0,0,1" for x in t)
    (tmp_path / "a.csv").write_text("t,x,y,z,qx,qy,qz,qw\n" + rows + "\n")
    p = mf.import_csv(tmp_path / "a.csv")
    mf.save_program(p, tmp_path / "a.motion.json")
    assert mf.load_program(tmp_path / "a.motion.json").sample_rate_hz == pytest.approx(50.0, rel=0.05)


def test_a_csv_import_with_a_rate_its_stamps_disagree_with_is_refused(tmp_path):
    (tmp_path / "a.csv").write_text("t,x,y,z,qx,qy,qz,qw\n" + "".join(f"{k / 10},0,0,1,0,0,0,1\n" for k in range(20)))
    with pytest.raises(mf.MotionFileError, match="sample_rate_hz: declares 80 Hz, but the sample times give 10 Hz"):
        mf.import_csv(tmp_path / "a.csv", sample_rate_hz=80.0)


def test_playbacks_executed_program_loads(tmp_path):
    cfg = make_config()
    prog = zigzag_program(1.0, 80.0, speed=0.3)
    run = playback_run(cfg, plan_playback(prog, arm=cfg.arm, hydraulics=cfg.hydraulics))
    path = tmp_path / "exe.motion.json"
    mf.save_program(run.program, path)
    assert mf.load_program(path).sample_rate_hz == run.program.sample_rate_hz
