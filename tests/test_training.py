import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from conftest import KillAfter
from motiongen.api import load_pretrained
from motiongen.checkpoint import save_checkpoint
from motiongen.errors import MotionGenError
from motiongen.models.registry import load_checkpoint
from motiongen.training.config import parse_overrides
from motiongen.training.run import resolve_config, train
from motiongen.training.steps import lr_factor

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "configs" / "tiny"


def _cfg(name, tmp, data_dir, *extra):
    return resolve_config(str(TINY / f"{name}.yaml"), [f"data.path={data_dir}", f"train.out_dir={tmp}", *extra], None)


def _weights(run_dir):
    return load_file(str(Path(run_dir) / "checkpoint" / "model.safetensors"))


@pytest.mark.parametrize("variant", [[], ["model.initial_pose_generator=true"], ["model.decoder=gcn"],
                                     ["model.initial_pose_generator=true", "model.decoder=gcn"]])  # fmt: skip
def test_a2m_variants_train_save_load_sample(tmp_path, humanact12_dir, variant):
    t = train(_cfg("a2m", tmp_path, humanact12_dir, *variant), quiet=True)
    assert np.isfinite([h["loss"] for h in t.history]).all()
    gen = load_pretrained(tmp_path)
    m1 = gen.sample(["walk", "sit"], num=2, length=10, seed=3)
    assert m1.shape == (4, 10, 24, 3)
    assert np.array_equal(m1, load_pretrained(tmp_path).sample(["walk", "sit"], num=2, length=10, seed=3))
    assert not np.array_equal(m1, gen.sample(["walk", "sit"], num=2, length=10, seed=4))
    meta = json.loads((tmp_path / "checkpoint" / "config.json").read_text())
    assert meta["data"]["action_names"][1] == "walk" and meta["version"] and meta["run"]["model"]["name"] == "a2m"
    # an initial pose is honoured as frame 1
    pose = np.random.default_rng(0).normal(size=(24, 3)).astype(np.float32)
    init = gen.sample_labels(np.array([0]), 5, 0, initial_pose=pose)
    assert np.allclose(init[0, 0], pose, atol=1e-6)


def test_sampling_temperature(tmp_path, humanact12_dir):
    train(_cfg("a2m", tmp_path, humanact12_dir, "model.initial_pose_generator=true"), quiet=True)
    gen = load_pretrained(tmp_path)
    labels = np.array([0, 1, 1])
    default = gen.sample_labels(labels, 8, seed=2)
    assert np.array_equal(default, gen.sample_labels(labels, 8, seed=2, temperature=1.0))
    assert not np.allclose(default, gen.sample_labels(labels, 8, seed=2, temperature=0.5))
    # temperature 0: every latent at the prior's mean, so the seed no longer matters
    assert np.allclose(gen.sample_labels(labels, 8, seed=2, temperature=0.0),
                       gen.sample_labels(labels, 8, seed=7, temperature=0.0), atol=1e-6)  # fmt: skip
    for bad in (-0.5, float("nan")):
        with pytest.raises(MotionGenError, match="temperature"):
            gen.sample_labels(labels, 8, seed=2, temperature=bad)


def test_default_temperature_from_the_config(tmp_path, humanact12_dir):
    """model.temperature is what sampling uses when no temperature is given; training ignores it."""
    t = train(_cfg("a2m", tmp_path / "a", humanact12_dir, "model.temperature=0.5"), quiet=True)
    t1 = train(_cfg("a2m", tmp_path / "b", humanact12_dir), quiet=True)
    assert [h["loss"] for h in t.history] == [h["loss"] for h in t1.history]
    gen, labels = load_pretrained(tmp_path / "a"), np.array([0, 1, 1])
    assert gen.temperature == 0.5 and load_pretrained(tmp_path / "b").temperature == 1.0
    default = gen.sample_labels(labels, 8, seed=2)
    assert np.array_equal(default, gen.sample_labels(labels, 8, seed=2, temperature=0.5))
    assert not np.allclose(default, gen.sample_labels(labels, 8, seed=2, temperature=1.0))
    assert np.array_equal(load_pretrained(tmp_path / "b").sample_labels(labels, 8, seed=2),
                          gen.sample_labels(labels, 8, seed=2, temperature=1.0))  # fmt: skip
    with pytest.raises(MotionGenError, match="model.temperature must be"):
        train(_cfg("a2m", tmp_path / "c", humanact12_dir, "model.temperature=-1"), quiet=True)


