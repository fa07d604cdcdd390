"""The ahead-of-time entries' argument check (``aot._checker``): a model is typed once per
structure, so models of one structure (a sweep's speeds) pass without Numba's ~0.7 ms typing
each, and a model whose arrays differ in what Numba's type depends on is told apart."""

from __future__ import annotations

import numba
import numpy as np

import piezowing as pw
from piezowing import aot
from piezowing.build import build_model
from piezowing.model.parameters import with_flight_condition


def test_models_of_one_structure_share_the_check_and_others_are_told_apart():
    sa = build_model(pw.load_case("seed_wing_flutter")).arrays
    check = aot._checker((numba.typeof(sa),))
    assert check((sa,))
    other = with_flight_condition(sa, speed_m_s=61.0)  # new arrays, same structure
    assert other is not sa and aot._fingerprint(other) == aot._fingerprint(sa)
    assert check((other,))
    # a non-contiguous array (another Numba layout) or another dtype is another type
    strided = sa._replace(beam=sa.beam._replace(lengths=np.repeat(sa.beam.lengths, 2)[::2]))
    assert aot._fingerprint(strided) != aot._fingerprint(sa) and not check((strided,))
    as_int = sa._replace(beam=sa.beam._replace(lengths=sa.beam.lengths.astype(np.int64)))
    assert not check((as_int,))
    readonly = sa.beam.lengths.copy()
    readonly.flags.writeable = False
    assert not check((sa._replace(beam=sa.beam._replace(lengths=readonly)),))
