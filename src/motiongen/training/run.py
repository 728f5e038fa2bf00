"""`motiongen train`: recipe -> phases; each phase: config -> dataset -> model -> the one Trainer
(or the model's own `fit(dataset)`), with resume and torchrun."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

import torch
import torch.distributed as dist

from motiongen.checkpoint import load_trainer_state, load_weights, named_modules, read_meta, save_checkpoint
from motiongen.data import load_dataset
from motiongen.data.dataset import MotionDataset
from motiongen.errors import MotionGenError
from motiongen.models.base import MotionGenerator
from motiongen.models.registry import build_model
from motiongen.training.config import RunConfig
from motiongen.training.recipe import (
    RECIPE_FILE,
    Phase,
    load_recipe,
    phases_from_raw,
    read_recipe,
    recipe_root,
    write_recipe,
)
from motiongen.training.trainer import CheckpointHook, EvalHook, ProgressHook, RefitHook, Trainer, setup_distributed


def resolve_config(config: str | None, overrides: list[str], resume: str | None) -> RunConfig:
    """The run config of a one-phase run: the resumed run's own config (or a YAML file), then the overrides."""
    phases = resolve_phases(config, overrides, resume)
    if len(phases) != 1:
        raise MotionGenError(f"{config or resume}: a recipe of {len(phases)} phases, not one run config")
    return phases[0].config


def resolve_phases(config: str | None, overrides: list[str], resume: str | None) -> list[Phase]:
    """The phases to run: a recipe's (or a plain config's one), or those of the run being resumed."""
    if resume:
        if (Path(resume) / RECIPE_FILE).exists():
            return read_recipe(resume, overrides)
        raw = read_meta(resume)["run"]  # the run's folder or its checkpoint/ folder
        run_dir = Path(resume).parent if Path(resume).name == "checkpoint" else Path(resume)
        raw["train"]["out_dir"] = str(run_dir)
        return phases_from_raw(raw, overrides, str(resume))
    if config:
        if Path(config).is_dir():
            raise MotionGenError(f"{config}: --config takes a YAML file, not a folder")
        return load_recipe(config, overrides)
    raise MotionGenError("give --config FILE.yaml (or --resume DIR)")


def data_facts(ds: MotionDataset, cfg: RunConfig) -> dict:
    """What config.json records about the data, and what models are sized from: the dataset's own
    facts, and how this run prepared it."""
    return {**ds.facts(), "scale": cfg.data.scale, "length": cfg.data.length}


def expand_path(path: str) -> str:
    out = os.path.expandvars(path)
    if "$" in out:
        raise MotionGenError(f"data.path {path!r}: set MOTIONGEN_DATA or pass data.path=FOLDER")
    return out


def warm_start(model: torch.nn.Module, init_from: str, facts: dict, reinit: tuple[str, ...] = ()) -> dict:
    """Load another checkpoint's weights into `model` (same model config, same data layout):
    training continues from them with a fresh optimiser and schedule, e.g. in a later session.
    The modules named in `reinit` keep their fresh weights (seeded by train.seed) instead.
    Returns what config.json records as `parent`: that checkpoint's run config, step and parent."""
    other = read_meta(init_from)
    for key in ("num_joints", "action_names", "skeleton"):
        if other["data"].get(key) != facts[key]:
            raise MotionGenError(
                f"train.init_from {init_from}: trained on other {key.replace('_', ' ')} than this data"
            )
    load_weights(model, init_from, keep=reinit)
    parent = {"checkpoint": str(init_from), "step": other.get("step"), "run": other["run"]}
    if "parent" in other:
        parent["parent"] = other["parent"]
    return parent


def freeze(model: torch.nn.Module, names: tuple[str, ...]) -> None:
    """train.freeze: the named modules' parameters get no gradient, so no step changes them."""
    for module in named_modules(model, names, "train.freeze").values():
        module.requires_grad_(False)


EVAL_METRICS = ("fid", "accuracy", "diversity", "multimodality")


