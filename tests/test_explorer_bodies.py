"""The explorer on a physical rig (SPEC §11): legs with a body, masses and gravity.

In a real browser (``hexaload explore --rig FAT.toml`` as a subprocess on a free 127.0.0.1 port,
ended by its pid): the indices, the pose's smallest clearance and pair, and every leg's push and
pull force (with gravity) shown equal ``hexaload evaluate --json`` and ``hexaload pose --json``
exactly; a rig changed in the page (fatter barrels) colours exactly the bodies of the pairs
below ``leg_clearance`` that ``hexaload pose`` names; no console error, no request outside
127.0.0.1. The response to a gene change on this rig is written to ``latency.json`` (reported,
not asserted). Without a browser: the physical fields' parsing and messages, the view against
:func:`hexaload.model.pose.pose_state` and :func:`hexaload.model.compute_indices`, the capsule
meshes and the closest points against the model's segment distance.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest

from tests.conftest import PageWatch, chromium_context, run_cli
from tests.test_explorer import _free_port, _stop_server, _wait_listening

#: A 25 kN-class rig: Ø160 barrels on a Ø100 bore, Ø70 rods, a Ø80 loading rod, 400 kg moving
#: mass off the axis, 40 kg barrels and 15 kg rods, gravity slightly tilted, both senses.
FAT_RIG = {
    "barrel_diameter": 160.0,
    "bore_diameter": 100.0,
    "rod_diameter": 70.0,
    "loading_rod_diameter": 80.0,
    "moving_mass": 400.0,
    "moving_com": [10.0, -20.0, 50.0],
    "barrel_mass": 40.0,
    "rod_mass": 15.0,
    "gravity": [0.4, 0.0, -9.8],
    "test_force_sense": "both",
}
BASELINE = "300,25,25,0.9,350"
#: The server evaluates the first view before it listens: after a change of the model the
#: compiled kernel is rebuilt then (over 90 s on this 2-core machine under a load of 9).
STARTUP_TIMEOUT_S = 300.0
COLLIDING = "#ff00ff"


def _toml(rig: dict) -> str:
    lines = ["[rig]"]
    for k, v in rig.items():
        lines.append(f"{k} = {json.dumps(v)}")
    return "\n".join(lines) + "\n"


def _rig_file(folder, name: str, **changes):
    path = folder / f"{name}.toml"
    path.write_text(_toml({**FAT_RIG, **changes}), encoding="utf-8")
    return path


def _fat_rig(**changes):
    from hexaload.model import Rig

    return Rig.from_mapping({**FAT_RIG, **changes})


# ---- in the browser -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fat_explorer(tmp_path_factory):
    """``hexaload explore --rig FAT.toml`` on a free port; ended by its pid afterwards."""
    pytest.importorskip("dash")
    folder = tmp_path_factory.mktemp("explorer-bodies")
    rig = _rig_file(folder, "fat")
    port = _free_port()
    log = folder / "server.log"
    with open(log, "w", encoding="utf-8") as fh:
        proc = subprocess.Popen(
            [sys.executable, "-m", "hexaload.cli", "explore", "--port", str(port), "--no-browser", "--rig", str(rig)],
            stdout=fh, stderr=subprocess.STDOUT, text=True, cwd=folder,
        )
    try:
        _wait_listening(port, proc, STARTUP_TIMEOUT_S)
        yield f"http://127.0.0.1:{port}/", folder
    finally:
        _stop_server(proc)


@pytest.fixture(scope="module")
def fat_page(fat_explorer, tmp_path_factory):
    sync_api = pytest.importorskip("playwright.sync_api")
    url, folder = fat_explorer
    shots = tmp_path_factory.mktemp("explorer-bodies-shots")
    with sync_api.sync_playwright() as pw:
        ctx = chromium_context(pw, tmp_path_factory.mktemp("chromium-profile"), width=1500, height=1000)
        try:
            page = ctx.new_page()
            watch = PageWatch(page, url)
            page.goto(url)
            page.wait_for_selector("#hx-wsi", timeout=60_000)
            page.wait_for_selector("#hx-mechanism .js-plotly-plot", timeout=60_000)
            yield page, watch, shots, folder
        finally:
            ctx.close()


#: The page shows the evaluation of the wanted input: ``want`` holds the design text and rig
#: values (by the names of ``Rig.numeric_values`` and the choices) that must match, and the
#: mechanism figure shows the same evaluation.
_SHOWS = """(want) => {
    const p = document.getElementById('hx-evaluated');
    const g = document.querySelector('#hx-mechanism .js-plotly-plot');
    if (!p || !p.dataset.key || !g || !g.layout || !g.layout.meta || g.layout.meta.key !== p.dataset.key) return false;
    const key = JSON.parse(p.dataset.key);
    if (want.design && key.design !== want.design) return false;
    for (const [k, v] of Object.entries(want.rig || {})) { if (key.rig[k] !== v) return false; }
    for (const k of ['phi_deg', 'psi_deg']) { if (k in want && key[k] !== want[k]) return false; }
    return true;
}"""

_BODIES = """() => {
    const g = document.querySelector('#hx-mechanism .js-plotly-plot');
    return g.data.filter(t => t.meta && t.meta.body).map(t => ({
        body: t.meta.body, colliding: t.meta.colliding, color: t.color, diameter: t.meta.diameter_mm,
        drawn: t.meta.drawn_diameter_mm, type: t.type, vertices: t.x.length}));
}"""


def _set(page, name: str, text: str) -> None:
    box = page.locator(f"#in-{name}")
    box.fill(text)
    box.press("Enter")


def _choose(page, name: str, option: str) -> None:
    """Pick ``option`` in a dcc.Dropdown (its options are ``role=option`` labels once opened)."""
    page.locator(f"#in-{name}").click()
    page.locator(f"[role=option]:has(input[value='{option}'])").click()
    page.keyboard.press("Escape")


def _cli_json(folder, *args) -> dict:
    proc = run_cli(*args, "--json", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def _data_value(page, selector: str) -> float:
    return float(page.get_attribute(selector, "data-value"))


def _check_indices(page, ref: dict) -> None:
    cards = (("hx-wsi", "wsi_deg", "{:.3f}°"), ("hx-gsi", "gsi_kn_per_um", "{:.4f} kN/µm"), ("hx-gli", "gli", "{:.4f}"),
             ("hx-min-clearance", "min_leg_clearance_mm", "{:.2f} mm"), ("hx-peak-push", "peak_push_force_n", "{:.0f} N"),
             ("hx-peak-pull", "peak_pull_force_n", "{:.0f} N"))
    for card, key, fmt in cards:
        if ref[key] is None:  # undefined (WSI 0): JSON null, NaN in the page
            assert page.inner_text(f"#{card}") == "—", key
            assert np.isnan(_data_value(page, f"#{card}")), key
        else:
            assert page.inner_text(f"#{card}") == fmt.format(ref[key]), key
            assert _data_value(page, f"#{card}") == ref[key], key
    lim = ref["wsi_limit"]
    assert page.inner_text("#hx-limit") == lim["constraint"].replace("_", " ")
    if lim["pair"]:
        assert page.inner_text("#hx-limit-pair") == lim["pair"]
    else:
        assert page.locator("#hx-limit-pair").count() == 0


def _check_pose(page, ref: dict) -> list[dict]:
    """The pose shown equals ``hexaload pose --json``; returns the figure's body traces."""
    assert _data_value(page, "#hx-pose-clearance") == ref["min_clearance_mm"]
    assert page.get_attribute("#hx-pose-clearance-line", "data-pair") == ref["min_clearance_pair"]
    assert page.get_attribute("#hx-pose-state", "data-feasible") == str(ref["feasible"]).lower()
    assert set(page.locator("#hx-legs th").all_inner_texts()) >= {f"F {s} (N)" for s in ref["leg_forces_n"]}
    for sense, forces in ref["leg_forces_n"].items():
        shown = [float(v) for v in page.eval_on_selector_all(f"#hx-legs td.hx-f-{sense}", "els => els.map(e => e.dataset.value)")]
        assert shown == forces, sense
    for sense in {"push", "pull"} - set(ref["leg_forces_n"]):
        assert page.locator(f"#hx-legs td.hx-f-{sense}").count() == 0
    lengths = [float(v) for v in page.eval_on_selector_all("#hx-legs td.hx-len", "els => els.map(e => e.dataset.value)")]
    assert lengths == ref["leg_lengths_mm"]
    pairs = ref["conditions"]["leg_interference"]["pairs"]
    if pairs:
        assert page.get_attribute("#hx-colliding", "data-pairs") == "|".join(pairs)
    else:
        assert page.locator("#hx-colliding").count() == 0
    bodies = page.evaluate(_BODIES)
    assert [b["body"] for b in bodies] == list(ref["bodies"])
    in_pairs = {name for p in pairs for name in p.split(" - ")}
    for b in bodies:
        assert b["type"] == "mesh3d" and b["vertices"] > 0
        assert b["diameter"] == 2 * ref["bodies"][b["body"]]["radius_mm"], b["body"]
        assert b["colliding"] == (b["body"] in in_pairs), b["body"]
        assert (b["color"] == COLLIDING) == (b["body"] in in_pairs), b["body"]
    return bodies


