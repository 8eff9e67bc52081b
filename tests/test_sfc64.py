"""The compiled SFC64 streams continue numpy's own SFC64 bit for bit."""

import numpy as np

from gcs_planner.planning.gsa import redraw_outside
from gcs_planner.planning.sfc64 import as_generator, new_streams


def test_streams_are_seeded_from_each_runs_generator():
    a = new_streams([np.random.default_rng(1), np.random.default_rng(2)])
    b = new_streams([np.random.default_rng(1), np.random.default_rng(2)])
    assert a.shape == (2, 4) and a.dtype == np.uint64
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[0], a[1])


def test_redrawn_coordinates_are_numpys_uniforms_from_the_same_state():
    streams = new_streams([np.random.default_rng(7)])
    reference = as_generator(streams[0])
    X = np.full((1, 4, 3), 5.0)  # every coordinate outside [0, 2]: one draw each, in C order
    out = redraw_outside(X, np.zeros(3), np.full(3, 2.0), streams)
    np.testing.assert_array_equal(out.ravel(), 2.0 * reference.random(12))
    np.testing.assert_array_equal(streams[0], reference.bit_generator.state["state"]["state"])
    assert X[0, 0, 0] == 5.0  # the input is left alone


def test_coordinates_inside_the_box_are_kept_and_draw_nothing():
    streams = new_streams([np.random.default_rng(3)])
    before = streams.copy()
    X = np.array([[[0.0, 1.0], [2.0, 3.0]]])
    out = redraw_outside(X, np.array([0.0, 1.0]), np.array([2.0, 3.0]), streams)
    np.testing.assert_array_equal(out, X)
    np.testing.assert_array_equal(streams, before)
