import numpy as np
import pytest
from scipy.integrate import quad

from dropsph.kernels import cubic_spline, cubic_spline_derivative, smoothing_length
from dropsph.lattice import box


@pytest.mark.parametrize("dim", [2, 3])
def test_kernel_integrates_to_one_on_fine_lattice(dim):
    h = 1.0
    dx = h / 12 if dim == 2 else h / 8
    x = box([-2.0 * h] * dim, [2.0 * h] * dim, dx)
    total = cubic_spline(np.linalg.norm(x, axis=1), h, dim).sum() * dx**dim
    assert abs(total - 1.0) < 1e-6


def test_kernel_integrates_to_one_exactly_1d_2d_3d():
    h = 0.7
    one_d = 2 * quad(lambda r: cubic_spline(r, h, 1), 0, 2 * h, points=[h])[0]
    two_d = quad(lambda r: 2 * np.pi * r * cubic_spline(r, h, 2), 0, 2 * h, points=[h])[0]
    three_d = quad(lambda r: 4 * np.pi * r**2 * cubic_spline(r, h, 3), 0, 2 * h, points=[h])[0]
    assert one_d == pytest.approx(1.0, abs=1e-10)
    assert two_d == pytest.approx(1.0, abs=1e-10)
    assert three_d == pytest.approx(1.0, abs=1e-10)


def test_paper_2d_prefactor_would_not_normalise():
    """Eq 8 as printed, ``15/(14 pi h^2)`` times the printed shape, integrates to 3 in 2-D; the
    kernel used is that shape with ``5/(14 pi h^2)``."""
    h = 0.8

    def shape(r):
        q = r / h
        return (2 - q) ** 3 - 4 * (1 - q) ** 3 if q < 1 else ((2 - q) ** 3 if q < 2 else 0.0)

    printed = quad(lambda r: 2 * np.pi * r * 15 / (14 * np.pi * h * h) * shape(r), 0, 2 * h, points=[h])[0]
    assert printed == pytest.approx(3.0, abs=1e-10)
    r = np.linspace(0.0, 2.2 * h, 50)
    assert np.allclose(cubic_spline(r, h, 2), [5 / (14 * np.pi * h * h) * shape(v) for v in r], rtol=1e-13, atol=0)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_derivative_matches_finite_difference(dim):
    h = 1.3
    r = np.linspace(0.01, 2.7, 200)
    e = 1e-6
    fd = (cubic_spline(r + e, h, dim) - cubic_spline(r - e, h, dim)) / (2 * e)
    assert np.allclose(cubic_spline_derivative(r, h, dim), fd, atol=1e-6)
    assert np.all(cubic_spline(r[r >= 2 * h], h, dim) == 0)


def test_smoothing_length_from_cutoff():
    assert smoothing_length(0.25e-3, 3.1) == pytest.approx(0.3875e-3)
