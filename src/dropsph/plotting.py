"""Figures: run histories and the Figure 1 comparison of SPH against the 1-D model."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .version import __version__  # noqa: E402


def _col(rows, key):
    return np.array([r[key] for r in rows], float)


def history_figure(rows: list[dict], path: Path, title: str = "", droplet: bool = True) -> None:
    """Temperatures and d^2 (droplet) or evaporated mass (basin) against time."""
    t = _col(rows, "t_s")
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for key, style in (("T_mean_K", "-"), ("T_surface_K", "--"), ("T_min_K", ":"), ("T_max_K", ":")):
        ax[0].plot(t, _col(rows, key) - 273.15, style, label=key.removesuffix("_K").replace("_", " "))
    ax[0].set_xlabel("t / s")
    ax[0].set_ylabel("T / °C")
    ax[0].legend()
    if droplet:
        ax[1].plot(t, (2e3 * _col(rows, "equivalent_radius_m")) ** 2)
        ax[1].set_ylabel("d² / mm²")
    else:
        ax[1].plot(t, _col(rows, "evaporated_mass_kg_m2"))
        ax[1].set_ylabel("evaporated mass / kg m⁻²")
    ax[1].set_xlabel("t / s")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure1(results: dict, path: Path) -> None:
    """Figure like the paper's Figure 1: heat-up temperatures, d^2(t), basin surface T and mass.

    ``results[case] = (sph_rows, ref_rows)`` for ``fig1-heatup``, ``fig1-d2law``, ``fig1-basin``.
    """
    fig, ax = plt.subplots(1, 4, figsize=(17, 4))
    sph, ref = results["fig1-heatup"]
    for rows, style, name in ((ref, "-", "1-D"), (sph, "o", "SPH")):
        kw = {"ms": 4, "mfc": "none", "markevery": max(1, len(rows) // 40)} if style == "o" else {}
        ax[0].plot(_col(rows, "t_s"), _col(rows, "T_mean_K") - 273.15, style, color="C0", label=f"{name} mean", **kw)
        ax[0].plot(_col(rows, "t_s"), _col(rows, "T_surface_K") - 273.15, style, color="C3", label=f"{name} surface", **kw)
    ax[0].set(xlabel="t / s", ylabel="T / °C", title="droplet heat-up (100 °C gas, 40 °C start)")
    sph, ref = results["fig1-d2law"]
    for rows, style, name in ((ref, "-", "1-D"), (sph, "o", "SPH")):
        kw = {"ms": 4, "mfc": "none", "markevery": max(1, len(rows) // 40)} if style == "o" else {}
        ax[1].plot(_col(rows, "t_s"), (2e3 * _col(rows, "equivalent_radius_m")) ** 2, style, label=name, **kw)
    ax[1].set(xlabel="t / s", ylabel="d² / mm²", title="d²-law (60 °C)")
    sph, ref = results["fig1-basin"]
    for rows, style, name in ((ref, "-", "1-D"), (sph, "o", "SPH")):
        kw = {"ms": 4, "mfc": "none", "markevery": max(1, len(rows) // 40)} if style == "o" else {}
        ax[2].plot(_col(rows, "t_s"), _col(rows, "T_surface_K") - 273.15, style, label=name, **kw)
        ax[3].plot(_col(rows, "t_s"), _col(rows, "evaporated_mass_kg_m2"), style, label=name, **kw)
    ax[2].set(xlabel="t / s", ylabel="surface T / °C", title="basin surface temperature (60 °C)")
    ax[3].set(xlabel="t / s", ylabel="evaporated mass / kg m⁻²", title="basin evaporated mass")
    for a in ax:
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


PAPER_TIMES_S = (0.0, 0.075, 0.5, 1.0, 2.0)


def _scale_bar(half_width_mm: float) -> float:
    """A round length [mm] of about a quarter of a frame ``2 half_width_mm`` wide."""
    target = 0.5 * half_width_mm
    for step in (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0):
        if step >= 0.5 * target:
            return step
    return 100.0


def read_snapshots(path: Path, needs=()) -> list[tuple[float, dict]]:
    """All snapshots of ``snapshots.h5`` as ``(t_s, {field: array})``, in time order; a truncated
    or foreign file, or one without the fields ``needs`` (named, with the version that wrote the
    file where it is another), raises ValueError naming it."""
    import h5py

    out = []
    try:
        with h5py.File(path, "r") as f:
            version = f.attrs.get("dropsph_version", "unknown")
            for key in sorted(f["snapshots"]):
                g = f["snapshots"][key]
                out.append((float(g.attrs["t_s"]), {k: g[k][()] for k in g}))
    except (OSError, KeyError) as err:
        raise ValueError(f"{path}: not a readable dropsph snapshot file ({err})") from None
    if not out:
        raise ValueError(f"{path}: holds no snapshots")
    missing = [k for k in needs if any(k not in fields for _, fields in out)]
    if missing:
        by = f" (written by dropsph {version}, this is {__version__})" if version != __version__ else ""
        raise ValueError(f"{path}: its snapshots have no field {', '.join(repr(k) for k in missing)}{by}")
    return out


def _views(x: np.ndarray, phase: np.ndarray, spacing: float):
    """What a snapshot panel draws of particles ``x`` (N, dim): in 2-D the particles; in 3-D
    (label, positions, phases) of the central cut (the layer ``0 <= z < l0``) and of the surface
    seen from +z (the upper half, drawn from the bottom up so that the nearest particle is on
    top)."""
    if x.shape[1] == 2:
        return [("", x, phase)]
    cut = (x[:, 2] >= 0.0) & (x[:, 2] < spacing)
    order = np.argsort(x[:, 2], kind="stable")
    order = order[x[order, 2] >= 0.0]
    return [("cut", x[cut, :2], phase[cut]), ("surface", x[order, :2], phase[order])]


def suspension_snapshots_figure(runs: dict, path: Path, times=PAPER_TIMES_S) -> None:
    """Rows of snapshots like the paper's Figures 2 and 3: one row per run (two for a 3-D run:
    its central cut and its surface seen from +z), columns at ``times`` [s] (the nearest snapshot
    is drawn, its time in the title; a run that ends before the last of ``times`` has them
    scaled to its end, so that the columns keep their share of the run); solids red, liquid blue.

    ``runs[label] = path of snapshots.h5``."""
    from scipy.spatial import cKDTree

    loaded = {}
    for label, snap_path in runs.items():
        snaps = read_snapshots(Path(snap_path), needs=("x", "phase"))
        x0 = snaps[0][1]["x"]
        # the particle spacing: the median distance to the nearest neighbour at the start
        spacing = float(np.median(cKDTree(x0).query(x0, k=2)[0][:, 1])) if len(x0) > 1 else 0.0
        loaded[label] = (snaps, spacing)
    rows = [(label, view) for label, (snaps, spacing) in loaded.items()
            for view in range(len(_views(snaps[0][1]["x"], snaps[0][1]["phase"], spacing)))]
    fig, axes = plt.subplots(len(rows), len(times), figsize=(2.6 * len(times), 2.7 * len(rows) + 0.3), squeeze=False,
                             layout="constrained")
    for row, (label, view) in enumerate(rows):
        snaps, spacing = loaded[label]
        ts = np.array([t for t, _ in snaps])
        scale = ts[-1] / max(times) if 0 < ts[-1] < max(times) else 1.0
        x0 = snaps[0][1]["x"]
        lim = 1.1 * np.max(np.abs(x0)) * 1e3
        for col, t in enumerate(times):
            ax = axes[row, col]
            k = int(np.argmin(np.abs(ts - scale * t)))
            f = snaps[k][1]
            name, x, ph = _views(f["x"], f["phase"], spacing)[view]
            if name == "surface":  # one scatter in depth order, each particle its colour
                keep = (ph == 0) | (ph == 1)
                ax.scatter(1e3 * x[keep, 0], 1e3 * x[keep, 1], s=4.0, linewidths=0,
                           c=np.where(ph[keep] == 1, "tab:red", "tab:blue"))
            else:
                for phase, colour in ((0, "tab:blue"), (1, "tab:red")):
                    sel = ph == phase
                    ax.scatter(1e3 * x[sel, 0], 1e3 * x[sel, 1], s=3.0, c=colour, linewidths=0)
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{1e3 * ts[k]:.0f} ms", fontsize=9)
            if col == 0:
                ax.set_ylabel(f"{label} ({name})" if name else label, fontsize=9)
                bar = _scale_bar(lim)
                ax.plot([-0.9 * lim, -0.9 * lim + bar], [-0.9 * lim] * 2, color="k", lw=2)
                ax.text(-0.9 * lim + 0.5 * bar, -0.85 * lim, f"{bar:g} mm", ha="center", va="bottom", fontsize=7)
    handles = [plt.Line2D([], [], ls="", marker="o", color=c, label=n) for n, c in (("liquid", "tab:blue"),
                                                                                    ("solid", "tab:red"))]
    fig.legend(handles=handles, loc="outside lower center", fontsize=8, ncol=2, frameon=False)
    fig.savefig(path, dpi=130, bbox_inches="tight", pad_inches=0.1)
    plt.close(fig)


def suspension_history_figure(runs: dict, path: Path) -> None:
    """Drying curves of suspension runs: liquid mass fraction, normalised drying rate, surface
    solid fraction and cluster count against time.  ``runs[label] = history rows``."""
    fig, ax = plt.subplots(1, 4, figsize=(17, 3.8))
    for label, rows in runs.items():
        t = _col(rows, "t_s")
        ax[0].plot(t, _col(rows, "liquid_mass_fraction"), label=label)
        ax[1].plot(t[1:], _col(rows, "normalised_drying_rate")[1:], label=label)
        ax[2].plot(t, _col(rows, "surface_solid_fraction"), label=label)
        ax[3].plot(t, _col(rows, "solid_cluster_count"), label=label)
    ax[0].set(xlabel="t / s", ylabel="liquid mass fraction")
    ax[1].set(xlabel="t / s", ylabel="drying rate / liquid-disc rate")
    ax[2].set(xlabel="t / s", ylabel="surface solid fraction")
    ax[3].set(xlabel="t / s", ylabel="solid clusters")
    for a in ax:
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


ENSEMBLE_LABELS = {"liquid_mass_fraction": "liquid mass fraction", "normalised_drying_rate": "drying rate / liquid-disc rate",
                   "surface_solid_fraction": "surface solid fraction", "solid_cluster_count": "solid clusters",
                   "porosity": "porosity", "mean_pore_size_m": "mean pore size / mm"}


def ensemble_figure(records: dict, path: Path) -> None:
    """Mean history curves of ensembles with their 95 % confidence bands, one panel per column of
    :data:`ENSEMBLE_LABELS`.  ``records[label]`` = an ``ensemble.json`` record
    (:func:`dropsph.ensemble.run_ensemble`); a panel without data is left empty."""
    keys = list(ENSEMBLE_LABELS)
    fig, ax = plt.subplots(2, 3, figsize=(11.5, 6.6))
    ax = ax.ravel()
    for label, rec in records.items():
        h = rec.get("history", {})
        t = np.asarray(h.get("t_s", []), float)
        for a, k in zip(ax, keys):
            if k not in h or t.size == 0:
                continue
            scale = 1e3 if k.endswith("_m") else 1.0
            mean = np.asarray(h[k]["mean"], float) * scale
            low, high = (np.asarray(h[k][b], float) * scale for b in ("ci95_low", "ci95_high"))
            first = 1 if k == "normalised_drying_rate" else 0  # no rate before the first interval
            line, = a.plot(t[first:], mean[first:], label=f"{label} (n = {rec.get('finished', '?')})")
            a.fill_between(t[first:], low[first:], high[first:], color=line.get_color(), alpha=0.25, lw=0)
    for a, k in zip(ax, keys):
        a.set(xlabel="t / s", ylabel=ENSEMBLE_LABELS[k])
    if ax[0].get_legend_handles_labels()[0]:  # no curve where no member finished
        ax[0].legend(fontsize=7)
    fig.suptitle("ensemble means with 95 % confidence bands", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def crust_figure(runs: dict, path: Path) -> None:
    """The two-period drying curve of crust runs (``runs[label] = history rows``): water mass and
    temperature against time, evaporation rate against moisture (kg water per kg solid)."""
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    for label, rows in runs.items():
        t = _col(rows, "t_s")
        m = _col(rows, "liquid_mass_kg")
        line, = ax[0].plot(t, m / m[0], label=label)
        ax[1].plot(t, _col(rows, "T_mean_K") - 273.15, color=line.get_color())
        ax[2].plot(_col(rows, "moisture_kg_kg"), _col(rows, "evaporation_rate_kg_s"), color=line.get_color())
        second = _col(rows, "period") == 2
        if np.any(second):
            k = int(np.argmax(second))
            for a, y in ((ax[0], m[k] / m[0]), (ax[1], _col(rows, "T_mean_K")[k] - 273.15)):
                a.plot(t[k], y, "o", color=line.get_color(), ms=4)
    ax[0].set(xlabel="time [s]", ylabel="water mass / initial")
    ax[1].set(xlabel="time [s]", ylabel="temperature [°C]")
    ax[2].set(xlabel="moisture [kg water / kg solid]", ylabel="evaporation rate [kg/s]")
    ax[2].invert_xaxis()
    ax[0].legend(fontsize=8)
    fig.suptitle("two-period drying (dot: crust forms)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def porous_history_figure(rows: list[dict], path: Path) -> None:
    """Porous-layer drying: liquid mass, drying rate and the two halves' front depths against time."""
    t = _col(rows, "t_s")
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    m = _col(rows, "liquid_mass_kg")
    ax[0].plot(t, m / m[0])
    ax[0].set(xlabel="time [s]", ylabel="liquid mass / initial")
    ax[1].plot(t[1:], _col(rows, "drying_rate_kg_s")[1:])
    ax[1].set(xlabel="time [s]", ylabel="drying rate [kg/(s m)]")
    ax[2].plot(t, 1e3 * _col(rows, "front_depth_large_pores_m"), label="large pores")
    ax[2].plot(t, 1e3 * _col(rows, "front_depth_small_pores_m"), label="small pores")
    ax[2].set(xlabel="time [s]", ylabel="front depth [mm]")
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def capillary_drop_figure(rows: list[dict], path: Path) -> None:
    """Capillary drop: interior against Laplace pressure, rms speed and the body's largest radius against time."""
    t = _col(rows, "t_s")
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    ax[0].plot(t, _col(rows, "interior_pressure_Pa"), label="interior")
    ax[0].plot(t, _col(rows, "laplace_pressure_Pa"), "--", label="Laplace (dim-1) σ/R")
    ax[0].set(xlabel="time [s]", ylabel="pressure [Pa]")
    ax[0].legend(fontsize=8)
    ax[1].semilogy(t[1:], np.maximum(_col(rows, "rms_speed_m_s")[1:], 1e-12))
    ax[1].set(xlabel="time [s]", ylabel="rms speed [m/s]")
    ax[2].plot(t, 1e3 * _col(rows, "max_radius_m"))
    ax[2].set(xlabel="time [s]", ylabel="largest radius [mm]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def sessile_drop_figure(rows: list[dict], prescribed_deg: float, path: Path) -> None:
    """Sessile drop: its contact angle against the prescribed one, and its rms speed, against time."""
    t = _col(rows, "t_s")
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.8))
    ax[0].plot(t, _col(rows, "contact_angle_deg"), label="drop")
    ax[0].axhline(prescribed_deg, ls="--", c="k", label="prescribed")
    ax[0].set(xlabel="time [s]", ylabel="contact angle [deg]")
    ax[0].legend(fontsize=8)
    ax[1].semilogy(t[1:], np.maximum(_col(rows, "rms_speed_m_s")[1:], 1e-12))
    ax[1].set(xlabel="time [s]", ylabel="rms speed [m/s]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def porous_snapshots_figure(snapshots: Path, path: Path, columns: int = 5) -> None:
    """Snapshots of a porous-layer run like the paper's Figure 4: solids red, liquid blue, gas
    small and coloured by its vapour pressure."""
    snaps = read_snapshots(Path(snapshots), needs=("x", "phase", "vapour_pressure"))
    pick = np.unique(np.linspace(0, len(snaps) - 1, min(columns, len(snaps))).round().astype(int))
    vmax = max(float(np.max(s["vapour_pressure"])) for _, s in snaps)
    fig, ax = plt.subplots(1, len(pick), figsize=(3.0 * len(pick) + 1.0, 3.2), squeeze=False, sharey=True,
                           layout="constrained")
    for col, (a, k) in enumerate(zip(ax[0], pick)):
        t, s = snaps[k]
        x, ph = 1e3 * s["x"], s["phase"]
        gas = (ph == 2) | (ph == 4)
        a.scatter(x[ph == 1, 0], x[ph == 1, 1], s=3, c="tab:red", linewidths=0, label="solid")
        a.scatter(x[ph == 0, 0], x[ph == 0, 1], s=3, c="tab:blue", linewidths=0, label="liquid")
        sc = a.scatter(x[gas, 0], x[gas, 1], s=3, c=s["vapour_pressure"][gas], cmap="viridis", vmin=0, vmax=vmax,
                       linewidths=0, marker="s")
        a.set_aspect("equal")
        a.set_xlabel("x [mm]", fontsize=8)
        if col == 0:
            a.set_ylabel("y [mm]", fontsize=8)
        a.tick_params(labelsize=7)
        a.set_title(f"{t:.0f} s", fontsize=9)
    fig.colorbar(sc, ax=ax[0].tolist(), shrink=0.8, label="gas: vapour pressure [Pa]")
    fig.legend(handles=[plt.Line2D([], [], ls="", marker="o", color=c, label=n)
                        for n, c in (("liquid", "tab:blue"), ("solid", "tab:red"))],
               loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    fig.savefig(path, dpi=120)
    plt.close(fig)


PHASE_COLOURS = {0: "tab:blue", 1: "tab:red", 2: "0.75", 3: "0.3", 4: "0.55"}


def snapshot_movie(snapshots: Path, path: Path, field: str = "phase", fps: int = 8) -> Path:
    """Render every snapshot of ``snapshots.h5`` to a movie: MP4 where matplotlib finds an ffmpeg
    encoder and ``path`` ends in .mp4, else an animated GIF (Pillow); particles in the x-y plane,
    coloured by phase or by ``field`` (one colour scale over all frames).  Returns the file written."""
    from matplotlib import animation

    snaps = read_snapshots(Path(snapshots))
    if not snaps:
        raise ValueError(f"{snapshots}: no snapshots")
    if "x" not in snaps[0][1]:
        raise ValueError(f"{snapshots}: the snapshots hold no particle positions (1-D model)")
    available = sorted(k for k, v in snaps[0][1].items() if v.ndim == 1 and v.shape[0] == snaps[0][1]["x"].shape[0])
    if field not in available:
        raise ValueError(f"field '{field}' not in the snapshots (available: {', '.join(available)})")
    path = Path(path)
    if path.suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        path = path.with_suffix(".gif")
    # the frame holds the particles still in the model (evaporated ones may have been flung far)
    x_all = np.concatenate([s["x"][s["phase"] != 9, :2] if "phase" in s else s["x"][:, :2] for _, s in snaps])
    lo, hi = x_all.min(axis=0), x_all.max(axis=0)
    pad = 0.05 * float(np.max(hi - lo))
    lo, hi = lo - pad, hi + pad
    values = np.concatenate([s[field] for _, s in snaps]) if field != "phase" else None
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_axis_off()
    sc = ax.scatter([], [], s=4, linewidths=0)
    if values is not None:
        sc.set_cmap("viridis")
        sc.set_clim(float(np.min(values)), float(np.max(values)))
        fig.colorbar(sc, ax=ax, shrink=0.8, label=field)
    title = ax.set_title("")

    def draw(k):
        t, s = snaps[k]
        keep = s["phase"] != 9 if "phase" in s else np.ones(len(s["x"]), bool)  # removed particles
        sc.set_offsets(s["x"][keep, :2])
        if values is None:
            sc.set_color([PHASE_COLOURS.get(int(p), "k") for p in s["phase"][keep]])
        else:
            sc.set_array(s[field][keep])
        title.set_text(f"t = {t:.3g} s")
        return sc, title

    anim = animation.FuncAnimation(fig, draw, frames=len(snaps), blit=False)
    writer = animation.FFMpegWriter(fps=fps) if path.suffix == ".mp4" else animation.PillowWriter(fps=fps)
    anim.save(path, writer=writer, dpi=100)
    plt.close(fig)
    return path
