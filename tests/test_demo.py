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
