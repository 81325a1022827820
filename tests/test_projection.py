import numpy as np
import pytest

from dropsph import Particles, Phase, lattice
from dropsph.isph import FlowModels, FlowSolver
from dropsph.kernels import smoothing_length
from dropsph.neighbours import build_pairs
from dropsph.operators import density_summation
from dropsph.physics.momentum import pressure_acceleration
from dropsph.physics.projection import PressureSolver, divergence, exact_projection_matrix, free_surface, ppe_matrix

L0 = 0.25e-3
RHO = 998.0


def patch(n=20, noise=0.0, rng=None, velocity=None):
    x = lattice.box([0, 0], [n * L0, n * L0], L0)
    if noise:
        x = x + rng.normal(0, noise * L0, x.shape)
    return Particles.from_arrays(x, Phase.LIQUID, L0, 300.0, RHO, velocity=velocity)


def swirl(x, n=20, amplitude=1e-3):
    k = 2 * np.pi / (n * L0)
    return amplitude * np.stack([np.sin(k * x[:, 1]) * np.cos(2 * k * x[:, 0]),
                                 np.cos(k * x[:, 0] + 0.3) * np.sin(3 * k * x[:, 1])], axis=1)


def test_exact_ppe_is_symmetric_and_consistent_with_the_operators(rng):
    p = patch(noise=0.05, rng=rng)
    pairs = build_pairs(p.x, smoothing_length(L0))
    vol = p.volume
    free = free_surface(vol, pairs)
    A, D, G = exact_projection_matrix(vol, p.m, p.rho, pairs, free)
    assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
    v = rng.normal(size=p.x.shape)
    q = rng.normal(size=p.n)
    assert np.allclose(D @ v.ravel(), divergence(v, vol, pairs))
    assert np.allclose((G @ q).reshape(p.n, 2), pressure_acceleration(q, p.m, p.rho, pairs))
    assert 0 < free.sum() < p.n


@pytest.mark.parametrize("ppe, reduction", [("exact", 1e-14), ("shao-lo", None)])
def test_projection_reduces_the_predictor_divergence(rng, ppe, reduction):
    p = patch(noise=0.05, rng=rng)
    p.v = swirl(p.x)
    solver = FlowSolver(p, FlowModels(viscosity=0.0, ppe=ppe, tol=1e-10))
    solver.step(1e-4)
    last = solver.last
    free = last["free"]
    before = np.sqrt(np.mean(last["div_predictor"][~free] ** 2))
    after = np.sqrt(np.mean(divergence(solver.p.v, p.volume, last["pairs"])[~free] ** 2))
    if reduction is not None:
        assert after < reduction * before  # divergence-free to round-off (6e-16 of the predictor's measured)
    else:
        assert after < before  # Shao & Lo's approximate projection: a partial reduction


def test_patch_at_rest_with_pressure_only_stays_at_rest():
    p = patch(n=12)
    x0 = p.x.copy()
    solver = FlowSolver(p, FlowModels(viscosity=0.0))
    for _ in range(1000):
        solver.step(1e-4)
    assert np.max(np.linalg.norm(p.x - x0, axis=1)) < 0.01 * L0


def closed_body_volume(p):
    pairs = build_pairs(p.x, smoothing_length(L0))
    return float(np.sum(p.m / density_summation(p.m, pairs)))


@pytest.mark.parametrize("steps, shifting, method", [(300, 0.0, "auto"), (300, 2.0, "auto"), (300, 0.0, "amg"), (300, 0.0, "sgs"),
                                                     (300, 0.0, "matrix-free"),
                                                     pytest.param(10_000, 0.0, "auto", marks=pytest.mark.validation),
                                                     pytest.param(10_000, 0.0, "amg", marks=pytest.mark.validation),
                                                     pytest.param(10_000, 0.0, "sgs", marks=pytest.mark.validation),
                                                     pytest.param(10_000, 0.0, "matrix-free", marks=pytest.mark.validation)])
def test_closed_liquid_body_keeps_its_volume(steps, shifting, method):
    """Within 1 % of its volume, with the direct solve (``auto`` at this size) and with the
    iterative ones at their default tolerance (the matrix-free CG with its single-precision
    product, as on droplets above ``PressureSolver.matrix_free_from``)."""
    p = patch(n=12)
    p.v = swirl(p.x, n=12, amplitude=2e-3)
    v0 = closed_body_volume(p)
    models = FlowModels(viscosity=1e-3, shifting=shifting)
    models.solver.method = method
    solver = FlowSolver(p, models)
    for _ in range(steps):
        solver.step(2e-4)
        assert models.solver.used == ("direct" if method == "auto" else method)
    assert abs(closed_body_volume(p) / v0 - 1) < 0.01
    moved = np.max(np.linalg.norm(p.v, axis=1))
    assert moved > 0  # it did flow


