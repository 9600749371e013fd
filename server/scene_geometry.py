"""Pure geometry and model choices of the 3D explorer (no viser, no browser: testable alone).

What is here and why it is kept apart from :mod:`server.scene`:

* the rig a browser's controls describe (:func:`material_rig`, :func:`scenario_material`): the
  paper's EI scaling is applied *once*, relative to the scenario's own material;
* the drawn shapes: the link as a prism along the deflected curve (:func:`link_prism`), the
  payload's drawn and true sizes (:func:`payload_sizes`), a slack cable as a sagging curve
  (:func:`cable_polyline`), the tension colour scale (:func:`tension_color`);
* the magnification chosen so the largest drawn deflection is a clear fraction of L
  (:func:`auto_magnification`) and the small-deflection warning (:func:`deflection_warning`);
* the camera framed on the rig's swept area (:func:`frame_camera`);
* mode shapes of a rig with located effects from the FE model's eigenvectors
  (:class:`FEModeShapes`; the explorer now draws the segmented link's modes of
  :func:`solver.mode_shapes.mode_shapes`, the simulator's basis, and the tests keep these as its check);
* the frequency figure as plotly JSON built without plotly's validation (:func:`frequency_figure`).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from cablelink.solver.fem import assemble
from cablelink.solver.frames import rotation
from cablelink.solver.parameters import MATERIALS, Rig, cable_taut, material_scaled, paper_material, paper_modulus
from cablelink.solver.simulation import SMALL_DEFLECTION_LIMIT

#: the drawn deflection aimed at by the automatic magnification, as a fraction of L
DRAWN_DEFLECTION_FRACTION = 0.15
#: the payload is drawn as a cube of this density holding its mass [kg/m^3] (water: a 10 g payload is a 22 mm cube,
#: 200 g a 58 mm one), so the drawn size follows the mass; the label says so
PAYLOAD_DRAWN_DENSITY = 1000.0
#: the drawn cube's side is never below this fraction of L (a 1 g payload still seen; the label says so)
PAYLOAD_MIN_DRAWN = 0.02
#: room kept around the payload for its label [fraction of L] (the label sits under the payload)
LABEL_ROOM = 0.12
#: the framed rig fills this much of the canvas's half-height at its top: the rest is room for the browser's
#: notices and the payload's label when the manoeuvre has swung it to the top edge (cut at 1024x768 before)
TOP_FILL = 0.72
#: drawn thickness of the link strip in the plane of motion and its height [fraction of L]
LINK_DRAWN_THICKNESS = 0.022
LINK_DRAWN_HEIGHT = 0.05
#: a slack cable's drawn sag [fraction of its length]: qualitative, so that slack reads at a glance
SLACK_SAG = 0.08
SLACK_COLOR = (80, 80, 80)      # rendered about (150, 150, 150): darker than the grid's lines
#: tension colour scale (taut cables), low to high: yellow-orange to dark red
TENSION_SCALE = ((245, 170, 0), (230, 80, 10), (150, 0, 30))
STEEL = MATERIALS["steel"]


# ----------------------------------------------------------------------------- the rig of the controls

def scenario_material(base: Rig) -> tuple[str, float, float]:
    """(material name, E [Pa], density [kg/m^3]) a scenario's link is made of.

    The paper's scenarios keep the steel section and scale EI with E (EI = 0.1775 N m^2 x E/207 GPa):
    the material is the one whose E gives the scenario's EI (:func:`solver.parameters.paper_material`); a scenario with another section
    is ``"custom"`` with the E that section would have under the paper's scaling and steel's density.
    """
    name = paper_material(base.EI)
    if name is not None:
        return name, MATERIALS[name].E, MATERIALS[name].density
    return "custom", paper_modulus(base.EI), STEEL.density


def material_rig(base: Rig, material: str, E_custom: float, density_custom: float, scale_rho: bool) -> Rig:
    """The base rig with the chosen material: EI scaled by E/E_base (applied once), rho by density if asked.

    ``E_custom`` [Pa] and ``density_custom`` [kg/m^3] are used when ``material == "custom"``. The scale is
    relative to the scenario's own material (:func:`scenario_material`), so choosing the material the
    scenario already has changes nothing (the explorer once applied copper twice: 0.0501 N m^2).
    """
    _, E_base, density_base = scenario_material(base)
    m = MATERIALS.get(material)
    E = m.E if m is not None else float(E_custom)
    density = m.density if m is not None else float(density_custom)
    EI = material_scaled(base.EI, E_base, E)
    rho = material_scaled(base.rho, density_base, density) if scale_rho else base.rho
    return base.replace(EI=EI, rho=rho)


# ----------------------------------------------------------------------------- magnification

def nice_factor(x: float) -> float:
    """The largest of 1, 2, 5 x 10^n not above x (x >= 1), so the factor shown is a round number."""
    if not math.isfinite(x) or x <= 1.0:
        return 1.0
    e = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10.0**e <= x * (1 + 1e-12):
            return m * 10.0**e
    return 10.0**e


def auto_magnification(max_deflection_m: float, L: float, fraction: float = DRAWN_DEFLECTION_FRACTION,
                       largest: float = 1000.0) -> float:
    """Magnification so the largest drawn deflection is at most ``fraction`` L (a round factor >= 1).

    ``max_deflection_m`` is the largest real |v(s, t)| [m] of what is shown; a deflection already
    larger than ``fraction`` L is drawn to scale (factor 1).
    """
    v = abs(float(max_deflection_m))
    if v <= 0.0 or not math.isfinite(v):
        return 1.0
    return min(nice_factor(fraction * L / v), largest)


def deflection_warning(max_deflection_m: float, L: float, limit: float = SMALL_DEFLECTION_LIMIT) -> str | None:
    """A warning text when the real deflection leaves the small-deflection range (``limit`` L), else None."""
    v = abs(float(max_deflection_m))
    if v <= limit * L:
        return None
    return (f"the real deflection reaches {1e3 * v:.0f} mm = {100 * v / L:.0f} % of L: beyond the "
            f"small-deflection range of the model (about {100 * limit:.0f} % of L); its numbers are not to be trusted")


# ----------------------------------------------------------------------------- drawn shapes

def payload_side(mp: float) -> float:
    """The side [m] of a cube of :data:`PAYLOAD_DRAWN_DENSITY` holding the mass ``mp`` [kg] (0 for no payload)."""
    return (max(float(mp), 0.0) / PAYLOAD_DRAWN_DENSITY) ** (1.0 / 3.0)


def payload_sizes(rig: Rig) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(drawn, true) box sizes (along the link, across it, height) [m] of the payload.

    Both are a cube whose volume holds the mass mp at :data:`PAYLOAD_DRAWN_DENSITY` (mp/rho_drawn = a^3): the
    drawn size follows the mass (eight times the mass, twice the side), never the inertia Jp (the paper's
    10 g with Jp = 3.5e-3 kg m^2 has a radius of gyration of 0.59 m: said in the label, not drawn). The drawn
    side is at least :data:`PAYLOAD_MIN_DRAWN` L so a light payload is still seen; no payload is drawn as that
    smallest cube too (its label says "no payload").
    """
    a = payload_side(rig.mp)
    true = (a, a, a)
    side = max(a, PAYLOAD_MIN_DRAWN * rig.L)
    return (float(side), float(side), float(side)), true


