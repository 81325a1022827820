import json

import h5py
import pytest

from dropsph.cli import main
from dropsph.run_folder import read_history


def test_version_and_cases(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert "dropsph" in capsys.readouterr().out
    assert main(["cases"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert {line.split()[0] for line in out} >= {"fig1-heatup", "fig1-d2law", "fig1-basin"}


@pytest.mark.parametrize(
    "case, override, key",
    [
        ("fig1-heatup", "geometry.radius_mm=1", "geometry.radius_mm"),
        ("fig1-heatup", "geometry.radius_m=-1e-3", "geometry.radius_m"),
        ("fig1-heatup", "gas.relative_humidity=1.5", "gas.relative_humidity"),
        ("fig1-heatup", "initial.temperature_K=-5", "initial.temperature_K"),
        ("fig1-heatup", "gas.temperature_K='hot'", "gas.temperature_K"),
        ("fig1-heatup", "colour=3", "colour"),
        ("suspension-large-strong", "geometry.radius_m=0.5e-3", "geometry.radius_m"),
        ("suspension-large-strong", "model='reference1d'", "model"),
        ("suspension-large-strong", "geometry.solid_pitch_spacings=2", "geometry.solid_pitch_spacings"),
        ("suspension-large-strong", "flow.cohesion_m_s2=-1", "flow.cohesion_m_s2"),
        ("suspension-large-strong", "drying.layers=5", "drying.layers"),
        # physically impossible: not liquid water, outside the property tables, steps longer than the run
        ("fig1-heatup", "initial.temperature_K=400", "initial.temperature_K"),
        ("fig1-heatup", "initial.temperature_K=250", "initial.temperature_K"),
        ("fig1-heatup", "liquid.reference_temperature_K=500", "liquid.reference_temperature_K"),
        ("fig1-heatup", "gas.temperature_K=210", "liquid.reference_temperature_K"),
        ("fig1-heatup", "gas.temperature_K=1e5", "gas.temperature_K"),
        ("fig1-heatup", "gas.pressure_Pa=1", "gas.pressure_Pa"),
        ("fig1-heatup", "numerics.dt_fixed_s=100", "numerics.dt_fixed_s"),
        ("fig1-heatup", "run.checkpoint_wall_s=0", "run.checkpoint_wall_s"),
        ("porous-layer", "porous.pitch_small_spacings=5", "porous.pitch_small_spacings"),
        ("porous-layer", "porous.radii_spacings='big'", "porous.radii_spacings"),
        ("fig1-heatup", "gas.temperature_K", "gas.temperature_K"),  # no value
        ("fig1-heatup", "gas..temperature_K=300", "gas..temperature_K"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, run_cli, case, override, key):
    out = tmp_path / "run"
    r = run_cli("run", case, "--out", str(out), "--set", override)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_unknown_key_in_case_file(tmp_path, run_cli):
    case = tmp_path / "bad.toml"
    case.write_text('[gas]\ntemperature_K = 330.0\nhumidity = 0.3\n')
    r = run_cli("run", str(case), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "gas.humidity" in r.stderr
    assert not (tmp_path / "o").exists()


def test_wrong_type_and_range_in_case_file_name_the_key_and_the_range(tmp_path, run_cli):
    case = tmp_path / "bad.toml"
    for text, message in (('[gas]\ntemperature_K = "warm"\n', "gas.temperature_K: Input should be a valid number"),
                          ('[gas]\nrelative_humidity = 1.2\n', "gas.relative_humidity: Input should be less than or equal to 1"),
                          ('[geometry]\nkind = "cube"\n', "geometry.kind: unknown kind 'cube' (available: droplet, basin"),
                          ('gas = 3\n', "gas: Input should be a valid dictionary"),
                          ('[gas\n', "not valid TOML")):
        case.write_text(text)
        r = run_cli("run", str(case), "--out", str(tmp_path / "o"))
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
        assert message in r.stderr, r.stderr
        assert not (tmp_path / "o").exists() and not (tmp_path / "o.partial").exists()


def test_python_api_rejects_bad_input_naming_the_key(tmp_path):
    import numpy as np

    import dropsph as ds
    from dropsph.isph import FlowModels

    for overrides, key in (({"gas.relative_humidity": 2.0}, "gas.relative_humidity"),
                           ({"geometry.colour": 1}, "geometry.colour"),
                           ({"initial.temperature_K": 380.0}, "initial.temperature_K")):
        with pytest.raises(ds.CaseError, match=key.replace(".", r"\.")):
            ds.run("fig1-heatup", tmp_path / "api", overrides)
    assert list(tmp_path.iterdir()) == []
    case = ds.load_case("fig1-heatup")
    with pytest.raises(ValueError, match="temperature_K"):
        case.gas.temperature_K = -3.0  # sections check every assignment
    case.initial.temperature_K = 372.0
    case.gas.pressure_Pa = 5e4  # water boils at 354 K here: the whole case is checked again by run
    with pytest.raises(ds.CaseError, match="initial.temperature_K"):
        ds.run(case, tmp_path / "api")
    assert list(tmp_path.iterdir()) == []
    for build, name in ((lambda: ds.GasState(temperature=330.0, relative_humidity=1.5), "relative_humidity"),
                        (lambda: ds.GasState(temperature=-1.0, relative_humidity=0.5), "GasState.temperature"),
                        (lambda: ds.TransferLaw(ds.GasState(5000.0, 0.5), ds.Antoine(), ds.Antoine()), "tabulated"),
                        (lambda: ds.TransferLaw(ds.GasState(330.0, 0.5), ds.Antoine(), ds.Antoine(), mode="given"),
                         "TransferLaw.alpha"),
                        (lambda: ds.Models(liquid=ds.water_liquid(300.0), scheme="rk4"), "Models.scheme"),
                        (lambda: ds.Models(liquid=ds.water_liquid(300.0), dt_max=0.0), "Models.dt_max"),
                        (lambda: FlowModels(ppe="fast"), "FlowModels.ppe"),
                        (lambda: FlowModels(density=-1.0), "FlowModels.density"),
                        (lambda: ds.Particles.from_arrays(np.zeros((3, 2)), 0, -1.0, 300.0, 998.0), "spacing")):
        with pytest.raises(ValueError, match=name):
            build()


def test_unknown_case_name(tmp_path, run_cli):
    r = run_cli("run", "no-such-case", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "no-such-case" in r.stderr


def test_run_writes_the_output_contract(tmp_path):
    for model in ("sph", "reference1d"):
        out = tmp_path / model
        code = main(["run", "fig1-heatup", "--out", str(out), "--quiet", "--set", "run.t_end_s=0.5",
                     "--set", "geometry.particles_per_radius=5", "--set", f"model='{model}'"])
        assert code == 0
        for name in ("config.toml", "history.csv", "snapshots.h5", "summary.json", "history.png"):
            assert (out / name).is_file(), name
        hist = read_history(out / "history.csv")
        for col in ("t_s", "liquid_mass_kg", "equivalent_radius_m", "T_min_K", "T_mean_K", "T_max_K",
                    "T_surface_K", "evaporation_rate_kg_s"):
            assert col in hist
        assert hist["t_s"][-1] == pytest.approx(0.5)
        summary = json.loads((out / "summary.json").read_text())
        assert "heatup_time_s" in summary and "evaporation_constant_m2_s" in summary
        with h5py.File(out / "snapshots.h5") as f:
            assert "model = \"" + model + "\"" in f.attrs["config"]
            assert len(f["snapshots"]) >= 2
        assert "particles_per_radius = 5.0" in (out / "config.toml").read_text()


def test_case_reference_doc_is_current():
    from pathlib import Path

    from dropsph.scenarios import reference

    doc = Path(__file__).parent.parent / "docs" / "cases.md"
    assert doc.read_text() == reference(), "regenerate: dropsph cases --reference > docs/cases.md"


def test_the_installed_command_runs():
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "dropsph.cli", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("dropsph ")
    r = subprocess.run([sys.executable, "-m", "dropsph.cli", "run", "no-such-case"], capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def _subcommands() -> list[str]:
    import argparse

    from dropsph.cli import build_parser

    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(action.choices)


@pytest.mark.parametrize("command", [[]] + [[name] for name in _subcommands()], ids=lambda c: " ".join(c) or "dropsph")
def test_every_help_text_prints(capsys, command):
    with pytest.raises(SystemExit) as e:
        main([*command, "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: dropsph")
    if not command:  # the overview names every subcommand
        assert all(name in out for name in _subcommands())


def test_help_and_cases_start_without_the_numerical_modules():
    """``dropsph --help`` and ``dropsph cases`` load neither numba, scipy nor CoolProp (they cost
    about a second to import; the commands that compute import them)."""
    import subprocess
    import sys

    code = ("import contextlib, io, sys\nfrom dropsph.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    main(['cases'])\n"
            "print(sorted(m for m in ('numba', 'scipy', 'CoolProp', 'h5py', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_a_reader_that_stops_early_ends_the_listing_without_a_traceback():
    """``dropsph cases | head -1``: the listing stops when its reader closes the pipe, with the
    exit status of SIGPIPE (141) and nothing on stderr."""
    import subprocess
    import sys

    # more than a pipe's buffer (64 KiB), so that the writer meets the closed pipe whatever the timing
    code = "import sys\nfrom dropsph.cli import main\nfor _ in range(100):\n    rc = main(['cases'])\n    if rc:\n        sys.exit(rc)"
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=0)
    first = proc.stdout.read(16)  # some of the first line, then the reader goes away
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert first and proc.wait(timeout=60) == 141
    assert err == ""