@pytest.mark.parametrize("method", ["direct", "amg", "sgs"])
def test_pressure_solver_methods(method):
    s = PressureSolver(tol=1e-10, method=method)
    p = patch(n=10)
    pairs = build_pairs(p.x, smoothing_length(L0))
    free = free_surface(p.volume, pairs)
    A = ppe_matrix(p.volume, p.rho, pairs, 0.1 * pairs.h, free)
    b = np.where(free, 0.0, 1.0)
    x = s.solve(A, b)
    assert s.residual < 1e-9
    assert (s.iterations > 0) == (method != "direct") and s.used == method
    assert np.all(x[~free] > 0)  # -Laplacian p = positive source gives positive pressure


def test_neutrally_buoyant_disc_in_liquid_at_rest_stays_at_rest():
    x = lattice.box([0, 0], [14 * L0, 14 * L0], L0)
    centre = np.array([7 * L0, 7 * L0])
    in_disc = np.linalg.norm(x - centre, axis=1) < 3 * L0
    p = Particles.from_arrays(x, np.where(in_disc, Phase.SOLID, Phase.LIQUID), L0, 300.0, RHO,
                              body=np.where(in_disc, 0, -1))
    x0 = p.x.copy()
    solver = FlowSolver(p, FlowModels(viscosity=1e-3))
    for _ in range(200):
        solver.step(1e-3)
    assert np.max(np.linalg.norm(p.x - x0, axis=1)) < 1e-6 * L0
    d = np.linalg.norm(p.x[in_disc][:, None] - p.x[in_disc][None], axis=-1)
    d0 = np.linalg.norm(x0[in_disc][:, None] - x0[in_disc][None], axis=-1)
    assert np.max(np.abs(d - d0)) < 1e-10 * d0.max()


@pytest.mark.validation
def test_square_patch_with_cohesion_relaxes_to_a_disc():
    from scipy.spatial import ConvexHull

    from dropsph.physics.pairwise import strength_table

    p = patch(n=20)
    solver = FlowSolver(p, FlowModels(viscosity=1e-3, cohesion=strength_table(50 * L0)))
    hull = ConvexHull(p.x)
    assert 4 * np.pi * hull.volume / hull.area**2 == pytest.approx(np.pi / 4)  # a square
    while solver.t < 2.5:
        solver.step(min(solver.stable_dt(), 5e-3))
    hull = ConvexHull(p.x)
    assert 4 * np.pi * hull.volume / hull.area**2 > 0.95


def test_particle_shifting_evens_out_a_disordered_patch(rng):
    from scipy.spatial import ConvexHull

    from dropsph.physics.shifting import shifting_displacement

    p = patch(n=16, noise=0.2, rng=rng)
    h = smoothing_length(L0)

    def concentration_spread(x):
        pairs = build_pairs(x, h)
        free = free_surface(p.volume, pairs)
        c = density_summation(p.volume, pairs)  # particle concentration sum_j V_j W_ij
        return np.std(c[~free]) / np.mean(c[~free])

    x = p.x.copy()
    for _ in range(30):
        pairs = build_pairs(x, h)
        x = x + shifting_displacement(p.volume, pairs, free_surface(p.volume, pairs), 0.2 * L0**2, L0)
    assert concentration_spread(x) < 0.5 * concentration_spread(p.x)
    assert ConvexHull(x).volume < 1.02 * ConvexHull(p.x).volume  # the free surface does not swell


def test_one_pass_exact_ppe_equals_the_sparse_product(monkeypatch):
    from dropsph.neighbours import Boundaries, build_pairs
    from dropsph.physics.exact_operator import ROW_ROOM
    from dropsph.physics.projection import (exact_projection_matrix, exact_projection_operator, free_surface,
                                            free_surface_renormalisation)

    l0 = 0.25e-3
    rng = np.random.default_rng(3)
    ball, box = lattice.ball, lattice.box
    layouts = [(ball(12 * l0, l0, 2), Boundaries()),
               (box((0, 0), (10 * l0, 10 * l0), l0), Boundaries(mirror=((0, 0.0),), periodic=((1, 0.0, 10 * l0),))),
               (ball(4 * l0, l0, 3), Boundaries())]
    for x, b in layouts:
        x = x + 0.1 * l0 * rng.standard_normal(x.shape)
        if b.mirror:
            x[:, 0] = np.abs(x[:, 0])
        pairs = build_pairs(x, 1.55 * l0, b)
        n = len(x)
        vol = np.full(n, l0 ** x.shape[1])
        rho = 998.0 * (1 + 0.1 * rng.random(n))
        free = free_surface(vol, pairs, 0.75)
        A, _, _ = exact_projection_matrix(vol, vol * rho, rho, pairs, free)
        B = exact_projection_operator(vol, vol * rho, rho, pairs, free)
        assert abs(A - B).max() <= 1e-12 * abs(A).max()
        # with the free-surface rows of G renormalised (not symmetric any more)
        L = free_surface_renormalisation(vol, pairs, free)
        A, _, _ = exact_projection_matrix(vol, vol * rho, rho, pairs, free, L)
        B = exact_projection_operator(vol, vol * rho, rho, pairs, free, L)
        assert abs(A - B).max() <= 1e-12 * abs(A).max()
        K = A[~free][:, ~free]
        assert abs(K - K.T).max() > 1e-3 * abs(K).max()
        # the one-pass assembly writes the rows of the two passes: to the bit, whether every row
        # fits its block's room, some are counted first, or every block overflows
        for renormal in (None, L):
            ref = None
            for room in (ROW_ROOM[x.shape[1]], 3.2, 0.1):
                monkeypatch.setitem(ROW_ROOM, x.shape[1], room)
                B = exact_projection_operator(vol, vol * rho, rho, pairs, free, renormal)
                got = (B.indptr, B.indices, B.data)
                if ref is not None:
                    assert all(np.array_equal(a, b) for a, b in zip(got, ref))
                ref = got


