import numpy as np
import pytest

from dropsph import Antoine, Boundaries, GasState, Models, Particles, Phase, Simulation, TransferLaw, lattice, water_liquid
from dropsph.kernels import smoothing_length
from dropsph.physics.heat import conduction_rate
from dropsph.neighbours import build_pairs

LIQ = water_liquid(320.0)


def droplet(ppr=6, radius=0.5e-3, octant=True, T=300.0, **model_kw):
    l0 = radius / ppr
    x = lattice.ball(radius, l0, 3, sector=octant)
    p = Particles.from_arrays(x, Phase.LIQUID, l0, T, LIQ.density)
    b = Boundaries(mirror=((0, 0.0), (1, 0.0), (2, 0.0))) if octant else Boundaries()
    return Simulation(p, Models(liquid=LIQ, **model_kw), b, multiplicity=8 if octant else 1)


@pytest.mark.parametrize("scheme", ["explicit", "implicit"])
def test_conduction_conserves_energy_to_round_off(scheme, rng):
    sim = droplet(scheme=scheme, dt_max=0.01)
    sim.p.T = 300.0 + 20.0 * rng.random(sim.p.n)
    e0 = np.sum(sim.p.m * LIQ.heat_capacity * sim.p.T)
    sim.run(0.3)
    e1 = np.sum(sim.p.m * LIQ.heat_capacity * sim.p.T)
    assert abs(e1 - e0) / e0 < (1e-13 if scheme == "explicit" else 1e-10)
    assert sim.p.T.max() - sim.p.T.min() < 20.0  # it did diffuse


def test_implicit_and_explicit_agree():
    runs = {}
    for scheme in ("explicit", "implicit"):
        sim = droplet(scheme=scheme, dt_max=0.002,
                      transfer=TransferLaw(GasState(360.0, 0.2), Antoine(), Antoine()))
        sim.run(0.5)
        runs[scheme] = sim.observe()["T_mean_K"]
    assert runs["implicit"] == pytest.approx(runs["explicit"], abs=0.02)


def test_liquid_lost_equals_mass_evaporated_with_particle_removal():
    law = TransferLaw(GasState(330.0, 0.0), Antoine(), Antoine(), mode="given", alpha=10.0, beta=2.0, latent_heat=False)
    sim = droplet(ppr=5, transfer=law, scheme="implicit", dt_max=0.05, max_mass_change=0.2)
    m0 = sim.p.m.sum()
    sim.run(4.0, every=0.5)
    removed = np.count_nonzero(sim.p.phase == Phase.REMOVED)
    assert removed > 0
    lost = m0 - sim.p.m[sim.p.liquid].sum()
    assert lost == pytest.approx(sim.evaporated_mass, rel=1e-12)
    assert np.all(sim.p.m >= 0)


def test_octant_with_mirrors_equals_full_sphere():
    law = TransferLaw(GasState(373.15, 0.5), Antoine(), Antoine())
    obs = []
    for octant in (True, False):
        sim = droplet(ppr=5, octant=octant, T=313.15, transfer=law, scheme="implicit", dt_max=0.02)
        sim.run(1.0)
        obs.append(sim.observe())
    for key in ("T_mean_K", "T_surface_K", "liquid_mass_kg", "evaporation_rate_kg_s"):
        assert obs[0][key] == pytest.approx(obs[1][key], rel=1e-9)


def test_heat_transfer_without_evaporation_keeps_mass():
    law = TransferLaw(GasState(350.0, 0.1), Antoine(), Antoine(), mass=False)
    sim = droplet(transfer=law, scheme="implicit", dt_max=0.05)
    m0 = sim.p.m.copy()
    sim.run(1.0)
    assert np.array_equal(sim.p.m, m0)
    assert sim.observe()["T_mean_K"] > 300.5


