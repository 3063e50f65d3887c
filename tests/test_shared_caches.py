"""Issue 16 item 5: the objects cached per process (the chair CSP, the wing's nominal plan)
are shared by every env and bench, so their arrays are read-only; seeds derive in one place."""

import numpy as np
import pytest

from assemblyzoo.envs.chair.assembly_core import load_problem
from assemblyzoo.envs.wing.spia_case import plan_for
from assemblyzoo.frozen import read_only
from assemblyzoo.seeding import child_sequences, derived_seed, keyed_sequence


def _arrays(obj, depth=0):
    import dataclasses

    if isinstance(obj, np.ndarray):
        yield obj
    elif dataclasses.is_dataclass(obj) and depth < 4:
        for f in dataclasses.fields(obj):
            yield from _arrays(getattr(obj, f.name), depth + 1)
    elif isinstance(obj, tuple | list) and depth < 4:
        for v in obj:
            yield from _arrays(v, depth + 1)


def test_cached_nominal_plan__arrays_are_read_only():
    plan = plan_for(1)
    arrays = list(_arrays(plan))
    assert len(arrays) > 5 and not any(a.flags.writeable for a in arrays)
    with pytest.raises(ValueError, match="read-only"):
        plan.relegated[0] = True
    assert plan_for(1) is plan


def test_cached_chair_problem__arrays_are_read_only():
    problem = load_problem("chair")
    arrays = list(_arrays(problem))
    assert arrays and not any(a.flags.writeable for a in arrays)


def test_read_only__walks_dicts_lists_and_dataclasses():
    d = {"a": [np.zeros(2)], "b": (np.ones(1),)}
    read_only(d)
    assert not d["a"][0].flags.writeable and not d["b"][0].flags.writeable


def test_seeding__derived_streams_are_numpys_keyed_sequences():
    assert derived_seed((0, 5)) == int(np.random.SeedSequence([0, 5]).generate_state(1)[0])
    a, b = child_sequences(3, 2)
    assert a.generate_state(1)[0] != b.generate_state(1)[0]
    assert keyed_sequence(1, 2).entropy == np.random.SeedSequence([1, 2]).entropy
