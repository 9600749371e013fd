"""An independent finite-element model of the link (Hermite cubic beam elements).

Kept apart from the exact solver on purpose: it shares only :class:`Rig` and
the cable linearisation, so the tests can check one against the other, and
the synthetic data of the calibration tests come from a different code path.

Per element of length h (DOFs v1, v1', v2, v2'):

* bending stiffness ``EI/h^3 [[12, 6h, -12, 6h], [6h, 4h^2, -6h, 2h^2], ...]``;
* consistent mass ``rho h/420 [[156, 22h, 54, -13h], ...]``;
* geometric stiffness of the compression P, ``-P/(30 h) [[36, 3h, -36, 3h], ...]``.

The hub spring ``k_hub`` acts on the root rotation (clamped when infinite),
the tip carries the cable spring and the payload's mass matrix about the tip,
``[[mp, mp e], [mp e, mp e^2 + Jp]]``. The generalised eigenproblem is solved
as ``M x = (1/w^2) K x`` (``eigh(M, K)``) so that the low modes keep their
accuracy on fine meshes and with a stiff hub spring.

Located effects and a general layout (:mod:`solver.link_layout`, issue 11)
--------------------------------------------------------------------------
A rig with a point mass or a hinge (``m_s, J_s, s_m, k_s, s_k``), or an
explicit ``layout``, is meshed with a node exactly at every station and
segment boundary (each interval between them gets ``ceil(n_elements len/L)``
equal elements). Each element's matrices are integrated by 4-point
Gauss-Legendre quadrature of ``EI(s) N''^T N''`` and ``rho(s) N^T N`` (exact
for a uniform segment and for a cubic profile); the geometric stiffness uses
the constant compression. A point mass adds ``m`` on the station's deflection
and ``J`` on its slope, a spring to ground ``k_g`` its stiffness on the deflection; a hinge gives its node two slope DOFs (hub side,
outboard side) joined by the spring ``[[k, -k], [-k, k]]``; a mass at a hinge
turns with the outboard slope. The extra slope DOFs are numbered after the
``2 (n + 1)`` regular ones, so DOF ``2 j`` is still the deflection of node j
(at ``nodes[j]``), and the tip's slope DOF is the outboard one. None of this
code is shared with the exact solver: only the Rig, the layout description
and the cable linearisation are. Two breakpoints (stations, boundaries)
closer than ``1e-3 L`` but not at one point are refused: the element between
them (stiffness ~ EI/h^3) would round the low modes off (a hinge 7e-4 L from
the tip already costs 5e-7 on the fundamental, at every mesh).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from .link_layout import LinkLayout, check_layout_matches, layout_of
from .parameters import ParameterError, Rig, rig_tip_spring_and_axial_load

__all__ = ["BeamModel", "assemble", "fe_frequencies"]


def _element_matrices(EI, rho, P, h):
    k = EI / h**3 * np.array([
        [12, 6 * h, -12, 6 * h],
        [6 * h, 4 * h * h, -6 * h, 2 * h * h],
        [-12, -6 * h, 12, -6 * h],
        [6 * h, 2 * h * h, -6 * h, 4 * h * h],
    ])
    m = rho * h / 420.0 * np.array([
        [156, 22 * h, 54, -13 * h],
        [22 * h, 4 * h * h, 13 * h, -3 * h * h],
        [54, 13 * h, 156, -22 * h],
        [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
    ])
    kg = P / (30.0 * h) * np.array([
        [36, 3 * h, -36, 3 * h],
        [3 * h, 4 * h * h, -3 * h, -h * h],
        [-36, -3 * h, 36, -3 * h],
        [3 * h, -h * h, -3 * h, 4 * h * h],
    ])
    return k - kg, m


@dataclass(frozen=True)
class BeamModel:
    """Assembled matrices; ``dofs`` are the global DOF numbers kept (v0 removed).

    Global DOF ``2 j`` is the deflection and ``2 j + 1`` the slope at node j
    (node 0 at the hub, node n at the tip). ``K_linear`` excludes the cable
    spring and compression, for time integration with nonlinear cables.
    """

    K: np.ndarray
    M: np.ndarray
    K_bending: np.ndarray
    K_geometric_unit: np.ndarray
    dofs: np.ndarray
    n_elements: int
    nodes: np.ndarray
    #: the share of ``M`` from rotary inertias (the payload's Jp, the stations' J) on slope DOFs: a
    #: rotation has no theta'^2 term in the rotating frame (:mod:`solver.fe_transient`)
    M_rotary: np.ndarray | None = None

    @property
    def tip_index(self) -> int:
        """Position of the tip deflection in the reduced vectors."""
        return int(np.flatnonzero(self.dofs == 2 * self.n_elements)[0])


def assemble(rig: Rig, n_elements: int = 60, *, cables: bool | None = None,
             tip_spring: float | None = None, axial_load: float | None = None,
             layout: LinkLayout | None = None) -> BeamModel:
    """FE matrices of the rig, reduced to the free DOFs (v(0) = 0 always).

    ``tip_spring`` and ``axial_load`` override the cables' linearisation.
    ``layout`` (:class:`solver.link_layout.LinkLayout`) replaces the rig's
    uniform link and located fields (which must then be at their defaults;
    use ``layout_of(rig, segments=...)`` to combine them); a rig with located
    effects and no layout is meshed from ``layout_of(rig)``.
    """
    if cables is not None:
        rig = rig.replace(cables=cables)
    K_tip, P = rig_tip_spring_and_axial_load(rig)
    K_tip = K_tip if tip_spring is None else tip_spring
    P = P if axial_load is None else axial_load
    if layout is not None:
        check_layout_matches(rig, layout)
        if not layout.is_plain:
            return _assemble_layout(rig, layout, n_elements, K_tip, P)
        if layout.segments[0].EI != rig.EI or layout.segments[0].rho != rig.rho:
            return _assemble_layout(rig, layout, n_elements, K_tip, P)
    elif rig.has_located_effects:
        return _assemble_layout(rig, layout_of(rig), n_elements, K_tip, P)
    n = int(n_elements)
    h = rig.L / n
    size = 2 * (n + 1)
    Kb = np.zeros((size, size))
    Kg1 = np.zeros((size, size))
    M = np.zeros((size, size))
    kb, m = _element_matrices(rig.EI, rig.rho, 0.0, h)
    kg1 = kb - _element_matrices(rig.EI, rig.rho, 1.0, h)[0]   # geometric stiffness per newton
    for j in range(n):
        sl = slice(2 * j, 2 * j + 4)
        Kb[sl, sl] += kb
        Kg1[sl, sl] += kg1
        M[sl, sl] += m
    t = 2 * n
    M[t, t] += rig.mp
    M[t, t + 1] += rig.mp * rig.e
    M[t + 1, t] += rig.mp * rig.e
    M[t + 1, t + 1] += rig.mp * rig.e**2 + rig.Jp
    M_rot = np.zeros((size, size))
    M_rot[t + 1, t + 1] = rig.Jp
    if np.isfinite(rig.k_hub):
        Kb[1, 1] += rig.k_hub
        keep = np.arange(1, size)
    else:
        keep = np.arange(2, size)
    K = Kb - P * Kg1
    K[t, t] += K_tip
    ix = np.ix_(keep, keep)
    return BeamModel(K=K[ix], M=M[ix], K_bending=Kb[ix], K_geometric_unit=Kg1[ix], dofs=keep,
                     n_elements=n, nodes=np.linspace(0.0, rig.L, n + 1), M_rotary=M_rot[ix])


_GAUSS_4 = np.polynomial.legendre.leggauss(4)


def _hermite(x, h):
    """Hermite shape functions N (4, q) and their second derivatives N'' (4, q) at ``x`` in [0, h]."""
    t = x / h
    N = np.array([1 - 3 * t**2 + 2 * t**3, h * (t - 2 * t**2 + t**3), 3 * t**2 - 2 * t**3, h * (t**3 - t**2)])
    N2 = np.array([(-6 + 12 * t) / h**2, (-4 + 6 * t) / h, (6 - 12 * t) / h**2, (6 * t - 2) / h])
    return N, N2


#: shortest gap between two mesh breakpoints, as a fraction of L (module docstring)
_GAP_MIN = 1e-3


def _layout_mesh(layout: LinkLayout, n_elements: int):
    """Node positions with a node at every station and segment boundary (module docstring)."""
    L = layout.L
    breaks = sorted({0.0, L, *layout.boundaries, *(min(max(st.s, 0.0), L) for st in layout.stations)})
    nodes = [0.0]
    for a, b in zip(breaks[:-1], breaks[1:]):
        if b - a <= 1e-12 * L:       # the same point (a station on a boundary): one node
            continue
        if b - a < _GAP_MIN * L:
            raise ParameterError("layout", f"stations or boundaries at {a:.9g} m and {b:.9g} m are closer than "
                                           f"{_GAP_MIN:g} L: an element that short (stiffness ~ EI/h^3) rounds the "
                                           f"FE model's low modes off; put them at one point or further apart")
        k = max(1, int(np.ceil(n_elements * (b - a) / L - 1e-9)))
        nodes.extend((a + (b - a) * np.arange(1, k + 1) / k).tolist())
        nodes[-1] = b
    return np.array(nodes)


def _property(layout: LinkLayout, which: str, x: np.ndarray, mid: float):
    profile = layout.EI_profile if which == "EI" else layout.rho_profile
    if profile is not None:
        return np.broadcast_to(np.asarray(profile(x), float), x.shape)
    return np.full(x.shape, getattr(layout.segment_at(mid), which))


def _assemble_layout(rig: Rig, layout: LinkLayout, n_elements: int, K_tip: float, P: float) -> BeamModel:
    nodes = _layout_mesh(layout, int(n_elements))
    n = nodes.size - 1
    # stations by node (a station at a breakpoint sits exactly on a node)
    at_node = {}
    for st in layout.stations:
        j = int(np.argmin(np.abs(nodes - st.s)))
        at_node.setdefault(j, []).append(st)
    # slope DOF of the element ends: left end of element j uses out_slope[j], right end in_slope[j + 1]
    size = 2 * (n + 1)
    in_slope = [2 * j + 1 for j in range(n + 1)]
    out_slope = list(in_slope)
    springs = []                       # (dof_a, dof_b or None for ground, k)
    masses = []                        # (dof, value)
    for j in range(n + 1):
        slope = in_slope[j]
        for st in at_node.get(j, []):
            if st.has_hinge:            # a new slope DOF beyond the hinge
                springs.append((slope, size, st.hinge))
                slope = size
                size += 1
            masses.append((2 * j, st.mass))
            masses.append((slope, st.inertia))
            springs.append((2 * j, None, st.spring))
        out_slope[j] = slope
    Kb = np.zeros((size, size))
    Kg1 = np.zeros((size, size))
    M = np.zeros((size, size))
    x_g, w_g = _GAUSS_4
    for j in range(n):
        a, b = nodes[j], nodes[j + 1]
        h = b - a
        xq = 0.5 * h * (x_g + 1)
        wq = 0.5 * h * w_g
        N, N2 = _hermite(xq, h)
        EI = _property(layout, "EI", a + xq, 0.5 * (a + b))
        rho = _property(layout, "rho", a + xq, 0.5 * (a + b))
        ke = (N2 * (EI * wq)) @ N2.T
        me = (N * (rho * wq)) @ N.T
        kg1 = 1.0 / (30.0 * h) * np.array([
            [36, 3 * h, -36, 3 * h],
            [3 * h, 4 * h * h, -3 * h, -h * h],
            [-36, -3 * h, 36, -3 * h],
            [3 * h, -h * h, -3 * h, 4 * h * h],
        ])
        idx = [2 * j, out_slope[j], 2 * j + 2, in_slope[j + 1]]
        ix = np.ix_(idx, idx)
        Kb[ix] += ke
        Kg1[ix] += kg1
        M[ix] += me
    for a_dof, b_dof, k in springs:
        if b_dof is None:              # to ground
            Kb[a_dof, a_dof] += k
            continue
        Kb[a_dof, a_dof] += k
        Kb[b_dof, b_dof] += k
        Kb[a_dof, b_dof] -= k
        Kb[b_dof, a_dof] -= k
    M_rot = np.zeros((size, size))
    for dof, value in masses:
        M[dof, dof] += value
        if dof % 2 or dof >= 2 * (n + 1):     # a slope DOF: the station's rotary inertia
            M_rot[dof, dof] += value
    t, r = 2 * n, out_slope[n]         # the payload turns with the outboard slope of the tip
    M[t, t] += rig.mp
    M[t, r] += rig.mp * rig.e
    M[r, t] += rig.mp * rig.e
    M[r, r] += rig.mp * rig.e**2 + rig.Jp
    M_rot[r, r] += rig.Jp
    fixed = {0}
    if np.isfinite(rig.k_hub):
        Kb[1, 1] += rig.k_hub
    else:
        fixed.add(1)
    keep = np.array([d for d in range(size) if d not in fixed])
    K = Kb - P * Kg1
    K[t, t] += K_tip
    ix = np.ix_(keep, keep)
    return BeamModel(K=K[ix], M=M[ix], K_bending=Kb[ix], K_geometric_unit=Kg1[ix], dofs=keep,
                     n_elements=n, nodes=nodes, M_rotary=M_rot[ix])


def fe_frequencies(rig: Rig, modes: int = 5, n_elements: int = 60, **kwargs) -> np.ndarray:
    """The first ``modes`` natural frequencies [Hz] of the FE model."""
    model = assemble(rig, n_elements, **kwargs)
    # largest eigenvalues of M x = mu K x are 1/w^2 of the lowest modes
    mu = eigh(model.M, model.K, eigvals_only=True, subset_by_index=[model.K.shape[0] - modes, model.K.shape[0] - 1])
    omega = 1.0 / np.sqrt(mu[::-1])
    return omega / (2 * np.pi)