def test_slab_conduction_matches_erf_solution_and_converges():
    """1-D particles: an erf profile at t0 evolved to t1 against the exact erf at t1."""
    from scipy.special import erf

    kappa = LIQ.conductivity / (LIQ.density * LIQ.heat_capacity)
    t0, t1, length = 5.0, 15.0, 16e-3

    def exact(x, t):
        return 300.0 + 10.0 * erf(x / (2.0 * np.sqrt(kappa * t)))

    errors, spacings = [], [1e-4, 7e-5, 5e-5]  # m
    for l0 in spacings:
        x = (np.arange(-length / 2, length / 2, l0) + 0.5 * l0)[:, None]
        p = Particles.from_arrays(x, Phase.LIQUID, l0, exact(x[:, 0], t0), LIQ.density)
        sim = Simulation(p, Models(liquid=LIQ, scheme="explicit", dt_max=1.0), geometry="basin")
        sim.t = t0
        sim.run(t1)
        inner = np.abs(x[:, 0]) < length / 4
        errors.append(np.sqrt(np.mean((sim.p.T[inner] - exact(x[inner, 0], t1)) ** 2)))
    rate = np.polyfit(np.log(spacings), np.log(errors), 1)[0]
    assert errors[-1] < 2e-4  # K, on a 10 K step
    assert rate > 1.8, f"measured order {rate:.2f}"


def test_eq11_as_printed_stalls_at_the_lattice_quadrature_error():
    from scipy.special import erf

    kappa = LIQ.conductivity / (LIQ.density * LIQ.heat_capacity)
    l0 = 5e-5
    x = (np.arange(-8e-3, 8e-3, l0) + 0.5 * l0)[:, None]
    exact = lambda x, t: 300.0 + 10.0 * erf(x / (2.0 * np.sqrt(kappa * t)))  # noqa: E731
    errs = {}
    for renormalise in (False, True):
        p = Particles.from_arrays(x, Phase.LIQUID, l0, exact(x[:, 0], 5.0), LIQ.density)
        sim = Simulation(p, Models(liquid=LIQ, scheme="explicit", renormalise=renormalise), geometry="basin")
        sim.t = 5.0
        sim.run(15.0)
        inner = np.abs(x[:, 0]) < 4e-3
        errs[renormalise] = np.sqrt(np.mean((sim.p.T[inner] - exact(x[inner, 0], 15.0)) ** 2))
    assert errs[False] > 100 * errs[True]


def test_conduction_rate_vanishes_for_uniform_temperature():
    l0 = 1e-4
    x = lattice.ball(1e-3, l0, 3)
    pairs = build_pairs(x, smoothing_length(l0))
    n = len(x)
    r = conduction_rate(np.full(n, 310.0), np.full(n, 0.6), np.full(n, 4180.0), np.full(n, 1e-9), np.full(n, 1000.0), pairs)
    assert np.allclose(r, 0.0, atol=1e-12)


def test_fickian_diffusion_conserves_and_matches_erf():
    from scipy.special import erf

    from dropsph.operators import diffusion_rate, lattice_laplacian_factor

    D, l0 = 2.5e-5, 2e-4
    x = (np.arange(-0.04, 0.04, l0) + 0.5 * l0)[:, None]
    pairs = build_pairs(x, smoothing_length(l0))
    vol = np.full(len(x), l0)
    exact = lambda t: 5000.0 + 1000.0 * erf(x[:, 0] / (2 * np.sqrt(D * t)))  # noqa: E731
    p = exact(1.0)
    total0 = np.sum(vol * p)
    dt = 0.1 * l0**2 / D
    scale = lattice_laplacian_factor(1)
    for _ in range(int(round(2.0 / dt))):
        p = p + dt * diffusion_rate(p, np.full(len(x), D), np.ones(len(x)), vol, np.ones(len(x)), pairs, scale)
    t = 1.0 + int(round(2.0 / dt)) * dt
    assert np.sum(vol * p) == pytest.approx(total0, rel=1e-13)
    inner = np.abs(x[:, 0]) < 0.02
    assert np.max(np.abs(p - exact(t))[inner]) < 0.5  # Pa, on a 2000 Pa step
