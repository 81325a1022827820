"""Every bad input a user can give the command line: exit 2, one line on stderr naming the problem,
nothing written or changed, within 10 s and 1 GB (tracemalloc peak) each."""

import time
import tracemalloc
from pathlib import Path

import h5py
import pytest

SHORT_SUSPENSION = ("suspension-small-weak", "--quiet", "--set", "run.t_end_s=0.025", "--set",
                    "run.output_interval_s=0.025", "--set", "geometry.radius_m=2e-3")


@pytest.fixture(scope="module")
def finished(tmp_path_factory, run_cli):
    """A finished short suspension run to damage copies of."""
    out = tmp_path_factory.mktemp("fuzz") / "run"
    assert run_cli("run", *SHORT_SUSPENSION, "--out", out).returncode == 0
    return out


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


def _setup(kind: str, place: Path, finished: Path):
    """Arguments of one bad invocation, with any file it needs made in ``place``; the expected word."""
    run = ("run", "fig1-d2law", "--quiet", "--out", "r")
    sets = {
        "t_end inf": ("run.t_end_s=inf", "run.t_end_s"), "t_end huge": ("run.t_end_s=1e308", "run.t_end_s"),
        "interval 1e-12": ("run.output_interval_s=1e-12", "run.output_interval_s"),
        "interval 1e-9": ("run.output_interval_s=1e-9", "run.output_interval_s"),
        "interval 1e-300": ("run.output_interval_s=1e-300", "run.output_interval_s"),
        "dt_max inf": ("numerics.dt_max_s=inf", "numerics.dt_max_s"),
        "checkpoint inf": ("run.checkpoint_wall_s=inf", "run.checkpoint_wall_s"),
        "antoine nan": ("vapour_pressure.antoine_A=nan", "vapour_pressure.antoine_A"),
        "velocity inf": ("gas.velocity_m_s=inf", "gas.velocity_m_s"),
        "name newline": ('name="a\\nb"', "name"), "name dollar": ("name='a$b'", "name"),
        "name path": ("name='../../escaped'", "name"), "description newline": ('description="a\\nb"', "description"),
        "full sphere 80": ("geometry.particles_per_radius=80", "geometry.particles_per_radius"),
        "hot humid gas": ("gas.temperature_K=494.15", "gas.relative_humidity"),
    }
    if kind in sets:
        override, word = sets[kind]
        extra = ("--set", "geometry.symmetry='full'") if kind == "full sphere 80" else ()
        extra += ("--set", "liquid.reference_temperature_K=350") if kind == "hot humid gas" else ()
        return (*run, "--set", override, *extra), word
    if kind in ("surface tension negative", "surface tension nan", "surface tension on a droplet"):
        case = "fig1-d2law" if kind == "surface tension on a droplet" else "capillary-square"
        value = {"surface tension negative": "-0.01", "surface tension nan": "nan"}.get(kind, "0.05")
        return ("run", case, "--quiet", "--out", "r", "--set", f"liquid.surface_tension_N_m={value}"), "liquid.surface_tension_N_m"
    if kind == "alpha inf":
        return ("run", "fig1-basin", "--quiet", "--out", "r", "--set", "transfer.alpha_W_m2K=inf"), "transfer.alpha_W_m2K"
    if kind == "beta huge":
        return ("run", "fig1-basin", "--quiet", "--out", "r", "--set", "transfer.beta_m_s=1e308"), "transfer.beta_m_s"
    if kind == "basin 1e-9":
        return ("run", "fig1-basin", "--quiet", "--out", "r", "--set", "geometry.spacing_m=1e-9"), "geometry.spacing_m"
    if kind == "case is a folder":
        (place / "case.toml").mkdir()
        return ("run", "case.toml", "--out", "r"), "folder"
    if kind == "case not utf-8":
        (place / "case.toml").write_bytes(b'name = "caf\xe9"\n')
        return ("run", "case.toml", "--out", "r"), "UTF-8"
    if kind == "case binary":
        (place / "case.toml").write_bytes(bytes(range(256)) * 4)
        return ("run", "case.toml", "--out", "r"), "case.toml"
    if kind == "case /dev/zero":
        return ("run", "/dev/zero", "--out", "r"), "/dev/zero"
    if kind == "NUL in path":
        return ("run", "case\0.toml", "--out", "r"), "NUL"
    if kind == "NUL in out":
        return (*run[:-1], "r\0x"), "--out"
    if kind == "rve is a folder":
        (place / "rve.json").mkdir()
        return ("run", "crust-two-period", "--quiet", "--out", "r", "--set", "crust.rve='rve.json'"), "crust.rve"
    if kind == "out parent is a file":
        (place / "file").write_text("x")
        return (*run[:-1], "file/r"), "--out"
    if kind == "sweep is a folder":
        (place / "sweep.toml").mkdir()
        return ("sweep", "sweep.toml"), "sweep.toml"
    if kind in ("sweep out is a file", "sweep out parent is a file", "sweep out NUL"):
        (place / "s.toml").write_text('base = "suspension-small-weak"\n[grid]\n"solids.contact_angle_deg" = [85.7, 72.2]\n')
        (place / "file").write_text("x")
        out = {"sweep out is a file": "file", "sweep out parent is a file": "file/s", "sweep out NUL": "s\0x"}[kind]
        return ("sweep", "s.toml", "--out", out), "--out"
    if kind == "figure damaged history":
        bad = _copy(finished, place / "bad")
        (bad / "history.csv").write_text("t_s,liquid_mass_kg\n0.0,abc\n1.0\n")
        return ("figure", "bad", "--out", "fig.png"), "history"
    if kind == "figure summary not an object":
        bad = _copy(finished, place / "bad")
        (bad / "summary.json").write_text("[1, 2, 3]")
        return ("figure", "bad", "--out", "fig.png"), "summary"
    if kind == "compare summary not an object":
        bad = _copy(finished, place / "bad")
        (bad / "summary.json").write_text('"text"')
        return ("compare", "bad"), "summary"
    if kind == "figure out is a folder":
        (place / "figs").mkdir()
        return ("figure", str(finished), "--out", "figs"), "--out"
    if kind == "figure renamed fields":
        bad = _copy(finished, place / "bad")
        with h5py.File(bad / "snapshots.h5", "r+") as f:
            for key in f["snapshots"]:
                f["snapshots"][key].move("phase", "kind_of_particle")
        return ("figure", "bad", "--out", "fig.png"), "phase"
    if kind == "figure other version":
        bad = _copy(finished, place / "bad")
        with h5py.File(bad / "snapshots.h5", "r+") as f:  # a version whose snapshots call x something else
            f.attrs["dropsph_version"] = "9.9.9"
            for key in f["snapshots"]:
                f["snapshots"][key].move("x", "position")
        return ("figure", "bad", "--out", "fig.png"), "written by dropsph 9.9.9"
    cli = {
        "rve radius 0": (("rve", "--random", "0.3", "--radius", "0"), "--radius"),
        "rve cell 10 m": (("rve", "--random", "0.3", "--cell", "10"), "--cell"),
        "rve huge box": (("rve", "--random", "0.3", "--cell", "0.5"), "particles"),
        "calibrate spacing 0": (("calibrate", "--spacing", "0"), "--spacing"),
        "calibrate slab nan": (("calibrate", "--slab", "nan"), "--slab"),
        "calibrate slab huge": (("calibrate", "--slab", "100000"), "--slab"),
        "calibrate s nan": (("calibrate", "--s", "nan"), "--s"),
        "calibrate seeds -1": (("calibrate", "--contact-angle", "0.9", "--seeds", "-1"), "--seeds"),
        "calibrate start 180": (("calibrate", "--contact-angle", "0.9", "--start-angle", "180"), "--start-angle"),
        "calibrate viscosity 0": (("calibrate", "--contact-angle", "0.9", "--viscosity", "0"), "--viscosity"),
        "validate resolutions abc": (("validate", "fig1", "--resolutions", "abc", "--out", "v"), "--resolutions"),
        "validate resolutions nan": (("validate", "fig1", "--resolutions", "nan", "--out", "v"), "--resolutions"),
        "validate capillarity set": (("validate", "capillarity", "--set", "flow.relax=0", "--out", "v"), "--set"),
        "validate unknown": (("validate", "capilarity", "--out", "v"), "capillarity"),
        "validate members 0": (("validate", "suspension", "--members", "0", "--out", "v"), "--members"),
        "validate members x": (("validate", "suspension", "--members", "x", "--out", "v"), "--members"),
        "validate regime members 1": (("validate", "regime", "--members", "1", "--out", "v"), "--members"),
        "validate fig1 members": (("validate", "fig1", "--members", "8", "--out", "v"), "--members"),
        "validate suspension bad key": (("validate", "suspension", "--set", "flow.bogus=1", "--out", "v"), "flow.bogus"),
        "validate regime bad value": (("validate", "regime", "--set", "random.jitter_spacings=2", "--out", "v"),
                                      "random.jitter_spacings"),
        "ensemble members 0": (("ensemble", "suspension-small-weak", "--members", "0", "--out", "e"), "--members"),
        "ensemble seed not whole": (("ensemble", "suspension-small-weak", "--members", "3", "--set", "random.seed=2.5",
                                     "--set", "random.jitter_spacings=0.05", "--out", "e"), "random.seed"),
        "ensemble no randomness": (("ensemble", "suspension-small-weak", "--members", "3", "--out", "e"), "no random inputs"),
        "transfer acceleration 0.5": (("run", "suspension3d-liquid-d2law", "--quiet", "--set", "drying.acceleration=0.5",
                                       "--out", "r"), "drying.acceleration"),
        "transfer acceleration nan": (("run", "suspension3d-liquid-d2law", "--quiet", "--set", "drying.acceleration=nan",
                                       "--out", "r"), "drying.acceleration"),
        "transfer solid conductivity -1": (("run", "suspension3d-liquid-d2law", "--quiet", "--set",
                                            "drying.solid_conductivity_W_mK=-1", "--out", "r"), "drying.solid_conductivity_W_mK"),
        "drying mode unknown": (("run", "suspension-small-weak", "--quiet", "--set", "drying.mode=gas", "--out", "r"),
                                "drying.mode"),
        "scaled case given a gas": (("run", "suspension-small-weak", "--quiet", "--set", "gas.temperature_K=350", "--out", "r"),
                                    "gas.temperature_K"),
        "suspension dim 4": (("run", "suspension-large-strong", "--quiet", "--set", "geometry.dim=4", "--out", "r"),
                             "geometry.dim"),
        "droplet dim": (("run", "fig1-d2law", "--quiet", "--set", "geometry.dim=3", "--out", "r"), "geometry.dim"),
        "position update unknown": (("run", "suspension-large-strong", "--quiet", "--set", "flow.position_update='leapfrog'",
                                     "--out", "r"), "flow.position_update"),
        "capillary step not a switch": (("run", "suspension-large-strong", "--quiet", "--set", "flow.capillary_step='often'",
                                         "--out", "r"), "flow.capillary_step"),
        "3-D packing does not fit": (("run", "suspension3d-small-weak", "--quiet", "--set", "random.solid_placement=random",
                                      "--set", "geometry.solid_pitch_spacings=2", "--out", "r"), "random.solid_placement"),
        "contact angle 180": (("run", "sessile-drop", "--quiet", "--set", "solids.contact_angle_deg=180", "--out", "r"),
                              "solids.contact_angle_deg"),
        "contact angle negative": (("run", "sessile-drop", "--quiet", "--set", "solids.contact_angle_deg=-30", "--out", "r"),
                                   "solids.contact_angle_deg"),
        "contact angle without a solid": (("run", "capillary-square", "--quiet", "--set", "solids.contact_angle_deg=60",
                                           "--out", "r"), "solids.contact_angle_deg"),
        "contact angle beyond the pair force": (("run", "suspension-small-weak", "--quiet", "--set",
                                                 "solids.contact_angle_deg=60", "--out", "r"), "solids.contact_angle_deg"),
        "suspension sigma and strength": (("run", "suspension-small-weak", "--quiet", "--set", "flow.cohesion_m_s2=2",
                                           "--out", "r"), "liquid.surface_tension_N_m"),
        "suspension angle and factor": (("run", "suspension-small-weak", "--quiet", "--set", "flow.liquid_solid=1.2",
                                         "--out", "r"), "solids.contact_angle_deg"),
    }
    return cli[kind]


