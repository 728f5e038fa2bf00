"""Fuzz every reader and the CLI's argument parsing with 10,000 generated cases each (Hypothesis;
the targets are tests/fuzz_readers.py): a crash or a hang stops the run, so the counts written to
bench/results/fuzz.json are cases survived."""

import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "tests"))
from common import write  # noqa: E402

from fuzz_readers import TARGETS, run  # noqa: E402


def main(cases: int = 10_000) -> None:
    warnings.simplefilter("ignore")
    out = {"cases_per_target": cases}
    for name in TARGETS:
        t = time.perf_counter()
        n = run(name, cases)
        out[f"{name}_cases_survived"] = n
        out[f"{name}_seconds"] = round(time.perf_counter() - t, 1)
        print(f"{name}: {n} cases, no crash or hang, {out[f'{name}_seconds']} s", flush=True)
    write("fuzz", out)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000)