def test_fat_legs_show_the_indices_and_pose_of_the_cli(fat_page):
    page, watch, shots, folder = fat_page
    rig = folder / "fat.toml"
    page.wait_for_function(_SHOWS, arg={"design": BASELINE, "rig": {"barrel_diameter": 160.0}, "phi_deg": 30.0,
                                        "psi_deg": 10.0}, timeout=30_000)
    assert page.get_attribute("#hx-physical", "open") is not None  # the rig sets physical values: the section is open
    _check_indices(page, _cli_json(folder, "evaluate", "--design", BASELINE, "--rig", rig))
    ref = _cli_json(folder, "pose", "--design", BASELINE, "--rig", rig, "--phi", 30, "--psi", 10)
    assert set(ref["leg_forces_n"]) == {"push", "pull"}
    assert ref["conditions"]["leg_interference"]["pairs"] == []
    bodies = _check_pose(page, ref)
    assert {b["diameter"] for b in bodies} == {160.0, 70.0, 80.0}
    page.screenshot(path=str(shots / "explorer-fat-legs.png"), full_page=True)
    page.locator("#hx-mechanism").screenshot(path=str(shots / "explorer-fat-legs-mechanism.png"))

    # another pose and a gene: the page follows, still equal to the command line
    _set(page, "psi_deg", "20")
    _set(page, "phi_deg", "100")
    _set(page, "theta_base", "22")
    want = "300,25,22,0.9,350"
    page.wait_for_function(_SHOWS, arg={"design": want, "phi_deg": 100.0, "psi_deg": 20.0}, timeout=30_000)
    _check_indices(page, _cli_json(folder, "evaluate", "--design", want, "--rig", rig))
    _check_pose(page, _cli_json(folder, "pose", "--design", want, "--rig", rig, "--phi", 100, "--psi", 20))
    _set(page, "theta_base", "25")
    _set(page, "phi_deg", "30")
    _set(page, "psi_deg", "10")
    page.wait_for_function(_SHOWS, arg={"design": BASELINE, "phi_deg": 30.0, "psi_deg": 10.0}, timeout=30_000)
    assert watch.external == [], watch.external
    assert watch.errors == []


