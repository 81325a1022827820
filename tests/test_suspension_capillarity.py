"""A suspension's surface tension and contact angle in physical units, mapped to the eq-22 pair
force by its calibrations (dropsph.calibrate, dropsph.scenarios.suspension_capillarity)."""

import math
from pathlib import Path

import numpy as np
import pytest

from dropsph.calibrate import (PAIR_CONTACT_ANGLE_ERRORS, PAIR_CONTACT_ANGLES, PAIR_REFERENCE, PAIR_TENSION_PER_S,
                               flat_surface_tension, liquid_solid_factor, pair_contact_angle, pair_strength,
                               pair_tension, resolved_factors)
from dropsph.config import CaseError
from dropsph.properties import water_surface_tension
from dropsph.scenarios import case_data, load_case, validate
from dropsph.scenarios.suspension_capillarity import capillarity_summary, pair_parameters
from reference_runs import WEAK_CONTINUUM

L0, RHO, CUT = PAIR_REFERENCE
PAPER = {"suspension-large-strong": 1.2, "suspension-large-weak": 0.9, "suspension-small-strong": 1.5,
         "suspension-small-weak": 0.9}


def test_the_stored_tension_is_the_reference_and_scales_with_the_lattice():
    assert pair_strength(PAIR_TENSION_PER_S[2], L0, RHO, CUT) == 1.0  # exactly: the paper's cases keep s = 1
    assert pair_tension(3.0, L0, RHO, CUT) == pytest.approx(3.0 * PAIR_TENSION_PER_S[2], rel=1e-15)
    # sigma ~ rho s l0^2 at a fixed cut-off in spacings; the cut-off itself changes the lattice sum
    assert pair_tension(1.0, 2 * L0, RHO, CUT) == pytest.approx(4.0 * PAIR_TENSION_PER_S[2], rel=1e-12)
    assert pair_tension(1.0, L0, 0.5 * RHO, CUT) == pytest.approx(0.5 * PAIR_TENSION_PER_S[2], rel=1e-12)
    ratio = flat_surface_tension(1.0, L0, 2.5, RHO) / flat_surface_tension(1.0, L0, CUT, RHO)
    assert pair_tension(1.0, L0, RHO, 2.5) == pytest.approx(ratio * PAIR_TENSION_PER_S[2], rel=1e-12)
    assert ratio != pytest.approx(1.0, abs=0.05)


def test_the_contact_angle_table_falls_with_the_factor_and_inverts_where_it_resolves_it():
    f = np.array([a for a, _ in PAIR_CONTACT_ANGLES])
    theta = np.array([b for _, b in PAIR_CONTACT_ANGLES])
    n = resolved_factors()
    assert n >= 4 and np.all(np.diff(f) > 0) and np.all(np.diff(theta[:n]) < 0)
    error = np.array(PAIR_CONTACT_ANGLE_ERRORS)
    if n < len(f):  # the first factor past the resolved ones is within two standard errors or above
        assert theta[n - 1] - theta[n] <= 2.0 * np.hypot(error[n - 1], error[n])
    for factor, angle in PAIR_CONTACT_ANGLES[:n]:  # the stored angles give back their factors exactly
        assert liquid_solid_factor(angle) == factor and pair_contact_angle(factor) == angle
    for factor, angle in PAIR_CONTACT_ANGLES[n:]:  # reported for the factor, not an angle that selects it
        assert pair_contact_angle(factor) == angle
        if angle < theta[n - 1]:
            with pytest.raises(ValueError, match="give flow.liquid_solid instead"):
                liquid_solid_factor(angle)
    mid = 0.5 * (theta[1] + theta[2])
    assert f[1] < liquid_solid_factor(mid) < f[2]
    assert pair_contact_angle(liquid_solid_factor(mid)) == pytest.approx(mid, abs=1e-12)
    with pytest.raises(ValueError, match="contact angles span"):
        liquid_solid_factor(theta[0] + 1.0)
    assert math.isnan(pair_contact_angle(f[-1] + 0.1))


@pytest.mark.parametrize("name", sorted(PAPER))
def test_the_paper_cases_are_given_in_sigma_and_theta_and_keep_their_pair_force(name):
    """Every case gives its tension; its wetting by the angle where an angle selects the factor
    (the weak 0.9 and the strong 1.2), by the factor where it does not (1.5, past the resolved
    factors of the calibration), its angle then reported."""
    case = load_case(name)
    by_angle = PAPER[name] <= PAIR_CONTACT_ANGLES[resolved_factors() - 1][0]
    assert case.liquid.surface_tension_N_m is not None and "cohesion_m_s2" not in case.flow.model_fields_set
    assert ("contact_angle_deg" in case.solids.model_fields_set) == by_angle
    assert ("liquid_solid" in case.flow.model_fields_set) == (not by_angle)
    assert pair_parameters(case) == (1.0, PAPER[name])
    again = validate(case_data(case))  # config.toml reads back to the same pair force
    assert pair_parameters(again) == (1.0, PAPER[name]) and case_data(again) == case_data(case)
    summary = capillarity_summary(case)
    assert summary["surface_tension_N_m"] == case.liquid.surface_tension_N_m
    assert summary["contact_angle_deg"] == (case.solids.contact_angle_deg if by_angle else pair_contact_angle(PAPER[name]))
    assert summary["capillary_number"] == pytest.approx(
        case.flow.viscosity_Pa_s * case.drying.layers_per_s * case.geometry.spacing_m / case.liquid.surface_tension_N_m)


