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
  in 2-D the disc of its area ``l0^2``, in 3-D the cube of its lattice cell: a ball of its
  volume would leave the cells' corners as false pores; the radial structure below labels voxels
  by their nearest particle and images the particles as discs and balls); the *envelope* is the
  condensed set closed with a disc of ``closing_spacings * l0`` and with its holes filled
  (scipy.ndimage); the *pore space* is the envelope minus the solids, whether it is still filled
  with liquid or already empty. Porosity is the pore share of the envelope; the pore-size
  distribution is the granulometry of the pore space (volume share reachable by a disc of
  diameter ``d``: the morphological opening, computed from distance maps; Münch & Holzer 2008),
  its volume-weighted mean the mean pore size.
* **Radial structure** (:func:`radial_structure`): each envelope voxel takes the phase of its
  nearest particle (void in holes wider than the closing disc); about the envelope's centroid,
  with ``R`` its equivalent radius, the solid and liquid fractions of shells one spacing wide
  (the radial solid-fraction profile against ``r / R``), the solid fraction of the outermost
  shell, the shell thickness (the first run of shells from the outside with solid fraction
  >= 0.5) and the core (``r < R / 2``): its void and liquid fractions and the hollowness
  ``1 - phi_solid(core)``.
* **Coordination number** (:func:`coordination_numbers`): how many other bodies each body
  touches (touching as for the clusters); **shrinkage**: :func:`equivalent_radius` of the
  envelope over the start's.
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
    graph = _contact_graph(x, body, phase, spacing, contact_spacings)
    if graph.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    _, labels = connected_components(graph, directed=False)
    return np.sort(np.bincount(labels))[::-1]


def _contact_graph(x, body, phase, spacing, contact_spacings):
    """Bodies (in order of their index) touching each other as a symmetric 0/1 sparse matrix."""
    sel = (np.asarray(phase) == Phase.SOLID) & (np.asarray(body) >= 0)
    ids, b = np.unique(np.asarray(body)[sel], return_inverse=True)
    if ids.size == 0:
        return coo_matrix((0, 0)).tocsr()
    pairs = cKDTree(np.asarray(x)[sel]).query_pairs(contact_spacings * spacing, output_type="ndarray")
    a, c = b[pairs[:, 0]], b[pairs[:, 1]]
    keep = a != c
    graph = coo_matrix((np.ones(int(keep.sum())), (a[keep], c[keep])), shape=(ids.size, ids.size)).tocsr()
    graph = ((graph + graph.T) > 0).astype(np.int64)
    return graph


def coordination_numbers(x: np.ndarray, body: np.ndarray, phase: np.ndarray, spacing: float,
                         contact_spacings: float = 1.5) -> np.ndarray:
    """Number of other solid bodies each body touches (touching as in :func:`solid_clusters`),
    in the order of the body index; its mean is the structure's coordination number."""
    graph = _contact_graph(x, body, phase, spacing, contact_spacings)
    return np.asarray(graph.sum(axis=1)).ravel().astype(np.int64)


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


def ball_closing(image: np.ndarray, radius_vox: int) -> np.ndarray:
    """Morphological closing of a boolean ``image`` with the ball ``|o| <= radius_vox`` voxels
    (``scipy.ndimage.binary_closing`` with :func:`_ball`), by two Euclidean distance maps: the
    dilation is the set within ``radius_vox`` of ``image``, its erosion the set farther than that
    from the dilation's complement.  Equal to the structuring-element closing wherever the
    dilation leaves the image's outermost layer empty (distances are square roots of integers, so
    the comparison with an integer radius is exact); otherwise the closing by structuring element
    is taken.  A distance map costs O(voxels), the structuring element O(voxels x ball)."""
    r = float(radius_vox)
    dilated = ndimage.distance_transform_edt(~image) <= r if np.any(image) else image.copy()
    edge = [np.take(dilated, [0, -1], axis=a) for a in range(dilated.ndim)]
    if any(np.any(e) for e in edge):
        return ndimage.binary_closing(image, structure=_ball(radius_vox, image.ndim))
    return ndimage.distance_transform_edt(dilated) > r


