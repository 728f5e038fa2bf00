import os
import pickle

import numpy as np
import pytest
import torch

from conftest import random_motion
from motiongen.data.motionfile import MotionFile
from motiongen.errors import MotionGenError
from motiongen.metrics import core
from motiongen.metrics.evaluator import EvaluatorConfig, LoadedEvaluator, MotionEvaluator, load_legacy_evaluator
from motiongen.metrics.protocol import FileSource, run_protocol
from motiongen.skeleton import get_skeleton


def test_fid_known_answers():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(5000, 4))
    assert core.fid(a, a) == pytest.approx(0, abs=1e-6)
    # two Gaussians: N(0, I) vs N(m, s^2 I): |m|^2 + d (1 + s^2 - 2 s)
    m, s = np.array([1.0, 0, 2, 0]), 2.0
    mu_a, mu_b, cov_a, cov_b = np.zeros(4), m, np.eye(4), s**2 * np.eye(4)
    assert core.frechet_distance(mu_a, cov_a, mu_b, cov_b) == pytest.approx(5 + 4 * (1 + 4 - 4))
    b = rng.normal(size=(20000, 4)) * s + m
    assert core.fid(rng.normal(size=(20000, 4)), b) == pytest.approx(9.0, rel=0.05)


def test_fid_singular_covariance_is_finite():
    a = np.zeros((50, 3))
    a[:, 0] = np.arange(50)
    assert np.isfinite(core.fid(a, a + 1))


def test_accuracy_diversity_multimodality():
    logits = np.eye(3)[[0, 1, 2, 2]]
    assert core.accuracy(core.confusion_matrix(logits, np.array([0, 1, 2, 1]), 3)) == 0.75
    conf = core.confusion_matrix(logits, np.array([0, 1, 2, 1]), 4)
    assert conf[1].tolist() == [0, 1, 1, 0] and conf.sum() == 4
    np.testing.assert_array_equal(core.class_accuracy(conf)[:3], [1.0, 0.5, 1.0])
    assert np.isnan(core.class_accuracy(conf)[3])  # class 3 was never asked for
    rng = np.random.default_rng(0)
    same = np.ones((10, 30))
    assert core.diversity(same, rng) == 0
    assert core.multimodality(same, np.array([0, 1] * 5), 2, rng) == 0
    # two well separated classes: multimodality (within class) << diversity (across)
    feats = np.concatenate([rng.normal(0, 0.01, (50, 2)), rng.normal(10, 0.01, (50, 2))])
    labels = np.repeat([0, 1], 50)
    assert core.multimodality(feats, labels, 2, rng) < 0.1 < 5 < core.diversity(feats, rng)


def test_mmd():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 5))
    assert np.allclose(core.mmd(x, x), 0, atol=1e-7)
    assert core.mmd(x, x + 3).max() > 0.5
    real = rng.normal(size=(20, 6, 2, 3))
    labels = np.repeat([0, 1], 10)
    avg, seq = core.mmd_per_class(real, real, labels, labels, 2)
    assert avg == pytest.approx(0, abs=1e-6) and seq == pytest.approx(0, abs=1e-6)
    avg2, seq2 = core.mmd_per_class(real, real + 1, labels, labels, 2)
    assert avg2 > 0.1 and seq2 > 0.1


@pytest.mark.parametrize("scale", [1e-3, 1.0, 30.0, "spread"])  # Taylor, exp and zero paths all taken
def test_mmd_matches_the_formula_written_out(scale):
    """Against PROTOCOL §5 written out in float64 for every bandwidth; passing x's own kernel sums
    (`kxx`) and the per-class memo of the real side changes nothing. "spread" puts distances from
    1e-6 to 1e4 in one matrix, so exponents below the clamp (-700) meet ones near 0."""
    rng = np.random.default_rng(1)
    if scale == "spread":
        scale = np.geomspace(1e-3, 30, 12)[None, :, None]  # each point its own scale
    x, y = rng.normal(size=(3, 12, 7)) * scale, (rng.normal(size=(3, 12, 7)) + 0.3) * scale

    def naive(a, b):
        k = lambda u, v, bw: np.exp(-((u[:, None] - v[None]) ** 2).sum(-1) / bw)  # noqa: E731
        off = ~np.eye(len(a), dtype=bool)
        return [np.sqrt(max((k(a, a, bw) + k(b, b, bw) - 2 * k(a, b, bw))[off].sum() / (len(a) * (len(a) - 1)), 0))
                for bw in core.MMD_BANDWIDTHS]  # fmt: skip

    want = np.array([naive(a, b) for a, b in zip(x, y)])
    got = core.mmd(x, y)
    assert np.allclose(got, want, rtol=1e-4, atol=1e-6)
    assert np.array_equal(core.mmd(x, y, kxx=core.offdiag_kernel_sums(x, x)), got)
    real, gen = x.reshape(6, 6, 7, 1), y.reshape(6, 6, 7, 1)  # 6 motions of 6 frames, 7 joints
    labels, memo = np.array([0, 0, 0, 1, 1, 1]), {}
    first = core.mmd_per_class(real, gen, labels, labels, 2, memo)
    assert sorted(memo) == ["frames_0_3", "frames_1_3", "seq_0_3", "seq_1_3"]
    assert (
        core.mmd_per_class(real, gen, labels, labels, 2, memo)
        == first
        == core.mmd_per_class(real, gen, labels, labels, 2)
    )