def test_velocity_loss_term(tmp_path, humanact12_dir):
    """model.velocity_weight adds GlocalNet's motion-flow term; 0 (the published loss) leaves it out."""
    t = train(_cfg("a2m", tmp_path, humanact12_dir, "model.velocity_weight=2.0"), quiet=True)
    assert all(h["velocity"] > 0 for h in t.history)
    model, batch = t.model, {"motion": torch.randn(3, 6, 24, 3), "action": torch.tensor([0, 1, 2])}
    torch.manual_seed(0)
    with_v = model(batch)
    model.config.velocity_weight = 0.0
    torch.manual_seed(0)
    without = model(batch)
    assert "velocity" not in without and torch.allclose(with_v["recon"], without["recon"])
    model.config.velocity_weight = 4.0
    torch.manual_seed(0)
    assert torch.allclose(model(batch)["velocity"], 2 * with_v["velocity"])


def test_lie_representation_trains_and_samples_rigid_skeletons(tmp_path, humanact12_dir):
    """Action2Motion's Lie-algebra variant: rotations + root, FK at generation, so bones are rigid."""
    lie = ["model.representation=lie", "model.decoder=gcn", "model.initial_pose_generator=true"]
    t = train(_cfg("a2m", tmp_path, humanact12_dir, *lie), quiet=True)
    assert np.isfinite([h["loss"] for h in t.history]).all()
    gen = load_pretrained(tmp_path)
    assert gen.model.pose_dim == 3 + 24 * 3
    m = gen.sample(["walk", "sit"], num=2, length=10, seed=3)
    assert m.shape == (4, 10, 24, 3) and np.isfinite(m).all()
    bones = np.stack([np.linalg.norm(m[..., c, :] - m[..., p, :], axis=-1) for p, c in gen.skeleton.bones], -1)
    assert np.allclose(bones, np.array(gen.skeleton.bone_lengths)[[c for _, c in gen.skeleton.bones]], atol=1e-5)
    # a pose on the skeleton survives encode -> decode, so an initial pose is honoured as frame 1
    clip = torch.as_tensor(np.load(next(humanact12_dir.glob("*.npy"))), dtype=torch.float32)[:5]
    pose = gen.model.decode(gen.model.encode(clip))
    assert torch.allclose(gen.model.decode(gen.model.encode(pose)), pose, atol=1e-5)
    init = gen.sample_labels(np.array([0]), 5, 0, initial_pose=pose[2].numpy())
    assert np.allclose(init[0, 0], pose[2].numpy(), atol=1e-5)


def test_periodic_evaluation_logs_protocol_metrics(tmp_path, humanact12_dir):
    """train.eval_every runs one protocol replication against the given evaluator and logs it."""
    from motiongen.metrics.evaluator import EvaluatorConfig, MotionEvaluator

    torch.manual_seed(0)
    ev = tmp_path / "ev.tar"
    torch.save(
        {"model": MotionEvaluator(EvaluatorConfig(), 24, 12).state_dict()}, ev, _use_new_zipfile_serialization=False
    )
    run = tmp_path / "run"
    train(_cfg("a2m", run, humanact12_dir, "train.eval_every=3", f"train.eval_evaluator={ev}"), quiet=True)
    lines = [json.loads(line) for line in (run / "eval.jsonl").read_text().splitlines()]
    assert [r["step"] for r in lines] == [3, 6]
    assert all(np.isfinite(r["fid"]) and 0 <= r["accuracy"] <= 1 and r["diversity"] > 0 for r in lines)
    assert lines[0]["fid"] != lines[1]["fid"]  # the model moved between the two evaluations
    with pytest.raises(MotionGenError, match="eval_evaluator"):
        train(_cfg("a2m", tmp_path / "r2", humanact12_dir, "train.eval_every=3"), quiet=True)


