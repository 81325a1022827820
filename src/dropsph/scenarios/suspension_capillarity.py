"""Capillarity of a suspension case: its surface tension and contact angle in physical units,
mapped to the eq-22 pair force, and its capillary numbers against the drying.

Inputs (one of each pair; the physical one is the case file's):

* ``liquid.surface_tension_N_m`` [N/m] sets the pair strength ``s`` [m s^-2] by the pair force's
  relaxed-slab calibration (:func:`~dropsph.calibrate.pair_strength`; divided by
  ``flow.liquid_liquid``), or ``flow.cohesion_m_s2`` sets ``s`` itself; with neither, the
  surface tension of water at ``initial.temperature_K``.
* ``solids.contact_angle_deg`` [deg] sets the liquid-solid factor by the pair force's
  sessile-drop calibration (:func:`~dropsph.calibrate.liquid_solid_factor`, measured in 2-D; a
  3-D case takes the factor of the 2-D angle, its own angle not measured), or
  ``flow.liquid_solid`` sets the factor itself (default 1.2).

With ``flow.capillarity = "continuum"`` neither is mapped: the liquid's surface tension acts as
the balanced continuum surface force (:mod:`dropsph.physics.capillarity`) and the contact angle
through the contact-line model on each solid disc (:mod:`dropsph.physics.wetting`, Huber et al.,
J. Comput. Phys. 310 (2016) 459); the pair force acts between solids of different bodies only,
with strength ``flow.cohesion_m_s2`` times ``flow.solid_solid`` (the solids' own attraction, which
capillarity does not carry; inside one disc its pairs squeezed the disc through the projection
and drained the liquid films over the outer discs of a droplet at rest, docs/method.md).  The
model resolves a disc's meniscus from 4 spacings' radius up (the floating
disc at 4 spacings settles within 0.4 spacing of ``R cos theta``, at 2 spacings not: docs/method.md),
so it takes solids of 8 spacings across or more, and it is 2-D.  A disc at a flat surface and at
a drop's curved surface settles where the circles meeting at its angle put it (within 0.5 and
1.2 spacings, docs/method.md), but in a drying droplet liquid fragments below the resolution
leave it (about 20 particles by 0.5 s in the example cases) and, from about 1 s, discs that
the drying has exposed leave it, so the built-in suspension cases keep the pair model.

In the pair model the contact angle is the one the pair force makes on a flat slab of solid particles with a drop
of 20 spacings radius; the suspended solids (2-4 spacings across) are smaller than the meniscus
it describes, so it names the strength of wetting in the units of a measurement, not a
resolved contact line; nor is it the pair force's static angle, which it has none of (a damped
drop's contact line stops anywhere in a window of at least 47 deg; docs/method.md).
"""

from __future__ import annotations

from ..config import Case
from ..physics.capillarity import capillary_numbers
from ..properties import water_surface_tension
from .common import surface_tension as given_surface_tension


def _given(section, key: str) -> bool:
    return key in section.model_fields_set


def check_capillarity(case: Case) -> None:
    """Refuse both inputs of a pair and inputs the calibrations do not reach."""
    from ..calibrate import liquid_solid_factor

    f = case.flow
    if continuum(case):
        _check_continuum(case)
        return
    if _given(f, "cohesion_m_s2") and case.liquid.surface_tension_N_m is not None:
        raise ValueError("liquid.surface_tension_N_m: give it or flow.cohesion_m_s2 (the pair strength it maps to), "
                         "not both")
    if case.liquid.surface_tension_N_m is not None and f.liquid_liquid == 0.0:
        raise ValueError("liquid.surface_tension_N_m: needs flow.liquid_liquid > 0 (the pair force's liquid-liquid "
                         "factor carries the tension)")
    if _given(case.solids, "contact_angle_deg"):
        if _given(f, "liquid_solid"):
            raise ValueError("solids.contact_angle_deg: give it or flow.liquid_solid (the factor it maps to), not both")
        try:
            liquid_solid_factor(case.solids.contact_angle_deg)
        except ValueError as err:
            raise ValueError(f"solids.contact_angle_deg: {err}") from None
    s, _ = pair_parameters(case)
    if not 0.0 <= s <= 1e4:
        raise ValueError(f"liquid.surface_tension_N_m: maps to a pair strength of {s:.4g} m/s^2, outside 0-1e4")


MIN_CONTINUUM_DIAMETER = 8.0  # spacings: the contact-line model's smallest resolved disc (radius 4)


def continuum(case: Case) -> bool:
    """Whether the case takes the continuum surface force with the contact-line model (module docstring)."""
    return case.flow.capillarity == "continuum"