def test_physical_measures_of_a_frozen_pose():
    x = np.repeat(random_motion("smpl24", 1, 0)[None], 30, axis=1)  # (1, 30, J, 3)
    sk = get_skeleton("smpl24")
    assert core.jitter(x, 20) == pytest.approx(0, abs=1e-9)
    assert core.foot_skating(x, sk.foot_joints, 20) == pytest.approx(0, abs=1e-9)
    assert core.bone_length_std(x, sk.parents) == pytest.approx(0, abs=1e-6)
    assert core.ground_penetration(x) == 0


def test_physical_measures_detect_problems():
    t = np.arange(20, dtype=float)
    x = np.zeros((1, 20, 2, 3))
    x[0, :, 1, 0] = 0.1 * t  # a foot sliding 0.1 m per frame along the ground
    x[0, :, 0, 2] = 1.0
    assert core.foot_skating(x, [1], fps=10) == pytest.approx(1.0)
    x[0, :, 1, 2] = -0.02 * t  # and sinking
    assert core.ground_penetration(x) > 0
    wobbly = x.copy()
    wobbly[0, ::2, 0, 2] += 0.1
    assert core.jitter(wobbly, 10) > core.jitter(x, 10)
    assert core.bone_length_std(wobbly, [-1, 0]) > 0


def _legacy_file(tmp_path, J=24, C=12, **changes):
    net = MotionEvaluator(EvaluatorConfig(), J, C)
    state = net.state_dict()
    state.update(changes)
    f = tmp_path / "gru_evaluator.tar"
    torch.save({"model": state, "optimizer": {"lr": 1e-3}, "iteration": 100}, f, _use_new_zipfile_serialization=False)
    return f, net


def test_legacy_evaluator_loads(tmp_path):
    f, net = _legacy_file(tmp_path)
    with open(f, "rb") as fh:
        assert fh.read(2) != b"PK"  # not a zip archive: the legacy format
    loaded = load_legacy_evaluator(f, 24, 12)
    x = torch.randn(3, 60, 24, 3)
    assert torch.allclose(loaded.features_and_logits(x)[1], net.features_and_logits(x)[1])


def test_legacy_evaluator_bad_parameters(tmp_path):
    f, _ = _legacy_file(tmp_path, **{"linear2.weight": torch.zeros(5, 30)})
    with pytest.raises(MotionGenError, match=r"linear2.weight has shape \(5, 30\), expected \(12, 30\)"):
        load_legacy_evaluator(f, 24, 12)
    net = MotionEvaluator(EvaluatorConfig(), 24, 12)
    state = net.state_dict()
    del state["recurrent.weight_hh_l1"]
    torch.save({"model": state}, f, _use_new_zipfile_serialization=False)
    with pytest.raises(MotionGenError, match="missing evaluator parameter.*weight_hh_l1"):
        load_legacy_evaluator(f, 24, 12)


class _Evil:
    def __reduce__(self):
        return (os.system, ("touch /tmp/motiongen_pwned",))


def test_pickle_that_runs_code_is_refused(tmp_path):
    f = tmp_path / "evil.tar"
    with open(f, "wb") as fh:
        pickle.dump({"model": _Evil()}, fh)
    if os.path.exists("/tmp/motiongen_pwned"):
        os.remove("/tmp/motiongen_pwned")
    with pytest.raises(MotionGenError, match="refused|not a readable"):
        load_legacy_evaluator(f, 24, 12)
    torch.save({"model": _Evil()}, f, _use_new_zipfile_serialization=False)
    with pytest.raises(MotionGenError, match="refused"):
        load_legacy_evaluator(f, 24, 12)
    assert not os.path.exists("/tmp/motiongen_pwned")