def voxelise(x: np.ndarray, radius: float, voxel: float, lower: np.ndarray, shape: tuple, cube: bool = False) -> np.ndarray:
    """Boolean image of the union of balls of ``radius`` [m] (``cube``: of axis-aligned cubes of
    half-side ``radius``) around ``x`` on a grid of ``voxel`` [m] starting at ``lower``."""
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
        inside = (np.all(np.abs(pos - x) <= radius, axis=1) if cube else
                  np.sum((pos - x) ** 2, axis=1) <= radius * radius)
        inside &= np.all((idx >= 0) & (idx < np.asarray(shape)), axis=1)
        img[tuple(idx[inside].T)] = True
    return img


@dataclass
class StructureImages:
    """Voxel images of a particle structure: ``condensed``, ``solid``, ``closed`` (the condensed
    set after the closing) and ``envelope`` (bool arrays of one shape), ``lower`` (dim,) m
    (corner of the first voxel) and ``voxel`` m."""

    condensed: np.ndarray
    solid: np.ndarray
    closed: np.ndarray
    envelope: np.ndarray
    lower: np.ndarray
    voxel: float


def structure_images(x: np.ndarray, phase: np.ndarray, spacing: float, voxels_per_spacing: int = 4,
                     closing_spacings: float = 2.0, cells: bool = False) -> StructureImages | None:
    """The images of the module docstring: each particle the disc (2-D) or ball (3-D) of its
    volume ``l0^dim``, or with ``cells`` in 3-D the cube of its lattice cell; the envelope is the
    condensed set closed with a disc of ``closing_spacings * l0`` with its holes filled.  None
    without condensed particles."""
    x = np.asarray(x, float)
    phase = np.asarray(phase)
    dim = x.shape[1]
    voxel = spacing / voxels_per_spacing
    cond = (phase == Phase.LIQUID) | (phase == Phase.SOLID)
    if not np.any(cond):
        return None
    # 2-D: the disc of the particle's area l0^2 (at 4 voxels per spacing exactly the 16 voxels of
    # its lattice cell); 3-D with ``cells``: the cube of its cell (a ball of its volume leaves the
    # cell's corners, 1/8 of a solid lattice at 4 voxels per spacing, empty)
    cube = cells and dim == 3
    radius = spacing * ((1.0 / np.pi) ** 0.5 if dim == 2 else 0.5 if cube else (3.0 / (4.0 * np.pi)) ** (1.0 / 3.0))
    if dim == 1:
        radius = 0.5 * spacing
    pad = closing_spacings * spacing + 2.0 * spacing
    lower = x[cond].min(axis=0) - pad
    shape = tuple(int(v) for v in np.ceil((x[cond].max(axis=0) + pad - lower) / voxel))
    condensed = voxelise(x[cond], radius, voxel, lower, shape, cube)
    solid = voxelise(x[phase == Phase.SOLID], radius, voxel, lower, shape, cube)
    close = int(round(closing_spacings * voxels_per_spacing))
    closed = ball_closing(condensed, close) if close > 0 else condensed
    closed = closed | condensed
    envelope = ndimage.binary_fill_holes(closed)
    return StructureImages(condensed, solid, closed, envelope, lower, voxel)