@pytest.mark.parametrize("dim", [2, 3])
def test_free_surface_renormalisation_makes_the_one_sided_gradient_exact(rng, dim):
    """On the free surface the support is one-sided: the plain difference gradient of a linear
    field is about half of it; renormalised it is exact (to round-off) on every free particle."""
    from dropsph.physics.projection import free_surface_renormalisation, renormalised_rows

    x = lattice.ball(6 * L0, L0, dim) + 0.05 * L0 * rng.standard_normal((len(lattice.ball(6 * L0, L0, dim)), dim))
    pairs = build_pairs(x, smoothing_length(L0))
    vol = np.full(len(x), L0**dim)
    free = free_surface(vol, pairs)
    slope = np.arange(1.0, dim + 1.0)
    f = x @ slope
    grad = pairs.xij * (pairs.dwdr / pairs.r)[:, None]
    raw = np.stack([np.bincount(pairs.i, weights=vol[pairs.j] * (f[pairs.j] - f[pairs.i]) * grad[:, a], minlength=len(x))
                    for a in range(dim)], axis=1)
    fixed = renormalised_rows(raw, free_surface_renormalisation(vol, pairs, free))
    assert np.allclose(fixed[free], slope, rtol=1e-9)
    assert np.median(np.linalg.norm(raw[free] - slope, axis=1)) > 0.2 * np.linalg.norm(slope)
    assert np.array_equal(fixed[~free], raw[~free])  # interior rows untouched


@pytest.mark.parametrize("method", ["direct", "amg"])
def test_pressure_solver_solves_the_renormalised_ppe(method):
    """The exact PPE with renormalised free-surface rows, solved as a general system
    (``symmetric=False``), as the surface tension's step does: the direct path (the band's
    factor) and AMG-GMRES both solve it to tolerance and agree.  It is symmetric to round-off
    (each renormalisation matrix inverts a symmetric one), though its rows differ from the
    plain PPE's."""
    from dropsph.physics.projection import (exact_projection_operator, free_surface_renormalisation,
                                            symmetric_to_round_off)

    p = patch(n=12)
    pairs = build_pairs(p.x, smoothing_length(L0))
    free = free_surface(p.volume, pairs)
    A = exact_projection_operator(p.volume, p.m, p.rho, pairs, free, free_surface_renormalisation(p.volume, pairs, free))
    plain = exact_projection_operator(p.volume, p.m, p.rho, pairs, free)
    assert symmetric_to_round_off(A) and abs(A - plain).max() > 1e-3 * np.abs(plain.diagonal()).min()
    b = np.where(free, 0.0, 1.0) * np.abs(A).max()
    s = PressureSolver(tol=1e-10, method=method)
    x = s.solve(A, b, symmetric=False)
    assert s.residual < 1e-9
    reference = PressureSolver(method="direct").solve(A, b, symmetric=False)
    assert np.allclose(x, reference, rtol=1e-6, atol=1e-9 * np.abs(reference).max())


def test_the_step_reuses_the_time_step_limits_accelerations_only_for_the_same_state(rng):
    """``stable_dt`` and the step after it share one evaluation of the forces; the step equals one
    computed afresh, and a changed viscosity or velocity is not served from the kept result."""
    from dropsph.physics.pairwise import strength_table

    def solver():
        p = patch(n=12, noise=0.05, rng=np.random.default_rng(3))
        p.v = swirl(p.x, n=12)
        return FlowSolver(p, FlowModels(viscosity=1e-3, cohesion=strength_table(50 * L0)))

    kept, fresh = solver(), solver()
    for _ in range(3):
        dt = kept.stable_dt()
        assert dt == fresh.stable_dt()
        fresh._acc_cache = None  # the step computes its forces again
        kept.step(dt)
        fresh.step(dt)
        assert np.array_equal(kept.p.x, fresh.p.x) and np.array_equal(kept.p.v, fresh.p.v)
    pairs = kept.pairs()
    a = kept.accelerations(pairs)
    kept.models.viscosity = 2e-3
    assert not np.array_equal(kept.accelerations(pairs), a)
    kept.models.viscosity = 1e-3
    assert np.array_equal(kept.accelerations(pairs), a)
    kept.p.v = kept.p.v * 1.5
    assert not np.array_equal(kept.accelerations(pairs), a)