def test_resume_continues_exactly(tmp_path, humanact12_dir):
    full = train(_cfg("a2m", tmp_path / "full", humanact12_dir, "train.schedule=cosine"), quiet=True)
    with pytest.raises(KeyboardInterrupt):
        train(
            _cfg("a2m", tmp_path / "part", humanact12_dir, "train.schedule=cosine"),
            quiet=True,
            extra_hooks=[KillAfter(5)],
        )
    cfg = resolve_config(None, [], str(tmp_path / "part"))
    assert cfg.train.steps == 6 and cfg.train.out_dir == str(tmp_path / "part")
    # Ctrl-C keeps every finished step: the checkpoint is at step 5, not the last periodic one (3)
    assert json.loads((tmp_path / "part" / "checkpoint" / "config.json").read_text())["step"] == 5
    resumed = train(cfg, resume=str(tmp_path / "part"), quiet=True)
    assert [h["loss"] for h in resumed.history] == pytest.approx([h["loss"] for h in full.history], rel=1e-6, abs=1e-9)
    a, b = _weights(tmp_path / "full"), _weights(tmp_path / "part")
    assert all(torch.allclose(a[k], b[k], atol=1e-6) for k in a)


def test_linear_schedule_values():
    cfg = resolve_config(
        str(TINY / "a2m.yaml"), ["train.schedule=linear", "train.steps=10", "train.warmup_steps=0"], None
    )
    assert [lr_factor(cfg.train, s) for s in (0, 5, 8, 10)] == pytest.approx([1.0, 1.0, 0.4, 0.0])


def test_linear_resume_of_constant_run_is_exact(tmp_path, humanact12_dir):
    """schedule=linear is constant for the first half, so a constant run of N steps resumed as a
    linear run of 2N is the linear run of 2N (how a GAN's run is lengthened with its decay)."""
    sched = ["train.warmup_steps=0", "train.steps=6"]
    full = train(_cfg("a2m", tmp_path / "full", humanact12_dir, *sched, "train.schedule=linear"), quiet=True)
    train(_cfg("a2m", tmp_path / "part", humanact12_dir, "train.warmup_steps=0", "train.steps=3"), quiet=True)
    more = resolve_config(None, ["train.steps=6", "train.schedule=linear"], str(tmp_path / "part"))
    resumed = train(more, resume=str(tmp_path / "part"), quiet=True)
    assert [h["loss"] for h in resumed.history] == pytest.approx(
        [h["loss"] for h in full.history][-len(resumed.history) :], rel=1e-6, abs=1e-9
    )
    a, b = _weights(tmp_path / "full"), _weights(tmp_path / "part")
    assert all(torch.allclose(a[k], b[k], atol=1e-6) for k in a)


