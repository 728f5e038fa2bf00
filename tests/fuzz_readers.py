"""Property-based fuzzing of every reader and of the CLI's argument parsing (Hypothesis).

Each target takes generated input and must either succeed or raise MotionGenError: any other
exception is a crash, and a case that runs past the deadline is a hang. `tests/test_fuzz.py` runs
a few hundred cases per target in CI; `bench/fuzz.py` runs 10,000 per target and records the counts.
"""

from __future__ import annotations

import io
import json
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motiongen.errors import MotionGenError

WORK = Path(tempfile.mkdtemp(prefix="motiongen-fuzz-"))
GOOD_BVH = None  # filled on first use: a valid BVH text to mutate


def _good_bvh() -> str:
    global GOOD_BVH
    if GOOD_BVH is None:
        from motiongen.data.bvh import write_bvh
        from motiongen.skeleton import get_skeleton

        sk = get_skeleton("cmu20")
        x = np.zeros((3, 20, 3), np.float32) + np.asarray(sk.offsets, np.float32).cumsum(0)[None] * 0.01
        write_bvh(WORK / "good.bvh", x, sk, 12)
        GOOD_BVH = (WORK / "good.bvh").read_text()
    return GOOD_BVH


def _expect_clean(fn, *args) -> None:
    try:
        fn(*args)
    except MotionGenError as e:
        assert "\n" not in str(e), f"a two-line message: {e!r}"


def _full(shape, dtype, fill):
    with np.errstate(invalid="ignore", over="ignore"):
        return np.full(shape, fill).astype(dtype)


arrays = st.one_of(
    st.builds(
        _full,
        st.lists(st.integers(0, 6), min_size=0, max_size=4).map(tuple),
        st.sampled_from(["f4", "f8", "i2", "u1", "c8", "bool", "f2"]),
        st.sampled_from([0.0, 1.0, -1e300, 1e300, float("nan"), float("inf"), 3.5]),
    ),
    st.builds(
        lambda T, J: np.random.default_rng(T * 31 + J).normal(size=(T, J, 3)), st.integers(0, 5), st.integers(0, 30)
    ),
)


def npy_bytes(data) -> bytes:
    kind = data.draw(st.sampled_from(["array", "bytes", "truncated"]))
    if kind == "bytes":
        return data.draw(st.binary(max_size=400))
    buf = io.BytesIO()
    np.save(buf, data.draw(arrays), allow_pickle=False)
    raw = buf.getvalue()
    return raw[: data.draw(st.integers(0, len(raw)))] if kind == "truncated" else raw


def target_npy(data) -> None:
    from motiongen.data import load_npy_clip
    from motiongen.data.readers import read_npy_clip

    f = WORK / "x.npy"
    f.write_bytes(npy_bytes(data))
    _expect_clean(load_npy_clip, f, 24)
    _expect_clean(read_npy_clip, f)


def target_npz(data) -> None:
    from motiongen.data import load_motions

    f = WORK / "x.npz"
    kind = data.draw(st.sampled_from(["bytes", "members", "truncated"]))
    if kind == "bytes":
        f.write_bytes(data.draw(st.binary(max_size=600)))
    else:
        members = {
            "motion": data.draw(arrays),
            "action": np.array(data.draw(st.lists(st.integers(-2, 3), max_size=6))),
            "action_names": np.array(data.draw(st.lists(st.text(max_size=5), max_size=4)), dtype=str),
            "skeleton": np.array(data.draw(st.sampled_from(["smpl24", "cmu20", "nope", ""]))),
            "fps": np.array(data.draw(st.sampled_from([20.0, 0.0, -1.0, float("nan"), 1e9]))),
        }
        for k in data.draw(st.lists(st.sampled_from(sorted(members)), max_size=2)):
            members.pop(k, None)
        buf = io.BytesIO()
        np.savez(buf, **members)
        raw = buf.getvalue()
        f.write_bytes(raw[: data.draw(st.integers(0, len(raw)))] if kind == "truncated" else raw)
    _expect_clean(load_motions, f)


def target_bvh(data) -> None:
    from motiongen.data.bvh import read_bvh

    text = _good_bvh()
    lines = text.splitlines()
    for _ in range(data.draw(st.integers(1, 4))):
        op = data.draw(st.sampled_from(["drop", "dup", "garble", "number", "cut"]))
        i = data.draw(st.integers(0, len(lines) - 1))
        if op == "drop":
            lines.pop(i)
        elif op == "dup":
            lines.insert(i, lines[i])
        elif op == "garble":
            lines[i] = data.draw(st.text(max_size=30))
        elif op == "number":
            lines[i] = " ".join(
                data.draw(st.sampled_from(["0", "-1", "nan", "1e309", "x", "7"])) for _ in lines[i].split()
            )
        else:
            lines = lines[:i]
        if not lines:
            lines = [""]
    f = WORK / "x.bvh"
    f.write_text("\n".join(lines))
    _expect_clean(read_bvh, f)