@pytest.mark.parametrize("method", ["amg", "sgs", "matrix-free"])
def test_iterative_projection_leaves_under_a_hundredth_of_the_predictor_divergence(rng, method):
    """The iterative paths (AMG-, Gauss-Seidel- and Jacobi-preconditioned CG, the last on the
    single-precision matrix-free product) at their default tolerance
    (3e-3) on a 5 %-perturbed lattice: the divergence after the projection is below 1 % of the
    predictor's on every measure."""
    p = patch(noise=0.05, rng=rng)
    p.v = swirl(p.x)
    models = FlowModels(viscosity=0.0)
    models.solver.method = method
    solver = FlowSolver(p, models)
    solver.step(1e-4)
    last = solver.last
    free = last["free"]
    before = divergence(last["v_star"], p.volume, last["pairs"])[~free]
    after = divergence(solver.p.v, p.volume, last["pairs"])[~free]
    assert models.solver.used == method and models.solver.iterations > 0
    assert np.sqrt(np.mean(after ** 2)) < 1e-2 * np.sqrt(np.mean(before ** 2))
    assert np.max(np.abs(after)) < 1e-2 * np.max(np.abs(before))


def test_auto_solver_takes_the_direct_solve_for_small_and_an_iterative_one_for_large_systems():
    """Above the direct limit: the Gauss-Seidel-preconditioned CG for a symmetric 2-D system,
    the multigrid for a 3-D or a non-symmetric one."""
    s = PressureSolver(direct_nonzeros=1000)
    p = patch(n=10)
    pairs = build_pairs(p.x, smoothing_length(L0))
    free = free_surface(p.volume, pairs)
    A = ppe_matrix(p.volume, p.rho, pairs, 0.1 * pairs.h, free)
    assert A.nnz > 1000 and not s.uses_direct(A) and PressureSolver().uses_direct(A)
    assert PressureSolver(direct_limit=10).uses_direct(A) and not PressureSolver(direct_limit=10).uses_direct(A, symmetric=False)
    b = np.where(free, 0.0, 1.0)
    s = PressureSolver(direct_nonzeros=1000, direct_limit=10)
    for dim, symmetric, used in ((2, True, "sgs"), (3, True, "amg"), (2, False, "amg")):
        x = s.solve(A, b, symmetric=symmetric, dim=dim)
        assert s.used == used and s.residual <= s.tol
        assert np.linalg.norm(A @ x - b) <= 1.01 * s.tol * np.linalg.norm(b)


def test_sweep_preconditioned_cg_falls_back_to_the_multigrid_when_it_does_not_converge():
    p = patch(n=12)
    pairs = build_pairs(p.x, smoothing_length(L0))
    free = free_surface(p.volume, pairs)
    A = ppe_matrix(p.volume, p.rho, pairs, 0.1 * pairs.h, free)
    b = np.where(free, 0.0, 1.0)
    s = PressureSolver(tol=1e-10, method="sgs", maxiter=2)
    with pytest.raises(RuntimeError, match="did not converge"):
        s.solve(A, b)  # neither path gets to 1e-10 in two iterations
    s = PressureSolver(tol=1e-6, method="sgs", maxiter=400)
    s.solve(A, b)
    assert s.used == "sgs" and s.residual <= 1e-6


def test_the_parallel_csr_product_and_the_dropped_matrix_equal_scipy():
    import scipy.sparse as sp

    from dropsph.physics.projection import csr_product, drop_weak_entries, symmetric_gauss_seidel

    rng = np.random.default_rng(3)
    A = sp.random(300, 300, density=0.05, random_state=4, format="csr")
    A = (A + A.T + sp.identity(300) * 5.0).tocsr()
    x = rng.normal(size=300)
    assert np.allclose(csr_product(A).matvec(x), A @ x, rtol=1e-14, atol=1e-14)
    d = np.sqrt(np.abs(A.diagonal()))
    for drop in (0.0, 0.05, 0.2, 10.0):
        M = drop_weak_entries(A, drop).tocoo()
        dense = A.toarray()
        keep = (np.abs(dense) >= drop * np.outer(d, d)) | np.eye(300, dtype=bool)
        assert np.array_equal(M.toarray(), np.where(keep, dense, 0.0))
    # the sweep is symmetric: (P u) . v = u . (P v)
    P = symmetric_gauss_seidel(A)
    u, v = rng.normal(size=300), rng.normal(size=300)
    assert abs(P.matvec(u) @ v - u @ P.matvec(v)) < 1e-12 * np.linalg.norm(u) * np.linalg.norm(v)


