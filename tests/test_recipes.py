"""Recipes: each shipped weight file is reproduced by one recipe, whose phases run in one command."""

import dataclasses
import json
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from conftest import KillAfter
from motiongen.api import load_pretrained
from motiongen.checkpoint import PRETRAINED
from motiongen.cli import main
from motiongen.errors import MotionGenError
from motiongen.models import model_configs
from motiongen.training.config import DataConfig, TrainConfig
from motiongen.training.recipe import load_recipe
from motiongen.training.run import train_phases

ROOT = Path(__file__).resolve().parent.parent
CONFIGS, TINY = ROOT / "configs", ROOT / "configs" / "tiny"
DERIVED = {"out_dir", "init_from"}  # where a run lives and what it starts from: the recipe fills them in


def _recorded_runs(shipped: str) -> list[tuple[int, dict]]:
    """(steps, run config) of every run behind a shipped checkpoint, first run first."""
    meta = json.loads((PRETRAINED / shipped / "config.json").read_text())
    runs = []
    while meta:
        runs.append((None if meta.get("fitted") else meta["step"], meta["run"]))  # a fitted model takes no steps
        meta = meta.get("parent")
    return runs[::-1]


# every shipped weight file, and the recipe that reproduces it
SHIPPED = {
    "humanact12": "a2m_humanact12",
    "cmu": "a2m_cmu",
    "evaluator_humanact12": "evaluator_humanact12",
    "evaluator_humanact12_seed1": "evaluator_humanact12_seed1",
    "evaluator_humanact12_seed2": "evaluator_humanact12_seed2",
    "evaluator_cmu": "evaluator_cmu",
    "glocal_humanact12": "glocal_humanact12",
    "glocal_cmu": "glocal_cmu",
    "gpdm_humanact12": "gpdm_humanact12",
    "gpdm_cmu": "gpdm_cmu",
    "gpdm_weizmann": "gpdm_weizmann",
    "video_weizmann": "video_weizmann",
    "video_weizmann_limb": "video_weizmann_limb",
    "flow_humanact12": "flow_humanact12",
    "posenet_weizmann": "posenet_weizmann",
    "posenet_weizmann_all": "posenet_weizmann_all",
    "videoaction_weizmann": "videoaction_weizmann",
    "flow_cmu": "flow_cmu",
    "flow_humanact12_1step": "flow_humanact12_1step",
}


@pytest.mark.parametrize("shipped, recipe", sorted(SHIPPED.items()))
def test_recipe_resolves_to_the_configs_the_shipped_weights_record(recipe, shipped):
    phases, runs = load_recipe(CONFIGS / f"{recipe}.yaml"), _recorded_runs(shipped)
    start = phases[0].config.train.init_from
    if start and (PRETRAINED / start).is_dir():  # it starts from another shipped model, whose runs come first
        assert runs[: -len(phases)] == _recorded_runs(start)
        runs = runs[-len(phases) :]
    assert len(phases) == len(runs)
    for i, (phase, (steps, run)) in enumerate(zip(phases, runs)):
        got = json.loads(json.dumps(phase.config.to_dict()))
        assert steps is None or phase.config.train.steps == steps
        classes = {"data": DataConfig, "model": model_configs()[run["model"]["name"]], "train": TrainConfig}
        for section, cls in classes.items():
            # a key an older run did not record had the default it has now
            defaults = json.loads(json.dumps(dataclasses.asdict(cls())))
            for key in set(got[section]) - (DERIVED if section == "train" else set()):
                want = run[section].get(key, defaults[key])
                assert got[section][key] == want, f"phase {i + 1} {phase.name}: {section}.{key}"
        if i > 0:
            assert phase.config.train.init_from == phases[i - 1].config.train.out_dir


def test_configs_holds_only_recipes():
    """One recipe per shipped model, plus tiny/ for tests; experiments live in docs/experiments.md."""
    assert sorted(p.stem for p in CONFIGS.glob("*.yaml")) == sorted(SHIPPED.values())
    assert sorted(p.name for p in PRETRAINED.iterdir() if p.is_dir()) == sorted(SHIPPED)


@pytest.mark.parametrize("path", sorted(CONFIGS.rglob("*.yaml")), ids=lambda p: p.name)
def test_every_config_resolves(path):
    for phase in load_recipe(path):
        assert phase.config.train.steps > 0 and phase.config.model.name in model_configs()


def _weights(folder):
    return load_file(str(Path(folder) / "checkpoint" / "model.safetensors"))


def test_tiny_recipe_runs_its_phases_and_resumes_at_any_phase(tmp_path, humanact12_dir, capsys):
    recipe = TINY / "a2m_phases.yaml"

    def phases(out):
        return load_recipe(recipe, [f"data.path={humanact12_dir}", f"train.out_dir={out}"])

    train_phases(phases(tmp_path / "ref"), "ref", quiet=True)  # straight through
    run = tmp_path / "run"
    train_phases(phases(run), "run", until="first", quiet=True)
    assert (run / "01_first" / "checkpoint").is_dir() and not (run / "02_second").exists()
    with pytest.raises(KeyboardInterrupt):  # killed in phase 2, after its step-3 checkpoint
        train_phases(phases(run), "run", quiet=True, extra_hooks=[KillAfter(3)])
    before = (run / "01_first" / "checkpoint" / "model.safetensors").stat().st_mtime_ns
    assert main(["train", "--resume", str(run)]) == 0  # phase 1 skipped, phase 2 resumed
    assert (run / "01_first" / "checkpoint" / "model.safetensors").stat().st_mtime_ns == before
    for p in ("01_first", "02_second"):
        a, b = _weights(tmp_path / "ref" / p), _weights(run / p)
        assert all(torch.allclose(a[k], b[k], atol=1e-6) for k in a), p
    meta = json.loads((run / "02_second" / "checkpoint" / "config.json").read_text())
    assert meta["step"] == 4 and meta["run"]["model"]["kl_weight"] == 1e-3 and meta["run"]["train"]["seed"] == 1
    assert meta["parent"]["checkpoint"] == str(run / "01_first") and meta["parent"]["step"] == 6
    # the run folder stands for its last phase
    assert load_pretrained(run).meta["run"] == meta["run"]
    capsys.readouterr()
    args = ["train", "--config", str(recipe), f"data.path={humanact12_dir}", f"train.out_dir={run}"]
    assert main(args) == 0 and "nothing to train" in capsys.readouterr().out


def test_recipe_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    for text, match in [
        ("base: bad.yaml\n", "refers back to itself"),
        ("model: {name: a2m}\nphases: []\n", "non-empty list"),
        ("model: {name: a2m}\nphases: [{train: {steps: 2}}]\n", "with a `name`"),
        ("model: {name: a2m}\nphases: [{name: a}, {name: a}]\n", "repeated"),
        ("model: {name: a2m}\nphases: [{name: a, train: {stepz: 2}}]\n", "unknown key"),
        ("?\n", "unknown section"),  # a YAML key that is null (found by bench/fuzz.py)
        ("model: {name: a2m, ? : 1}\n", "unknown key"),
    ]:
        bad.write_text(text)
        with pytest.raises(MotionGenError, match=match):
            load_recipe(bad)
    with pytest.raises(MotionGenError, match="no phase 'third'"):
        train_phases(load_recipe(TINY / "a2m_phases.yaml"), "tiny", until="third")
