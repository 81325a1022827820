"""Builders: turn a validated :class:`~dropsph.config.Case` into a runnable model."""

from __future__ import annotations

import numpy as np

from .config import Case
from .lattice import ball, box
from .neighbours import Boundaries
from .particles import Particles, Phase
from .physics.transfer import GasState, TransferLaw
from .physics.vapour_pressure import IAPWS, Antoine, Raoult
from .properties import LiquidProperties, water_liquid
from .reference1d import Reference1D
from .simulation import Models, Simulation


def liquid_properties(case: Case) -> LiquidProperties:
    """Water properties at the case's reference temperature (default: mean of start and gas), CoolProp."""
    T_ref = case.liquid.reference_temperature_K
    if T_ref is None:
        T_ref = 0.5 * (case.initial.temperature_K + case.gas.temperature_K)
    return water_liquid(T_ref, case.gas.pressure_Pa)


def transfer_law(case: Case) -> TransferLaw | None:
    """The surface law of eq 14-15 set up from the case, or None when heat and mass transfer are off."""
    tr, vp = case.transfer, case.vapour_pressure
    if not (tr.heat or tr.mass):
        return None
    pure = Antoine(vp.antoine_A, vp.antoine_B, vp.antoine_C) if vp.model == "antoine" else IAPWS()
    surface_vp = pure if vp.mole_fraction == 1.0 else Raoult(pure, vp.mole_fraction)
    g = case.gas
    return TransferLaw(
        gas=GasState(g.temperature_K, g.relative_humidity, g.pressure_Pa, g.velocity_m_s),
        vapour_pressure=surface_vp, saturation_pressure=pure, mode=tr.mode, alpha=tr.alpha_W_m2K,
        beta=tr.beta_m_s, heat=tr.heat, mass=tr.mass, latent_heat=tr.latent_heat, stefan=tr.stefan)


def models(case: Case) -> Models:
    n = case.numerics
    return Models(liquid=liquid_properties(case), transfer=transfer_law(case), conduction=case.conduction.enabled,
                  scheme=case.conduction.scheme, renormalise=case.conduction.renormalise, dt_max=n.dt_max_s, explicit_safety=n.explicit_safety,
                  max_mass_change=n.max_mass_change, cutoff_spacings=n.cutoff_spacings)


def build_sph(case: Case) -> Simulation:
    """Fixed-particle 3-D SPH model: an octant or full droplet, or a periodic basin column."""
    liq = liquid_properties(case)
    geo = case.geometry
    T0 = case.initial.temperature_K
    if geo.kind == "droplet":
        spacing = geo.radius_m / geo.particles_per_radius
        octant = geo.symmetry == "octant"
        x = ball(geo.radius_m, spacing, 3, sector=octant)
        k = 8 if octant else 1
        # particle volumes sum to the sphere's volume, so the equivalent radius starts at R0
        vol = 4.0 / 3.0 * np.pi * geo.radius_m**3 / (k * len(x))
        parts = Particles.from_arrays(x, Phase.LIQUID, spacing, T0, liq.density, mass=liq.density * vol)
        bnd = Boundaries(mirror=((0, 0.0), (1, 0.0), (2, 0.0))) if octant else Boundaries()
        return Simulation(parts, models(case), bnd, multiplicity=k, geometry="droplet")
    spacing = geo.spacing_m
    width = geo.width_spacings * spacing
    x = box([0.0, 0.0, 0.0], [width, width, geo.depth_m], spacing)
    parts = Particles.from_arrays(x, Phase.LIQUID, spacing, T0, liq.density)
    bnd = Boundaries(mirror=((2, 0.0),), periodic=((0, 0.0, width), (1, 0.0, width)))
    return Simulation(parts, models(case), bnd, multiplicity=1, geometry="basin", surface_area=width * width)


def build_reference(case: Case) -> Reference1D:
    """The 1-D reference model of the same case (sphere of radius R0, or slab of the basin depth)."""
    geo = case.geometry
    law = transfer_law(case)
    if law is None:
        raise ValueError("transfer: the 1-D reference model needs heat or mass transfer switched on")
    size = geo.radius_m if geo.kind == "droplet" else geo.depth_m
    return Reference1D(liquid_properties(case), law, size, case.initial.temperature_K,
                       geometry="sphere" if geo.kind == "droplet" else "slab",
                       cells=case.reference1d.cells, stretch=case.reference1d.stretch,
                       conduction=case.conduction.enabled)