def target_folder(data) -> None:
    """A motion folder: labels.csv and skeleton.json generated, clips valid or not."""
    from motiongen.data import load_dataset

    d = Path(tempfile.mkdtemp(dir=WORK))
    names = [f"c{i}.npy" for i in range(data.draw(st.integers(0, 3)))]
    for n in names:
        (d / n).write_bytes(npy_bytes(data))
    rows = data.draw(
        st.lists(st.tuples(st.sampled_from(names + ["missing.npy", "", "a,b"]), st.text(max_size=6)), max_size=5)
    )
    header = data.draw(st.sampled_from(["file,action", "action,file", "x", ""]))
    (d / "labels.csv").write_text("\n".join([header] + [f"{a},{b}" for a, b in rows]))
    sk = data.draw(st.one_of(
        st.sampled_from(['{"name": "smpl24"}', '{"name": "cmu20", "fps": 0}', "{", "[]", '{"joint_names": [1], "parents": [5]}']),
        st.text(max_size=40),
    ))  # fmt: skip
    (d / "skeleton.json").write_text(sk)
    _expect_clean(load_dataset, d)
    _expect_clean(load_dataset, d, "auto", True)


def target_yaml(data) -> None:
    from motiongen.training.recipe import load_recipe

    f = WORK / "c.yaml"
    kind = data.draw(st.sampled_from(["text", "bytes", "structured"]))
    if kind == "bytes":
        f.write_bytes(data.draw(st.binary(max_size=200)))
    elif kind == "text":
        f.write_text(data.draw(st.text(max_size=200)))
    else:
        value = st.one_of(
            st.integers(-5, 10**6), st.floats(allow_nan=True), st.text(max_size=8), st.none(), st.booleans()
        )
        section = st.dictionaries(
            st.sampled_from(["steps", "lr", "name", "hidden", "length", "path", "seed", "x"]), value, max_size=4
        )
        cfg = data.draw(st.dictionaries(st.sampled_from(["data", "model", "train", "phases", "base", "other"]),
                                        st.one_of(section, value, st.lists(section, max_size=3)), max_size=4))  # fmt: skip
        f.write_text(json.dumps(cfg, default=str))  # JSON is YAML
    _expect_clean(load_recipe, f)


def target_checkpoint(data) -> None:
    from motiongen.models.registry import load_checkpoint

    d = Path(tempfile.mkdtemp(dir=WORK))
    meta = data.draw(st.sampled_from(["{}", "[", '{"run": {"model": {"name": "a2m"}}, "data": {}}',
                                      '{"run": {"model": {"name": "a2m", "hidden": -1}}, "data": {"num_joints": 24, "num_classes": 2, "skeleton": {}}}',
                                      '{"run": {"model": {"name": "zzz"}}, "data": {}}']))  # fmt: skip
    (d / "config.json").write_text(meta)
    (d / "model.safetensors").write_bytes(data.draw(st.binary(max_size=100)))
    _expect_clean(load_checkpoint, d)


def _run_cli(argv: list[str]) -> tuple[int, str]:
    """main(argv)'s exit code and stderr; an internal error (a bug of ours) is a failure."""
    import contextlib

    from motiongen.cli import main

    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as e:  # --help
            code = e.code
    text = err.getvalue()
    assert "internal error" not in text and "Traceback" not in text, f"{argv}: {text}"
    assert code in (0, 1, 130, None), f"{argv}: exit {code}: {text}"
    assert code != 1 or text.count("\n") == 1, f"{argv}: not one line: {text!r}"
    return code or 0, text


def target_cli(data) -> None:
    """Random argv: one line or success, never an internal error or a traceback."""
    tokens = st.sampled_from(["sample", "evaluate", "render", "data", "info", "convert", "view", "compare", "train",
                              "--num", "--length", "--seed", "--out", "--max", "--every", "--fps", "--reps", "-1",
                              "0", "1e9", "nan", "x", str(WORK / "none.npz"), "--temperature", "--windows"])  # fmt: skip
    _run_cli(data.draw(st.lists(tokens, min_size=1, max_size=6)))


def _small_motion_file() -> Path:
    """A valid 2-motion, 6-frame HumanAct12 motion file (made once)."""
    f = WORK / "small.npz"
    if not f.exists():
        from motiongen.data import save_motions
        from motiongen.skeleton import get_skeleton

        rng = np.random.default_rng(0)
        save_motions(f, rng.normal(scale=0.3, size=(2, 6, 24, 3)), np.array([0, 1]), ["walk", "run"],
                     get_skeleton("smpl24"), 20.0)  # fmt: skip
    return f


NUMBERS = st.sampled_from(["0", "-1", "-0", "1", "2", "0.5", "1e-300", "1e300", "nan", "inf", "-inf", "1e9",
                           "99999999999999999999", "0x10", "", " ", "1,5", "two", "7"])  # fmt: skip