def pore_structure(x: np.ndarray, phase: np.ndarray, spacing: float, voxels_per_spacing: int = 4,
                   closing_spacings: float = 2.0) -> PoreStructure:
    """Porosity and pore-size distribution of the particle structure (see the module docstring)."""
    dim = np.asarray(x).shape[1]
    # the solids as their particles' cells: in 3-D balls of their volume would leave 1/8 of a
    # solid lattice as false pores
    img = structure_images(x, phase, spacing, voxels_per_spacing, closing_spacings, cells=True)
    if img is None:
        return PoreStructure(float("nan"), float("nan"), np.zeros(0), np.zeros(0), 0.0, spacing / voxels_per_spacing)
    voxel, envelope = img.voxel, img.envelope
    pores = envelope & ~img.solid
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
        # only voxels within r of a centre count: the distance map on the centres' bounding box
        # grown by r (the same distances there; larger balls fit in ever smaller regions)
        box = _grown_box(centres, r)
        reach = ndimage.distance_transform_edt(~centres[box])
        covered.append(float(np.count_nonzero(pores[box] & (reach < r))) / n_pore)
        r += 1
    covered = np.array(covered)
    share = covered[:-1] - covered[1:]  # pore share whose largest fitting ball has radius r-1 .. r
    diameters = (2.0 * np.arange(len(share)) + 1.0) * voxel  # class midpoints
    mean = float(np.sum(share * diameters) / max(np.sum(share), 1e-300))
    return PoreStructure(float(n_pore / n_env), mean, diameters, share, n_env * cell, voxel)


def _grown_box(mask: np.ndarray, grow: int) -> tuple:
    """Slices of the bounding box of ``mask``'s True voxels grown by ``grow`` on every side
    (clipped to the image)."""
    box = []
    for a in range(mask.ndim):
        hit = np.flatnonzero(np.any(mask, axis=tuple(b for b in range(mask.ndim) if b != a)))
        box.append(slice(max(int(hit[0]) - grow, 0), min(int(hit[-1]) + grow + 1, mask.shape[a])))
    return tuple(box)


@dataclass
class RadialStructure:
    """Radial structure of a droplet about the centre of its envelope (:func:`radial_structure`).

    ``radius_m`` R (largest distance of the envelope from its centre); per bin of ``r / R``
    (``r_over_R``: bin centres): ``solid_fraction`` and ``liquid_fraction`` of the envelope's
    volume (NaN where a bin holds no envelope); ``outer_shell_solid_fraction`` (the outermost
    bin); ``shell_thickness_m``; ``core_void_fraction`` and ``core_liquid_fraction`` (of the
    envelope within ``core_fraction * R``); ``hollowness`` = 1 - the core's solid fraction."""

    radius_m: float
    r_over_R: np.ndarray
    solid_fraction: np.ndarray
    liquid_fraction: np.ndarray
    outer_shell_solid_fraction: float
    shell_thickness_m: float
    core_void_fraction: float
    core_liquid_fraction: float
    hollowness: float


