"""`motiongen evaluate` end to end on synthetic data, with an evaluator written in the legacy format."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
import torch

from motiongen.checkpoint import resolve_checkpoint
from motiongen.cli import evaluate as cli_evaluate
from motiongen.cli import main
from motiongen.data import load_dataset, save_motions
from motiongen.metrics.evaluator import EvaluatorConfig, MotionEvaluator
from motiongen.skeleton import get_skeleton


@pytest.fixture
def setup(tmp_path, eval_dir):
    torch.manual_seed(0)
    ev = tmp_path / "ev.tar"
    net = MotionEvaluator(EvaluatorConfig(), 24, 12)
    torch.save({"model": net.state_dict(), "iteration": 1}, ev, _use_new_zipfile_serialization=False)
    ds = load_dataset(eval_dir)
    motion = np.stack([c[:30] for c in ds.clips])
    good = tmp_path / "good.npz"
    save_motions(good, motion, ds.actions, ds.action_names, ds.skeleton, ds.fps)
    return tmp_path, eval_dir, ev, ds, motion


def _run(data, ev, *extra):
    return main(["evaluate", "--data", str(data), "--evaluator", str(ev), "--reps", "2", "--quiet", *extra])


def test_evaluate_writes_table(setup, capsys):
    tmp, data, ev, ds, motion = setup
    assert _run(data, ev, "--samples", str(tmp / "good.npz"), "--out", str(tmp / "t")) == 0
    out = capsys.readouterr().out
    assert "| Real data |" in out and "| good |" in out and "FID ↓" in out and " ± " in out
    table = json.loads((tmp / "t.json").read_text())
    assert [r["name"] for r in table["rows"]] == ["Real data", "good"]
    assert len(table["rows"][1]["replications"]["fid"]) == 2
    assert (tmp / "t.md").read_text().count("|") > 20
    # per-class accuracy pools the replications: each class asked for 2 x its count
    good = table["rows"][1]
    assert list(good["class_accuracy"]) == list(ds.action_names)
    assert np.asarray(good["confusion"]).sum(1).tolist() == (2 * ds.class_counts()).tolist()
    assert np.isclose(np.trace(good["confusion"]) / np.sum(good["confusion"]), good["summary"]["accuracy"][0])
    assert "Per-class accuracy" in (tmp / "t.md").read_text()


def test_evaluate_takes_repeated_flags_and_names_rows_apart(setup, capsys):
    tmp, data, ev, ds, motion = setup
    (tmp / "b").mkdir()
    save_motions(tmp / "b" / "good.npz", motion[:, ::-1], ds.actions, ds.action_names, ds.skeleton, ds.fps)
    other = tmp / "other.npz"
    save_motions(other, motion, ds.actions, ds.action_names, ds.skeleton, ds.fps)
    args = ["--samples", str(tmp / "good.npz"), "--samples", str(tmp / "b" / "good.npz"), str(other)]
    assert _run(data, ev, *args, "--out", str(tmp / "t")) == 0
    names = [r["name"] for r in json.loads((tmp / "t.json").read_text())["rows"]]
    assert names == ["Real data", str(tmp / "good.npz"), str(tmp / "b" / "good.npz"), "other"]


@pytest.mark.parametrize(
    "problem,match",
    [
        ("joints", "expected 24"),
        ("nan", "NaN or Inf"),
        ("action", "outside the 12 action names"),
        ("few", "fewer than 2 motions"),
    ],
)
def test_evaluate_bad_samples(setup, capsys, problem, match):
    tmp, data, ev, ds, motion = setup
    f = tmp / "bad.npz"
    if problem == "joints":
        save_motions(f, np.zeros((len(ds), 30, 20, 3)), ds.actions, ds.action_names, get_skeleton("cmu20"), 20)
    elif problem == "nan":
        m = motion.copy()
        m[2, 5, 3, 1] = np.nan
        save_motions(f, motion, ds.actions, ds.action_names, ds.skeleton, ds.fps)  # motiongen never writes NaN:
        np.savez(f, **{**dict(np.load(f)), "motion": m})  # another program did
    elif problem == "action":
        save_motions(f, motion, np.full(len(ds), 12), ds.action_names + ["extra"], ds.skeleton, ds.fps)
        z = dict(np.load(f))
        z["action_names"] = np.array(ds.action_names)
        np.savez(f, **z)
    elif problem == "few":
        save_motions(f, motion[:4], ds.actions[:4], ds.action_names, ds.skeleton, ds.fps)
    assert _run(data, ev, "--samples", str(f)) == 1
    err = capsys.readouterr().err
    assert match in err and "bad.npz" in err and err.count("\n") == 1


def test_evaluate_bad_evaluator(setup, capsys):
    tmp, data, ev, ds, motion = setup
    bad = tmp / "bad_ev.tar"
    state = MotionEvaluator(EvaluatorConfig(), 24, 12).state_dict()
    state["linear1.weight"] = torch.zeros(30, 64)
    torch.save({"model": state}, bad, _use_new_zipfile_serialization=False)
    assert _run(data, bad, "--samples", str(tmp / "good.npz")) == 1
    assert "linear1.weight has shape (30, 64)" in capsys.readouterr().err
    # a generator's checkpoint is not an evaluator
    generator = resolve_checkpoint("humanact12")
    assert _run(data, generator, "--samples", str(tmp / "good.npz")) == 1
    assert "not an evaluator checkpoint (it holds model 'a2m')" in capsys.readouterr().err


def test_evaluator_train_then_evaluate_with_it(setup, capsys):
    tmp, data, ev, ds, motion = setup
    run = tmp / "my_eval"
    argv = [
        "evaluator",
        "train",
        "--data",
        str(data),
        "--out",
        str(run),
        "train.steps=3",
        "model.hidden=8",
        "train.threads=1",
    ]
    assert main(argv) == 0
    meta = json.loads((run / "checkpoint" / "config.json").read_text())
    assert meta["data"]["length"] == 60 and meta["run"]["model"]["name"] == "evaluator"
    assert _run(data, run, "--samples", str(tmp / "good.npz")) == 0
    assert "| good |" in capsys.readouterr().out


@pytest.fixture
def generator(setup):
    """A tiny generator trained through the CLI on the synthetic data: its run folder."""
    tmp, data = setup[0], setup[1]
    tiny = str(Path(__file__).parent.parent / "configs" / "tiny" / "a2m.yaml")
    assert main(["train", "--config", tiny, f"data.path={data}", f"train.out_dir={tmp / 'gen'}"]) == 0
    return tmp / "gen"


def test_evaluate_and_sample_take_a_temperature(setup, generator, capsys, monkeypatch):
    tmp, data, ev, ds, motion = setup
    # a dot in the --out prefix stays in the names
    assert _run(data, ev, "--checkpoint", str(generator), "--temperature", "0.5", "--out", str(tmp / "t0.5")) == 0
    assert (tmp / "t0.5.md").exists()
    table = json.loads((tmp / "t0.5.json").read_text())
    assert table["temperature"] == 0.5
    assert [r["name"] for r in table["rows"]] == ["Real data", "gen (temperature 0.5)"]
    capsys.readouterr()
    assert main(["sample", "--checkpoint", str(generator), "--temperature", "-1", "--out", str(tmp / "s.npz")]) != 0
    err = capsys.readouterr().err.strip()
    assert "temperature must be" in err and len(err.splitlines()) == 1
    # evaluate refuses it before it loads any data
    monkeypatch.setattr(cli_evaluate, "_load_eval_data", lambda args: pytest.fail("evaluate loaded the data"))
    assert _run(data, ev, "--checkpoint", str(generator), "--temperature", "nan", "--out", str(tmp / "bad")) != 0
    err = capsys.readouterr().err.strip()
    assert "temperature must be" in err and len(err.splitlines()) == 1 and not (tmp / "bad.json").exists()


def test_evaluate_uses_the_models_default_temperature(setup, generator):
    tmp, data, ev, ds, motion = setup
    cfg = generator / "checkpoint" / "config.json"
    meta = json.loads(cfg.read_text())
    meta["run"]["model"]["temperature"] = 0.5  # what training with model.temperature=0.5 records
    cfg.write_text(json.dumps(meta))
    assert _run(data, ev, "--checkpoint", str(generator), "--out", str(tmp / "own")) == 0
    own = json.loads((tmp / "own.json").read_text())
    assert [r["name"] for r in own["rows"]] == ["Real data", "gen (temperature 0.5)"]
    assert own["temperature"] is None and own["temperatures"] == {"gen (temperature 0.5)": 0.5}
    assert _run(data, ev, "--checkpoint", str(generator), "--temperature", "0.5", "--out", str(tmp / "given")) == 0
    given = json.loads((tmp / "given.json").read_text())
    assert given["rows"][1]["replications"] == own["rows"][1]["replications"]
    assert _run(data, ev, "--checkpoint", str(generator), "--temperature", "1", "--out", str(tmp / "one")) == 0
    one = json.loads((tmp / "one.json").read_text())
    assert [r["name"] for r in one["rows"]] == ["Real data", "gen"]
    assert one["rows"][1]["replications"] != own["rows"][1]["replications"]


def test_interpolate_writes_strip_and_animation(setup, generator):
    tmp, data, ev, ds, motion = setup
    argv = ["interpolate", "--checkpoint", str(generator), "--from", "walk", "--to", "sit", "--steps", "3"]
    assert main([*argv, "--length", "8", "--out", str(tmp / "w2s_v0.1")]) == 0
    for ext in ("npz", "gif", "png"):
        assert (tmp / f"w2s_v0.1.{ext}").stat().st_size > 0
    npz = np.load(tmp / "w2s_v0.1.npz")
    assert npz["motion"].shape[:2] == (3, 8)


def _results(path, seed, fid, name="model"):
    from motiongen.metrics.protocol import RowResult, write_results

    real, row = RowResult("Real data"), RowResult(name)
    for f in fid:
        real.add({"fid": 0.0, "accuracy": 1.0})
        row.add({"fid": f, "accuracy": 0.8})
    info = {"title": "t", "data": "/a/humanact12", "evaluator": "/x/ev", "reps": len(fid), "seed": seed}
    return write_results([real, row], path, info)[0]


def test_compare_prints_paired_differences(tmp_path, capsys):
    a = _results(tmp_path / "a", 0, [0.30, 0.20, 0.40], name="stage1")
    b = _results(tmp_path / "b", 0, [0.20, 0.15, 0.30], name="stage2")
    assert main(["compare", str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert "stage2 minus stage1" in out
    assert "| FID ↓ | 0.3000 | 0.2167 | -0.0833 ± " in out and "| 3 / 0 / 0 of 3 |" in out
    assert "| Accuracy ↑ | 0.8000 | 0.8000 | +0.0000 ± 0.0000 | 0 / 3 / 0 of 3 |" in out
    # rows by name, here the Real data row of the same file against the model's
    assert main(["compare", str(a), str(a), "--base-row", "Real data"]) == 0
    assert "| FID ↓ | 0.0000 | 0.3000 | +0.3000 ± " in capsys.readouterr().out


@pytest.mark.parametrize(
    "problem, match",
    [
        ("seed", "seed 1 differs from .*a.json's 0; the rows do not share replications"),
        ("reps", "reps 2 differs"),
        ("row", "no row 'nope' \\(rows: 'Real data', 'model'\\)"),
        ("corrupt", "b.json: not a results file"),
        ("missing", "b.json: no such file"),
        ("no replications", "b.json: row 'model' has no per-replication values"),
    ],
)
def test_compare_refuses_rows_that_are_not_paired(tmp_path, capsys, problem, match):
    a = _results(tmp_path / "a", 0, [0.3, 0.2, 0.4])
    b = tmp_path / "b.json"
    if problem in ("seed", "reps", "row"):
        _results(tmp_path / "b", 1 if problem == "seed" else 0, [0.3, 0.2] if problem == "reps" else [0.3, 0.2, 0.4])
    elif problem == "corrupt":
        b.write_text("{not json")
    elif problem == "no replications":
        data = json.loads(a.read_text())
        del data["rows"][-1]["replications"]  # a summary only, as a hand-made file might be
        b.write_text(json.dumps(data))
    extra = ["--row", "nope"] if problem == "row" else []
    assert main(["compare", str(a), str(b), *extra]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and re.search(match, err), err


def test_compare_windowed_results_window_by_window(tmp_path, capsys):
    from motiongen.metrics.protocol import RowResult

    def rec(name, fid):
        row = RowResult(name)
        for f in fid:
            row.add({"fid": f, "speed_cm": 1.0})
        return {"name": name, "summary": row.summary(), "replications": row.values}

    def windowed(path, rows):
        info = {"data": "/a/humanact12", "evaluator": "/x/ev", "reps": 2, "seed": 0, "window": 60, "length": 120}
        path.write_text(json.dumps({**info, "real": rec("Real data", [0, 0]), "rows": rows}))
        return str(path)

    a = windowed(tmp_path / "a.json", {"m": [rec("m", [1.0, 1.2]), rec("m", [2.0, 2.4])]})
    b = windowed(tmp_path / "b.json", {"m": [rec("m", [1.0, 1.0]), rec("m", [1.0, 1.4])]})
    assert main(["compare", a, b]) == 0
    out = capsys.readouterr().out
    assert "frames 0-60" in out and "frames 60-120" in out and "| FID ↓ | 2.2000 | 1.2000 | -1.0000 ± " in out
    assert "Speed (cm/frame)" in out
    assert main(["compare", a, b, "--window", "1"]) == 0 and "frames 0-60" not in capsys.readouterr().out
    assert main(["compare", a, b, "--window", "2"]) == 1
    assert "no window 2 (it has 2)" in capsys.readouterr().err
    flat = _results(tmp_path / "flat", 0, [0.3, 0.2])
    assert main(["compare", a, str(flat)]) == 1
    assert "one file is from `evaluate --windows`" in capsys.readouterr().err


def test_windowed_evaluation_of_long_samples(setup, generator, capsys):
    """`evaluate --windows`: consecutive windows of long samples, a table, JSON and a PNG plot."""
    tmp, data, ev, ds, motion = setup
    # the legacy evaluator's clip length for smpl24 is 60: 3 windows of 60 in 180-frame samples
    assert _run(data, ev, "--checkpoint", str(generator), "--windows", "--length", "180", "--no-mmd",
                "--out", str(tmp / "w")) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "| gen | 0–60 |" in out and "| gen | 120–180 |" in out and "Speed (cm/frame)" in out
    res = json.loads((tmp / "w.json").read_text())
    assert res["window"] == 60 and len(res["rows"]["gen"]) == 3 and len(res["real"]["replications"]["fid"]) == 2
    assert {"fid", "accuracy", "diversity", "speed_cm", "jitter"} <= set(res["rows"]["gen"][0]["summary"])
    assert (tmp / "w.png").stat().st_size > 10_000
    # a samples file must be long enough
    assert _run(data, ev, "--samples", str(tmp / "good.npz"), "--windows", "--length", "180") == 1
    assert "at least 180 frames" in capsys.readouterr().err
