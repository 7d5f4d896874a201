import numpy as np
import pytest

from sph.vectors import lengths


def test_lengths_are_numpy_s_row_norms_to_the_bit():
    rng = np.random.default_rng(0)
    v = np.vstack([rng.normal(size=(1000, 2)) * 10.0 ** rng.integers(-150, 150, (1000, 1)),
                   [[0.0, 0.0], [3.0, 4.0], [1e200, 1e200], [np.nan, 1.0], [-np.inf, 0.0]]])
    with np.errstate(over="ignore", invalid="ignore"):  # 1e200^2
        assert np.array_equal(lengths(v), np.linalg.norm(v, axis=1), equal_nan=True)
        assert lengths(v[::2]).shape == (503,)  # a strided view


def test_lengths_refuses_other_shapes():
    for shape in ((5,), (5, 3), (2, 2, 2)):
        with pytest.raises(ValueError, match=r"lengths: expected an \(N, 2\) array"):
            lengths(np.zeros(shape))