def protocol_eval(cfg: RunConfig, ds: MotionDataset, meta: dict) -> Callable[[torch.nn.Module, int], dict]:
    """The periodic evaluation: one replication of the protocol (PROTOCOL §3-§4, no MMD) of the
    model being trained against the training data, seeded by the step. A progress signal for
    choosing when to stop, not a result to report (that is `motiongen evaluate`, 20 replications)."""
    from motiongen.metrics.protocol import ModelSource, evaluate, evaluator_for
    from motiongen.models.base import sample_motions

    if not cfg.train.eval_evaluator:
        raise MotionGenError("train.eval_every needs train.eval_evaluator (humanact12, cmu, or a folder)")
    ev = evaluator_for(ds, cfg.train.eval_evaluator)
    scale = meta["data"]["scale"]

    def run(model: torch.nn.Module, step: int) -> dict:
        src = ModelSource("model", lambda labels, length, seed: sample_motions(model, labels, length, seed, scale))
        rows = evaluate(ds, ev, [src], reps=1, seed=step, with_mmd=False, progress=False)
        return {k: round(v, 4) for k, (v, _) in rows[1].summary().items() if k in EVAL_METRICS}

    return run


def train(
    cfg: RunConfig,
    resume: str | None = None,
    dataset: MotionDataset | None = None,
    quiet: bool = False,
    extra_hooks: list | None = None,
) -> Trainer | torch.nn.Module:
    """One run (one phase): the trainer after its last step, or a fitted model's own result."""
    check_run_folders([Phase("run", cfg)])
    device = setup_distributed() if cfg.train.device in ("auto", "cuda") else "cpu"
    if cfg.train.threads:
        torch.set_num_threads(cfg.train.threads)
    ds = dataset or load_dataset(expand_path(cfg.data.path), cfg.data.format, split=cfg.data.split)
    facts = data_facts(ds, cfg)
    torch.manual_seed(cfg.train.seed)  # the initial weights
    model = build_model(cfg.model, facts)
    meta = {"run": cfg.to_dict(), "data": facts}  # facts carry the label names and the skeleton
    if resume:  # a resumed warm start keeps its lineage
        parent = read_meta(resume).get("parent")
    else:
        parent = warm_start(model, cfg.train.init_from, facts, tuple(cfg.train.reinit)) if cfg.train.init_from else None
    if parent:
        meta["parent"] = parent
    freeze(model, tuple(cfg.train.freeze))
    out = Path(cfg.train.out_dir)
    if getattr(model, "train_step", None) is None:  # fitted in closed form or by L-BFGS: no loop
        model.fit(ds)
        save_checkpoint(out / "checkpoint", model, {**meta, "step": 0, "fitted": True})
        return model
    model = model.to(device)
    d = cfg.data
    clips = {"clip_frames": model.clip_frames} if hasattr(model, "clip_frames") else {}  # a video classifier's windows
    if getattr(model, "sequence", 0):  # a video GAN's clip for its GP smoothness term
        clips["sequence"] = model.sequence
    if getattr(model, "wants_background", False):  # a video GAN's learned plate: each pair's clip median
        clips["background"] = True
    if d.inner_starts:  # motion windows only (a video batcher takes no such option)
        clips["inner_starts"] = d.inner_starts
    batcher = ds.batcher(d.length, d.scale, d.mirror, cfg.train.seed, device, d.pad_mask, d.chain_clips, d.chain_blend,
                         **clips)  # fmt: skip
    if not dist.is_initialized() or dist.get_rank() == 0:
        out.mkdir(parents=True, exist_ok=True)
    hooks = [CheckpointHook(cfg.train.ckpt_every)]
    if not quiet:
        hooks.insert(0, ProgressHook(cfg.train.log_every, out / "log.jsonl"))
    if cfg.train.eval_every:
        if not isinstance(model, MotionGenerator):
            raise MotionGenError(f"train.eval_every: model {cfg.model.name!r} does not generate motions")
        hooks.append(EvalHook(cfg.train.eval_every, protocol_eval(cfg, ds, meta), out / "eval.jsonl"))
    if hasattr(model, "refit_steps"):  # Algorithm 1 of the video GAN: its GPDM refitted between rounds
        hooks.append(RefitHook(model.refit_steps(cfg.train.steps), lambda step: model.refit(ds)))
    if hasattr(model, "critic_steps"):  # the video GAN's critic, fine-tuned on generated frames
        hooks.append(RefitHook(model.critic_steps(cfg.train.steps), lambda step: model.refresh_critic(ds, step),
                               out / "critic_refresh.jsonl"))  # fmt: skip
    trainer = Trainer(model, cfg.train, batcher, meta, hooks + list(extra_hooks or []))
    if resume:
        load_weights(model, resume)
        trainer.load_state_dict(load_trainer_state(resume))
        if trainer.step >= cfg.train.steps:
            raise MotionGenError(f"{resume}: already at step {trainer.step} of {cfg.train.steps}; raise train.steps")
    trainer.fit()
    if dist.is_initialized():  # leave the process group cleanly: gloo threads alive at exit abort the process
        dist.barrier()
        dist.destroy_process_group()
    return trainer