def _check_continuum(case: Case) -> None:
    g, f = case.geometry, case.flow
    if g.dim != 2:
        raise ValueError("flow.capillarity: the continuum model's contact line is 2-D; a 3-D suspension takes 'pair'")
    if g.solids and g.solid_diameter_spacings < MIN_CONTINUUM_DIAMETER:
        raise ValueError(f"geometry.solid_diameter_spacings: the continuum model resolves solids of "
                         f"{MIN_CONTINUUM_DIAMETER:g} spacings across or more, got {g.solid_diameter_spacings:g} "
                         f"(refine geometry.spacing_m)")
    for key in ("liquid_solid", "liquid_liquid"):
        if _given(f, key):
            raise ValueError(f"flow.{key}: a factor of the pair force's capillarity; with flow.capillarity = "
                             f"'continuum' give liquid.surface_tension_N_m and solids.contact_angle_deg")


def surface_tension(case: Case) -> float:
    """The suspension's surface tension [N/m]: ``liquid.surface_tension_N_m``, the relaxed-slab
    tension of ``flow.cohesion_m_s2`` times ``flow.liquid_liquid``, or water's."""
    from ..calibrate import pair_tension

    f, g = case.flow, case.geometry
    if _given(f, "cohesion_m_s2") and not continuum(case):
        return pair_tension(f.cohesion_m_s2 * f.liquid_liquid, g.spacing_m, f.density_kg_m3,
                            case.numerics.cutoff_spacings, g.dim)
    return given_surface_tension(case)


def pair_parameters(case: Case) -> tuple[float, float]:
    """The pair strength ``s`` [m s^-2] and the liquid-solid factor of the case (module docstring;
    continuum: ``flow.cohesion_m_s2`` and 0, the pair force between solids of different bodies only)."""
    from ..calibrate import liquid_solid_factor, pair_strength

    f, g = case.flow, case.geometry
    if continuum(case):
        return float(f.cohesion_m_s2), 0.0
    if _given(f, "cohesion_m_s2") or f.liquid_liquid == 0.0:
        s = f.cohesion_m_s2
    else:
        s = pair_strength(surface_tension(case), g.spacing_m, f.density_kg_m3, case.numerics.cutoff_spacings,
                          g.dim) / f.liquid_liquid
    factor = (liquid_solid_factor(case.solids.contact_angle_deg) if _given(case.solids, "contact_angle_deg")
              else f.liquid_solid)
    return float(s), float(factor)


def capillarity_sections(sections: dict, case: Case) -> dict:
    """The suspension's ``sections`` with only the capillarity inputs ``case`` gives (so that its
    ``config.toml`` reads back to the same pair force): ``flow.cohesion_m_s2`` when given,
    ``flow.liquid_solid`` unless a contact angle is, ``solids`` only with a contact angle; with
    the continuum model neither pair factor of the liquid."""
    out = dict(sections)
    # continuum: flow without the pair force's capillary factors (refused there)
    drop = {"liquid_solid", "liquid_liquid"} if continuum(case) else set()
    if not _given(case.flow, "cohesion_m_s2"):
        drop.add("cohesion_m_s2")
    if _given(case.solids, "contact_angle_deg"):
        drop.add("liquid_solid")
    else:
        out.pop("solids", None)
    flow = out["flow"]
    keys = set(type(case.flow).model_fields) if not isinstance(flow, set) else flow
    out["flow"] = keys - drop
    out["liquid"] = set(out.get("liquid", set())) | {"surface_tension_N_m"}
    return out


def capillarity_summary(case: Case) -> dict:
    """Capillarity of the run against its drying (:func:`~dropsph.physics.capillarity.capillary_numbers`)
    for the model's surface tension (:func:`surface_tension`) and, beside it, water's at the initial
    temperature, at the drying velocity of the scaled flux (``layers_per_s`` spacings per second)
    and the initial radius; the pair force's strength and liquid-solid factor and, in 2-D, the
    contact angle of that factor (:func:`~dropsph.calibrate.pair_contact_angle`; NaN in 3-D, where
    it is not measured)."""
    from ..calibrate import pair_contact_angle

    g, f = case.geometry, case.flow
    velocity = case.drying.layers_per_s * g.spacing_m
    sigma = surface_tension(case)
    s, factor = pair_parameters(case)
    water = water_surface_tension(case.initial.temperature_K)
    if continuum(case):
        angle = float(case.solids.contact_angle_deg)
        factor = float("nan")
    else:
        angle = pair_contact_angle(factor) if g.dim == 2 else float("nan")
    out = {"capillarity_model": f.capillarity, "surface_tension_N_m": sigma, "water_surface_tension_N_m": water,
           "drying_velocity_m_s": velocity, "pair_strength_m_s2": s, "liquid_solid_factor": factor,
           "contact_angle_deg": angle}
    for prefix, value in (("", sigma), ("water_", water)):
        numbers = capillary_numbers(value, f.viscosity_Pa_s, f.density_kg_m3, g.radius_m, velocity) if value > 0 else {}
        out[prefix + "capillary_number"] = numbers.get("capillary_number", float("nan"))
        out[prefix + "capillary_time_s"] = numbers.get("capillary_time_s", float("nan"))
        out[prefix + "capillary_over_drying_time"] = numbers.get("capillary_over_drying_time", float("nan"))
    return out
