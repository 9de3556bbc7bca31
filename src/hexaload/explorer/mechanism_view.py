"""The explorer's 3-D view of the mechanism at one pose, with the leg bodies of SPEC §11.

Each body (every leg's barrel and rod, the loading rod) is drawn as the capsule the interference
test uses (SPEC §11.1: its segment, swept by its radius, hemispherical ends), a plotly ``Mesh3d``
in the scene's millimetres with ``aspectmode="data"``, so the drawn diameters are to scale with
the joint layout. A body of diameter 0 (a line in the model) is drawn as a nominal thin tube
(:data:`NOMINAL_DIAMETER_FRACTION` of the scene's span) and its hover says so. Legs are
coloured by their force (blue: pushes the platform, the actuator in compression; red: pulls);
bodies of a pair closer than ``leg_clearance`` are :data:`COLLIDING_COLOUR`; the pair of the
smallest clearance is joined by a dashed line between its closest axis points.

Arrays in, a plotly figure out in its JSON form (a dict of ``data`` and ``layout``, what Dash
sends to the page; building it through ``plotly.graph_objects`` validates every property and
cost 0.1-0.2 s per update, more than the model). ``plotly.graph_objects.Figure(fig)`` reads it
(the tests check that it is valid). Every body trace carries ``meta = {"body": name,
"colliding": bool, "diameter_mm": d, "drawn_diameter_mm": d'}`` for the explorer's browser tests.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["COLLIDING_COLOUR", "NOMINAL_DIAMETER_FRACTION", "capsule_mesh", "closest_points", "mechanism_bodies_3d"]

#: Colour of a body in a pair below ``leg_clearance`` (apart from the force colours blue-grey-red).
COLLIDING_COLOUR = "#ff00ff"
#: Drawn diameter of a body whose diameter is 0, as a fraction of the scene's largest extent.
NOMINAL_DIAMETER_FRACTION = 0.0125
_LOADING_ROD_COLOUR = "#333333"
_AROUND = 20  # facets around a capsule
_CAP_RINGS = 4  # rings of each hemispherical end


def _body_names() -> tuple[str, ...]:
    from hexaload.model.bodies import BODY_NAMES

    return BODY_NAMES


def closest_points(p1, q1, p2, q2) -> tuple[np.ndarray, np.ndarray]:
    """The closest points of segments ``p1 -> q1`` and ``p2 -> q2`` (each shape (3,)).

    The same candidates as :func:`hexaload.model.bodies.segment_distance` (the four endpoint to
    segment projections and, when it lies inside both segments, the interior stationary point),
    the closest pair of them returned; used to draw where the smallest clearance is.

    Returns
    -------
    x1, x2 : numpy.ndarray, shape (3,)
        On the first and on the second segment.
    """
    p1, q1, p2, q2 = (np.asarray(v, dtype=float).reshape(3) for v in (p1, q1, p2, q2))

    def onto(x, a, b):
        d = b - a
        dd = float(d @ d)
        t = 0.0 if dd <= 0 else min(1.0, max(0.0, float((x - a) @ d) / dd))
        return a + t * d

    cands = [(p1, onto(p1, p2, q2)), (q1, onto(q1, p2, q2)), (onto(p2, p1, q1), p2), (onto(q2, p1, q1), q2)]
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, b, c, f = float(d1 @ d1), float(d2 @ d2), float(d1 @ d2), float(d1 @ r), float(d2 @ r)
    det = a * e - b * b
    if det > 0:
        s, t = (b * f - c * e) / det, (a * f - b * c) / det
        if 0 < s < 1 and 0 < t < 1:
            cands.append((p1 + s * d1, p2 + t * d2))
    return min(cands, key=lambda xy: float(np.linalg.norm(xy[0] - xy[1])))


def capsule_mesh(start, end, radius: float, *, around: int = _AROUND, cap_rings: int = _CAP_RINGS):
    """A closed, outward-oriented triangle mesh of the capsule of segment ``start -> end`` and
    ``radius`` (> 0): ``cap_rings`` rings on each hemispherical end, ``around`` facets round.

    Returns
    -------
    vertices : numpy.ndarray, shape (2 cap_rings around + 2, 3)
        The two poles last.
    faces : numpy.ndarray of int, shape (4 cap_rings around, 3)
        Vertex indices, counter-clockwise seen from outside.
    """
    a = np.asarray(start, dtype=float).reshape(3)
    b = np.asarray(end, dtype=float).reshape(3)
    axis = b - a
    length = float(np.linalg.norm(axis))
    w = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(w, helper)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    t0 = np.linspace(-0.5 * np.pi, 0.0, cap_rings + 1)[1:]  # the start's hemisphere without its pole
    t1 = np.linspace(0.0, 0.5 * np.pi, cap_rings + 1)[:-1]  # the end's, without its pole
    z = np.r_[radius * np.sin(t0), length + radius * np.sin(t1)]  # along the axis from start
    rho = np.r_[radius * np.cos(t0), radius * np.cos(t1)]
    theta = np.linspace(0.0, 2 * np.pi, around, endpoint=False)
    ring = np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * v  # (around, 3)
    rings = (a + z[:, None, None] * w + rho[:, None, None] * ring[None, :, :]).reshape(-1, 3)
    n_rings = len(z)
    south, north = n_rings * around, n_rings * around + 1
    vertices = np.vstack([rings, a - radius * w, b + radius * w])
    k = np.arange(around)
    kn = (k + 1) % around
    faces = [np.stack([np.full(around, south), kn, k], axis=1)]
    for r in range(n_rings - 1):
        i0, i1, j0, j1 = r * around + k, (r + 1) * around + k, r * around + kn, (r + 1) * around + kn
        faces += [np.stack([i0, j0, i1], axis=1), np.stack([j0, j1, i1], axis=1)]
    top = (n_rings - 1) * around
    faces.append(np.stack([top + k, top + kn, np.full(around, north)], axis=1))
    return vertices, np.concatenate(faces)


def _force_colour(f: float, fmax: float) -> str:
    """Blue (push: the actuator in compression) – grey – red (pull: in tension)."""
    if not np.isfinite(f):
        return "rgb(150,150,150)"
    t = 0.0 if fmax <= 0 else max(-1.0, min(1.0, f / fmax))
    grey = np.array([190.0, 190.0, 190.0])
    end = np.array([31.0, 119.0, 180.0]) if t >= 0 else np.array([214.0, 39.0, 40.0])
    c = grey + abs(t) * (end - grey)
    return "rgb({:.0f},{:.0f},{:.0f})".format(*c)


def _trace(kind: str, **props) -> dict:
    """One trace in plotly's JSON form (arrays as lists)."""
    out = {"type": kind}
    for k, v in props.items():
        out[k] = v.tolist() if isinstance(v, np.ndarray) else v
    return out


