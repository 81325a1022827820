"""The CSF surface area (paper eq 12-13, dropsph.physics.surface) against geometric areas.

"True area" is the area of the shape whose volume is the particles' volume (a disc or sphere of
the particles' equivalent radius), so that the mass and the area of a body agree.
"""

import numpy as np
import pytest
from scipy.integrate import quad

from dropsph.kernels import cubic_spline, smoothing_length
from dropsph.lattice import ball, box
from dropsph.neighbours import Boundaries, build_pairs
from dropsph.physics.surface import kernel_surface_constants, surface_areas, surface_calibration

L0 = 1.0e-4
TOL = 0.01


def areas(x, boundaries=Boundaries(), condensed=None):
    h = smoothing_length(L0)
    pairs = build_pairs(x, h, boundaries)
    vol = np.full(len(x), L0 ** x.shape[1])
    cond = np.ones(len(x), bool) if condensed is None else condensed
    area, _ = surface_areas(x, vol, cond, pairs, L0, 3.1)
    return area


def equivalent_radius(n, dim):
    return np.sqrt(n * L0**2 / np.pi) if dim == 2 else (3 * n * L0**3 / (4 * np.pi)) ** (1 / 3)


def sphere_area(r, dim):
    return 2 * np.pi * r if dim == 2 else 4 * np.pi * r * r


def lattice_body(inside, dim, n):
    axis = np.arange(-n, n + 1) * L0
    grid = np.stack([g.ravel() for g in np.meshgrid(*([axis] * dim), indexing="ij")], axis=1)
    return grid[inside(grid)]


@pytest.mark.parametrize("radius", range(6, 41))
def test_disc_area_at_every_radius(radius):
    x = ball(radius * L0, L0, 2)
    assert areas(x).sum() / sphere_area(equivalent_radius(len(x), 2), 2) - 1 == pytest.approx(0, abs=TOL)


OCTANT = Boundaries(mirror=((0, 0.0), (1, 0.0), (2, 0.0)))


@pytest.mark.parametrize("radius", range(6, 25))
def test_sphere_octant_area_at_every_radius(radius):
    x = ball(radius * L0, L0, 3, sector=True)
    true = sphere_area(equivalent_radius(8 * len(x), 3), 3)
    assert 8 * areas(x, OCTANT).sum() / true - 1 == pytest.approx(0, abs=TOL)


def test_full_sphere_area_at_every_radius():
    errors = {}
    for radius in range(6, 25):
        full = ball(radius * L0, L0, 3)
        errors[radius] = areas(full).sum() / sphere_area(equivalent_radius(len(full), 3), 3) - 1
        if radius in (6, 13, 24):  # the octant with its mirror planes is the same body
            octant = 8 * areas(ball(radius * L0, L0, 3, sector=True), OCTANT).sum()
            assert areas(full).sum() == pytest.approx(octant, rel=1e-10)
    assert max(abs(e) for e in errors.values()) < TOL, errors


@pytest.mark.parametrize("dim", [2, 3])
def test_disc_and_sphere_off_the_lattice(dim):
    # the centre anywhere in a lattice cell
    rng = np.random.default_rng(7)
    for radius in (6.0, 9.5, 14.0):
        for _ in range(3):
            c = rng.random(dim) * L0
            x = lattice_body(lambda g: np.sum((g - c) ** 2, axis=1) <= (radius * L0) ** 2, dim, int(radius) + 2)
            true = sphere_area(equivalent_radius(len(x), dim), dim)
            assert areas(x).sum() / true - 1 == pytest.approx(0, abs=TOL)


@pytest.mark.parametrize("dim", [2, 3])
def test_flat_surface_area(dim):
    w = 6 * L0
    x = box([0.0] * dim, [w] * (dim - 1) + [20 * L0], L0)
    periodic = tuple((a, 0.0, w) for a in range(dim - 1))
    one_face = areas(x, Boundaries(mirror=((dim - 1, 0.0),), periodic=periodic)).sum()
    assert one_face / w ** (dim - 1) - 1 == pytest.approx(0, abs=1e-9)
    two_faces = areas(x, Boundaries(periodic=periodic)).sum()  # a free slab: both faces
    assert two_faces / (2 * w ** (dim - 1)) - 1 == pytest.approx(0, abs=1e-9)


def test_concave_and_convex_surfaces_of_an_annulus():
    # the hole's surface is concave; each surface on its own is right, not only the sum
    for outer, inner in ((20, 8), (24, 12), (30, 10)):
        def disc(g, r):
            return np.sum(g**2, axis=1) <= (r * L0) ** 2 * (1 - 1e-9)
        n_out = len(lattice_body(lambda g: disc(g, outer), 2, outer + 2))
        n_in = len(lattice_body(lambda g: disc(g, inner), 2, outer + 2))
        x = lattice_body(lambda g: disc(g, outer) & ~disc(g, inner), 2, outer + 2)
        a = areas(x)
        hole = np.linalg.norm(x, axis=1) < 0.5 * (outer + inner) * L0
        assert a[~hole].sum() / sphere_area(equivalent_radius(n_out, 2), 2) - 1 == pytest.approx(0, abs=TOL)
        assert a[hole].sum() / sphere_area(equivalent_radius(n_in, 2), 2) - 1 == pytest.approx(0, abs=TOL)