def payload_label(rig: Rig) -> str:
    """The payload's true mass and what the drawn cube is (:func:`payload_sizes`: a cube of water of that mass,
    or the smallest drawn cube); short, so that it stays inside the canvas (its inertia is on the Rig tab)."""
    if rig.mp <= 0:
        return "no payload"
    side = 1e3 * payload_side(rig.mp)
    least = 1e3 * PAYLOAD_MIN_DRAWN * rig.L
    drawn = "water cube" if side >= least else f"drawn {least:.0f} mm"
    return f"payload {1e3 * rig.mp:.3g} g ({drawn})"


def link_prism(s: np.ndarray, v: np.ndarray, thickness: float, height: float) -> np.ndarray:
    """Vertices (4 n, 3) of a prism of ``thickness`` (in the plane) and ``height`` (along z) along (s, v).

    The four corners of each station are offset along the curve's in-plane normal and along z; the
    faces (:func:`link_prism_faces`) are the four long sides and the two ends.
    """
    p = np.stack([s, v], axis=1).astype(float)
    tangent = np.gradient(p, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    out = np.empty((len(s), 4, 3))
    for k, (a, b) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
        out[:, k, :2] = p + a * 0.5 * thickness * normal
        out[:, k, 2] = b * 0.5 * height
    return out.reshape(-1, 3).astype(np.float32)


def link_prism_faces(n_stations: int) -> np.ndarray:
    """Triangles (uint32) of :func:`link_prism`'s vertices: four sides and two end caps."""
    faces = []
    for i in range(n_stations - 1):
        for k in range(4):
            a, b = 4 * i + k, 4 * i + (k + 1) % 4
            c, d = a + 4, b + 4
            faces += [(a, c, b), (b, c, d)]
    last = 4 * (n_stations - 1)
    faces += [(0, 1, 2), (0, 2, 3), (last, last + 2, last + 1), (last, last + 3, last + 2)]
    return np.array(faces, np.uint32)


def cable_polyline(anchor: np.ndarray, tip: np.ndarray, taut: bool, points: int = 12,
                   sag: float = SLACK_SAG) -> np.ndarray:
    """Segments (points - 1, 2, 3) of a cable: straight when taut, a sagging arc when slack.

    The slack arc is a parabola of depth ``sag`` x its length, bowed away from the link in the plane
    and downwards (seen from above and obliquely), only to show slack at a glance.
    """
    anchor, tip = np.asarray(anchor, float), np.asarray(tip, float)
    u = np.linspace(0.0, 1.0, points)[:, None]
    pts = anchor + u * (tip - anchor)
    if not taut:
        length = float(np.linalg.norm(tip - anchor))
        d = tip - anchor
        side = np.array([-d[1], d[0], 0.0])
        side /= max(np.linalg.norm(side), 1e-12)
        if np.dot(side, anchor) < 0:        # bow outwards, away from the link (the anchor's side)
            side = -side
        bow = 4.0 * u * (1 - u) * sag * length
        pts = pts + bow * (0.7 * side + 0.7 * np.array([0.0, 0.0, -1.0]))
    return np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32)