@pytest.mark.parametrize("parallel", [False, True])
def test_the_compiled_sweep_cg_solves_to_its_tolerance_like_pyamgs(parallel, monkeypatch):
    """:func:`~dropsph.physics.krylov.sgs_cg` (its one-thread compiled loop and its loop with
    parallel products) reaches the relative residual asked for, takes the iterations of pyamg's
    CG with the same sweep within one, keeps the start where it already meets the tolerance,
    and returns NaNs when it cannot converge within ``maxiter``."""
    import pyamg

    from dropsph.physics import krylov

    if parallel:
        monkeypatch.setattr(krylov, "PARALLEL_ROWS", 1)
    A = pyamg.gallery.poisson((40, 40), format="csr")
    b = np.random.default_rng(5).normal(size=A.shape[0])
    M = krylov.drop_weak_entries(A, 0.05)
    x, its = krylov.sgs_cg(A, M, b, None, 1e-8, 500)
    assert np.linalg.norm(b - A @ x) <= 1e-8 * np.linalg.norm(b)
    res = []
    pyamg.krylov.cg(A, b, tol=1e-8, maxiter=500, M=krylov.symmetric_gauss_seidel(M), residuals=res)
    assert abs(its - (len(res) - 1)) <= 1 and its > 10
    x2, its2 = krylov.sgs_cg(A, M, b, x, 1e-8, 500)
    assert its2 == 0 and np.array_equal(x2, x)
    x3, _ = krylov.sgs_cg(A, M, b, None, 1e-12, 2)
    assert np.all(np.isnan(x3))


def test_pressure_solver_falls_back_to_the_whole_matrix_when_the_dropped_one_is_indefinite():
    """Dropping every off-diagonal entry (drop = 10) leaves the diagonal, a fine preconditioner;
    a drop that removes too much to converge in ``maxiter`` is repeated on the whole matrix."""
    p = patch(n=12)
    pairs = build_pairs(p.x, smoothing_length(L0))
    free = free_surface(p.volume, pairs)
    from dropsph.physics.projection import drop_weak_entries, exact_projection_operator

    A = exact_projection_operator(p.volume, p.m, p.rho, pairs, free)
    kept = drop_weak_entries(A, 0.05)
    assert kept.nnz < A.nnz and np.array_equal(kept.diagonal(), A.diagonal())
    d = np.sqrt(A.diagonal())
    assert np.all(np.abs(kept.tocoo().data) >= 0.05 * (d[kept.tocoo().row] * d[kept.tocoo().col]) - 1e-30)
    b = np.where(free, 0.0, 1.0) * np.abs(A).max()
    s = PressureSolver(tol=1e-8, method="amg", maxiter=3, drop=1e6)
    with pytest.raises(RuntimeError, match="did not converge"):
        s.solve(A, b)
    s = PressureSolver(tol=1e-8, method="amg", maxiter=400, drop=0.5)
    x = s.solve(A, b)
    assert s.residual < 1e-7
    assert np.allclose(A @ x, b, atol=1e-6 * np.abs(b).max())


def taylor_green(n, nu=1e-6, re=100.0):
    L = n * L0
    x = lattice.box([0, 0], [L, L], L0)
    k = 2 * np.pi / L
    u = re * nu / L
    v = u * np.stack([-np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]), np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])], axis=1)
    return Particles.from_arrays(x, Phase.LIQUID, L0, 300.0, RHO, velocity=v), L, k


@pytest.mark.parametrize("n, method", [pytest.param(64, "auto", marks=pytest.mark.validation),
                                       pytest.param(64, "sgs", marks=pytest.mark.validation), (32, "auto"), (32, "amg")])
def test_taylor_green_vortex_decays_at_the_exact_rate(n, method):
    """Periodic Taylor-Green vortex (Re = 100): the kinetic energy decays as exp(-4 nu k^2 t).  The
    liquid fills its periodic cell (``free_surface=False``), so it is projected as enclosed (Shao &
    Lo's Laplacian with the difference-form gradient), with particle shifting (A = 5) and the
    velocity's Taylor correction.  Over one decay time (the e-folding of the energy) at CFL 0.05
    the energy stays within 2 % of the exact decay at every tenth of it (64^2, the direct solve that
    ``auto`` takes, 36 s, and the compiled sweep, 14 s: 1.04 % measured; 32^2: 0.44 %).  Without the
    shifting it was 41 % low at the end (32^2); with the exact projection's symmetric gradient 81 %
    (docs/method.md)."""
    from dropsph.neighbours import Boundaries

    nu = 1e-6
    p, L, k = taylor_green(n, nu)
    ke0 = np.sum(p.v ** 2)
    models = FlowModels(viscosity=nu * RHO, shifting=5.0, free_surface=False)
    models.solver.method = method
    solver = FlowSolver(p, models, Boundaries(periodic=((0, 0.0, L), (1, 0.0, L))))
    tau = 1 / (4 * nu * k * k)
    errors, iterations = [], []
    for tenth in range(1, 11):
        while solver.t < tenth * tau / 10 * (1 - 1e-12):
            solver.step(min(solver.stable_dt(cfl=0.05), tenth * tau / 10 - solver.t))
            iterations.append(models.solver.iterations)
        errors.append(np.sum(p.v ** 2) / ke0 / np.exp(-solver.t / tau) - 1)
    assert max(np.abs(errors)) < 0.02, errors
    assert abs(-np.log(np.sum(p.v ** 2) / ke0) / solver.t * tau - 1) < 0.02  # the rate over the whole decay
    assert np.all((p.x >= 0) & (p.x < L))  # wrapped back into the periodic cell
    assert max(iterations) <= (0 if models.solver.used == "direct" else 30)


