import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest


def test_xdmf_references_every_snapshot_dataset(short_run):
    xdmf = short_run / "snapshots.xdmf"
    root = ET.parse(xdmf).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    with h5py.File(short_run / "snapshots.h5", "r") as f:
        keys = sorted(f["snapshots"])
        assert len(grids) == len(keys) > 1
        times = []
        for grid, key in zip(grids, keys):
            g = f["snapshots"][key]
            times.append(float(grid.find("Time").get("Value")))
            assert times[-1] == pytest.approx(float(g.attrs["t_s"]))
            n = g["x"].shape[0]
            assert grid.find("Topology").get("NumberOfElements") == str(n)
            named = {"x"} | {a.get("Name") for a in grid.findall("Attribute")}
            assert named == {k for k in g if g[k].ndim in (1, 2) and g[k].shape[0] == n}
            for item in grid.iter("DataItem"):
                file_name, path = item.text.split(":")
                assert file_name == "snapshots.h5"
                shape = tuple(int(s) for s in item.get("Dimensions").split())
                assert f[path].shape == shape
        assert np.all(np.diff(times) > 0)


def test_movie_of_a_short_run(short_run, tmp_path, run_cli):
    from PIL import Image

    out = tmp_path / "movie.gif"
    r = run_cli("movie", str(short_run), "--out", str(out), "--field", "pressure")
    assert r.returncode == 0, r.stderr
    with h5py.File(short_run / "snapshots.h5", "r") as f:
        frames = len(f["snapshots"])
    with Image.open(out) as im:
        assert im.n_frames == frames


def test_movie_bad_input(short_run, tmp_path, run_cli):
    r = run_cli("movie", str(tmp_path))
    assert r.returncode == 2 and "no snapshots.h5" in r.stderr
    out = tmp_path / "m.gif"
    r = run_cli("movie", str(short_run), "--field", "nope", "--out", str(out))
    assert r.returncode == 2 and "field 'nope'" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
    one_d = tmp_path / "ref"
    assert run_cli("run", "fig1-d2law", "--set", "model='reference1d'", "--set", "run.t_end_s=20", "--out",
                   str(one_d), "--quiet").returncode == 0
    assert not (one_d / "snapshots.xdmf").exists()
    r = run_cli("movie", str(one_d), "--out", str(out))
    assert r.returncode == 2 and "no particle positions" in r.stderr
    assert not out.exists()


@pytest.mark.parametrize("damage", ["truncated", "foreign"])
@pytest.mark.parametrize("command", ["movie", "figure", "rve"])
def test_damaged_snapshot_files_give_one_line(short_run, tmp_path, run_cli, damage, command):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(short_run, run)
    h5 = run / "snapshots.h5"
    data = h5.read_bytes()
    h5.write_bytes(data[: len(data) // 3] if damage == "truncated" else b"not an HDF5 file\n")
    out = tmp_path / ("out.gif" if command == "movie" else "out.png")
    args = {"movie": ("movie", str(run), "--out", str(out)), "figure": ("figure", str(run), "--out", str(out)),
            "rve": ("rve", "--run", str(run), "--out", str(tmp_path / "out.json"))}[command]
    r = run_cli(*args)
    assert r.returncode == 2
    assert "snapshots.h5" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists() and not (tmp_path / "out.json").exists()


def test_a_failing_figure_never_costs_the_results_and_figure_draws_them_again(tmp_path, run_cli, monkeypatch):
    import dropsph.plotting as plotting

    def broken(*args, **kwargs):
        raise RuntimeError("no fonts today")

    monkeypatch.setattr(plotting, "history_figure", broken)
    out = tmp_path / "run"
    r = run_cli("run", "fig1-d2law", "--quiet", "--set", "model='reference1d'", "--set", "run.t_end_s=10",
                "--out", out)
    assert r.returncode == 0, r.stderr
    assert "the figures failed" in r.stderr and f"dropsph figure {out}" in r.stderr
    for name in ("config.toml", "history.csv", "summary.json", "snapshots.h5"):
        assert (out / name).exists()
    assert not (out / "history.png").exists() and not (tmp_path / "run.partial").exists()
    monkeypatch.undo()
    r = run_cli("figure", out)
    assert r.returncode == 0, r.stderr
    assert (out / "history.png").exists()