def test_fatter_barrels_collide_and_are_coloured(fat_page):
    page, watch, shots, folder = fat_page
    _set(page, "barrel_diameter", "270")
    page.wait_for_function(_SHOWS, arg={"design": BASELINE, "rig": {"barrel_diameter": 270.0}, "phi_deg": 30.0,
                                        "psi_deg": 10.0}, timeout=30_000)
    rig = _rig_file(folder, "fat270", barrel_diameter=270.0)
    ev = _cli_json(folder, "evaluate", "--design", BASELINE, "--rig", rig)
    assert ev["wsi_limit"]["constraint"] == "leg_interference" and ev["wsi_limit"]["pair"]
    _check_indices(page, ev)
    ref = _cli_json(folder, "pose", "--design", BASELINE, "--rig", rig, "--phi", 30, "--psi", 10)
    pairs = ref["conditions"]["leg_interference"]["pairs"]
    assert pairs and not ref["feasible"]
    bodies = _check_pose(page, ref)
    assert sum(b["colliding"] for b in bodies) == len({n for p in pairs for n in p.split(" - ")}) > 0
    assert "interferes with" in page.inner_text("#hx-legs")
    page.screenshot(path=str(shots / "explorer-colliding.png"), full_page=True)
    page.locator("#hx-mechanism").screenshot(path=str(shots / "explorer-colliding-mechanism.png"))
    _set(page, "barrel_diameter", "160")
    page.wait_for_function(_SHOWS, arg={"rig": {"barrel_diameter": 160.0}}, timeout=30_000)
    assert page.locator("#hx-colliding").count() == 0
    assert watch.external == [], watch.external
    assert watch.errors == []


