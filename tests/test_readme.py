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
