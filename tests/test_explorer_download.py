"""The explorer's glTF download (issue 21), in a real browser and without one.

``hexaload explore --rig SIZED.toml`` runs as a subprocess on a free 127.0.0.1 port and is ended by
its pid. In the page a gene and the pose are changed; a click on "Download glTF (.glb)" is caught
with playwright's ``expect_download``; the saved file, loaded with trimesh, is a scene of the
export layer's named parts whose every node frame is that of :func:`hexaload.export.cad_parts` for
the same design, rig and pose (1e-6 mm), and whose joint centres are those the page's mechanism
figure draws. A bad field or a design the export cannot draw gives an in-page message and no file;
an explorer without trimesh says so in the page. No console error, no request outside 127.0.0.1.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

from tests.conftest import PageWatch, chromium_context
from tests.test_explorer import _free_port, _stop_server, _wait_listening
from tests.test_explorer_bodies import _SHOWS, _set

trimesh = pytest.importorskip("trimesh")

#: A rig with leg bodies (the glTF draws its diameters; the loading rod's is nominal).
SIZED = {"barrel_diameter": 50.0, "bore_diameter": 30.0, "rod_diameter": 25.0, "moving_mass": 20.0}
#: The server evaluates the first view before it listens (see tests/test_explorer_bodies.py).
STARTUP_TIMEOUT_S = 300.0
GENES = ("rod_length", "theta_platform", "theta_base", "radius_ratio", "stroke")


def _sized_rig():
    from hexaload.model import Rig

    return Rig.from_mapping(SIZED)


def _start(folder, *python_prefix: str):
    """``hexaload explore --rig SIZED.toml`` on a free port (``python_prefix``: code run first)."""
    rig = folder / "sized.toml"
    rig.write_text(_sized_rig().to_toml(), encoding="utf-8")
    port = _free_port()
    if python_prefix:
        cmd = [sys.executable, "-c", "\n".join(python_prefix) + "\nimport sys\nfrom hexaload.cli.main import main\n"
               f"sys.exit(main(['explore', '--port', '{port}', '--no-browser', '--rig', {str(rig)!r}]))\n"]
    else:
        cmd = [sys.executable, "-m", "hexaload.cli", "explore", "--port", str(port), "--no-browser", "--rig", str(rig)]
    log = open(folder / "server.log", "w", encoding="utf-8")  # closed by _stop, after the server ends
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True, cwd=folder)
    return proc, port, log


def _stop(proc, log) -> None:
    try:
        _stop_server(proc)
    finally:
        log.close()


@pytest.fixture(scope="module")
def explorer_url(tmp_path_factory):
    pytest.importorskip("dash")
    proc, port, log = _start(tmp_path_factory.mktemp("explorer-download"))
    try:
        _wait_listening(port, proc, STARTUP_TIMEOUT_S)
        yield f"http://127.0.0.1:{port}/"
    finally:
        _stop(proc, log)


def _open(pw, url, tmp_path_factory):
    ctx = chromium_context(pw, tmp_path_factory.mktemp("chromium-profile"), width=1500, height=1000)
    page = ctx.new_page()
    watch = PageWatch(page, url)
    page.goto(url)
    page.wait_for_selector("#hx-wsi", timeout=60_000)
    page.wait_for_selector("#hx-mechanism .js-plotly-plot", timeout=60_000)
    page.wait_for_selector("#hx-download-button", timeout=60_000)
    return ctx, page, watch


@pytest.fixture(scope="module")
def pw():
    """One Playwright for the module (its sync API allows one at a time)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as playwright:
        yield playwright


@pytest.fixture(scope="module")
def page(explorer_url, pw, tmp_path_factory):
    shots = tmp_path_factory.mktemp("explorer-download-shots")
    ctx, page, watch = _open(pw, explorer_url, tmp_path_factory)
    downloads: list = []
    page.on("download", downloads.append)
    try:
        yield page, watch, shots, downloads
    finally:
        ctx.close()


#: The joint centres the mechanism figure draws: the base and platform rings (B_1..B_6, A_1..A_6).
_DRAWN_JOINTS = """() => {
    const g = document.querySelector('#hx-mechanism .js-plotly-plot');
    const ring = name => { const t = g.data.find(t => t.name === name);
                           return t.x.slice(0, 6).map((x, i) => [x, t.y[i], t.z[i]]); };
    return {B: ring('base'), A: ring('platform')};
}"""


def _node_matrix(scene, name: str) -> np.ndarray:
    return np.asarray(scene.graph.get(name)[0], dtype=float)


def _node_extras(scene, name: str) -> dict:
    parent = scene.graph.transforms.parents[name]
    return scene.graph.transforms.edge_data[(parent, name)]["metadata"]