KINDS = ["t_end inf", "t_end huge", "interval 1e-12", "interval 1e-9", "interval 1e-300", "dt_max inf", "checkpoint inf",
         "antoine nan", "velocity inf", "alpha inf", "beta huge", "name newline", "name dollar", "name path",
         "description newline", "full sphere 80", "basin 1e-9", "hot humid gas", "case is a folder", "case not utf-8",
         "case binary", "case /dev/zero", "NUL in path", "NUL in out", "rve is a folder", "out parent is a file",
         "sweep is a folder", "figure damaged history", "figure summary not an object", "compare summary not an object",
         "figure out is a folder", "figure renamed fields", "figure other version", "rve radius 0", "rve cell 10 m",
         "rve huge box", "calibrate spacing 0", "calibrate slab nan", "calibrate slab huge", "calibrate s nan", "calibrate seeds -1",
         "validate resolutions abc", "validate resolutions nan", "validate capillarity set", "validate unknown",
         "validate members 0", "validate members x", "validate regime members 1", "validate fig1 members",
         "validate suspension bad key", "validate regime bad value", "ensemble members 0", "ensemble seed not whole",
         "ensemble no randomness", "sweep out is a file", "sweep out parent is a file", "sweep out NUL", "transfer acceleration 0.5", "transfer acceleration nan",
         "transfer solid conductivity -1", "drying mode unknown", "scaled case given a gas", "suspension dim 4", "droplet dim", "position update unknown", "capillary step not a switch", "3-D packing does not fit",
         "surface tension negative", "surface tension nan", "surface tension on a droplet", "contact angle 180",
         "contact angle negative", "contact angle without a solid", "contact angle beyond the pair force",
         "suspension sigma and strength", "suspension angle and factor"]


def _state(root: Path) -> dict:
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*")}


@pytest.mark.parametrize("kind", KINDS)
def test_bad_input_is_one_line_exit_2_and_changes_nothing(kind, tmp_path, monkeypatch, run_cli, finished):
    monkeypatch.chdir(tmp_path)
    args, word = _setup(kind, tmp_path, finished)
    before, outside = _state(tmp_path), _state(finished)
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        r = run_cli(*args)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    took = time.perf_counter() - t0
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and word in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert _state(tmp_path) == before and _state(finished) == outside
    assert took < 10.0 and peak < 2**30
