import pytest

from motiongen.cli import main


@pytest.mark.slow
def test_demo_writes_page_and_files(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "demo")]) == 0
    d = tmp_path / "demo"
    for f in ("index.html", "grid.gif", "grid.mp4", "filmstrip.png", "samples.npz", "viewer.html"):
        assert (d / f).stat().st_size > 500, f
    assert len(list((d / "bvh").glob("*.bvh"))) == 12
    page = (d / "index.html").read_text()
    assert "grid.gif" in page and "bvh/011_throw.bvh" in page and 'href="viewer.html"' in page
    assert "demo written to" in capsys.readouterr().out


def test_sample_cli_rejects_unknown_action(capsys, tmp_path):
    assert main(["sample", "--action", "fly", "--out", str(tmp_path / "x.npz")]) == 1
    assert "unknown action 'fly'" in capsys.readouterr().err


def test_demo_of_a_model_with_a_text_option(tmp_path, humanact12_dir):
    """A model whose sampling options include text (flow's `ends`, gpdm's `sampler`) makes its page;
    a bad option is refused before any work."""
    from pathlib import Path

    from motiongen.demo import make_demo
    from motiongen.errors import MotionGenError
    from motiongen.training.run import resolve_config, train

    tiny = Path(__file__).resolve().parent.parent / "configs" / "tiny" / "flow.yaml"
    train(resolve_config(str(tiny), [f"data.path={humanact12_dir}", f"train.out_dir={tmp_path / 'run'}"], None),
          quiet=True)  # fmt: skip
    with pytest.raises(MotionGenError, match="ends"):
        make_demo(tmp_path / "bad", checkpoint=str(tmp_path / "run"), long_checkpoint=None, ends="maybe")
    assert not (tmp_path / "bad").exists()
    page = make_demo(tmp_path / "demo", checkpoint=str(tmp_path / "run"), length=8, long_checkpoint=None, ends="data")
    assert "ends data" in page.read_text()
