import numpy as np
import pytest

from dropsph.kernels import smoothing_length
from dropsph.lattice import ball, box
from dropsph.neighbours import Boundaries, build_pairs
from dropsph.physics.surface import surface_weight

L0 = 1.0e-4


def effective_area(x, boundaries, multiplicity=1, condensed=None):
    h = smoothing_length(L0)
    pairs = build_pairs(x, h, boundaries)
    vol = np.full(len(x), L0 ** x.shape[1])
    cond = np.ones(len(x), bool) if condensed is None else condensed
    s, _, _ = surface_weight(x, vol, cond, pairs, L0, 3.1)
    return float(np.sum(s * vol)) * multiplicity, s


@pytest.mark.parametrize("radius_spacings", [10, 14, 20])
def test_circle_area(radius_spacings):
    x = ball(radius_spacings * L0, L0, 2)
    perimeter = 2 * np.pi * np.sqrt(len(x) * L0**2 / np.pi)
    area, _ = effective_area(x, Boundaries())
    assert abs(area / perimeter - 1) < 0.02


@pytest.mark.parametrize("radius_spacings", [10, 12, 20])
def test_sphere_area_octant(radius_spacings):
    x = ball(radius_spacings * L0, L0, 3, sector=True)
    r_eq = (3 * 8 * len(x) * L0**3 / (4 * np.pi)) ** (1 / 3)
    area, _ = effective_area(x, Boundaries(mirror=((0, 0.0), (1, 0.0), (2, 0.0))), multiplicity=8)
    assert abs(area / (4 * np.pi * r_eq**2) - 1) < 0.02


def test_full_sphere_equals_octant():
    r = 10 * L0
    full, _ = effective_area(ball(r, L0, 3), Boundaries())
    octant, _ = effective_area(ball(r, L0, 3, sector=True), Boundaries(mirror=((0, 0.0), (1, 0.0), (2, 0.0))), 8)
    assert full == pytest.approx(octant, rel=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
def test_flat_surface_area(dim):
    w = 6 * L0
    x = box([0.0] * dim, [w] * (dim - 1) + [20 * L0], L0)
    b = Boundaries(mirror=((dim - 1, 0.0),), periodic=tuple((a, 0.0, w) for a in range(dim - 1)))
    area, _ = effective_area(x, b)
    assert abs(area / w ** (dim - 1) - 1) < 0.01


def test_liquid_shielded_by_solids_gets_no_surface():
    # a flat liquid pool covered by four layers of solids: solids count as condensed colour
    w = 6 * L0
    x = box([0.0, 0.0], [w, 20 * L0], L0)
    b = Boundaries(mirror=((1, 0.0),), periodic=((0, 0.0, w),))
    solid_top = x[:, 1] > 16 * L0
    _, s = effective_area(x, b)
    assert np.all(s[~solid_top] < 1e-8 * s.max())
    assert s[solid_top].sum() > 0
