"""Figures: run histories and the Figure 1 comparison of SPH against the 1-D model."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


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