def test_an_enclosed_disordered_liquid_is_projected_with_a_gradient_free_of_its_constant():
    """A liquid filling a 5 %-perturbed periodic cell: the projection reduces the divergence of a
    swirl (measured: to 0.165 of the predictor's).  With the exact projection's symmetric gradient,
    which does not vanish for the pressure's free constant on a disordered lattice, the divergence
    grew to 2.6 times the predictor's."""
    from dropsph.neighbours import Boundaries

    n, rng = 24, np.random.default_rng(3)
    L, k = n * L0, 2 * np.pi / (n * L0)
    x = np.mod(lattice.box([0, 0], [L, L], L0) + 0.05 * L0 * rng.standard_normal((n * n, 2)), L)
    v = 1e-3 * np.stack([np.sin(k * x[:, 1]) + 0.3 * np.cos(2 * k * x[:, 0]), np.cos(k * x[:, 0]) * np.sin(2 * k * x[:, 1])], 1)
    p = Particles.from_arrays(x, Phase.LIQUID, L0, 300.0, RHO, velocity=v)
    solver = FlowSolver(p, FlowModels(viscosity=0.0, tol=1e-10), Boundaries(periodic=((0, 0.0, L), (1, 0.0, L))))
    solver.step(1e-4)
    last = solver.last
    assert not np.any(last["free"])  # enclosed by the free-surface test too
    before = divergence(last["v_star"], p.volume, last["pairs"])
    after = divergence(p.v, p.volume, last["pairs"])
    assert np.sqrt(np.mean(after ** 2)) < 0.25 * np.sqrt(np.mean(before ** 2))


def test_the_shifted_velocity_follows_a_linear_flow_exactly(rng):
    """The Taylor correction after shifting: ``v + (dx . grad) v`` is the velocity at the shifted
    position for a linear field on a disordered particle set, also beside a mirror plane (whose
    ghosts flip the normal component)."""
    from dropsph.neighbours import Boundaries
    from dropsph.physics.shifting import shifted_velocity

    x = lattice.box([0, 0], [14 * L0, 14 * L0], L0) + 0.5 * L0
    x = x + rng.uniform(-0.1, 0.1, x.shape) * L0
    vol = np.full(len(x), L0 * L0)
    dx = rng.uniform(-0.1, 0.1, x.shape) * L0
    # dv_c / dx_a; beside the plane y = 0 a field its mirror image continues: v_x even, v_y odd in y
    for b, grad in ((Boundaries(), [[0.3, -1.2], [0.7, 0.4]]), (Boundaries(mirror=((1, 0.0),)), [[0.3, 0.0], [0.0, 0.4]])):
        pairs = build_pairs(x, smoothing_length(L0), b)
        got = shifted_velocity(x @ np.transpose(grad), dx, vol, pairs)
        assert np.allclose(got, (x + dx) @ np.transpose(grad), rtol=0, atol=1e-9 * np.abs(x @ np.transpose(grad)).max())
        assert not np.allclose(got, x @ np.transpose(grad), rtol=0, atol=1e-3 * np.abs(x @ np.transpose(grad)).max())


def test_the_iterative_solve_is_repeatable_and_leaves_numpy_random_alone():
    """pyamg draws the start vector of its spectral-radius estimate from numpy's global
    generator: one matrix must give one answer (runs repeat and resume bit for bit), and the
    caller's random stream is not consumed."""
    import pyamg

    from dropsph.physics.projection import PressureSolver

    A = pyamg.gallery.poisson((60, 60), format="csr")
    b = np.random.default_rng(3).normal(size=A.shape[0])
    solver = PressureSolver(tol=1e-3, method="amg", drop=0.0)
    np.random.seed(11)
    x1 = solver.solve(A, b)
    after = np.random.rand()
    np.random.seed(12)
    x2 = solver.solve(A, b)
    np.random.seed(11)
    assert np.random.rand() == after  # the solve drew nothing from the caller's stream
    assert solver.used == "amg" and np.array_equal(x1, x2)