def tension_color(T: float, T_max: float) -> np.ndarray:
    """RGB (uint8) of a taut cable's tension T [N] on the scale 0..T_max (piecewise linear, clipped)."""
    x = 0.0 if T_max <= 0 else min(max(T / T_max, 0.0), 1.0)
    stops = np.array(TENSION_SCALE, float)
    pos = x * (len(stops) - 1)
    i = min(int(pos), len(stops) - 2)
    c = stops[i] + (pos - i) * (stops[i + 1] - stops[i])
    return np.round(c).astype(np.uint8)


def tension_legend_html(T_max: float) -> str:
    """The colour legend: the taut scale from 0 to T_max [N] and the slack grey."""
    grad = ", ".join(f"rgb{c}" for c in TENSION_SCALE)
    return (f'<div style="font-size:12px;line-height:1.3">'
            f'<b>cables</b>: taut = straight, coloured by tension '
            f'<span style="display:inline-block;width:90px;height:10px;vertical-align:middle;'
            f'background:linear-gradient(to right, {grad})"></span> 0 to {T_max:.3g} N; '
            f'slack = <span style="color:rgb{SLACK_COLOR}"><b>grey, sagging</b></span></div>')


def is_taut(rig: Rig, T: float) -> bool:
    """A cable is taut when the rig has cables and its tension is positive (the one rule for label and colour)."""
    return bool(rig.cables) and cable_taut(T)