def test_init_from_continues_from_weights(tmp_path, humanact12_dir, cmu_dir):
    """train.init_from starts from another run's weights (fresh optimiser); other data is refused."""
    train(_cfg("a2m", tmp_path / "a", humanact12_dir), quiet=True)
    zero_lr = ["train.lr=0", "train.warmup_steps=0", f"train.init_from={tmp_path / 'a'}"]
    train(_cfg("a2m", tmp_path / "b", humanact12_dir, *zero_lr), quiet=True)
    a, b = _weights(tmp_path / "a"), _weights(tmp_path / "b")
    assert all(torch.equal(a[k], b[k]) for k in a)  # lr 0: the weights are exactly the loaded ones
    train(_cfg("a2m", tmp_path / "c", humanact12_dir, f"train.init_from={tmp_path / 'b'}"), quiet=True)
    meta_a, meta_c = (json.loads((tmp_path / x / "checkpoint" / "config.json").read_text()) for x in "ac")
    assert "parent" not in meta_a  # config.json carries the whole chain of warm starts
    assert meta_c["parent"]["run"]["train"]["lr"] == 0 and meta_c["parent"]["parent"]["run"] == meta_a["run"]
    assert meta_c["parent"]["parent"]["step"] == meta_a["step"]
    more = resolve_config(None, [f"train.steps={meta_c['step'] + 2}"], str(tmp_path / "c"))
    train(more, resume=str(tmp_path / "c"), quiet=True)  # a resumed warm start keeps its parent
    assert json.loads((tmp_path / "c" / "checkpoint" / "config.json").read_text())["parent"] == meta_c["parent"]
    with pytest.raises(MotionGenError, match="init_from.*other"):
        train(_cfg("a2m", tmp_path / "d", cmu_dir, f"train.init_from={tmp_path / 'a'}"), quiet=True)


def test_reinit_keeps_fresh_weights_for_named_modules(tmp_path, humanact12_dir):
    """train.reinit: those modules start from fresh weights (also ones the parent lacks), the rest
    from init_from's; a name the model lacks is refused."""
    train(_cfg("glocal", tmp_path / "a", humanact12_dir), quiet=True)
    fresh = ["train.lr=0", "train.warmup_steps=0", "train.seed=7", f"train.init_from={tmp_path / 'a'}"]
    more = [*fresh, "model.init_components=2", "train.reinit=[init_encoder,init_decoder,init_prior]"]
    train(_cfg("glocal", tmp_path / "b", humanact12_dir, *more), quiet=True)
    scratch = ["train.lr=0", "train.warmup_steps=0", "train.seed=7", "model.init_components=2"]
    train(_cfg("glocal", tmp_path / "c", humanact12_dir, *scratch), quiet=True)
    a, b, c = (_weights(tmp_path / x) for x in "abc")
    assert "init_prior.weight" in b and "init_prior.weight" not in a and set(b) == set(c)
    for k in b:  # lr 0: the named modules hold seed 7's initial weights, as a run from scratch starts
        assert torch.equal(b[k], c[k] if k.startswith("init_") else a[k])
    with pytest.raises(MotionGenError, match="reinit.*no module nope"):
        train(_cfg("glocal", tmp_path / "d", humanact12_dir, *fresh, "train.reinit=[nope]"), quiet=True)


def test_freeze_leaves_named_modules_untrained(tmp_path, humanact12_dir):
    """train.freeze: those modules keep init_from's weights exactly while the rest train."""
    train(_cfg("glocal", tmp_path / "a", humanact12_dir), quiet=True)
    more = [f"train.init_from={tmp_path / 'a'}", "train.freeze=[init_encoder,init_decoder]", "train.weight_decay=0.1"]
    train(_cfg("glocal", tmp_path / "b", humanact12_dir, *more), quiet=True)
    a, b = _weights(tmp_path / "a"), _weights(tmp_path / "b")
    assert all(torch.equal(a[k], b[k]) for k in a if k.startswith(("init_encoder.", "init_decoder.")))
    assert not all(torch.equal(a[k], b[k]) for k in a if k.startswith("dec_"))
    with pytest.raises(MotionGenError, match="freeze.*no module nope"):
        train(_cfg("glocal", tmp_path / "c", humanact12_dir, "train.freeze=[nope]"), quiet=True)