def _show(page, genes: dict[str, str], phi: str, psi: str) -> str:
    """Type the genes and the pose; wait until the page (indices and mechanism) shows them."""
    for name, text in genes.items():
        _set(page, name, text)
    _set(page, "phi_deg", phi)
    _set(page, "psi_deg", psi)
    design = ",".join(page.input_value(f"#in-{g}") for g in GENES)
    page.wait_for_function(_SHOWS, arg={"design": design, "phi_deg": float(phi), "psi_deg": float(psi)}, timeout=60_000)
    return design


def test_the_download_button_is_in_sight_above_the_views(page):
    """The button sits above the views it exports, in the first screen of a 1500 x 1000 window
    (not at the end of the sidebar)."""
    page, watch, shots, _ = page
    box = page.evaluate("""() => {
        const r = e => document.querySelector(e).getBoundingClientRect();
        const b = r('#hx-download-button'), m = r('#hx-mechanism'), s = r('.hx-main');
        return {top: b.top + window.scrollY, bottom: b.bottom + window.scrollY, mech: m.top + window.scrollY,
                left: b.left, main_left: s.left, height: window.innerHeight};
    }""")
    assert box["bottom"] <= box["height"]
    assert box["top"] < box["mech"]
    assert box["left"] >= box["main_left"]  # in the page's main column, beside the sidebar
    page.screenshot(path=str(shots / "download_button.png"))
    assert watch.errors == [] and watch.external == []


def test_the_download_is_the_gltf_of_the_design_and_pose_shown(page, tmp_path):
    from hexaload.export import cad_parts, rig_pose
    from hexaload.model import Design

    page, watch, shots, downloads = page
    design_text = _show(page, {"rod_length": "365", "theta_base": "22.5"}, phi="40", psi="15")
    genes = [float(v) for v in design_text.split(",")]
    t0 = time.perf_counter()
    with page.expect_download(timeout=60_000) as info:
        page.click("#hx-download-button")
    download = info.value
    seconds = time.perf_counter() - t0
    assert download.failure() is None
    name = download.suggested_filename
    assert name == "rig_" + design_text.replace(",", "_") + "_phi40_psi15.glb"
    saved = tmp_path / name
    download.save_as(saved)
    page.wait_for_selector("#hx-download-note", timeout=30_000)
    assert page.get_attribute("#hx-download-note", "data-filename") == name
    page.screenshot(path=str(shots / "explorer-download.png"), full_page=True)
    print(f"\nglTF download: {saved.stat().st_size} bytes, click to file {seconds:.2f} s; screenshot {shots}")

    scene = trimesh.load(saved)
    assert isinstance(scene, trimesh.Scene)
    rp = rig_pose(Design.from_array(genes), _sized_rig(), pose=(40.0, 15.0))
    parts = cad_parts(rp)
    nodes = set(scene.graph.nodes_geometry)
    assert {"platform", "leg1/barrel"} <= nodes
    assert nodes == {p.name for p in parts}
    for part in parts:
        T = _node_matrix(scene, part.name)
        np.testing.assert_allclose(T[:3, 3], part.frame[:3, 3], rtol=0, atol=1e-6, err_msg=part.name)
        np.testing.assert_allclose(T[:3, :3], part.frame[:3, :3], rtol=0, atol=1e-12, err_msg=part.name)
        extras = _node_extras(scene, part.name)
        assert extras["diameter_mm"] == pytest.approx(2 * part.radius, abs=1e-12), part.name
        assert extras["nominal_diameter"] == part.nominal, part.name
    assert _node_extras(scene, "leg1/barrel")["diameter_mm"] == SIZED["barrel_diameter"]
    # the joint centres are those the page draws at this pose (the mechanism figure's rings)
    drawn = page.evaluate(_DRAWN_JOINTS)
    for i in range(6):
        np.testing.assert_allclose(_node_matrix(scene, f"leg{i + 1}/u_joint")[:3, 3], drawn["B"][i], rtol=0, atol=1e-6)
        np.testing.assert_allclose(_node_matrix(scene, f"leg{i + 1}/s_joint")[:3, 3], drawn["A"][i], rtol=0, atol=1e-6)
    meta = scene.metadata
    assert meta["design"] == Design.from_array(genes).model_dump()
    assert (meta["phi_deg"], meta["psi_deg"], meta["units"]) == (40.0, 15.0, "mm")
    assert meta["rig"]["barrel_diameter"] == SIZED["barrel_diameter"]
    assert meta["feasible"] == (page.get_attribute("#hx-pose-state", "data-feasible") == "true")
    assert watch.external == [], watch.external
    assert watch.errors == []