def _differences(old: dict, new: dict, keys=("model", "data")) -> list[str]:
    """`section.key old -> new` for each setting that makes a run another run (data.path aside:
    the same data lies in another folder on another machine; a key the older run did not record
    had its default then, which is no difference)."""
    out = []
    for sec in keys:
        a, b = old.get(sec) or {}, new.get(sec) or {}
        for k in sorted(set(a) & set(b)):
            if (sec, k) != ("data", "path") and a[k] != b[k]:
                out.append(f"{sec}.{k} {a.get(k)!r} there, {b.get(k)!r} here")
    return out


def check_run_folders(phases: list[Phase]) -> None:
    """Refuse, before any work, a run folder that holds another recipe's run: another list of
    phases in its recipe.json, or a phase checkpoint trained with another model or data config."""
    root = recipe_root(phases)
    hint = "give train.out_dir=NEW_FOLDER, or --resume the run that is there"
    if root is not None and (root / RECIPE_FILE).exists():
        old = read_recipe(root)
        if [p.name for p in old] != [p.name for p in phases]:
            raise MotionGenError(f"{root}: holds a recipe run with phases {', '.join(p.name for p in old)}, "
                                 f"not {', '.join(p.name for p in phases)}; {hint}")  # fmt: skip
    if root is None and (Path(phases[0].config.train.out_dir) / RECIPE_FILE).exists():
        raise MotionGenError(f"{phases[0].config.train.out_dir}: holds a recipe run, not this one-run config; {hint}")
    if root is not None and (root / "checkpoint" / "config.json").exists():
        raise MotionGenError(f"{root}: holds a one-run checkpoint, not this recipe's phases; {hint}")
    for phase in phases:
        ckpt = Path(phase.config.train.out_dir) / "checkpoint"
        if (ckpt / "config.json").exists():
            diff = _differences(read_meta(ckpt)["run"], phase.config.to_dict())
            if diff:
                raise MotionGenError(f"{ckpt.parent}: holds a run of another config ({'; '.join(diff[:3])}); {hint}")


def phase_state(cfg: RunConfig) -> str:
    """'done', 'partial' (a checkpoint to resume) or 'new', from the phase folder's checkpoint."""
    ckpt = Path(cfg.train.out_dir) / "checkpoint"
    if not (ckpt / "config.json").exists():
        return "new"
    meta = read_meta(ckpt)
    return "done" if meta.get("fitted") or meta.get("step", 0) >= cfg.train.steps else "partial"


def train_phases(
    phases: list[Phase],
    source: str,
    until: str | None = None,
    quiet: bool = False,
    dataset: MotionDataset | None = None,
    extra_hooks: list | None = None,
):
    """Run a recipe's phases in order (up to and including `until`): finished phases are skipped,
    a partial one resumes from its checkpoint. Returns the last phase's trainer (or fitted model)."""
    names = [p.name for p in phases]
    if until is not None and until not in names:
        raise MotionGenError(f"{source}: no phase {until!r} (phases: {', '.join(names)})")
    check_run_folders(phases)  # before anything is written: a folder of another run is never rewritten
    write_recipe(phases, source)  # all phases, so that --resume later runs the rest
    if until is not None:
        phases = phases[: names.index(until) + 1]
    result = None
    for i, phase in enumerate(phases):
        state = phase_state(phase.config)
        label = f"phase {i + 1}/{len(phases)} {phase.name!r}"
        if state == "done":
            if not quiet and len(phases) > 1:
                print(f"{label}: done, in {phase.config.train.out_dir}")
            continue
        if not quiet and len(phases) > 1:
            print(f"{label}: {'resuming' if state == 'partial' else 'training'} in {phase.config.train.out_dir}")
        resume = phase.config.train.out_dir if state == "partial" else None
        result = train(phase.config, resume=resume, quiet=quiet, dataset=dataset, extra_hooks=extra_hooks)
    return result