# ----------------------------------------------------------------------------- camera

def rig_outline(rig: Rig, theta_max: float) -> np.ndarray:
    """Points (n, 2) [m] the rig covers while the hub turns from 0 to ``theta_max`` [rad]."""
    drawn, _ = payload_sizes(rig)
    reach = rig.L + max(rig.e, 0.0) + drawn[0]
    half = max(rig.D, 0.5 * drawn[1], 0.03)
    # the payload's label below it (LABEL_ROOM L each way): inside the canvas at every hub angle
    room = LABEL_ROOM * rig.L
    local = np.array([[-0.04, -half], [-0.04, half], [reach, -half], [reach, half], [reach, 0.15 * rig.L],
                      [reach, -0.15 * rig.L], [reach + room, -0.5 * drawn[1] - room],
                      [reach - room, -0.5 * drawn[1] - room]])
    pts = []
    for th in np.linspace(0.0, theta_max, 7):
        pts.append(local @ rotation(th).T)          # each row (x, y) turned with the hub
    return np.concatenate(pts)


def framing_key(rig: Rig) -> tuple:
    """What the camera's framing depends on (:func:`rig_outline`): a change of it frames the rig again."""
    drawn, _ = payload_sizes(rig)
    return (round(rig.L, 9), round(rig.D, 9), round(max(rig.e, 0.0), 9), round(drawn[0], 9))


@dataclass(frozen=True)
class CameraPose:
    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float]


def frame_camera(rig: Rig, view: str, aspect: float, fov: float, theta_max: float = 0.0,
                 fill: float = 0.85) -> CameraPose:
    """A camera pose (z up) that shows the rig's swept area filling ``fill`` of the view.

    ``view`` is ``"top"`` (looking down, x to the right and y up on screen: the planar motion seen
    true) or ``"oblique"`` (40 degrees above the plane, from -y). ``fov`` is viser's vertical field of
    view [rad], ``aspect`` width/height of the canvas. The camera looks at the centre of the swept
    area's bounding box; its distance is the smallest (bisection) at which every outline point
    projects within ``fill`` of the half-width and half-height (pinhole: x/(z tan(fov/2) aspect)).
    """
    pts = rig_outline(rig, theta_max)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.0])
    elevation = math.radians(89.5 if view == "top" else 40.0)   # exactly overhead is the orbit controls' pole
    back = np.array([0.0, -math.cos(elevation), math.sin(elevation)])   # from the centre to the camera
    forward = -back
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    p = np.column_stack([pts, np.zeros(len(pts))]) - centre
    tan_half, aspect = math.tan(0.5 * fov), max(float(aspect), 0.2)
    top = min(fill, TOP_FILL)           # the top edge kept free (notices, the payload's label at 90 degrees)

    def fits(d: float) -> bool:
        q = p - d * back
        z = q @ forward
        if np.any(z <= 1e-6):
            return False
        x, y = (q @ right) / (z * tan_half * aspect), (q @ up) / (z * tan_half)
        return bool(np.abs(x).max() <= fill and y.max() <= top and -y.min() <= fill)

    near, far = 0.05, 50.0
    for _ in range(50):
        mid = 0.5 * (near + far)
        near, far = (near, mid) if fits(mid) else (mid, far)
    pos = centre + far * back
    return CameraPose(tuple(float(x) for x in pos), tuple(float(x) for x in centre), (0.0, 0.0, 1.0))


# ----------------------------------------------------------------------------- FE mode shapes

