"""Morphology of a drying suspension: solid clusters, surface coverage, porosity and pores.

The paper judges its suspension runs (Figures 2 and 3) by eye: solids "stay wetted" or
"cluster", the product is "dense" or "porous", a "crust" forms.  dropsph measures these:

* **Clusters** (:func:`solid_clusters`): two suspended solids (rigid bodies) touch when any of
  their particles are closer than ``contact_spacings * l0`` (default 1.5: no liquid particle fits
  between them); clusters are the connected groups of touching bodies (scipy.sparse.csgraph),
  sizes counted in bodies.  A lone solid is a cluster of one.
* **Surface solid fraction** (:func:`surface_solid_fraction`): the share of the droplet's
  surface area (CSF surface weights, colour 1 on liquid and solid) that lies on solid particles.
* **Porosity and pores** (:func:`pore_structure`): the particle set is voxelised (each particle
  a disc/ball of its volume); the *envelope* is the condensed set closed with a disc of
  ``closing_spacings * l0`` and with its holes filled (scipy.ndimage); the *pore space* is the
  envelope minus the solids, whether it is still filled with liquid or already empty.  Porosity
  is the pore share of the envelope; the pore-size distribution is the granulometry of the pore
  space (volume share reachable by a disc of diameter ``d``: the morphological opening, computed
  from distance maps; Münch & Holzer 2008), its volume-weighted mean the mean pore size.
* **Detached particles** (:func:`detached_particles`): condensed particles outside the droplet's
  largest body (bodies: chains of neighbours within the kernel support).  A liquid or solid
  particle flung out of the droplet counts; in a sound run it is 0.

All lengths in m.  2-D (areas per unit depth) and 3-D.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .neighbours import PairList, connected_groups
from .particles import Phase


def solid_clusters(x: np.ndarray, body: np.ndarray, phase: np.ndarray, spacing: float,
                   contact_spacings: float = 1.5) -> np.ndarray:
    """Sizes of the clusters of touching solid bodies (number of bodies in each), largest first.

    ``x`` (N, dim) m, ``body`` (N,) body index (-1: none), ``phase`` (N,); solid particles in no
    body are ignored."""
    sel = (np.asarray(phase) == Phase.SOLID) & (np.asarray(body) >= 0)
    if not np.any(sel):
        return np.zeros(0, dtype=np.int64)
    ids, b = np.unique(np.asarray(body)[sel], return_inverse=True)
    pairs = cKDTree(np.asarray(x)[sel]).query_pairs(contact_spacings * spacing, output_type="ndarray")
    a, c = b[pairs[:, 0]], b[pairs[:, 1]]
    keep = a != c
    graph = coo_matrix((np.ones(int(keep.sum())), (a[keep], c[keep])), shape=(ids.size, ids.size))
    _, labels = connected_components(graph, directed=False)
    return np.sort(np.bincount(labels))[::-1]


def surface_solid_fraction(area: np.ndarray, phase: np.ndarray) -> float:
    """Share of the surface area ``area`` (N,) [m^(dim-1)] on solid particles; NaN without surface."""
    area = np.asarray(area, float)
    total = float(area.sum())
    if total <= 0:
        return float("nan")
    return float(area[np.asarray(phase) == Phase.SOLID].sum() / total)


@dataclass
class PoreStructure:
    """``porosity`` [-]; ``mean_pore_size_m``; ``pore_diameters_m`` and ``pore_volume_fraction``
    (share of the pore space in pores of each diameter class); ``envelope_volume`` [m^dim];
    ``voxel_m``."""

    porosity: float
    mean_pore_size_m: float
    pore_diameters_m: np.ndarray
    pore_volume_fraction: np.ndarray
    envelope_volume: float
    voxel_m: float


def _ball(radius_vox: int, dim: int) -> np.ndarray:
    r = np.arange(-radius_vox, radius_vox + 1)
    grids = np.meshgrid(*([r] * dim), indexing="ij")
    return sum(g * g for g in grids) <= radius_vox * radius_vox + 1e-9


def voxelise(x: np.ndarray, radius: float, voxel: float, lower: np.ndarray, shape: tuple) -> np.ndarray:
    """Boolean image of the union of balls of ``radius`` [m] around ``x`` on a grid of ``voxel`` [m]
    starting at ``lower``."""
    img = np.zeros(shape, dtype=bool)
    if len(x) == 0:
        return img
    dim = x.shape[1]
    reach = int(np.ceil(radius / voxel))
    offs = np.stack(np.meshgrid(*([np.arange(-reach, reach + 1)] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    centre = np.floor((x - lower) / voxel).astype(np.int64)
    for off in offs:
        idx = centre + off
        pos = lower + (idx + 0.5) * voxel
        inside = np.sum((pos - x) ** 2, axis=1) <= radius * radius
        inside &= np.all((idx >= 0) & (idx < np.asarray(shape)), axis=1)
        img[tuple(idx[inside].T)] = True
    return img


def pore_structure(x: np.ndarray, phase: np.ndarray, spacing: float, voxels_per_spacing: int = 4,
                   closing_spacings: float = 2.0) -> PoreStructure:
    """Porosity and pore-size distribution of the particle structure (see the module docstring)."""
    x = np.asarray(x, float)
    phase = np.asarray(phase)
    dim = x.shape[1]
    voxel = spacing / voxels_per_spacing
    cond = (phase == Phase.LIQUID) | (phase == Phase.SOLID)
    if not np.any(cond):
        return PoreStructure(float("nan"), float("nan"), np.zeros(0), np.zeros(0), 0.0, voxel)
    # a ball of the particle's volume l0^dim
    radius = spacing * ((1.0 / np.pi) ** 0.5 if dim == 2 else (3.0 / (4.0 * np.pi)) ** (1.0 / 3.0))
    if dim == 1:
        radius = 0.5 * spacing
    pad = closing_spacings * spacing + 2.0 * spacing
    lower = x[cond].min(axis=0) - pad
    shape = tuple(int(v) for v in np.ceil((x[cond].max(axis=0) + pad - lower) / voxel))
    condensed = voxelise(x[cond], radius, voxel, lower, shape)
    solid = voxelise(x[phase == Phase.SOLID], radius, voxel, lower, shape)
    close = int(round(closing_spacings * voxels_per_spacing))
    envelope = ndimage.binary_closing(condensed, structure=_ball(close, dim)) if close > 0 else condensed
    envelope = ndimage.binary_fill_holes(envelope | condensed)
    pores = envelope & ~solid
    n_env, n_pore = int(envelope.sum()), int(pores.sum())
    cell = voxel**dim
    if n_pore == 0:
        return PoreStructure(0.0, 0.0, np.zeros(0), np.zeros(0), n_env * cell, voxel)
    # granulometry: share of pore voxels covered by the opening with a ball of radius r, i.e. within
    # r of a voxel whose distance to the solids and the outside is at least r (two distance maps)
    depth = ndimage.distance_transform_edt(pores)
    covered = [1.0]
    r = 1
    while covered[-1] > 0:
        centres = depth >= r
        if not np.any(centres):
            covered.append(0.0)
            break
        reach = ndimage.distance_transform_edt(~centres)
        covered.append(float(np.count_nonzero(pores & (reach < r))) / n_pore)
        r += 1
    covered = np.array(covered)
    share = covered[:-1] - covered[1:]  # pore share whose largest fitting ball has radius r-1 .. r
    diameters = (2.0 * np.arange(len(share)) + 1.0) * voxel  # class midpoints
    mean = float(np.sum(share * diameters) / max(np.sum(share), 1e-300))
    return PoreStructure(float(n_pore / n_env), mean, diameters, share, n_env * cell, voxel)


def detached_particles(pairs: PairList, condensed: np.ndarray) -> int:
    """Number of ``condensed`` (N,) particles that are not in the largest connected body
    (:func:`dropsph.neighbours.connected_groups` of the neighbour ``pairs``); 0 for none."""
    condensed = np.asarray(condensed, bool)
    if not np.any(condensed):
        return 0
    _, label = connected_groups(pairs, condensed)
    sizes = np.bincount(label[condensed])
    return int(np.count_nonzero(condensed) - sizes.max())