def test_same_seed_same_result_other_seed_differs(tmp_path, humanact12_dir):
    train(_cfg("a2m", tmp_path / "a", humanact12_dir), quiet=True)
    train(_cfg("a2m", tmp_path / "b", humanact12_dir), quiet=True)
    train(_cfg("a2m", tmp_path / "c", humanact12_dir, "train.seed=1"), quiet=True)
    a, b, c = (_weights(tmp_path / x) for x in "abc")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_optimiser_settings_come_from_the_config(tmp_path, humanact12_dir):
    trainer = train(_cfg("a2m", tmp_path, humanact12_dir, "train.eps=1e-10", "train.weight_decay=1e-5"), quiet=True)
    group = trainer.stepper.optimizer.param_groups[0]
    assert group["eps"] == 1e-10 and group["weight_decay"] == 1e-5


def test_config_errors(tmp_path, humanact12_dir):
    with pytest.raises(MotionGenError, match="unknown key.*hiden"):
        _cfg("a2m", tmp_path, humanact12_dir, "model.hiden=3")
    with pytest.raises(MotionGenError, match="not one of"):
        _cfg("a2m", tmp_path, humanact12_dir, "model.decoder=transformer")
    with pytest.raises(MotionGenError, match="not a valid int"):
        _cfg("a2m", tmp_path, humanact12_dir, "train.steps=many")
    with pytest.raises(MotionGenError, match="section.key"):
        parse_overrides(["steps=3"])
    assert _cfg("a2m", tmp_path, humanact12_dir, "train.lr=1e-3").train.lr == 1e-3


def test_checkpoint_files_are_readable_by_others(tmp_path):
    model = torch.nn.Linear(2, 2)
    ckpt = save_checkpoint(tmp_path / "checkpoint", model, {"run": {}}, {"step": 0})
    assert {f.name: f.stat().st_mode & 0o777 for f in ckpt.iterdir()} == {
        "config.json": 0o644,
        "model.safetensors": 0o644,
        "trainer_state.pt": 0o644,
    }


def test_checkpoint_with_wrong_weights_is_refused(tmp_path, humanact12_dir):
    train(_cfg("a2m", tmp_path, humanact12_dir), quiet=True)
    meta_file = tmp_path / "checkpoint" / "config.json"
    meta = json.loads(meta_file.read_text())
    meta["run"]["model"]["hidden"] = 32
    meta_file.write_text(json.dumps(meta))
    with pytest.raises(MotionGenError, match="weights do not fit the config"):
        load_checkpoint(tmp_path)