class FEModeShapes:
    """Mode shapes of a rig from the FE model's eigenvectors (mass-normalised), for drawing.

    The independent FE model (:func:`solver.fem.assemble`) with its located effects (a point mass or
    a hinge on the link); the explorer draws :func:`solver.mode_shapes.mode_shapes` (the segmented
    link's, issue 22), and the tests check them against these. ``M x = mu K x`` is
    solved as the FE module does (``eigh(M, K)``, w^2 = 1/mu), each vector scaled to x^T M x = 1 and
    signed so the tip deflects positively. Between nodes the shape is the elements' own Hermite cubic
    (DOF 2 j the deflection of node j, 2 j + 1 its slope; a hinge's outboard slope is the extra DOF
    numbered after the 2 (n + 1) regular ones, as solver/fem.py documents), so the slope jump at a
    hinge is drawn. Same call as ``ModeShapes``: ``shapes(s)`` deflections, ``shapes(s, 1)`` slopes.
    """

    def __init__(self, rig: Rig, modes: int = 5, n_elements: int = 24):
        model = assemble(rig, n_elements)
        n_dof = model.K.shape[0]
        mu, x = eigh(model.M, model.K, subset_by_index=[n_dof - modes, n_dof - 1])
        order = np.argsort(mu)[::-1]
        mu, x = mu[order], x[:, order]
        x = x / np.sqrt(np.einsum("im,ij,jm->m", x, model.M, x))
        nodes = np.asarray(model.nodes, float)
        n = nodes.size - 1
        full = np.zeros((max(int(model.dofs.max()) + 1, 2 * (n + 1)), modes))
        full[model.dofs] = x
        in_slope = np.arange(n + 1) * 2 + 1
        out_slope = in_slope.copy()
        if not math.isinf(rig.k_s):                    # the one hinge of a Rig: its outboard slope DOF
            out_slope[int(np.argmin(np.abs(nodes - rig.s_k)))] = 2 * (n + 1)
        v = full[0:2 * (n + 1):2].T                    # (modes, nodes)
        sign = np.where(v[:, -1] < 0, -1.0, 1.0)[:, None]
        self.rig = rig
        self.nodes = nodes
        self.v_nodes = v * sign
        self.slope_in = full[in_slope].T * sign        # slope at each node, hub side
        self.slope_out = full[out_slope].T * sign      # slope at each node, outboard side
        self.omega = 1.0 / np.sqrt(mu)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    def __call__(self, s, derivative: int = 0) -> np.ndarray:
        if derivative not in (0, 1):
            raise ValueError("FEModeShapes draws deflections and slopes only (derivative 0 or 1)")
        s = np.atleast_1d(np.asarray(s, float))
        j = np.clip(np.searchsorted(self.nodes, s, side="right") - 1, 0, self.nodes.size - 2)
        h = self.nodes[j + 1] - self.nodes[j]
        xi = (s - self.nodes[j]) / h
        v0, v1 = self.v_nodes[:, j], self.v_nodes[:, j + 1]
        t0, t1 = self.slope_out[:, j], self.slope_in[:, j + 1]
        if derivative == 0:         # Hermite cubic of the element (solver/fem.py's shape functions)
            return ((1 - 3 * xi**2 + 2 * xi**3) * v0 + h * (xi - 2 * xi**2 + xi**3) * t0
                    + (3 * xi**2 - 2 * xi**3) * v1 + h * (-xi**2 + xi**3) * t1)
        return ((-6 * xi + 6 * xi**2) * v0 / h + (1 - 4 * xi + 3 * xi**2) * t0
                + (6 * xi - 6 * xi**2) * v1 / h + (-2 * xi + 3 * xi**2) * t1)


# ----------------------------------------------------------------------------- the frequency figure

class FigureJSON:
    """A ready plotly figure JSON for viser's ``handle.figure`` (it calls ``to_json()`` only).

    Building a ``plotly.graph_objects.Figure`` validates every property (several ms per figure on a
    slider drag); the explorer's figure is a fixed small dict, so it is written as JSON directly.
    """

    def __init__(self, figure: dict):
        self.dict = figure
        self._json = json.dumps(figure, separators=(",", ":"))

    def to_json(self) -> str:
        return self._json


#: plotly's mode bar without the cloud upload ("Share chart") and the plotly logo
PLOTLY_CONFIG = {"showSendToCloud": False, "showEditInChartStudio": False, "displaylogo": False,
                 "modeBarButtonsToRemove": ["sendDataToCloud", "lasso2d", "select2d"]}


