"""GSA's compiled move against eqs. (5)-(10), and its streams against numpy's SFC64."""

import numpy as np
import pytest

from gcs_planner.planning.gsa import masses
from gcs_planner.planning.gsa_kernels import as_generator, gsa_move, new_streams, redraw_outside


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


def reference_move(X, V, M, heaviest, G, rng, per_dim):
    """Eqs. (5), (7)-(10) in plain numpy, drawing in the kernel's order: per agent, the force
    numbers of every Kbest member (D each, or one), then the agent's velocity numbers."""
    X_next, V_next = np.empty_like(X), np.empty_like(V)
    dim = X.shape[1]
    for i in range(X.shape[0]):
        a = np.zeros(dim)
        for j in heaviest:
            r = rng.random(dim if per_dim else 1)
            a += r * G * M[j] * (X[j] - X[i]) / (np.linalg.norm(X[j] - X[i]) + np.finfo(float).eps)
        V_next[i] = rng.random(dim if per_dim else 1) * V[i] + a
        X_next[i] = X[i] + V_next[i]
    return X_next, V_next


@pytest.mark.parametrize("per_dim", [True, False], ids=["reference", "paper-literal"])
def test_gsa_move_is_eqs_5_to_10_with_the_runs_own_uniforms(per_dim):
    rng = np.random.default_rng(11)
    X, V = rng.uniform(-5, 5, (2, 6, 3)), rng.uniform(-1, 1, (2, 6, 3))
    M = masses(rng.random((2, 6)))
    heaviest = np.argsort(-M, axis=-1, kind="stable")[:, :3]
    streams = new_streams([np.random.default_rng(1), np.random.default_rng(2)])
    references = [as_generator(stream) for stream in streams]
    X_next, V_next = gsa_move(X, V, M, heaviest, 2.5, streams, per_dim, per_dim)
    for b, reference in enumerate(references):
        x_ref, v_ref = reference_move(X[b], V[b], M[b], heaviest[b], 2.5, reference, per_dim)
        np.testing.assert_allclose(X_next[b], x_ref, rtol=1e-13)
        np.testing.assert_allclose(V_next[b], v_ref, rtol=1e-13)
        np.testing.assert_array_equal(streams[b], reference.bit_generator.state["state"]["state"])