def test_a_pull_only_rig_shows_the_pull_forces(fat_page):
    page, watch, shots, folder = fat_page
    _choose(page, "test_force_sense", "pull")
    _set(page, "moving_com_y", "35")
    page.wait_for_function(_SHOWS, arg={"rig": {"test_force_sense": "pull", "moving_com_y": 35.0}}, timeout=30_000)
    rig = _rig_file(folder, "fat-pull", test_force_sense="pull", moving_com=[10.0, 35.0, 50.0])
    _check_indices(page, _cli_json(folder, "evaluate", "--design", BASELINE, "--rig", rig))
    ref = _cli_json(folder, "pose", "--design", BASELINE, "--rig", rig, "--phi", 30, "--psi", 10)
    assert list(ref["leg_forces_n"]) == ["pull"]
    _check_pose(page, ref)
    assert watch.errors == []


def test_a_bad_physical_value_shows_a_message(fat_page):
    page, watch, shots, folder = fat_page
    _set(page, "rod_diameter", "120")  # wider than the Ø100 bore
    page.wait_for_selector("#hx-error", timeout=15_000)
    assert "rod_diameter must be smaller than bore_diameter (100.0 mm), got 120.0" in page.inner_text("#hx-error")
    _set(page, "gravity_y", "abc")
    page.wait_for_function("() => document.getElementById('hx-error').innerText.includes('gravity_y')", timeout=15_000)
    assert "gravity_y: a number is expected, got the string 'abc'" in page.inner_text("#hx-error")
    assert page.get_attribute("#hx-indices", "class") == "hx-stale"
    _set(page, "gravity_y", "0.25")  # not the last good view's value: the page must evaluate anew
    _set(page, "rod_diameter", "70")
    page.wait_for_function(_SHOWS, arg={"rig": {"rod_diameter": 70.0, "gravity_y": 0.25}}, timeout=30_000)
    assert page.locator("#hx-error").count() == 0
    assert page.get_attribute("#hx-indices", "class") == ""
    _set(page, "gravity_y", "0")
    page.wait_for_function(_SHOWS, arg={"rig": {"gravity_y": 0.0}}, timeout=30_000)
    assert watch.errors == []