#: the explorer's plots read from the back of a class at 1024x768: ticks, axis titles, legend and title [px]
PLOT_FONT = 12
PLOT_TITLE_FONT = 13
#: at most this many 1-2-5 ticks on a log axis; more (a range of more than three decades): the decades alone
MAX_LOG_TICKS = 10


def log_ticks(lo: float, hi: float) -> tuple[list[float], list[str], tuple[float, float]]:
    """Ticks of a log axis at 1, 2, 5 x 10^n covering [lo, hi] (> 0), with their full values as texts.

    Returns (values, texts, (log10 of the axis's bottom, of its top)): the axis runs from the largest tick
    at or below ``lo`` to the smallest at or above ``hi``, so the data sit between labelled ticks; each text is
    the value itself (20 Hz reads "20", 0.5 Hz "0.5": plotly's own log ticks label 20 and 50 as "2" and "5").
    Beyond :data:`MAX_LOG_TICKS` ticks the decades alone are kept (1, 10, 100, ...).
    """
    lo, hi = float(min(lo, hi)), float(max(lo, hi))
    if not (lo > 0 and math.isfinite(hi)):
        raise ValueError(f"log ticks need 0 < lo <= hi finite, got {lo!r}, {hi!r}")
    e_lo, e_hi = math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 1
    every = [m * 10.0**e for e in range(e_lo, e_hi + 1) for m in (1, 2, 5)]
    every = [float(f"{v:.12g}") for v in every]
    bottom = max(v for v in every if v <= lo * (1 + 1e-12))
    top = min(v for v in every if v >= hi * (1 - 1e-12))
    if top == bottom:
        top = min(v for v in every if v > bottom)
    values = [v for v in every if bottom <= v <= top]
    if len(values) > MAX_LOG_TICKS:
        decades = [v for v in every if abs(v / 10.0 ** math.floor(math.log10(v) + 1e-9) - 1) < 1e-9]
        bottom = max(v for v in decades if v <= bottom)
        top = min(v for v in decades if v >= top)
        values = [v for v in decades if bottom <= v <= top]
    return values, [f"{v:g}" for v in values], (math.log10(bottom), math.log10(top))


def frequency_figure(answer: dict, cables_on: bool, height: int = 230) -> FigureJSON:
    """Fig. 4 (frequencies without and with cables, log axis) beside Fig. 5 (chi per mode) in one figure.

    The configuration the rig has (cables on or off) is drawn solid and thick, the other one thin and
    dotted, and chi is grey when the cables are off, so ticking "cables" visibly changes the plot.
    Values rounded to 1e-6 Hz (what the page shows and the tests compare with ``cablelink freq``).
    """
    n = len(answer["with_cables_hz"])
    modes = list(range(1, n + 1))
    on, off = dict(width=3, dash="solid"), dict(width=1.5, dash="dot")
    traces = [
        dict(type="scatter", x=modes, y=[round(v, 6) for v in answer["without_cables_hz"]], name="without cables",
             mode="lines+markers", line=dict(color="#285aaa", **(off if cables_on else on)), xaxis="x", yaxis="y"),
        dict(type="scatter", x=modes, y=[round(v, 6) for v in answer["with_cables_hz"]], name="with cables",
             mode="lines+markers", line=dict(color="#dc3c14", **(on if cables_on else off)), xaxis="x", yaxis="y"),
        dict(type="bar", x=modes, y=[round(v, 6) for v in answer["chi"]], name="chi",
             marker=dict(color="#7a3fa0" if cables_on else "#bbbbbb"), xaxis="x2", yaxis="y2", showlegend=False),
    ]
    state = "cables on" if cables_on else "cables OFF (dotted: if they were on)"
    values = [v for v in answer["without_cables_hz"] + answer["with_cables_hz"] if v > 0 and math.isfinite(v)]
    tickvals, ticktext, log_range = log_ticks(min(values), max(values)) if values else ([], [], (0.0, 2.0))
    font, small = dict(size=PLOT_FONT), dict(size=PLOT_FONT - 1)
    layout = dict(
        # the legend in a row of its own above the plots (never over the data or the ticks)
        template="none", height=height, margin=dict(l=44, r=8, t=44, b=34),
        title=dict(text=f"frequencies [Hz], {state} · chi", font=dict(size=PLOT_TITLE_FONT), x=0.01, y=0.98,
                   yanchor="top"),
        xaxis=dict(domain=[0, 0.6], dtick=1, tickfont=font, title=dict(text="mode", font=small, standoff=2)),
        yaxis=dict(type="log", tickmode="array", tickvals=tickvals, ticktext=ticktext, range=list(log_range),
                   tickfont=font),
        xaxis2=dict(domain=[0.72, 1.0], dtick=1, anchor="y2", tickfont=font,
                    title=dict(text="mode", font=small, standoff=2)),
        yaxis2=dict(anchor="x2", tickfont=font, rangemode="tozero"),
        legend=dict(orientation="h", x=0.0, xanchor="left", y=1.0, yanchor="bottom", font=small,
                    bgcolor="rgba(255,255,255,0)"),
    )
    return FigureJSON(dict(data=traces, layout=layout))