def test_protocol_runs_and_ranks_real_above_frozen():
    """A tiny synthetic end-to-end: real clips as samples score an FID near the Real row."""
    sk = get_skeleton("cmu20")
    torch.manual_seed(0)
    ev = LoadedEvaluator(MotionEvaluator(EvaluatorConfig(), 20, 2), 16, 1.0, "random")
    clips = [random_motion("cmu20", 24, i, scale=0.2 + 0.3 * (i % 2)) for i in range(16)]
    labels = np.array([i % 2 for i in range(16)])
    motion = np.stack(clips)
    real = FileSource("real", MotionFile(motion, labels, ["a", "b"], sk, 12, np.full(16, 24)))
    frozen = FileSource(
        "frozen", MotionFile(np.repeat(motion[:, :1], 24, 1), labels, ["a", "b"], sk, 12, np.full(16, 24))
    )
    rows = run_protocol(clips, labels, 2, sk, 12, ev, [real, frozen], reps=3, seed=0, progress=False)
    s = {r.name: r.summary() for r in rows}
    assert set(s) == {"Real data", "real", "frozen"}
    assert s["frozen"]["fid"][0] > s["real"]["fid"][0]
    assert s["frozen"]["jitter"][0] == pytest.approx(0, abs=1e-9)
    assert len(rows[0].values["fid"]) == 3
    rows2 = run_protocol(clips, labels, 2, sk, 12, ev, [real], reps=3, seed=0, progress=False)
    assert rows2[1].values["fid"] == rows[1].values["fid"]  # same seed, same numbers


def test_cached_real_side_gives_the_same_numbers(tmp_path, monkeypatch):
    """A second run reads each replication's real side from the cache and matches a run without
    it in every value; a corrupt entry is recomputed; a changed evaluator misses the cache."""
    monkeypatch.setenv("MOTIONGEN_CACHE", str(tmp_path))
    sk = get_skeleton("cmu20")
    torch.manual_seed(0)
    ev = LoadedEvaluator(MotionEvaluator(EvaluatorConfig(), 20, 2), 16, 1.0, "random")
    clips = [random_motion("cmu20", 24, i, scale=0.2 + 0.3 * (i % 2)) for i in range(16)]
    labels = np.array([i % 2 for i in range(16)])
    gen = FileSource("g", MotionFile(np.stack(clips)[:, ::-1].copy(), labels, ["a", "b"], sk, 12, np.full(16, 24)))

    def run(**kw):
        rows = run_protocol(clips, labels, 2, sk, 12, ev, [gen], reps=3, seed=0, progress=False, **kw)
        return [(r.values, r.confusion.tolist()) for r in rows]

    fresh = run(use_cache=False)
    assert not (tmp_path / "protocol").exists()
    assert run() == fresh  # fills the cache
    entries = sorted((tmp_path / "protocol").rglob("rep*.npz"))
    assert len(entries) == 3
    assert run() == fresh  # reads it
    entries[1].write_bytes(b"not an npz")
    assert run() == fresh  # recomputed, and written again
    with torch.no_grad():
        next(ev.net.parameters()).add_(0.1)
    assert run() != fresh and len(list((tmp_path / "protocol").iterdir())) == 2  # another evaluator, another key


def test_with_extension_keeps_dots_in_prefixes():
    from motiongen.data.motionfile import with_extension

    assert with_extension("runs/fid_t0.8", ".json", (".json", ".md")).name == "fid_t0.8.json"
    assert with_extension("table.json", ".md", (".json", ".md")).name == "table.md"
    assert with_extension("a.b/jump_to_sit", ".gif", (".gif",)).as_posix() == "a.b/jump_to_sit.gif"
    assert with_extension("x.png", ".npz", (".npz", ".png")).name == "x.npz"


def test_paired_differences_known_answer():
    from motiongen.metrics.protocol import mean_interval, paired_differences

    base = {"fid": [1.0, 2.0, 3.0, 4.0], "accuracy": [0.5, 0.6, 0.7, 0.8], "jitter": [1.0, 1.0, 1.0, 1.0]}
    other = {"fid": [0.9, 1.7, 3.1, 3.5], "accuracy": [0.6, 0.7, 0.8, 0.9]}
    d = paired_differences(base, other)
    assert list(d) == ["fid", "accuracy"]  # only the metrics both rows have, in the base's order
    diff = np.array([-0.1, -0.3, 0.1, -0.5])
    assert d["fid"]["diff"] == pytest.approx(diff.mean())
    assert d["fid"]["interval"] == pytest.approx(1.96 * diff.std() / 2)
    assert (d["fid"]["lower"], d["fid"]["higher"], d["fid"]["reps"]) == (3, 1, 4)
    # the shared noise cancels: a constant gain has no interval, though each row's own is wide
    assert d["accuracy"]["diff"] == pytest.approx(0.1) and d["accuracy"]["interval"] == pytest.approx(0, abs=1e-12)
    assert mean_interval(base["accuracy"])[1] > 0.05
    with pytest.raises(MotionGenError, match="not paired"):
        paired_differences(base, {"fid": [1.0, 2.0]})