def test_the_matrix_free_exact_operator_equals_the_matrix(monkeypatch):
    """``ExactOperator``'s product and diagonal against the assembled ``V D G`` (2-D, 3-D, mirror
    and periodic ghosts): with double-precision gradients its product is the matrix's to
    round-off; with the single-precision ones it takes by default, it is the product of the matrix
    assembled from those rounded gradients to round-off, and the double-precision matrix's within
    1e-6 (relative, on the rows that are not free surface)."""
    from dropsph.neighbours import Boundaries
    from dropsph.physics.exact_operator import ExactOperator

    l0 = 0.25e-3
    rng = np.random.default_rng(5)
    layouts = [(lattice.ball(12 * l0, l0, 2), Boundaries()),
               (lattice.box((0, 0), (10 * l0, 10 * l0), l0), Boundaries(mirror=((0, 0.0),), periodic=((1, 0.0, 10 * l0),))),
               (lattice.ball(5 * l0, l0, 3), Boundaries()),
               (lattice.box((0, 0, 0), (6 * l0,) * 3, l0), Boundaries(mirror=((2, 0.0),), periodic=((0, 0.0, 6 * l0),)))]
    for x, b in layouts:
        x = x + 0.1 * l0 * rng.standard_normal(x.shape)
        for axis, at in b.mirror:
            x[:, axis] = at + np.abs(x[:, axis] - at)
        pairs = build_pairs(x, 1.55 * l0, b)
        n = len(x)
        vol = np.full(n, l0 ** x.shape[1])
        rho = RHO * (1 + 0.1 * rng.random(n))
        free = free_surface(vol, pairs, 0.75)
        A, _, _ = exact_projection_matrix(vol, vol * rho, rho, pairs, free)
        with monkeypatch.context() as m:  # the matrix of the single-precision gradients
            rounded = pairs.gradients().astype(np.float32).astype(float)
            m.setattr(pairs, "gradients", lambda: rounded)
            A32, _, _ = exact_projection_matrix(vol, vol * rho, rho, pairs, free)
        interior = ~free

        def err(y, ref):
            return np.abs(y - ref)[interior].max() / np.abs(ref)[interior].max()

        op = ExactOperator(vol, vol * rho, rho, pairs, free)
        with monkeypatch.context() as m:
            m.setattr(ExactOperator, "gradient_dtype", np.float64)
            op64 = ExactOperator(vol, vol * rho, rho, pairs, free)
        for _ in range(3):
            q = rng.normal(size=n)
            assert err(op64.matvec(q), A @ q) < 1e-12
            assert err(op.matvec(q), A32 @ q) < 1e-12
            assert 0 < err(op.matvec(q), A @ q) < 1e-6
            assert np.array_equal(op.matvec(q)[free], q[free])
        d = op.diagonal()
        assert np.all(d > 0)
        if not b.mirror:  # exact from each particle's own pairs; with mirror ghosts a preconditioner
            assert np.allclose(d, A.diagonal(), rtol=1e-10, atol=0)


def test_the_3d_droplet_projects_matrix_free_to_the_solver_tolerance(monkeypatch):
    """``auto`` takes the matrix-free CG for a 3-D droplet of a few thousand particles: the
    divergence left is below the tolerance of the predictor's; a rough (white-noise) predictor,
    which needs more iterations than an assembly costs, and a solve that cannot converge fall
    back to the assembled matrix's multigrid (the run goes on)."""
    from dropsph.physics.exact_operator import ExactOperator
    from dropsph.scenarios.suspension import suspension_droplet

    def projected(velocity):
        s = suspension_droplet(8, L0, 2, 4, relax=0.0, layers_per_s=0.0, dim=3, solids=False)  # no rigid projection
        s.p.v = velocity(s.p.x)
        s.step(1e-4)
        last, vol = s.last, s.flow_mass / s.p.rho
        before = divergence(last["v_star"], vol, last["pairs"])[~last["free"]]
        after = divergence(s.p.v, vol, last["pairs"])[~last["free"]]
        assert np.linalg.norm(after) < s.models.tol * 1.01 * np.linalg.norm(before)
        return s.models.solver

    k = np.pi / (8 * L0)
    smooth = projected(lambda x: 1e-3 * np.stack([np.sin(k * x[:, 1]), np.sin(k * x[:, 2]), np.cos(k * x[:, 0])], 1))
    assert smooth.used == "matrix-free" and 0 < smooth.iterations <= 200
    assert smooth.uses_matrix_free(2176, 3) and not smooth.uses_matrix_free(2176, 2)
    assert not smooth.uses_matrix_free(2176, 3, symmetric=False) and not smooth.uses_matrix_free(1000, 3)
    assert smooth.uses_matrix_free(100_000, 3)  # faster than the assembled multigrid at 30k (3.5 against 8.0 s a step)
    assert smooth.uses_matrix_free(64_000, 2) and not smooth.uses_matrix_free(4_999, 2)  # 2-D: above the direct solve
    rough = projected(lambda x: 1e-3 * np.random.default_rng(2).normal(size=x.shape))
    assert rough.used.startswith("amg")
    # a preconditioner that is no use (a diagonal with a zero)
    monkeypatch.setattr(ExactOperator, "diagonal", lambda self: np.zeros(self.shape[0]))
    assert projected(lambda x: 1e-3 * np.stack([np.sin(k * x[:, 1]), 0 * x[:, 0], 0 * x[:, 0]], 1)).used.startswith("amg")