@pytest.mark.slow
def test_two_process_ddp_matches_one_process(tmp_path, humanact12_dir):
    """torchrun with 2 CPU processes (gloo) gives the weights of 1 process with the same global batch."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT / "src")}
    common = ["--config", str(TINY / "evaluator.yaml"), f"data.path={humanact12_dir}"]
    torchrun = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2"]
    for cmd, out in [([*torchrun, "-m", "motiongen"], "ddp"), ([sys.executable, "-m", "motiongen"], "one")]:
        r = subprocess.run([*cmd, "train", *common, f"train.out_dir={tmp_path / out}"],
                           env=env, capture_output=True, text=True, timeout=300)  # fmt: skip
        assert r.returncode == 0, f"{out} run failed:\n{r.stderr[-3000:]}"
    a, b = _weights(tmp_path / "ddp"), _weights(tmp_path / "one")
    assert all(torch.allclose(a[k], b[k], atol=1e-5) for k in a)
    logs = [json.loads(line) for line in (tmp_path / "ddp" / "log.jsonl").read_text().splitlines()]
    assert logs[-1]["step"] == 6  # only rank 0 logs


@pytest.mark.slow
def test_ctrl_c_saves_and_says_how_to_resume(tmp_path, humanact12_dir):
    """A real SIGINT in `motiongen train`: a checkpoint at the current step, one line saying how to
    resume, and --resume finishing the run."""
    import signal
    import time

    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    cmd = [sys.executable, "-m", "motiongen", "train", "--config", str(TINY / "a2m.yaml"), f"data.path={humanact12_dir}",
           f"train.out_dir={tmp_path}", "train.steps=100000", "train.ckpt_every=0"]  # fmt: skip
    errfile = tmp_path / "stderr.txt"
    with open(errfile, "w") as fh:  # a file, not a pipe: a full pipe would block the progress bar
        # a shell that runs this suite in the background has SIGINT ignored, and children inherit that
        restore = lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)
        p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=fh, preexec_fn=restore)
        log = tmp_path / "log.jsonl"
        t0 = time.time()
        while not (log.exists() and log.read_text().count("\n") >= 3) and time.time() - t0 < 120:
            time.sleep(0.2)
        p.send_signal(signal.SIGINT)
        p.wait(timeout=120)
    err = errfile.read_text()
    assert p.returncode == 130 and "Traceback" not in err
    assert "--resume" in err and "interrupted at step" in err
    step = json.loads((tmp_path / "checkpoint" / "config.json").read_text())["step"]
    assert step >= 6
    r = subprocess.run([sys.executable, "-m", "motiongen", "train", "--resume", str(tmp_path), f"train.steps={step + 2}"],
                       env=env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads((tmp_path / "checkpoint" / "config.json").read_text())["step"] == step + 2


def test_a_kill_between_the_checkpoint_renames_is_recovered(tmp_path, humanact12_dir):
    """save_checkpoint renames the old folder aside, then the new one in: a kill between the two
    leaves only `.checkpoint.old`, which loading puts back."""
    train(_cfg("a2m", tmp_path, humanact12_dir), quiet=True)
    before = load_pretrained(tmp_path).sample(["walk"], length=4, seed=0)
    os.replace(tmp_path / "checkpoint", tmp_path / ".checkpoint.old")
    assert np.array_equal(load_pretrained(tmp_path).sample(["walk"], length=4, seed=0), before)
    assert (tmp_path / "checkpoint" / "config.json").exists() and not (tmp_path / ".checkpoint.old").exists()


def test_ema_checkpoints_hold_the_average_and_resume_exactly(tmp_path, humanact12_dir):
    """With train.ema the checkpoint holds the moving average of the weights (not the last step's),
    the periodic evaluation and sampling use it, and a run stopped and resumed ends where an
    unstopped one does, average and raw weights both."""
    ema = ["train.ema=0.5", "train.schedule=cosine"]
    full = train(_cfg("a2m", tmp_path / "full", humanact12_dir, *ema), quiet=True)
    raw = full.model.state_dict()
    saved = _weights(tmp_path / "full")
    avg = dict(full.ema.module.named_parameters())
    assert all(torch.equal(saved[k], avg[k].detach()) for k in avg)
    assert any(not torch.allclose(saved[k], raw[k]) for k in avg)  # the average is not the last step
    assert full.sampled_model() is full.ema.module
    fresh = train(_cfg("flow", tmp_path / "flow", humanact12_dir, "train.ema=0.9"), quiet=True)
    stats = dict(fresh.model.named_buffers())  # set by the first batch, after the average was made
    assert all(torch.equal(b, stats[k]) for k, b in fresh.sampled_model().named_buffers())
    assert bool(fresh.sampled_model().stats_ready)
    with pytest.raises(KeyboardInterrupt):
        train(_cfg("a2m", tmp_path / "part", humanact12_dir, *ema), quiet=True, extra_hooks=[KillAfter(3)])
    resumed = train(resolve_config(None, [], str(tmp_path / "part")), resume=str(tmp_path / "part"), quiet=True)
    assert [h["loss"] for h in resumed.history] == pytest.approx([h["loss"] for h in full.history], rel=1e-6, abs=1e-9)
    b = _weights(tmp_path / "part")
    assert all(torch.allclose(saved[k], b[k], atol=1e-6) for k in saved)
    assert all(torch.allclose(raw[k], resumed.model.state_dict()[k], atol=1e-6) for k in raw)
    with pytest.raises(MotionGenError, match="train.ema"):
        train(_cfg("a2m", tmp_path / "bad", humanact12_dir, "train.ema=1.0"), quiet=True)
