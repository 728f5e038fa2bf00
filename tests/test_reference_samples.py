"""Same seed, same motion as before the speed work, for every shipped generator (to float
tolerance): the samples recorded by `tests/make_reference_samples.py`."""

import numpy as np
import pytest

from make_reference_samples import CASES, OUT, SHIPPED, reference


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("name", SHIPPED)
def test_same_seed_same_motion_as_recorded(name, case):
    want = np.load(OUT)[f"{name}/{case}"]
    got = reference(name, case)
    assert got.shape == want.shape
    # float32 rounding of reordered sums, carried through the frames: 1e-4 of the motion's extent
    assert np.abs(got - want).max() < 1e-4 * max(1.0, float(np.abs(want).max()))