def test_gene_change_latency_on_the_fat_rig(fat_page):
    """Enter in ``rod_length`` until the page shows the new design (reported, not asserted)."""
    page, watch, shots, folder = fat_page
    timings = []
    for rod in ("350", "365", "380", "300"):
        box = page.locator("#in-rod_length")
        box.fill(rod)
        t0 = time.perf_counter()
        box.press("Enter")
        page.wait_for_function(_SHOWS, arg={"design": f"{rod},25,25,0.9,350"}, timeout=30_000)
        timings.append(time.perf_counter() - t0)
    record = {"what": "fat-leg rig: Enter in the rod_length field until the indices and the mechanism figure show the new design",
              "seconds": timings, "median_s": float(np.median(timings))}
    (shots / "latency.json").write_text(json.dumps(record, indent=2), encoding="utf-8")
    print(f"\nexplorer response to a gene change, fat-leg rig: {', '.join(f'{t:.3f}' for t in timings)} s")
    assert len(timings) == 4
    assert watch.errors == []


# ---- without a browser -----------------------------------------------------------------------------


def test_physical_fields_round_trip_and_defaults():
    from hexaload.explorer.state import PHYSICAL_FIELDS, default_values, has_physical_values, parse_inputs
    from hexaload.model import Rig

    rig = _fat_rig(barrel_length=400.0, rod_com=123.456789012345)
    values = default_values(None, rig)
    assert values["barrel_com"] == ""  # a derived default: an empty field
    assert values["rod_com"] == "123.456789012345"  # written to read back exactly
    assert parse_inputs(values, Rig()).rig == rig  # every value from the page's texts, none from the base rig
    plain = default_values()
    assert {k: plain[k] for k, _ in PHYSICAL_FIELDS if plain[k] == ""} == {"barrel_length": "", "barrel_com": "", "rod_com": ""}
    assert parse_inputs(plain).rig == Rig()
    assert has_physical_values(rig) and not has_physical_values(Rig())
    assert has_physical_values(Rig(test_force_sense="pull"))
    values = dict(values, barrel_length="", gravity_x="-1.5", moving_com_z="7")
    got = parse_inputs(values).rig
    assert got.barrel_length is None and got.gravity == (-1.5, 0.0, -9.8) and got.moving_com == (10.0, -20.0, 7.0)


def test_physical_fields_name_parameter_range_and_value():
    from hexaload.explorer.state import default_values, parse_inputs

    values = dict(default_values(None, _fat_rig()), barrel_diameter="-5", gravity_y="abc", moving_mass="", leg_clearance="nan",
                  test_force_sense="sideways")
    with pytest.raises(ValueError) as err:
        parse_inputs(values)
    msg = str(err.value)
    assert "barrel_diameter must lie in [0, 5000] mm, got -5.0" in msg
    assert "gravity_y: a number is expected, got the string 'abc'" in msg
    assert "moving_mass: a number is expected, got the string ''" in msg
    assert "leg_clearance must lie in [0, 1000] mm, got nan" in msg
    assert "test_force_sense must be 'push', 'pull' or 'both', got 'sideways'" in msg
    with pytest.raises(ValueError, match=r"rod_diameter must be smaller than bore_diameter \(100.0 mm\), got 120.0"):
        parse_inputs(dict(default_values(None, _fat_rig()), rod_diameter="120"))


def test_evaluate_view_is_pose_state_and_compute_indices():
    from hexaload.explorer.state import default_values, evaluate_view
    from hexaload.model import Design, compute_indices
    from hexaload.model.geometry import mechanism
    from hexaload.model.pose import pose_state

    rig = _fat_rig()
    d = Design.from_name("baseline")
    view = evaluate_view(dict(default_values(d, rig), phi_deg="75", psi_deg="12.5", rating_N="3000"), rig)
    ix = compute_indices(d.to_array(), rig)
    for k in ("wsi_deg", "gsi_kn_per_um", "gli", "min_leg_clearance_mm", "peak_push_force_n", "peak_pull_force_n"):
        assert view.indices[k] == float(getattr(ix, k)), k
    assert view.indices["limit_text"] == str(ix.limit_descriptions())
    st = pose_state(mechanism(d, rig), np.deg2rad(12.5), np.deg2rad(75.0))
    assert view.pose["senses"] == ["push", "pull"]
    for s in ("push", "pull"):
        assert np.array_equal(view.pose["leg_forces_N"][s], st.leg_forces_n[s])
    assert np.array_equal(view.pose["leg_lengths_mm"], st.leg_lengths_mm)
    assert (view.pose["min_clearance_mm"], view.pose["min_clearance_pair"]) == st.min_clearance
    assert view.pose["feasible"] == st.feasible and view.pose["colliding_pairs"] == []
    assert np.array_equal(view.pose["weight_N"], st.weight_wrench[:3])
    over = [i for i in range(6) if max(abs(st.leg_forces_n["push"][i]), abs(st.leg_forces_n["pull"][i])) > 3000]
    assert [i for i, f in enumerate(view.pose["leg_flags"]) if "over rating" in f] == over
    assert view.pose["barrel_length_mm"] == 0.9 * 450.0  # the default 0.9 l_min, l_min = stroke + dead_length


