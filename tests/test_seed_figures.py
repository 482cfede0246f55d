"""``reproduce --figures``: the seed's figures drawn from the models as PNG."""
import os

import pytest

from trainer.cli import main
from trainer.config import make_config
from trainer.studies import seed_figures

PNG = b"\x89PNG\r\n\x1a\n"


def test_the_sensor_and_actuator_figures_are_drawn(tmp_path):
    cfg = make_config()
    paths = [seed_figures.fig_a3_1(cfg, str(tmp_path)), seed_figures.table_a5_6(cfg, str(tmp_path)),
             *seed_figures.inversion_error_figures(cfg, str(tmp_path))]
    for p in paths:
        with open(p, "rb") as fh:
            assert fh.read(8) == PNG, p
    names = {p.rsplit("/", 1)[-1] for p in paths}
    assert names <= set(seed_figures.FIGURE_FILES)


def test_figures_refuse_a_file_and_existing_pictures(tmp_path, capsys):
    f = tmp_path / "not_a_dir"
    f.write_text("x")
    assert main(["reproduce", "--figures", str(f)]) == 2
    (tmp_path / "figs").mkdir()
    (tmp_path / "figs" / seed_figures.FIGURE_FILES[0]).write_bytes(b"mine")
    assert main(["reproduce", "--figures", str(tmp_path / "figs")]) == 2
    assert (tmp_path / "figs" / seed_figures.FIGURE_FILES[0]).read_bytes() == b"mine"
    assert "exists" in capsys.readouterr().err
    # as every output folder (trainer.files.outputs): a name, in a folder that exists
    assert main(["reproduce", "--figures", ""]) == 2
    assert "empty folder name" in capsys.readouterr().err
    assert main(["reproduce", "--figures", str(tmp_path / "no" / "figs")]) == 2
    assert "does not exist" in capsys.readouterr().err and not (tmp_path / "no").exists()


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("FIGURES_FULL") != "1", reason="draws every figure (~30 s alone): FIGURES_FULL=1")
def test_every_figure_comes_from_one_command(tmp_path):
    assert main(["reproduce", "--figures", str(tmp_path / "figs")]) == 0
    for name in seed_figures.FIGURE_FILES:
        assert (tmp_path / "figs" / name).read_bytes()[:8] == PNG, name