# ----------------------------------------------------------------------------- a run's drawn link (issue 12)

@dataclass(frozen=True)
class LinkPose:
    """One drawn frame of a link: the prism's vertices, its tip and the payload's pose (rig frame) [m, rad]."""

    vertices: np.ndarray            # (4 n, 3) float32, :func:`link_prism` of the magnified curve
    tip: np.ndarray                 # (3,) float32, the drawn tip (L, M v(L), 0)
    payload_position: np.ndarray    # (3,) float32, the payload box's centre
    payload_angle: float            # the box's rotation about z [rad]: the drawn tip slope


def link_pose(rig: Rig, s: np.ndarray, v: np.ndarray, slope: float, magnification: float) -> LinkPose:
    """The drawn link and payload for a real deflection ``v(s)`` [m] and tip slope ``slope`` [-].

    The deflection is drawn ``magnification`` times; the payload's centre sits beyond the drawn tip
    along the drawn tip tangent, at the offset e plus half its drawn depth (:func:`payload_sizes`).
    """
    vd = magnification * np.asarray(v, float)
    verts = link_prism(s, vd, LINK_DRAWN_THICKNESS * rig.L, LINK_DRAWN_HEIGHT * rig.L)
    tip = np.array([s[-1], vd[-1], 0.0], np.float32)
    angle = math.atan(magnification * slope)
    drawn, _ = payload_sizes(rig)
    box = tip + np.array([math.cos(angle), math.sin(angle), 0.0], np.float32) * (rig.e + drawn[0] / 2)
    return LinkPose(verts, tip, box.astype(np.float32), angle)


def frame_index(frame_t: np.ndarray, t: float) -> int:
    """The index of a run's link-shape frame shown at animation time ``t`` [s] (the first at or after t)."""
    return int(min(max(int(np.searchsorted(frame_t, t)), 0), frame_t.size - 1))


def run_state(frame_t, frame_theta, frame_s, frame_v, t: float, s: np.ndarray):
    """(hub angle [rad], v(s) [m], tip slope v'(L) [-]) of a simulated run at animation time ``t``.

    ``frame_v`` (frames, stations) is the simulator's deflection at the stations ``frame_s``; it is
    drawn at the stations ``s`` by linear interpolation, and the tip slope is the last chord's.
    """
    i = frame_index(frame_t, t)
    v = np.interp(s, frame_s, frame_v[i])
    slope = float((v[-1] - v[-2]) / (s[-1] - s[-2]))
    return float(frame_theta[i]), v, slope


# ----------------------------------------------------------------------------- input shaping (issue 12)

#: the shaper picker's choices (label shown -> solver.shaping's kind; None: no shaper)
SHAPER_CHOICES = {"none": None, "ZV": "zv", "ZVD": "zvd", "EI": "ei"}