def test_colliding_bodies_are_the_models_pairs():
    import plotly.graph_objects as go

    from hexaload.explorer.mechanism_view import COLLIDING_COLOUR
    from hexaload.explorer.state import default_values, evaluate_view
    from hexaload.model import Design
    from hexaload.model.bodies import BODY_NAMES, PAIRS, pair_name
    from hexaload.model.geometry import mechanism
    from hexaload.model.pose import pose_state

    rig = _fat_rig(barrel_diameter=270.0)
    view = evaluate_view(default_values(None, rig), rig)
    st = pose_state(mechanism(Design.from_name("baseline"), rig), np.deg2rad(10.0), np.deg2rad(30.0))
    pairs = st.conditions["leg_interference"]["pairs"]
    assert pairs and view.pose["colliding_pairs"] == pairs
    assert "leg_interference" in view.pose["violations"]
    want = {int(b) for k in range(len(PAIRS)) if pair_name(k) in pairs for b in PAIRS[k]}
    assert set(view.pose["colliding_bodies"]) == want
    fig = view.mechanism_figure
    go.Figure(fig)  # valid plotly (every property checked)
    bodies = [t for t in fig["data"] if isinstance(t.get("meta"), dict) and "body" in t["meta"]]
    assert [t["meta"]["body"] for t in bodies] == list(BODY_NAMES)
    for k, t in enumerate(bodies):
        assert (t["color"] == COLLIDING_COLOUR) == (k in want) == t["meta"]["colliding"]
    # with every diameter 0 the axes come closer than leg_clearance nowhere here, and nothing is a body
    plain = evaluate_view(dict(default_values(), psi_deg="25"))
    assert not plain.pose["has_body"] and plain.pose["colliding_pairs"] == []
    assert "leg_interference" not in plain.pose["violations"]


def test_zero_diameters_are_nominal_tubes():
    from hexaload.explorer.mechanism_view import NOMINAL_DIAMETER_FRACTION
    from hexaload.explorer.state import default_values, evaluate_view

    view = evaluate_view(default_values())
    st = view.state
    pts = np.vstack([st.base_joints_mm, st.platform_joints_mm, st.specimen_point_mm, st.position_mm])
    nominal = NOMINAL_DIAMETER_FRACTION * float(np.ptp(pts, axis=0).max())
    bodies = [t for t in view.mechanism_figure["data"] if isinstance(t.get("meta"), dict) and "body" in t["meta"]]
    assert len(bodies) == 13
    for t in bodies:
        assert t["meta"]["diameter_mm"] == 0.0 and t["meta"]["drawn_diameter_mm"] == pytest.approx(nominal, rel=1e-12)
        assert "a line in the model" in t["hovertext"]
    # a set diameter is drawn as it is
    view = evaluate_view(default_values(None, _fat_rig()), _fat_rig())
    drawn = {t["meta"]["body"]: t["meta"]["drawn_diameter_mm"] for t in view.mechanism_figure["data"]
             if isinstance(t.get("meta"), dict) and "body" in t["meta"]}
    assert drawn["leg1/barrel"] == 160.0 and drawn["leg4/rod"] == 70.0 and drawn["loading_rod"] == 80.0


