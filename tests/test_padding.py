"""Batch lengths rounded up to a few compiled sizes (studies/_padding.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxentry.studies._padding import POWER_OF_TWO_UP_TO, pad_rows, padded_length


def test_padded_lengths_hold_the_batch_with_bounded_waste():
    sizes = np.array([padded_length(n) for n in range(1, 20_001)])
    n = np.arange(1, 20_001)
    assert np.all(sizes >= n)
    small = n <= POWER_OF_TWO_UP_TO
    # powers of two, at most twice the rows, up to 512
    assert np.all(sizes[small] & (sizes[small] - 1) == 0)
    assert np.all(sizes[small] < 2 * n[small])
    # above, at most 25 % more rows and four sizes per doubling
    assert np.all(sizes[~small] < 1.25 * n[~small])
    for k in range(10, 14):
        inside = np.unique(sizes[(n > 2**k) & (n <= 2 ** (k + 1))])
        assert len(inside) == 4, (k, inside)
    assert [padded_length(n) for n in (1, 2, 3, 7, 9, 100, 513, 1000, 1025)] == [
        1, 2, 4, 8, 16, 128, 640, 1024, 1280,
    ]  # fmt: skip
    with pytest.raises(ValueError, match="batch length must be >= 1"):
        padded_length(0)


def test_pad_rows_repeats_the_last_row_and_keeps_gradients():
    x = jnp.arange(6.0).reshape(2, 3)
    np.testing.assert_array_equal(pad_rows(x, 5, axis=1), [[0, 1, 2, 2, 2], [3, 4, 5, 5, 5]])
    np.testing.assert_array_equal(pad_rows(x, 4), [[0, 1, 2], [3, 4, 5], [3, 4, 5], [3, 4, 5]])
    # the padded rows, sliced off, give the real rows no extra cotangent
    g = jax.grad(lambda v: jnp.sum(pad_rows(v, 8)[:3] ** 2))(jnp.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(g, [2.0, 4.0, 6.0])
