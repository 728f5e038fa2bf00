"""Recipes: one YAML file per shipped model, whose phases run in order in one `motiongen train`.

    data: {path: ${MOTIONGEN_DATA}/humanact12, length: 60}
    model: {name: a2m, decoder: gcn}
    train: {steps: 20000, lr: 1.0e-3, out_dir: runs/a2m_humanact12}
    phases:                       # optional; without it the file is one run
      - name: stage1              # phase 1: the sections above, plus what it sets
      - name: stage2              # phase 2: phase 1's config, plus what it sets ...
        model: {kl_weight: 1.0e-3}
        train: {steps: 6000, lr: 2.0e-4, seed: 1}

Each phase's config is the one before it with the phase's own keys merged in, so a recipe reads
like the history of changes it records; command-line overrides apply to every phase. Phase k
runs in `OUT/NN_name/` and starts from phase k-1's weights (fresh optimiser and schedule: its
`train.init_from` is filled in). The run folder's `recipe.json` lists the phases, so a killed
recipe continues with `motiongen train --config FILE` or `--resume OUT`: finished phases are
skipped, a partial one resumes exactly, the rest run.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from motiongen.checkpoint import phase_folder
from motiongen.config import load_yaml, merge, parse_overrides
from motiongen.errors import MotionGenError
from motiongen.models.registry import model_configs
from motiongen.training.config import RunConfig, build_run_config

RECIPE_FILE = "recipe.json"


@dataclass
class Phase:
    name: str
    config: RunConfig  # its train.out_dir is the phase's own folder


def phases_from_raw(raw: dict, overrides: list[str], where: str) -> list[Phase]:
    """The phases of a recipe mapping (with or without `phases:`), each as a full run config."""
    raw = dict(raw)
    steps = raw.pop("phases", None)
    extra = parse_overrides(overrides)
    if steps is None:
        return [Phase("run", build_run_config(merge(raw, extra), model_configs()))]
    if not isinstance(steps, list) or not steps:
        raise MotionGenError(f"{where}: `phases` must be a non-empty list of mappings with a name")
    phases, current, names = [], raw, set()
    for i, step in enumerate(steps):
        if not isinstance(step, dict) or not isinstance(step.get("name"), str) or not step["name"]:
            raise MotionGenError(f"{where}: phase {i + 1} must be a mapping with a `name`")
        step = dict(step)
        name = step.pop("name")
        if name in names or not name.replace("_", "").replace("-", "").isalnum():
            raise MotionGenError(f"{where}: phase name {name!r} is repeated or not a plain word")
        names.add(name)
        current = merge(current, step)
        cfg = build_run_config(merge(current, extra), model_configs())
        root = cfg.train.out_dir
        cfg.train.out_dir = str(phase_folder(root, i, name))
        if i > 0 and not step.get("train", {}).get("init_from"):
            cfg.train.init_from = phases[-1].config.train.out_dir
        phases.append(Phase(name, cfg))
    return phases


def load_recipe(path: str | Path, overrides: list[str] = ()) -> list[Phase]:
    """A recipe (or a plain config: one phase) with `section.key=value` overrides on every phase."""
    return phases_from_raw(load_yaml(path), list(overrides), str(path))


def recipe_root(phases: list[Phase]) -> Path | None:
    """The run folder of a multi-phase recipe (the folder holding its phase folders), else None."""
    return Path(phases[0].config.train.out_dir).parent if len(phases) > 1 or phases[0].name != "run" else None


def write_recipe(phases: list[Phase], source: str) -> None:
    root = recipe_root(phases)
    if root is None:
        return
    root.mkdir(parents=True, exist_ok=True)
    record = {"source": source, "phases": [{"name": p.name, "run": p.config.to_dict()} for p in phases]}
    (root / RECIPE_FILE).write_text(json.dumps(record, indent=1))


def read_recipe(run_dir: str | Path, overrides: list[str] = ()) -> list[Phase]:
    """The phases a recipe run recorded in its folder, with overrides on every phase."""
    f = Path(run_dir) / RECIPE_FILE
    try:
        record = json.loads(f.read_text())
        runs = [(p["name"], p["run"]) for p in record["phases"]]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise MotionGenError(f"{f}: not a readable recipe record ({e})") from None
    extra = parse_overrides(list(overrides))
    out = []
    for name, run in runs:
        cfg = build_run_config(merge(run, extra), model_configs())
        cfg.train.out_dir, cfg.train.init_from = run["train"]["out_dir"], run["train"]["init_from"]
        out.append(Phase(name, cfg))
    return out