def test_ellipse_area():
    # curvature from 1/(3.2 l0) at the tips to 1/(50 l0) on the flanks
    for p, q in ((20, 8), (30, 10)):
        x = lattice_body(lambda g: (g[:, 0] / (p * L0)) ** 2 + (g[:, 1] / (q * L0)) ** 2 <= 1, 2, p + 2)
        s = np.sqrt(len(x) * L0**2 / (np.pi * p * q * L0**2))  # the ellipse of the particles' area
        a, b = p * L0 * s, q * L0 * s
        perimeter = np.pi * (3 * (a + b) - np.sqrt((3 * a + b) * (a + 3 * b)))  # Ramanujan, 1e-5 here
        assert areas(x).sum() / perimeter - 1 == pytest.approx(0, abs=TOL)


def test_separate_bodies_each_get_their_own_area():
    big, small = ball(12 * L0, L0, 2), ball(6 * L0, L0, 2) + [40 * L0, 0.0]
    a = areas(np.vstack([big, small]))
    assert a[: len(big)].sum() / sphere_area(equivalent_radius(len(big), 2), 2) - 1 == pytest.approx(0, abs=TOL)
    assert a[len(big):].sum() / sphere_area(equivalent_radius(len(small), 2), 2) - 1 == pytest.approx(0, abs=TOL)


def test_single_particle_and_fully_periodic_box_have_no_surface():
    assert areas(np.zeros((1, 2))).sum() == 0.0
    w = 8 * L0
    x = box([0.0, 0.0], [w, w], L0)
    assert areas(x, Boundaries(periodic=((0, 0.0, w), (1, 0.0, w)))).sum() == pytest.approx(0, abs=1e-12 * w)


def test_liquid_shielded_by_solids_gets_no_surface():
    # a flat liquid pool covered by four layers of solids: solids count as condensed colour
    w = 6 * L0
    x = box([0.0, 0.0], [w, 20 * L0], L0)
    b = Boundaries(mirror=((1, 0.0),), periodic=((0, 0.0, w),))
    solid_top = x[:, 1] > 16 * L0
    a = areas(x, b)
    assert np.all(a[~solid_top] < 1e-8 * a.max())
    assert a[solid_top].sum() > 0


@pytest.mark.parametrize("dim", [2, 3])
def test_kernel_constants_are_the_continuum_integrals(dim):
    # the closed forms against the defining integrals of the kernel's projection on the normal:
    # W1(z) = int W dA_perp, mu(z) = int W rho^2 dA_perp (the sphere bends away by rho^2 / 2R)
    h = smoothing_length(1.0)

    def w(r):
        return float(cubic_spline(r, h, dim))

    def perp(z, power):
        top = np.sqrt(max(4 * h * h - z * z, 0.0))
        if dim == 2:
            return 2 * quad(lambda y: w(np.hypot(z, y)) * y**power, 0, top)[0]
        return quad(lambda p: w(np.hypot(z, p)) * 2 * np.pi * p ** (power + 1), 0, top)[0]

    m1 = quad(lambda z: z * perp(z, 0), 0, 2 * h, points=[h])[0]
    m2 = quad(lambda z: z * z * perp(z, 0), 0, 2 * h, points=[h])[0]
    n_perp = quad(lambda z: perp(z, 2), 0, 2 * h, points=[h])[0]
    mu0 = perp(0.0, 2)
    depth, delta, beta = kernel_surface_constants(dim)
    assert quad(lambda z: perp(z, 0), 0, 2 * h, points=[h])[0] == pytest.approx(0.5, rel=1e-8)
    assert depth == pytest.approx(2 * m1, rel=1e-7)
    # delta from its definition: (A/2 - integral |grad phi|) / (A kappa / 2)
    assert delta == pytest.approx(2 * m1 - mu0 / (dim - 1), rel=1e-7)
    assert beta == pytest.approx(2 * m2 - n_perp / (dim - 1) - 2 * m1 * m1, rel=1e-7)
    # the flat lattice's band depth is the continuum's within 1 % (the lattice samples the band)
    assert surface_calibration(dim).band_depth_spacings == pytest.approx(depth, rel=0.01)


@pytest.mark.parametrize("ppr", range(6, 25))
def test_droplet_area_at_start(ppr):
    from dropsph.scenarios import REGISTRY, builtin_case

    case = builtin_case("fig1-d2law", [f"geometry.particles_per_radius={ppr}"])
    sim = REGISTRY["droplet"].simulation(case)
    r0 = case.geometry.radius_m
    assert sim.equivalent_radius() == pytest.approx(r0, rel=1e-12)
    assert sim.surface_area() / (4 * np.pi * r0**2) - 1 == pytest.approx(0, abs=TOL)


@pytest.mark.parametrize("radius", [10, 20])
def test_disordered_particles_have_area_only_at_their_surface(radius):
    # moving particles are not on a lattice: the colour gradient of a particle with a full support
    # is then the noise of the disorder (with it counted, +8 % at R = 10 and +23 % at R = 20 for
    # 0.05 l0 of jitter); only particles with a free-surface particle in their support get area
    rng = np.random.default_rng(radius)
    x0 = ball(radius * L0, L0, 2)
    x = x0 + 0.05 * L0 * rng.standard_normal(x0.shape)
    a = areas(x)
    assert a.sum() / sphere_area(equivalent_radius(len(x), 2), 2) - 1 == pytest.approx(0, abs=0.04)
    deep = np.linalg.norm(x0, axis=1) < (radius - 5) * L0  # 5 spacings in: beyond any support
    assert np.all(a[deep] == 0.0)
