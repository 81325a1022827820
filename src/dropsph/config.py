"""Case files: the schema of a declarative configuration (TOML), every parameter once with its unit.

Unknown keys, wrong types and out-of-range values are rejected with a message naming the key.
Keys carry their SI unit in the name (``_K``, ``_m``, ``_s``, ``_Pa``, ...).  What a case kind
reads and the checks across sections belong to its scenario (:mod:`dropsph.scenarios`, whose
``validate`` is the full validation of a case).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from . import cases


MAX_ROWS = 100_000  # history rows of one run
MAX_SNAPSHOTS = 10_000  # snapshots of one run


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


class Geometry(_Section):
    """What is simulated: the case kind and its sizes (each kind reads its own keys)."""

    kind: str = Field("droplet", description="the case kind (see the table of kinds above)")
    radius_m: float = Field(0.7e-3, gt=0, lt=0.1, description="initial droplet radius, m")
    particles_per_radius: float = Field(10.0, ge=3, le=80, description="droplet resolution, spacings per radius")
    symmetry: Literal["octant", "full"] = Field("octant", description="octant with three mirror planes, or the full sphere")
    shape: Literal["disc", "sphere", "square", "sessile"] = Field("disc", description="capillary-drop: the body at the start (2-D disc or square of side 2 radius_m, 3-D sphere, or a 2-D half-disc of radius_m on a fixed flat wall with solids.contact_angle_deg)")
    depth_m: float = Field(10e-3, gt=0, lt=1.0, description="basin depth (adiabatic bottom), m")
    spacing_m: float = Field(0.25e-3, gt=0, lt=0.01, description="particle spacing of a basin or a suspension, m")
    width_spacings: int = Field(4, ge=4, le=64, description="basin column width in spacings (periodic sideways)")
    solid_diameter_spacings: float = Field(4.0, ge=1, le=20, description="suspension: diameter of each solid disc, spacings")
    solid_pitch_spacings: float = Field(7.0, ge=1, le=40, description="suspension: distance between solid centres on their square lattice, spacings (sets the solid fraction)")
    solids: bool = Field(True, description="suspension: place the solid discs (false: a liquid disc without solids, the control of the drying rate)")
    dim: Literal[2, 3] = Field(2, description="suspension: 2 (the paper's disc with solid discs) or 3 (a sphere with solid balls; diameter and pitch as in 2-D)")


class Flow(_Section):
    """Moving particles of a suspension: incompressible SPH, rigid solids, cohesion (eq 19-22)."""

    density_kg_m3: float = Field(998.0, gt=0, description="liquid (and solid) density, kg/m^3")
    viscosity_Pa_s: float = Field(1e-3, gt=0, le=10, description="liquid dynamic viscosity, Pa s")
    capillarity: Literal["pair", "continuum"] = Field("pair", description="suspension: pair = the paper's eq-22 pair force carries the surface tension and the wetting (liquid.surface_tension_N_m and solids.contact_angle_deg mapped to it by its calibrations); continuum = the balanced continuum surface force with liquid.surface_tension_N_m and the contact-line model with solids.contact_angle_deg (2-D, solids of 8 spacings across or more; the pair force then acts between solids of different bodies only; in a drying suspension exposed discs leave the droplet from about 1 s, docs/method.md)")
    cohesion_m_s2: float = Field(1.0, ge=0, le=1e4, description="strength s of the pair force (eq 22) as an acceleration, m/s^2, instead of liquid.surface_tension_N_m (which maps to it); `dropsph calibrate` gives its surface tension")
    liquid_solid: float = Field(1.2, ge=0, le=10, description="liquid-solid factor of s (wetting), instead of solids.contact_angle_deg (which maps to it)")
    solid_solid: float = Field(1.0, ge=0, le=10, description="solid-solid factor of s (with flow.capillarity = continuum: of flow.cohesion_m_s2, the solids' attraction)")
    liquid_liquid: float = Field(1.0, ge=0, le=10, description="liquid-liquid factor of s")
    shifting: float = Field(0.0, ge=0, le=10, description="particle shifting coefficient (Lind et al. 2012), 0 = off")
    position_update: Literal["trapezoid", "symplectic"] = Field("symplectic", description="moving particles' position update: symplectic = x + dt v_new, as the rigid bodies move, less the pressure force's torque on each body about the old positions (the pair force's calibrations are made with it); trapezoid = x + dt (v_old + v_new)/2, which stirs a pair-force liquid in proportion to the step (14-16 times faster at rest; docs/method.md)")
    relax: float = Field(0.05, ge=0, le=1, description="weight of the density-invariant PPE source, which closes the vacancies left by evaporated particles (0: divergence-free projection only)")
    capillary_step: bool = Field(False, description="pair force: also limit the step by its capillary waves, Brackbill et al.'s 0.25 sqrt(rho h^3 / (2 pi sigma)) at its relaxed-slab surface tension (the continuum model always has this limit); with it a pair-force droplet comes to rest instead of keeping a step-dependent agitation (docs/method.md); off by default until the pair force's calibrations are re-made with it")


class Drying(_Section):
    """Drying of a suspension: the paper's scaled constant flux on every liquid surface, or the gas's heat and mass transfer."""

    mode: Literal["scaled", "transfer"] = Field("scaled", description="scaled: the paper's constant flux (drying.layers_per_s); transfer: the surface law of eq 14-15 from [gas] and [transfer] with heat conduction, as in Figure 1")
    layers_per_s: float = Field(5.0, ge=0, le=1000, description="scaled: particle layers a flat liquid surface loses per second (paper: 5)")
    acceleration: float = Field(1.0, ge=1, le=1e6, description="transfer: time-acceleration factor, heat and mass transfer and conduction run this many times faster than the flow (drying time = factor x flow time; 1: none)")
    solid_conductivity_W_mK: Optional[float] = Field(None, ge=0, le=1e4, description="transfer: thermal conductivity of the solids, W/(m K) (default: the liquid's)")
    solid_heat_capacity_J_kgK: Optional[float] = Field(None, gt=0, le=1e5, description="transfer: specific heat capacity of the solids, J/(kg K) (default: the liquid's)")


class Morphology(_Section):
    """Structure analysis of a suspension run (dropsph.morphology)."""

    contact_spacings: float = Field(1.5, gt=0, le=5, description="solids closer than this (spacings) touch and form a cluster")
    closing_spacings: float = Field(2.0, ge=0, le=10, description="closing radius of the droplet envelope for the porosity, spacings")
    voxels_per_spacing: int = Field(4, ge=1, le=16, description="voxels per spacing of the porosity image")
    first_period_threshold: float = Field(0.5, gt=0, lt=1, description="the first drying period ends when the drying rate falls below this share of a liquid droplet's")


class Solids(_Section):
    """Wetting of solids by the liquid: the capillary-drop's wall (dropsph.physics.wetting) or a suspension's solids (the pair force's calibration), 2-D."""

    contact_angle_deg: float = Field(90.0, gt=0, lt=180, description="contact angle of the liquid on the solid, measured in the liquid, degrees (capillary-drop with geometry.shape = sessile; suspension: sets flow.liquid_solid by the pair force's flat-slab calibration)")


class Crust(_Section):
    """Suspended solids and the second drying period of the 1-D droplet model (crust-droplet; dropsph.crust1d)."""

    solid_fraction: float = Field(0.1, gt=0, lt=1, description="initial solid volume fraction of the droplet")
    threshold: float = Field(0.5, gt=0, lt=1, description="solid volume fraction at the surface at which the crust forms and the second period starts")
    D_eff_over_D: float = Field(0.3, gt=0, le=1e6, description="effective vapour diffusivity of the crust over that of the gas (as dropsph rve reports it)")
    rve: str = Field("", description="a dropsph rve JSON record; when set, its D_eff_over_D is used")
    solid_density_kg_m3: float = Field(2000.0, gt=0, le=25000, description="density of the solids, kg/m^3")
    solid_heat_capacity_J_kgK: float = Field(1000.0, gt=0, le=10000, description="heat capacity of the solids, J/(kg K)")


class Porous(_Section):
    """The porous layer of the paper's Figure 4 (geometry.kind = "porous-layer"; dropsph.porous)."""

    width_spacings: int = Field(48, ge=8, le=400, description="width of the layer, spacings (left half large pores, right half small)")
    depth_spacings: int = Field(32, ge=4, le=400, description="depth of the porous layer, spacings")
    gas_spacings: int = Field(8, ge=1, le=200, description="gas above the layer up to the fixed-vapour-pressure layer, spacings")
    radii_spacings: list[float] = Field([2.0, 3.0], min_length=1, max_length=8, description="solid disc radii, spacings, alternating in a checkerboard")
    pitch_large_spacings: float = Field(10.0, gt=0, le=100, description="distance between disc centres on the large-pore side, spacings")
    pitch_small_spacings: float = Field(6.0, gt=0, le=100, description="distance between disc centres on the small-pore side, spacings")
    speedup: float = Field(500.0, ge=1, le=1e5, description="drying-rate scaling: the liquid's water density is water's divided by this (paper: 'scaled again')")
    move_gas: bool = Field(False, description="move the gas particles with weakly compressible SPH (liquid and solids as boundaries); converted in place they stay at rest, so off by default")


class Random(_Section):
    """Seeded randomness of the initial state (suspension): what the members of an ensemble vary."""

    seed: int = Field(0, ge=0, le=2**63 - 1, strict=True, description="seed of the random generator (numpy PCG64); member k of an ensemble uses seed + k")
    solid_placement: Literal["lattice", "random"] = Field("lattice", description="solid discs on the square lattice of geometry.solid_pitch_spacings, or as many discs at random lattice nodes (random sequential addition, no two closer than one diameter plus one spacing)")
    jitter_spacings: float = Field(0.0, ge=0, le=0.25, description="random displacement of each liquid particle and of each solid disc as a whole, uniform within +-this in each axis, spacings (0: none)")


class Initial(_Section):
    temperature_K: float = Field(313.15, gt=0, description="initial liquid temperature, K")


class Gas(_Section):
    temperature_K: float = Field(373.15, gt=0, le=2000, description="gas temperature far from the surface, K (200-600 K with transfer.mode = correlation: the air property tables)")
    relative_humidity: float = Field(0.5, ge=0, le=1, description="relative humidity of the gas, 0-1")
    pressure_Pa: float = Field(101325.0, ge=1e4, le=1e7, description="gas pressure, Pa")
    velocity_m_s: float = Field(0.0, ge=0, le=1000.0, description="gas speed relative to the droplet, m/s")


class Transfer(_Section):
    """Heat and mass transfer to the gas (eq 14, 15)."""

    mode: Literal["correlation", "given"] = Field("correlation", description="Ranz-Marshall, or alpha/beta given")
    alpha_W_m2K: float = Field(0.0, ge=0, le=1e6, description="heat transfer coefficient when mode = given, W/(m^2 K)")
    beta_m_s: float = Field(0.0, ge=0, le=100.0, description="mass transfer coefficient when mode = given, m/s")
    heat: bool = Field(True, description="heat transfer to the gas on/off")
    mass: bool = Field(True, description="evaporation on/off")
    latent_heat: bool = Field(True, description="latent heat of evaporation on/off")
    stefan: bool = Field(False, description="Stefan-flow corrections on/off")


class VapourPressure(_Section):
    model: Literal["antoine", "iapws"] = Field("antoine", description="pure-liquid vapour pressure model")
    antoine_A: float = Field(4.6543, ge=-20, le=20, description="Antoine A, log10(p/bar) = A - B/(T + C)")
    antoine_B: float = Field(1435.264, gt=0, le=1e5, description="Antoine B, K")
    antoine_C: float = Field(-64.848, ge=-273.15, le=1000, description="Antoine C, K")
    mole_fraction: float = Field(1.0, gt=0, le=1, description="solvent mole fraction (Raoult's law), 1 = pure")


class Liquid(_Section):
    reference_temperature_K: Optional[float] = Field(None, gt=0, description="temperature of the constant liquid properties, K; default: mean of initial and gas temperature")
    surface_tension_N_m: Optional[float] = Field(None, gt=0, le=1.0, description="surface tension of the liquid against its gas, N/m (capillary-drop; suspension: sets flow.cohesion_m_s2 by the pair force's relaxed-slab calibration); default: water at initial.temperature_K (CoolProp)")


class Conduction(_Section):
    enabled: bool = Field(True, description="heat conduction inside the liquid on/off")
    scheme: Literal["explicit", "implicit"] = Field("implicit", description="time integration of conduction")
    renormalise: bool = Field(True, description="scale eq 11 by the lattice quadrature factor (false: eq 11 as printed)")


class Numerics(_Section):
    cutoff_spacings: float = Field(3.1, ge=2.0, le=5.0, description="kernel cut-off radius in particle spacings")
    dt_max_s: float = Field(0.05, gt=0, le=1e6, description="largest time step, s")
    explicit_safety: float = Field(0.1, gt=0, le=0.5, description="safety factor of the explicit conduction limit")
    max_mass_change: float = Field(0.05, gt=0, le=0.5, description="largest mass fraction a particle loses per step")
    dt_fixed_s: float = Field(0.0, ge=0, description="fixed time step in place of the solver's stability limits, s (0: adaptive); above those limits a run is unstable and stops with a numerical failure")
    dt_min_s: float = Field(1e-9, gt=0, description="a step limit shorter than this (not imposed by an output time) stops the run as a time-step collapse, s")


class Reference(_Section):
    cells: int = Field(60, ge=5, le=2000, description="finite volumes of the 1-D model")
    stretch: float = Field(8.0, ge=1, le=100, description="inner/outer cell width ratio of the 1-D grid")


class Run(_Section):
    t_end_s: float = Field(10.0, gt=0, le=1e7, description="simulated time, s")
    output_interval_s: float = Field(0.1, gt=0, description="time between history rows and snapshots, s")
    snapshot_every: int = Field(10, ge=1, description="write a snapshot every this many history rows")
    stop_radius_fraction: float = Field(0.2, ge=0, lt=1, description="stop a droplet run when R/R0 falls below this")
    checkpoint_wall_s: float = Field(300.0, gt=0, le=1e12, description="write a checkpoint after this much wall-clock time, s")
    checkpoint_interval_s: float = Field(0.0, ge=0, description="also write a checkpoint after this much simulated time, s (0: by wall time only)")


class Case(_Section):
    """A complete run description."""

    name: str = Field("custom", min_length=1, max_length=100, pattern=r"^\w[\w.+-]*$",
                      description="case name (run folder default runs/<name>-<model>): letters, digits, _ . + -, "
                                  "starting with a letter, digit or _")
    description: str = Field("", max_length=500, pattern=r"^[^\x00-\x1f\x7f]*$",
                             description="one line shown by `dropsph cases` (no control characters)")
    model: Literal["sph", "reference1d"] = Field("sph", description="SPH, or the 1-D reference model (default: the first model of the case kind)")
    geometry: Geometry = Geometry()
    flow: Flow = Flow()
    drying: Drying = Drying()
    morphology: Morphology = Morphology()
    random: Random = Random()
    initial: Initial = Initial()
    gas: Gas = Gas()
    transfer: Transfer = Transfer()
    vapour_pressure: VapourPressure = VapourPressure()
    liquid: Liquid = Liquid()
    conduction: Conduction = Conduction()
    numerics: Numerics = Numerics()
    reference1d: Reference = Reference()
    solids: Solids = Solids()
    crust: Crust = Crust()
    porous: Porous = Porous()
    run: Run = Run()

    @model_validator(mode="after")
    def _times(self):
        r = self.run
        if r.output_interval_s > r.t_end_s:
            raise ValueError("run.output_interval_s: must not exceed run.t_end_s")
        rows = r.t_end_s / r.output_interval_s
        if rows > MAX_ROWS:
            raise ValueError(f"run.output_interval_s: run.t_end_s / run.output_interval_s = {rows:.3g} history rows; "
                             f"at most {MAX_ROWS}")
        if rows / r.snapshot_every > MAX_SNAPSHOTS:
            raise ValueError(f"run.snapshot_every: {rows / r.snapshot_every:.3g} snapshots; at most {MAX_SNAPSHOTS} "
                             f"(write one every {int(rows // MAX_SNAPSHOTS) + 1} rows or more)")
        return self


class CaseError(ValueError):
    """A case file or override that cannot be used; the message names the key."""


_PATTERNS = {"name": "letters, digits and _ . + - only, starting with a letter, digit or _ (it names a folder)",
             "description": "one line without control characters"}


def _format(err: ValidationError) -> str:
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"])
    msg = e["msg"].removeprefix("Value error, ")
    if e["type"] == "extra_forbidden":
        return f"unknown key '{loc}'"
    if e["type"] == "string_pattern_mismatch" and loc in _PATTERNS:
        return f"{loc}: {_PATTERNS[loc]}, got {e['input']!r}"
    return f"{loc}: {msg}" if loc else msg


def parse(data: dict) -> Case:
    """The schema's :class:`Case` of a nested dict (types and ranges only; the full validation is
    :func:`dropsph.scenarios.validate`); raises :class:`CaseError` with a one-line message."""
    try:
        return Case.model_validate(data)
    except ValidationError as err:
        raise CaseError(_format(err)) from None


MAX_CASE_BYTES = 1 << 20  # a case file is a few hundred bytes; refuse anything over 1 MiB


def load(path: str | Path) -> dict:
    """Read a TOML case file into a dict (not yet validated): a regular file of at most 1 MiB of UTF-8."""
    text = str(path)
    if "\0" in text:
        raise CaseError(f"case file: a NUL byte in the path {text!r}")
    p = Path(path)
    if not p.exists():
        raise CaseError(f"case file not found: {path}")
    if not p.is_file():
        raise CaseError(f"{path}: not a case file (a {'folder' if p.is_dir() else 'device or special file'})")
    try:
        with open(p, "rb") as f:
            raw = f.read(MAX_CASE_BYTES + 1)
    except OSError as err:
        raise CaseError(f"{path}: cannot read ({err.strerror})") from None
    if len(raw) > MAX_CASE_BYTES:
        raise CaseError(f"{path}: larger than {MAX_CASE_BYTES} bytes; not a case file")
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as err:
        raise CaseError(f"{path}: not UTF-8 text (byte {err.start})") from None
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{path}: not valid TOML ({err})") from None


def apply_override(data: dict, assignment: str) -> dict:
    """Apply one ``key.sub=value`` override (value parsed as a TOML literal, else a string)."""
    if "=" not in assignment:
        raise CaseError(f"override '{assignment}' is not of the form key=value")
    key, raw = assignment.split("=", 1)
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return set_key(data, key.strip(), value)


def overrides_of(assignments) -> dict:
    """``key.sub=value`` assignments (as :func:`apply_override` parses them) as a dict of dotted
    keys, ``{"flow.liquid_solid": 0.9}``, the form :func:`dropsph.scenarios.with_overrides` takes."""
    data: dict = {}
    for a in assignments or []:
        apply_override(data, a)

    def flat(node: dict, prefix: str) -> dict:
        out = {}
        for k, v in node.items():
            out.update(flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
        return out
    return flat(data, "")


def set_key(data: dict, key: str, value) -> dict:
    """Set the dotted ``key`` (e.g. ``flow.liquid_solid``) of the case dict ``data`` to ``value``."""
    node = data
    parts = key.split(".")
    if not all(parts):
        raise CaseError(f"unknown key '{key}'")
    for part in parts[:-1]:
        nxt = node.setdefault(part, {})
        if not isinstance(nxt, dict):
            raise CaseError(f"unknown key '{key}'")
        node = nxt
    node[parts[-1]] = value
    return data


def resolve(spec: str) -> dict:
    """A case file path or a built-in case name, as a dict (not yet validated)."""
    if "\0" in spec:
        raise CaseError(f"case: a NUL byte in {spec!r}")
    if spec.endswith(".toml") or Path(spec).exists():
        return load(spec)
    if spec in cases.names():
        return tomllib.loads(cases.text(spec))
    raise CaseError(f"unknown case '{spec}' (not a file; built-in cases: {', '.join(cases.names())})")


def to_toml(data: dict) -> str:
    """A case dict (top-level keys, then one table per section) as TOML text; None values are left out."""
    lines = []
    for key, value in data.items():
        if not isinstance(value, dict):
            lines.append(f"{key} = {_toml_value(value)}")
    for key, value in data.items():
        if isinstance(value, dict):
            lines.append(f"\n[{key}]")
            for k, v in value.items():
                if v is not None:
                    lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    s = str(v).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{s}"'


def reference_markdown(kinds: list[tuple[str, str, tuple, dict]]) -> str:
    """The case-file reference (docs/cases.md), generated from the schema and the case kinds:
    ``kinds`` lists (kind, description, models, sections read: section -> keys or None for all)."""
    lines = ["# Case-file reference", "",
             "Generated from `dropsph.config` and `dropsph.scenarios` (`dropsph cases --reference > docs/cases.md`).",
             "Every key is optional; unknown keys are errors, and so is a section or key that the case's kind",
             "does not read. Units are SI and named in the key.", "",
             "| `geometry.kind` | what it is | `model` (first: default) | sections it reads |", "|---|---|---|---|"]
    for kind, description, models, reads in kinds:
        read = ", ".join(f"`[{k}]`" + ("" if v is None else " (" + ", ".join(f"`{x}`" for x in sorted(v)) + ")")
                         for k, v in reads.items())
        lines.append(f"| `{kind}` | {description} | {' / '.join(models)} | {read} |")
    lines.append("")
    top = [(k, f) for k, f in Case.model_fields.items() if not isinstance(f.default, BaseModel)]
    lines += ["| key | default | meaning |", "|---|---|---|"]
    lines += [f"| `{k}` | `{f.default!r}` | {f.description or ''} |" for k, f in top]
    for name, field in Case.model_fields.items():
        if not isinstance(field.default, BaseModel):
            continue
        section = type(field.default)
        lines += ["", f"## [{name}]", ""]
        if section.__doc__:
            lines += [section.__doc__.strip().splitlines()[0], ""]
        lines += ["| key | default | allowed | meaning |", "|---|---|---|---|"]
        for key, f in section.model_fields.items():
            allowed = []
            for m in f.metadata:
                for attr, sym in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
                    if getattr(m, attr, None) is not None:
                        allowed.append(f"{sym} {getattr(m, attr)}")
            ann = getattr(f.annotation, "__args__", None)
            if ann and all(isinstance(a, str) for a in ann):
                allowed.append(" / ".join(ann))
            lines.append(f"| `{key}` | `{f.default!r}` | {', '.join(allowed)} | {f.description or ''} |")
    return "\n".join(lines) + "\n"