def test_a_bad_field_or_an_undrawable_design_gives_a_message_and_no_file(page):
    page, watch, shots, downloads = page
    before = len(downloads)
    _set(page, "stroke", "abc")
    page.wait_for_selector("#hx-error", timeout=30_000)
    page.click("#hx-download-button")
    page.wait_for_selector("#hx-download-error", timeout=30_000)
    text = page.inner_text("#hx-download-error")
    assert "No glTF" in text and "stroke" in text and "'abc'" in text
    # barrels as long as the shortest leg: the view says they do not fit, the export refuses
    _set(page, "stroke", "350")
    _set(page, "barrel_length", "2000")
    page.wait_for_function(_SHOWS, arg={"rig": {"barrel_length": 2000.0}}, timeout=60_000)
    page.click("#hx-download-button")
    page.wait_for_function("() => { const e = document.getElementById('hx-download-error');"
                           " return !!e && e.innerText.includes('barrel_length'); }", timeout=30_000)
    assert "l_min" in page.inner_text("#hx-download-error")
    page.screenshot(path=str(shots / "explorer-download-refused.png"), full_page=True)
    page.wait_for_timeout(500)
    assert len(downloads) == before
    # a field changed: the message was about other values and goes
    _set(page, "barrel_length", "")
    page.wait_for_function(_SHOWS, arg={"rig": {"barrel_length": None}}, timeout=60_000)
    assert page.locator("#hx-download-error").count() == 0
    assert watch.errors == []


def test_without_trimesh_the_page_says_what_to_install(pw, tmp_path_factory):
    pytest.importorskip("dash")
    folder = tmp_path_factory.mktemp("explorer-no-trimesh")
    proc, port, log = _start(folder, "import sys; sys.modules['trimesh'] = None")
    try:
        _wait_listening(port, proc, STARTUP_TIMEOUT_S)
        url = f"http://127.0.0.1:{port}/"
        ctx, page, watch = _open(pw, url, tmp_path_factory)
        try:
            downloads: list = []
            page.on("download", downloads.append)
            page.click("#hx-download-button")
            page.wait_for_selector("#hx-download-error", timeout=30_000)
            text = page.inner_text("#hx-download-error")
            assert "needs trimesh, which is not installed: pip install trimesh" in text
            assert page.inner_text("#hx-wsi") not in ("", "—")  # the rest of the page works
            page.screenshot(path=str(folder / "explorer-download-no-trimesh.png"), full_page=True)
            page.wait_for_timeout(500)
            assert downloads == []
            assert watch.errors == [] and watch.external == []
        finally:
            ctx.close()
    finally:
        _stop(proc, log)


# ---- without a browser --------------------------------------------------------------------------


def test_gltf_download_is_the_export_of_the_fields():
    from hexaload.explorer.download import gltf_download
    from hexaload.explorer.state import default_values, parse_inputs
    from hexaload.export import gltf_bytes, rig_pose
    from hexaload.model import Design

    rig = _sized_rig()
    values = dict(default_values(Design.from_name("paper-optimum"), rig), phi_deg="200", psi_deg="7.5")
    dl = gltf_download(values, rig)
    inp = parse_inputs(values, rig)
    rp = rig_pose(inp.design, inp.rig, pose=(200.0, 7.5))
    assert dl.content == gltf_bytes(rp)  # the export layer's bytes for the same design, rig and pose
    assert dl.filename.endswith("_phi200_psi7.5.glb")
    assert dl.filename == "rig_" + "_".join(f"{v:.6g}" for v in inp.design.to_array()) + "_phi200_psi7.5.glb"
    np.testing.assert_array_equal(dl.rig_pose.platform_joints, rp.platform_joints)
    assert dl.note.startswith(dl.filename) and "exported anyway" not in dl.note


def test_an_infeasible_pose_is_exported_with_a_note():
    from hexaload.explorer.download import gltf_download
    from hexaload.explorer.state import default_values, parse_inputs
    from hexaload.export import rig_pose

    values = dict(default_values(), phi_deg="0", psi_deg="45")  # far beyond the baseline's boundary
    inp = parse_inputs(values)
    rp = rig_pose(inp.design, inp.rig, pose=(0.0, 45.0))
    assert rp.violations  # the premise: this pose breaks a condition
    dl = gltf_download(values)
    assert dl.rig_pose.violations == rp.violations
    assert dl.note.endswith(f"The pose violates {', '.join(v.replace('_', ' ') for v in rp.violations)} (exported anyway).")
    assert trimesh.load(trimesh.util.wrap_as_stream(dl.content), file_type="glb").metadata["feasible"] is False


def test_gltf_download_without_trimesh_names_the_package(tmp_path):
    code = ("import sys; sys.modules['trimesh'] = None\n"
            "from hexaload.explorer.download import ExportUnavailable, gltf_download\n"
            "from hexaload.explorer.state import default_values\n"
            "try:\n    gltf_download(default_values())\n"
            "except ExportUnavailable as exc:\n    print(exc); sys.exit(3)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 3, proc.stderr
    assert proc.stdout.strip() == "the glTF download needs trimesh, which is not installed: pip install trimesh"