def target_cli_values(data) -> None:
    """Each numeric option of the cheap commands with values from a hostile list, on a valid file:
    the command succeeds or refuses in one line naming the option; it never runs away (deadline)."""
    f = _small_motion_file()
    out = Path(tempfile.mkdtemp(dir=WORK))
    cases = [
        ["render", str(f), "--out", str(out / "a.png"), "--fps", "{v}"],
        ["render", str(f), "--out", str(out / "a.png"), "--max", "{v}"],
        ["render", str(f), "--out", str(out / "a.png"), "--every", "{v}"],
        ["view", str(f), "--out", str(out / "v.html"), "--max", "{v}"],
        ["view", "--serve", str(f), "--port", "{v}", "--help"],
        ["data", "convert", str(f), "--out", str(out / "c.npz"), "--length", "{v}"],
        ["data", "convert", str(f), "--out", str(out / "c.npz"), "--fps", "{v}"],
        ["sample", "--checkpoint", "humanact12", "--out", str(out / "s.npz"), "--num", "{v}", "--length", "2"],
        ["sample", "--checkpoint", "humanact12", "--out", str(out / "s.npz"), "--length", "{v}", "--num", "0"],
        ["sample", "--checkpoint", "humanact12", "--out", str(out / "s.npz"), "--seed", "{v}", "--length", "2"],
        ["sample", "--checkpoint", "humanact12", "--out", str(out / "s.npz"), "--temperature", "{v}", "--length", "2"],
        ["interpolate", "--checkpoint", "humanact12", "--action", "walk", "--out", str(out / "i"), "--steps", "{v}",
         "--length", "2"],
        ["evaluate", "--samples", str(f), "--reps", "{v}", "--data", str(out / "none")],
    ]  # fmt: skip
    argv = [a.replace("{v}", data.draw(NUMBERS)) for a in data.draw(st.sampled_from(cases))]
    code, err = _run_cli(argv)
    if code == 1:
        assert err.startswith("motiongen: error:"), err


def target_meaning(data) -> None:
    """Motion files whose format is valid and whose meaning is wrong (lengths past the frames,
    unknown or mismatched skeletons, actions past the names, absurd fps, huge but finite
    coordinates, no frames): every command that reads one succeeds or refuses in one line."""
    T = data.draw(st.integers(0, 5))
    N = data.draw(st.integers(0, 3))
    J = data.draw(st.sampled_from([24, 20, 15, 1, 0]))
    z = {
        "motion": np.full((N, T, J, 3), data.draw(st.sampled_from([0.0, 0.3, 1e30, -1e30, 3e38]))).astype(np.float32),
        "action": np.asarray(data.draw(st.lists(st.integers(-2, 14), min_size=N, max_size=N)), dtype=np.int64),
        "action_names": np.array(data.draw(st.sampled_from([["walk", "run"], ["walk"], [], ["a"] * 13]))),
        "skeleton": np.array(data.draw(st.sampled_from(["smpl24", "cmu20", "mediapipe15", "zzz", "", "../x"]))),
        "fps": np.array(data.draw(st.sampled_from([20.0, 0.0, -5.0, 1e-4, 1e5, float("nan")]))),
        "lengths": np.asarray(data.draw(st.lists(st.integers(-3, 9), min_size=N, max_size=N)), dtype=np.int64),
    }
    for key in data.draw(st.lists(st.sampled_from(sorted(z)), max_size=2)):
        z.pop(key, None)  # a field missing
    d = Path(tempfile.mkdtemp(dir=WORK))
    f = d / "m.npz"
    np.savez(f, **z)
    argv = data.draw(st.sampled_from([
        ["data", "info", str(f)],
        ["render", str(f), "--out", str(d / "r.png")],
        ["view", str(f), "--out", str(d / "v.html")],
        ["data", "convert", str(f), "--out", str(d / "bvh")],
        ["sample", "--checkpoint", "humanact12", "--initial-pose", str(f), "--out", str(d / "s.npz"), "--length", "3"],
    ]))  # fmt: skip
    _run_cli(argv)


TARGETS = {"npy": target_npy, "npz": target_npz, "bvh": target_bvh, "folder": target_folder, "yaml": target_yaml,
           "checkpoint": target_checkpoint, "cli": target_cli, "cli_values": target_cli_values,
           "meaning": target_meaning}  # fmt: skip


def run(name: str, cases: int, deadline_ms: int = 5000) -> int:
    """Run `cases` generated cases of a target; returns how many ran (raises on a crash or a hang)."""
    count = 0

    @settings(max_examples=cases, deadline=deadline_ms, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))  # fmt: skip
    @given(st.data())
    def prop(data):
        nonlocal count
        count += 1
        TARGETS[name](data)

    prop()
    return count