def test_the_model_keys_still_set_the_pair_force_and_read_back():
    data = case_data(load_case("suspension-small-weak"))
    data["liquid"].pop("surface_tension_N_m")
    data.pop("solids")
    data["flow"].update(cohesion_m_s2=2.0, liquid_solid=1.1)
    case = validate(data)
    assert pair_parameters(case) == (2.0, 1.1)
    assert capillarity_summary(case)["surface_tension_N_m"] == pytest.approx(2.0 * PAIR_TENSION_PER_S[2], rel=1e-15)
    again = validate(case_data(case))
    assert pair_parameters(again) == (2.0, 1.1) and again.liquid.surface_tension_N_m is None


def test_without_either_input_the_liquid_is_water():
    data = case_data(load_case("suspension-small-weak"))
    data["liquid"].pop("surface_tension_N_m")
    case = validate(data)
    s, _ = pair_parameters(case)
    assert s == pytest.approx(water_surface_tension(case.initial.temperature_K) / PAIR_TENSION_PER_S[2], rel=1e-12)
    assert pair_parameters(validate(case_data(case)))[0] == s  # and stays water when read back


@pytest.mark.parametrize("sets, key", [
    ({"flow.cohesion_m_s2": 1.0}, "liquid.surface_tension_N_m"),
    ({"flow.liquid_solid": 0.9}, "solids.contact_angle_deg"),
    ({"solids.contact_angle_deg": 179.0}, "solids.contact_angle_deg"),
    ({"solids.contact_angle_deg": 10.0}, "solids.contact_angle_deg"),
    ({"liquid.surface_tension_N_m": 1.0, "geometry.spacing_m": 0.1e-3}, "liquid.surface_tension_N_m"),
    ({"flow.liquid_liquid": 0.0}, "liquid.surface_tension_N_m"),
])
def test_conflicting_or_unreachable_inputs_are_refused(sets, key):
    with pytest.raises(CaseError, match=key.replace(".", r"\.")):
        load_case("suspension-small-weak", sets)


def test_in_3d_the_angle_takes_the_2d_factor_and_the_tension_the_3d_slab():
    case = load_case("suspension-small-weak", {"geometry.dim": 3})
    s, factor = pair_parameters(case)
    assert factor == 0.9 and s == pytest.approx(PAIR_TENSION_PER_S[2] / PAIR_TENSION_PER_S[3], rel=1e-12)
    summary = capillarity_summary(case)
    assert math.isnan(summary["contact_angle_deg"]) and summary["surface_tension_N_m"] == PAIR_TENSION_PER_S[2]
    with pytest.raises(CaseError, match=r"solids\.contact_angle_deg: give it or flow\.liquid_solid"):
        load_case("suspension3d-small-weak", {"solids.contact_angle_deg": 80.0})


EXAMPLES = Path(WEAK_CONTINUUM).parent
CONTINUUM = {"suspension-large-strong-continuum": ("suspension-large-strong", 66.1),
             "suspension-large-weak-continuum": ("suspension-large-weak", 85.2)}


@pytest.mark.parametrize("name", sorted(CONTINUUM))
def test_the_continuum_examples_keep_the_paper_cases_tension_angle_and_drying_velocity(name):
    case, (paper, angle) = load_case(str(EXAMPLES / f"{name}.toml")), CONTINUUM[name]
    base = load_case(paper)
    assert case.flow.capillarity == "continuum" and case.solids.contact_angle_deg == angle
    assert case.liquid.surface_tension_N_m == base.liquid.surface_tension_N_m
    g, b = case.geometry, base.geometry
    assert g.radius_m == b.radius_m and g.solid_diameter_spacings * g.spacing_m == b.solid_diameter_spacings * b.spacing_m
    assert g.solid_pitch_spacings * g.spacing_m == b.solid_pitch_spacings * b.spacing_m
    assert case.drying.layers_per_s * g.spacing_m == base.drying.layers_per_s * b.spacing_m  # the same m/s
    summary = capillarity_summary(case)
    assert summary["capillarity_model"] == "continuum" and summary["contact_angle_deg"] == angle
    assert math.isnan(summary["liquid_solid_factor"]) and summary["pair_strength_m_s2"] == 1.0
    assert summary["capillary_over_drying_time"] == pytest.approx(capillarity_summary(base)["capillary_over_drying_time"])
    assert capillarity_summary(base)["capillarity_model"] == "pair"
    again = validate(case_data(case))  # config.toml reads back to the same model
    assert case_data(again) == case_data(case) and again.flow.capillarity == "continuum"