def radial_structure(x: np.ndarray, phase: np.ndarray, spacing: float, bins: int | None = None,
                     shell_threshold: float = 0.5, core_fraction: float = 0.5, voxels_per_spacing: int = 4,
                     closing_spacings: float = 2.0) -> RadialStructure | None:
    """The radial solid-fraction profile, shell thickness and hollowness of a droplet.

    Every voxel of the envelope (:func:`structure_images`) takes the phase of its nearest
    condensed particle (a Voronoi tessellation of the particle centres, scipy.ndimage distance
    transform) if it is in the closed set (the particles and the gaps narrower than the closing
    disc) or that particle is within ``0.5 sqrt(dim) l0`` (the corner of its lattice cell); the
    rest of the envelope, the enclosed holes, is void.  So a packed region of solid particles is
    solid throughout and a hole wider than the closing disc is void.  About the envelope's centroid ``c``, with
    ``R = max |x - c|`` over the envelope, ``bins`` shells of equal width in ``r / R`` (default:
    one spacing wide) give the solid and liquid fractions ``phi_s(r) = V_solid / V_envelope``
    of each shell.  Shell thickness: from the outside in, the first run of shells with
    ``phi_s >= shell_threshold``, from its outer to its inner edge (0 if no shell reaches it).
    Core: ``r < core_fraction * R``; ``hollowness = 1 - phi_s(core)`` (its liquid plus void
    fraction).  None without condensed particles.  Lengths m."""
    x = np.asarray(x, float)
    phase = np.asarray(phase)
    img = structure_images(x, phase, spacing, voxels_per_spacing, closing_spacings)
    if img is None:
        return None
    dim = x.shape[1]
    cond = (phase == Phase.LIQUID) | (phase == Phase.SOLID)
    xc, solid_p = x[cond], phase[cond] == Phase.SOLID
    # nearest particle of every voxel: the particles' centre voxels carry their index
    label = np.full(img.envelope.shape, -1, dtype=np.int64)
    idx = np.clip(np.floor((xc - img.lower) / img.voxel).astype(np.int64), 0, np.array(label.shape) - 1)
    label[tuple(idx.T)] = np.arange(len(xc))
    dist, nearest = ndimage.distance_transform_edt(label < 0, return_indices=True)
    owner = label[tuple(nearest)]
    filled = img.envelope & (img.closed | (dist * img.voxel <= 0.5 * np.sqrt(dim) * spacing))
    solid = filled & solid_p[owner]
    liquid = filled & ~solid_p[owner]
    centres = img.lower + (np.stack(np.nonzero(img.envelope), axis=1) + 0.5) * img.voxel
    centre = centres.mean(axis=0)
    grids = np.meshgrid(*[img.lower[a] + (np.arange(img.envelope.shape[a]) + 0.5) * img.voxel for a in range(dim)],
                        indexing="ij")
    r = np.sqrt(sum((g - c) ** 2 for g, c in zip(grids, centre)))
    radius = equivalent_radius(np.count_nonzero(img.envelope) * img.voxel ** dim, dim)
    n_bins = int(bins) if bins is not None else max(1, int(round(radius / spacing)))
    which = (r / radius * n_bins).astype(np.int64)
    inside = img.envelope & (which < n_bins)
    env_count = np.bincount(which[inside], minlength=n_bins).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        phi_s = np.bincount(which[solid & inside], minlength=n_bins) / env_count
        phi_l = np.bincount(which[liquid & inside], minlength=n_bins) / env_count
    edges = np.linspace(0.0, radius, n_bins + 1)
    thickness, k = 0.0, n_bins - 1
    while k >= 0 and not phi_s[k] >= shell_threshold:
        k -= 1
    if k >= 0:
        outer = edges[k + 1]
        while k >= 0 and phi_s[k] >= shell_threshold:
            k -= 1
        thickness = float(outer - edges[k + 1])
    core = img.envelope & (r < core_fraction * radius)
    n_core = int(core.sum())
    if n_core:
        core_solid = np.count_nonzero(solid & core) / n_core
        core_liquid = np.count_nonzero(liquid & core) / n_core
        core_void = 1.0 - core_solid - core_liquid
    else:
        core_solid = core_liquid = core_void = float("nan")
    return RadialStructure(radius, 0.5 * (edges[:-1] + edges[1:]) / radius, phi_s, phi_l, float(phi_s[-1]), thickness,
                           float(core_void), float(core_liquid), float(1.0 - core_solid))


def equivalent_radius(envelope_volume: float, dim: int) -> float:
    """Radius of the disc (2-D, volume per unit depth) or ball (3-D) of ``envelope_volume`` [m^dim];
    its ratio to the start's is the droplet's shrinkage."""
    if dim == 2:
        return float(np.sqrt(envelope_volume / np.pi))
    if dim == 3:
        return float((3.0 * envelope_volume / (4.0 * np.pi)) ** (1.0 / 3.0))
    return 0.5 * float(envelope_volume)


def detached_particles(pairs: PairList, condensed: np.ndarray) -> int:
    """Number of ``condensed`` (N,) particles that are not in the largest connected body
    (:func:`dropsph.neighbours.connected_groups` of the neighbour ``pairs``); 0 for none."""
    condensed = np.asarray(condensed, bool)
    if not np.any(condensed):
        return 0
    _, label = connected_groups(pairs, condensed)
    sizes = np.bincount(label[condensed])
    return int(np.count_nonzero(condensed) - sizes.max())