def test_capsule_mesh_is_the_capsule():
    from collections import Counter

    from hexaload.explorer.mechanism_view import capsule_mesh
    from hexaload.model.bodies import point_segment_distance

    rng = np.random.default_rng(7)
    for _ in range(20):
        a, b = rng.normal(0, 300, 3), rng.normal(0, 300, 3)
        r = float(rng.uniform(1, 90))
        v, f = capsule_mesh(a, b, r)
        assert np.allclose(point_segment_distance(v, a, b), r, rtol=0, atol=1e-9 * (1 + r))
        edges = Counter((int(x), int(y)) for t in f for x, y in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])))
        assert max(edges.values()) == 1 and all(edges[(y, x)] == 1 for x, y in edges)  # closed, consistently oriented
        assert len(v) - len(edges) // 2 + len(f) == 2  # a sphere's Euler characteristic
        p0, p1, p2 = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        volume = float(np.einsum("ij,ij->i", p0, np.cross(p1, p2)).sum()) / 6.0
        exact = np.pi * r * r * float(np.linalg.norm(b - a)) + 4.0 / 3.0 * np.pi * r**3
        assert 0.95 * exact < volume < exact  # outward (positive), inscribed (below the capsule's)


def test_closest_points_are_at_the_models_segment_distance():
    from hexaload.explorer.mechanism_view import closest_points
    from hexaload.model.bodies import point_segment_distance, segment_distance

    rng = np.random.default_rng(11)
    cases = [tuple(rng.normal(0, 100, (4, 3))) for _ in range(300)]
    for _ in range(100):  # parallel and nearly parallel segments
        p1, d = rng.normal(0, 100, 3), rng.normal(0, 1, 3)
        off = rng.normal(0, 30, 3)
        cases.append((p1, p1 + 200 * d, p1 + off + rng.uniform(-100, 100) * d,
                      p1 + off + rng.uniform(-100, 300) * (d + rng.normal(0, 1e-9, 3))))
    cases.append((np.zeros(3), np.zeros(3), np.ones(3), 2 * np.ones(3)))  # a point and a segment
    for p1, q1, p2, q2 in cases:
        x1, x2 = closest_points(p1, q1, p2, q2)
        want = float(segment_distance(p1, q1, p2, q2))
        assert float(np.linalg.norm(x1 - x2)) == pytest.approx(want, rel=1e-12, abs=1e-9)
        assert float(point_segment_distance(x1, p1, q1)) < 1e-9 and float(point_segment_distance(x2, p2, q2)) < 1e-9


def test_no_home_pose_and_no_room_for_the_rod_are_shown_not_raised():
    import plotly.graph_objects as go

    from hexaload.explorer.state import default_values, evaluate_view
    from hexaload.model import Rig

    rig = Rig(base_radius=1000.0)  # r/R 0.5, stroke 50: the home legs are shorter than the joints' offset
    view = evaluate_view(dict(default_values(None, rig), radius_ratio="0.5", stroke="50"), rig)
    assert view.indices["wsi_limit"] == "no_home_pose" and np.isnan(view.indices["min_leg_clearance_mm"])
    assert any("no home pose" in n for n in view.notes)
    assert np.isnan(view.pose["min_clearance_mm"]) and view.pose["min_clearance_pair"] is None
    fig = view.mechanism_figure
    go.Figure(fig)
    assert not [t for t in fig["data"] if t["type"] == "mesh3d"]  # no pose: no bodies drawn
    rig = _fat_rig(barrel_length=460.0)  # l_min = 450 mm
    view = evaluate_view(default_values(None, rig), rig)
    assert view.indices["wsi_limit"] == "barrel_too_long" and view.pose["violations"] == ["bodies_fit"]
    assert any("barrel_length 460 mm is not shorter than l_min 450 mm" in n for n in view.notes)