def _mm(x_m: float) -> str:
    return f"{1e3 * x_m:.4g} mm"


def _pct(ratio) -> str:
    return "n/a (no unshaped residual)" if ratio is None else f"{100 * ratio:.4g} %"


def shaping_residual_markdown(shaper: dict, residual: dict, time_penalty_s: float) -> str:
    """The residual vibration after the move, shaped against unshaped, as the explorer's panel shows it.

    ``shaper``, ``residual`` and ``time_penalty_s`` are :class:`server.sim_adapter.ShapedRuns`'s
    (``residual['shaped' | 'unshaped']['tip_peak_m' | 'tip_rms_m']`` [m] over the same window after
    each move's end, ``residual['ratio']['tip_peak' | 'tip_rms']`` shaped/unshaped). Numbers to four
    significant digits.
    """
    sh, un, ratio = residual["shaped"], residual["unshaped"], residual["ratio"]
    kind = str(shaper["kind"]).upper()
    n = len(shaper["times_s"])
    window = float(sh["window_s"])
    return (f"**{kind}, {shaper['modes']} mode{'s' if shaper['modes'] != 1 else ''}**: {n} impulses over "
            f"{time_penalty_s:.4g} s (the shaped move ends {time_penalty_s:.4g} s later).\n\n"
            f"Residual tip vibration over {window:.4g} s after each move's end:\n\n"
            f"| tip | shaped | unshaped | ratio |\n|---|---|---|---|\n"
            f"| peak | {_mm(sh['tip_peak_m'])} | {_mm(un['tip_peak_m'])} | {_pct(ratio['tip_peak'])} |\n"
            f"| rms | {_mm(sh['tip_rms_m'])} | {_mm(un['tip_rms_m'])} | {_pct(ratio['tip_rms'])} |\n\n"
            f"Solid link and the live plot: shaped; translucent link: unshaped.")


def sensitivity_figure(curve: dict, height: int = 230) -> FigureJSON:
    """The sensitivity plot: residual vibration against the design-frequency error (plotly JSON).

    ``curve`` is :func:`server.sim_adapter.shaped_sensitivity`'s answer: ``delta`` (the design
    frequencies scaled by 1 + delta), ``residual_pct`` (the simulator's residual tip envelope, % of
    the unshaped move's) and ``closed_form_pct`` ((S2) of the first mode alone, the linear
    single-mode limit), drawn dashed for comparison.
    """
    x = [round(100 * d, 6) for d in curve["delta"]]
    kind = str(curve["kind"]).upper()
    modes = int(curve["modes"])
    traces = [
        dict(type="scatter", x=x, y=[round(v, 6) for v in curve["residual_pct"]], mode="lines",
             name="simulated, all modes", line=dict(color="#dc3c14", width=2.5)),
        dict(type="scatter", x=x, y=[round(v, 6) for v in curve["closed_form_pct"]], mode="lines",
             name="formula, first mode only", line=dict(color="#285aaa", width=1.5, dash="dash")),
    ]
    layout = dict(
        template="none", height=height, margin=dict(l=44, r=8, t=48, b=38),
        title=dict(text=f"{kind} ({modes} mode{'s' if modes != 1 else ''}): residual vs frequency error",
                   font=dict(size=PLOT_TITLE_FONT), x=0.01, y=0.98, yanchor="top"),
        xaxis=dict(title=dict(text="error of the design frequency [%]", font=dict(size=PLOT_FONT - 1)),
                   range=[min(x), max(x)], zeroline=True, tickfont=dict(size=PLOT_FONT)),
        yaxis=dict(title=dict(text="residual [% of unshaped]", font=dict(size=PLOT_FONT - 1)), rangemode="tozero",
                   tickfont=dict(size=PLOT_FONT)),
        legend=dict(orientation="h", x=0.0, y=1.0, yanchor="bottom", font=dict(size=PLOT_FONT - 1)),
    )
    return FigureJSON(dict(data=traces, layout=layout))