def test_the_continuum_suspension_has_the_surface_force_the_angle_and_solid_pairs_only():
    from dropsph.particles import Phase
    from dropsph.scenarios.suspension import build_suspension

    case = load_case(WEAK_CONTINUUM, {"geometry.radius_m": 2.5e-3})
    s = build_suspension(case)
    m = s.models
    assert m.surface_tension == 2.884e-4 and m.wetting.contact_angle_deg == 85.2 and m.wetting.wall_point is None
    L, S = int(Phase.LIQUID), int(Phase.SOLID)
    assert m.cohesion[L, L] == 0 and m.cohesion[L, S] == 0 and m.cohesion[S, L] == 0 and m.cohesion[S, S] == 1.0
    assert s.bodies is not None and np.all(s.disc_radii >= 4.0 * s.p.spacing)
    # the solids' pair force acts between bodies only: at rest, with one disc, no particle feels one
    # (inside the disc it squeezed the disc through the projection, docs/method.md)
    assert m.cohesion_in_bodies is False and s.bodies.count == 1
    assert not np.any(s.accelerations(s.pairs()))
    v0 = s.p.v.copy()
    s.step(min(5e-3, s.stable_dt()))  # it steps, and the capillary limit holds the step
    assert np.all(np.isfinite(s.p.x)) and not np.array_equal(s.p.v, v0)


@pytest.mark.parametrize("sets, key", [
    ({"geometry.dim": 3}, "flow.capillarity"),
    ({"geometry.solid_diameter_spacings": 6}, "geometry.solid_diameter_spacings"),
    ({"flow.liquid_solid": 0.9}, "flow.liquid_solid"),
    ({"flow.liquid_liquid": 1.0}, "flow.liquid_liquid"),
    ({"flow.capillarity": "csf"}, "flow.capillarity"),
])
def test_continuum_inputs_it_cannot_take_are_refused(sets, key):
    with pytest.raises(CaseError, match=key.replace(".", r"\.")):
        load_case(WEAK_CONTINUUM, sets)


def test_the_continuum_model_takes_solids_free_droplets_of_any_size():
    case = load_case(WEAK_CONTINUUM, {"geometry.solids": False, "geometry.solid_diameter_spacings": 2})
    assert case.flow.capillarity == "continuum"


def test_with_the_surface_force_the_density_source_leaves_the_surface_band_alone():
    """A water-viscosity drop at rest (no drying) under the continuum model with the suspensions'
    density-invariant source (relax 0.05): the source acts only where the kernel sees no free
    surface, and the drop stays below 5 % of its capillary speed over 0.1 s (with the source on
    the surface band too it reached 18 %, and shed a particle by 0.4 s)."""
    from dropsph.scenarios.suspension import build_suspension

    case = load_case(WEAK_CONTINUUM, {"geometry.solids": False, "geometry.radius_m": 2.5e-3,
                                                          "drying.layers_per_s": 0.0})
    assert case.flow.relax == 0.05 and case.flow.viscosity_Pa_s == 1e-3
    s = build_suspension(case)
    while s.t < 0.1:
        s.step(min(5e-3, s.stable_dt(), 0.1 + 1e-12 - s.t))
    speed = math.sqrt(np.mean(np.sum(s.p.v**2, axis=1)))
    capillary = math.sqrt(case.liquid.surface_tension_N_m / (case.flow.density_kg_m3 * case.geometry.radius_m))
    assert speed < 0.05 * capillary, speed / capillary


@pytest.mark.validation
def test_the_continuum_suspension_droplet_at_rest_keeps_its_films_and_stays_calm():
    """The weak continuum example without drying (40 spacings, 21 discs of 8 spacings, the outer
    ones under a liquid film of about 4 spacings): at rest nothing should move.  Over 0.3 s no
    disc particle may reach the free surface (the films hold) and the rms liquid speed stays below
    5 % of the droplet's capillary speed sqrt(sigma / (rho R)).  With the solids' pair force
    inside each disc (docs/method.md) the films over two outer discs had thinned to one particle
    by 0.085 s and the droplet erupted (rms 0.0047 m/s, 62 % of 0.0076 m/s, at 0.3 s; discs 17
    and 20 at the free surface at 0.113 s)."""
    from dropsph.scenarios.suspension import build_suspension

    case = load_case(WEAK_CONTINUUM, {"drying.layers_per_s": 0.0})
    s = build_suspension(case)
    liquid = s.p.body < 0
    while s.t < 0.3:
        s.step(min(case.numerics.dt_max_s, s.stable_dt(), 0.3 + 1e-12 - s.t))
        exposed = np.flatnonzero(s.models.wetting.exposed)
        assert exposed.size == 0, f"discs {exposed.tolist()} reached the free surface at t = {s.t:.4g} s"
    speed = math.sqrt(np.mean(np.sum(s.p.v[liquid] ** 2, axis=1)))
    capillary = math.sqrt(case.liquid.surface_tension_N_m / (case.flow.density_kg_m3 * case.geometry.radius_m))
    print(f"continuum suspension droplet at rest: rms liquid speed {speed / capillary:.2%} of sqrt(sigma/(rho R)) at 0.3 s")
    assert speed < 0.05 * capillary, speed / capillary