def test_a_tiny_step_does_not_kick_a_liquid_at_rest():
    """The density-invariant source corrects a fraction of the density error per step, with a
    velocity that grows as 1/dt; below RELAX_MIN_STEP its weight falls with the step.  Without that a
    step of 1e-13 s raised the largest speed of this disc from 0.014 to 2e7 m/s."""
    from dropsph.scenarios.suspension import suspension_droplet

    s = suspension_droplet(10, L0, 4, 7, relax=0.05, layers_per_s=0.0, solids=False)
    for _ in range(20):
        s.step(min(5e-3, s.stable_dt()))
    before = float(np.abs(s.p.v).max())
    s.step(1e-13)
    assert float(np.abs(s.p.v).max()) < 1.5 * before


def test_a_flow_step_runs_blas_on_one_thread_and_gives_its_threads_back(monkeypatch):
    """numpy's BLAS runs in the calling thread during a step (its spinning threads took the cores
    from numba's kernels) and has its former thread count again after it."""
    from threadpoolctl import threadpool_info, threadpool_limits

    from dropsph import isph

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    seen = []
    original = isph.divergence

    def recording(*args, **kwargs):
        seen.append(blas_threads())
        return original(*args, **kwargs)

    monkeypatch.setattr(isph, "divergence", recording)
    p = patch(n=8)
    p.v = swirl(p.x, n=8)
    solver = FlowSolver(p, FlowModels(viscosity=1e-3))
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        solver.step(1e-4)
        assert blas_threads() == before
    assert seen and before and all(n == 1 for threads in seen for n in threads)


def test_every_connected_liquid_in_open_space_keeps_a_free_surface():
    """A compacted 3-D liquid whose ``div r`` passes the threshold everywhere (volumes doubled):
    without groups no particle is free; with them each ball of two gets exactly its particle of
    least ``div r`` (its most open one), and a ball that the test does find free is left as it is."""
    from dropsph.neighbours import connected_groups
    from dropsph.physics.projection import divergence_of_position

    ball = lattice.ball(4 * L0, L0, 3)
    x = np.vstack([ball, ball + [20 * L0, 0, 0], ball + [0, 20 * L0, 0]])
    vol = np.full(len(x), L0 ** 3)
    vol[: 2 * len(ball)] *= 2.0  # the first two balls compacted, the third one not
    pairs = build_pairs(x, smoothing_length(L0, 3.1))
    groups = connected_groups(pairs, np.ones(len(x), bool))
    assert groups[0] == 3
    plain = free_surface(vol, pairs)
    assert not plain[: 2 * len(ball)].any() and plain[2 * len(ball):].sum() > 50
    kept = free_surface(vol, pairs, groups=groups)
    div = divergence_of_position(vol, pairs)
    for k in range(2):
        part = slice(k * len(ball), (k + 1) * len(ball))
        assert kept[part].sum() == 1 and div[part][kept[part]][0] == div[part].min()
    assert np.array_equal(kept[2 * len(ball):], plain[2 * len(ball):])


def test_a_droplet_that_loses_its_free_surface_is_not_projected_as_enclosed():
    """A 3-D liquid ball in open space whose particles are all compacted past the ``div r``
    threshold (twice the volume a particle): the step pins its most open particle at ``p = 0``
    instead of taking the enclosed liquid's projection (mean-free pressure, no reference), which
    a droplet never is.  With the enclosed projection the 3-D pair-force sphere of 10 spacings,
    whose surface the test loses by 0.1 s, swung its radius of gyration from 7.71 to 5.78 spacings
    and back within 0.05 s.  In a periodic cell the liquid is still enclosed (test above)."""
    x = lattice.ball(4 * L0, L0, 3)
    p = Particles.from_arrays(x, Phase.LIQUID, L0, 300.0, RHO, mass=2 * RHO * L0 ** 3, velocity=-x / L0 * 1e-3)
    solver = FlowSolver(p, FlowModels(viscosity=1e-3))
    solver.step(1e-4)
    free = solver.last["free"]
    assert free.sum() == 1
    assert solver.pressure[free][0] == 0.0 and solver.pressure.max() > 0  # it stops the converging flow
