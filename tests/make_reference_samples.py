"""Writes tests/data/reference_samples.npz: a few seeded samples of every shipped generator, taken
before a change to a sampling hot path, so `tests/test_reference_samples.py` can check the change
keeps what each model computes (same seed, same motion, to float tolerance).

    python tests/make_reference_samples.py [NAME ...]   # only when a model's output is meant to change
"""

import sys
from pathlib import Path

import numpy as np

OUT = Path(__file__).parent / "data" / "reference_samples.npz"
SHIPPED = (
    "humanact12",
    "cmu",
    "glocal_humanact12",
    "glocal_cmu",
    "gpdm_humanact12",
    "gpdm_cmu",
    "flow_humanact12",
    "flow_cmu",
    "flow_humanact12_1step",
)
CASES = {  # name -> (labels, length, seed, options, initial-pose frames)
    "plain": ([0, 3, 5, 7], 24, 0, {}, 0),
    "cold": ([1, 2], 16, 1, {"temperature": 0.5}, 0),
    "start": ([4, 6], 16, 2, {}, 3),
}


def reference(name: str, case: str) -> np.ndarray:
    from motiongen.api import load_pretrained

    gen = load_pretrained(name)
    labels, length, seed, options, k = CASES[case]
    options = {key: v for key, v in options.items() if key in gen.options}
    init = None
    if k:
        init = gen.sample_labels(np.array([labels[0]]), k, 99)[0]  # a start of the model's own
    return gen.sample_labels(np.array(labels) % len(gen.action_names), length, seed, initial_pose=init, **options)


def main() -> None:
    """Records the named shipped models (default: all), keeping the others' recorded samples."""
    names = sys.argv[1:] or SHIPPED
    arrays = dict(np.load(OUT)) if OUT.exists() else {}
    arrays.update({f"{name}/{case}": reference(name, case) for name in names for case in CASES})
    OUT.parent.mkdir(exist_ok=True)
    np.savez_compressed(OUT, **arrays)
    print(f"wrote {OUT} ({OUT.stat().st_size // 1024} KB, {len(arrays)} arrays)")


if __name__ == "__main__":
    main()
