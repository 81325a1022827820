import re
from pathlib import Path


def test_readme_python_example_runs():
    text = (Path(__file__).parent.parent / "README.md").read_text()
    code = re.findall(r"```python\n(.*?)```", text, re.S)[0]
    env = {}
    exec(compile(code, "README.md", "exec"), env)
    rows, sim = env["rows"], env["sim"]
    assert len(rows) == 6 and abs(rows[-1]["t_s"] - 0.5) < 1e-12
    assert rows[-1]["T_mean_K"] > 293.15          # warmed by the 70 °C gas
    assert rows[-1]["evaporation_rate_kg_s"] > 0
    assert env["area"].sum() * 8 > 0
    assert env["T"] is sim.p.T and sim.p.n == len(env["x"])


def test_user_guide_covers_every_case_and_command():
    from dropsph import cases

    guide = (Path(__file__).parent.parent / "docs" / "guide.md").read_text()
    for name in cases.names():
        assert f"`{name}`" in guide, f"docs/guide.md does not describe the case {name}"
    shown = set(re.findall(r"dropsph (\w+)", guide))
    for cmd in ("cases", "run", "sweep", "ensemble", "validate", "figure", "compare", "calibrate", "rve", "movie"):
        assert cmd in shown, f"docs/guide.md does not show dropsph {cmd}"


def test_user_guide_sweep_example_is_a_valid_sweep(tmp_path):
    from dropsph.sweep import load_sweep, resolve_cases

    guide = (Path(__file__).parent.parent / "docs" / "guide.md").read_text()
    text = next(block for block in re.findall(r"```toml\n(.*?)```", guide, re.S) if block.startswith("base ="))
    path = tmp_path / "wetting.toml"
    path.write_text(text)
    spec, folder = load_sweep(path)
    runs = resolve_cases(spec, folder)
    assert len(runs) == 6 and runs[0][1].solids.contact_angle_deg == 85.7 and runs[-1][1].geometry.solid_pitch_spacings == 8.0
