"""A few hundred generated cases per reader and for the CLI's argument parsing (bench/fuzz.py runs 10,000)."""

import pytest

pytest.importorskip("hypothesis")

from fuzz_readers import TARGETS, run  # noqa: E402


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_reader_never_crashes_or_hangs(name):
    cases = {"cli": 150, "folder": 150, "bvh": 150, "cli_values": 80, "meaning": 80}
    assert run(name, cases.get(name, 300)) > 0