def _flat(colour: str) -> list:
    return [[0.0, colour], [1.0, colour]]


def mechanism_bodies_3d(
    base_joints: np.ndarray,
    platform_joints: np.ndarray,
    centre: np.ndarray,
    specimen_point: np.ndarray,
    direction: np.ndarray,
    body_start: np.ndarray,
    body_end: np.ndarray,
    body_radius: np.ndarray,
    leg_forces_N: np.ndarray,
    *,
    colliding_pairs: Sequence[tuple[int, int]] = (),
    min_pair: tuple[tuple[int, int], float] | None = None,
    leg_lengths_mm: np.ndarray | None = None,
    leg_flags: Sequence[str] | None = None,
    force_N: float | None = None,
    sense: str = "push",
    leg_clearance_mm: float | None = None,
    gravity: tuple[np.ndarray, np.ndarray] | None = None,
    title: str = "",
    meta: Mapping[str, Any] | None = None,
):
    """The mechanism at one pose: base, platform, the 13 bodies as capsules, the force.

    Parameters
    ----------
    base_joints : numpy.ndarray, shape (6, 3)
        B_i, mm.
    platform_joints : numpy.ndarray, shape (6, 3)
        A_i in world coordinates, mm.
    centre : numpy.ndarray, shape (3,)
        Platform centre P.
    specimen_point : numpy.ndarray, shape (3,)
        Q, the end of the loading rod at the specimen.
    direction : numpy.ndarray, shape (3,)
        Unit loading direction n (the rod's axis).
    body_start, body_end : numpy.ndarray, shape (13, 3)
        The bodies' segments in the order of :data:`hexaload.model.bodies.BODY_NAMES`.
    body_radius : numpy.ndarray, shape (13,)
        Capsule radii, mm (0: a line, drawn as a nominal thin tube).
    leg_forces_N : numpy.ndarray, shape (6,)
        Leg forces at the drawn test-force sense, > 0 pushes the platform.
    colliding_pairs : sequence of (int, int)
        Body index pairs below ``leg_clearance``: both bodies drawn in :data:`COLLIDING_COLOUR`.
    min_pair : ((int, int), float), optional
        The pair of the smallest clearance and that clearance (mm): a dashed line joins the
        closest points of its axes.
    leg_lengths_mm : numpy.ndarray, shape (6,), optional
    leg_flags : sequence of str, length 6, optional
        Non-empty for a leg out of stroke, past a joint limit, interfering or over its
        rating: an orange diamond and "⚠ leg i" at its middle, the text in the hover.
    force_N : float, optional
        The test force (arrow label).
    sense : {"push", "pull"}
        The test-force sense the leg colours are for.
    leg_clearance_mm : float, optional
        The clearance condition (given when the rig has a body), for the labels.
    gravity : (numpy.ndarray (3,), numpy.ndarray (3,)), optional
        Gravity (m/s²) and the point to draw its arrow from (the moving mass's centre, mm).
    meta : mapping, optional
        Stored in ``layout.meta`` (the explorer records the evaluated design there).

    Returns
    -------
    dict
        ``{"data": [...], "layout": {...}}``, plotly's JSON form of the figure.
    """
    names = _body_names()
    B = np.asarray(base_joints, float).reshape(6, 3)
    A = np.asarray(platform_joints, float).reshape(6, 3)
    P = np.asarray(centre, float).reshape(3)
    Q = np.asarray(specimen_point, float).reshape(3)
    n = np.asarray(direction, float).reshape(3)
    S = np.asarray(body_start, float).reshape(13, 3)
    E = np.asarray(body_end, float).reshape(13, 3)
    rad = np.asarray(body_radius, float).reshape(13)
    F = np.asarray(leg_forces_N, float).reshape(6)
    flags = list(leg_flags) if leg_flags is not None else [""] * 6
    fmax = float(np.nanmax(np.abs(F))) if np.isfinite(F).any() else 1.0
    points = np.vstack([B, A, Q[None, :], P[None, :]])
    points = points[np.isfinite(points).all(axis=1)]
    span = float(np.ptp(points, axis=0).max()) if len(points) else 1.0
    span = span or 1.0
    nominal = NOMINAL_DIAMETER_FRACTION * span
    bad_bodies = {int(b) for pair in colliding_pairs for b in pair}
    partners: dict[int, list[str]] = {}
    for a, b in colliding_pairs:
        partners.setdefault(int(a), []).append(names[int(b)])
        partners.setdefault(int(b), []).append(names[int(a)])
    cl = f" < leg_clearance {leg_clearance_mm:g} mm" if leg_clearance_mm is not None else ""

    traces: list[dict] = []
    ring = np.r_[np.arange(6), 0]
    traces.append(_trace("scatter3d", x=B[ring, 0], y=B[ring, 1], z=B[ring, 2], mode="lines+markers", name="base",
                               line={"color": "#444444", "width": 5}, marker={"size": 3, "color": "#444444"},
                               hovertemplate="B%{pointNumber}<extra>base</extra>"))
    traces.append(_trace("scatter3d", x=A[ring, 0], y=A[ring, 1], z=A[ring, 2], mode="lines+markers", name="platform",
                               line={"color": "#8c564b", "width": 6}, marker={"size": 3, "color": "#8c564b"},
                               surfaceaxis=2, surfacecolor="rgba(140,86,75,0.25)",
                               hovertemplate="A%{pointNumber}<extra>platform</extra>"))
    shown_colliding = False
    for k, name in enumerate(names):
        if not (np.isfinite(S[k]).all() and np.isfinite(E[k]).all()):
            continue
        d = 2.0 * float(rad[k])
        drawn = d if d > 0 else nominal
        verts, faces = capsule_mesh(S[k], E[k], 0.5 * drawn)
        verts = np.round(verts, 2)
        leg = k // 2 if k < 12 else None
        if k in bad_bodies:
            colour = COLLIDING_COLOUR
        elif leg is None:
            colour = _LOADING_ROD_COLOUR
        else:
            colour = _force_colour(F[leg], fmax)
        size = f"Ø{d:g} mm" if d > 0 else f"diameter 0 (a line in the model), drawn Ø{drawn:.0f} mm"
        lines = [f"<b>{name}</b>", size, f"length {np.linalg.norm(E[k] - S[k]):.1f} mm"]
        if leg is not None:
            lines.append(f"leg {leg + 1} force {F[leg]:+.1f} N at the {sense} test force (push +)")
            if leg_lengths_mm is not None:
                lines.append(f"leg length {float(leg_lengths_mm[leg]):.1f} mm")
        if k in bad_bodies:
            lines.append(f"<b>colliding{cl}</b> with " + ", ".join(partners[k]))
        legend = k in bad_bodies and not shown_colliding
        shown_colliding = shown_colliding or legend
        if legend:
            label = f"colliding (clearance < {leg_clearance_mm:g} mm)" if leg_clearance_mm is not None else "colliding"
        else:
            label = name
        traces.append(_trace(
            "mesh3d", x=verts[:, 0], y=verts[:, 1], z=verts[:, 2], i=faces[:, 0], j=faces[:, 1], k=faces[:, 2],
            color=colour, opacity=1.0, flatshading=False, name=label,
            showlegend=legend or leg is None, legendgroup="colliding" if k in bad_bodies else name,
            hovertext="<br>".join(lines), hoverinfo="text",
            lighting={"ambient": 0.55, "diffuse": 0.7, "specular": 0.15, "roughness": 0.6},
            meta={"body": name, "colliding": k in bad_bodies, "diameter_mm": d, "drawn_diameter_mm": float(drawn)},
        ))
    if min_pair is not None:
        (a, b), clear = min_pair
        if np.isfinite(clear):
            x1, x2 = closest_points(S[a], E[a], S[b], E[b])
            seg = np.vstack([x1, x2])
            traces.append(_trace("scatter3d",
                x=seg[:, 0], y=seg[:, 1], z=seg[:, 2], mode="lines+markers", line={"color": "#111111", "width": 4, "dash": "dash"},
                marker={"size": 3, "color": "#111111"},
                name=f"smallest clearance {clear:.1f} mm",
                hovertemplate=f"smallest clearance {clear:.2f} mm<br>{names[a]} - {names[b]}<br>(axes' closest points)<extra></extra>",
                meta={"pair": f"{names[a]} - {names[b]}", "clearance_mm": float(clear)},
            ))
    bad_legs = [i for i in range(6) if flags[i] and np.isfinite(B[i]).all() and np.isfinite(A[i]).all()]
    if bad_legs:
        mid = 0.5 * (B[bad_legs] + A[bad_legs])
        traces.append(_trace("scatter3d", x=mid[:, 0], y=mid[:, 1], z=mid[:, 2], mode="markers+text",
                                   name="flagged leg",
                                   text=[f"⚠ leg {i + 1}" for i in bad_legs], textposition="middle right",
                                   textfont={"color": "#c45500", "size": 13},
                                   customdata=[flags[i] for i in bad_legs],
                                   hovertemplate="%{text}: %{customdata}<extra></extra>",
                                   marker={"symbol": "diamond-open", "size": 9, "color": "#ff7f0e", "line": {"width": 3}}))
    if np.isfinite(P).all() and np.isfinite(n).all():
        # the rod lies along n, so the arrow starts at the rod's end furthest along n (clear of the rod)
        start = P if float(np.dot(P - Q, n)) > 0 else Q
        tip = start + 0.3 * span * n
        label = "loading direction n"
        traces.append(_trace("scatter3d", x=[start[0], tip[0]], y=[start[1], tip[1]], z=[start[2], tip[2]], mode="lines", name=label,
                                   line={"color": "#9467bd", "width": 7}, hoverinfo="skip"))
        traces.append(_trace("cone", x=[tip[0]], y=[tip[1]], z=[tip[2]], u=[n[0]], v=[n[1]], w=[n[2]], sizemode="absolute",
                              sizeref=0.08 * span, anchor="tip", colorscale=_flat("#9467bd"), showscale=False,
                              name="force", hoverinfo="skip", showlegend=False))
    if gravity is not None:
        g, at = (np.asarray(v, float).reshape(3) for v in gravity)
        gn = float(np.linalg.norm(g))
        if gn > 0 and np.isfinite(at).all():
            u = g / gn
            tip = at + 0.18 * span * u
            traces.append(_trace("scatter3d", x=[at[0], tip[0]], y=[at[1], tip[1]], z=[at[2], tip[2]], mode="lines+markers",
                                       name="gravity",
                                       line={"color": "#2ca02c", "width": 5}, marker={"size": [4, 0.1], "color": "#2ca02c"},
                                       hoverinfo="skip"))
            traces.append(_trace("cone", x=[tip[0]], y=[tip[1]], z=[tip[2]], u=[u[0]], v=[u[1]], w=[u[2]], sizemode="absolute",
                                  sizeref=0.05 * span, anchor="tip", colorscale=_flat("#2ca02c"), showscale=False,
                                  hoverinfo="skip", showlegend=False))
    # a colour bar for the leg forces (an invisible marker trace carries it)
    anchor = P if np.isfinite(P).all() else np.zeros(3)
    traces.append(_trace("scatter3d", x=[anchor[0]], y=[anchor[1]], z=[anchor[2]], mode="markers", showlegend=False, hoverinfo="skip",
                               marker={"size": 0.1, "opacity": 0, "color": [0.0], "cmin": -fmax, "cmax": fmax,
                                       "colorscale": [[0, "rgb(214,39,40)"], [0.5, "rgb(190,190,190)"], [1, "rgb(31,119,180)"]],
                                       "colorbar": {"title": {"text": "leg force (N)<br>push +"}, "thickness": 12, "x": 1.0}}))
    layout = {
        "title": {"text": title, "font": {"size": 14}} if title else None, "meta": dict(meta or {}),
        "scene": {"xaxis": {"title": {"text": "X (mm)"}}, "yaxis": {"title": {"text": "Y (mm)"}},
                  "zaxis": {"title": {"text": "Z (mm)"}}, "aspectmode": "data"},
        "margin": {"l": 20, "r": 0, "t": 40 if title else 10, "b": 0},
        "legend": {"orientation": "h", "x": 0, "y": 0, "font": {"size": 10}, "bgcolor": "rgba(255,255,255,0.7)"},
        "uirevision": "mechanism",
    }
    return {"data": traces, "layout": layout}
