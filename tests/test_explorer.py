"""``hexaload explore`` in a real browser: started as a subprocess on a free 127.0.0.1 port, ended
by its pid; a gene changed in the page gives the indices of ``hexaload evaluate --json``; a bad
value gives a message in the page; a click on a front point loads that design. The response to
a gene change (model + redraw) is measured and written to ``latency.json`` (reported, not
asserted). Plus the explorer's input parsing without a browser."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from tests.conftest import PageWatch, chromium_context, run_cli

GENES = ("rod_length", "theta_platform", "theta_base", "radius_ratio", "stroke")
STARTUP_TIMEOUT_S = 90.0


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_listening(port: int, proc: subprocess.Popen, timeout: float) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise AssertionError(f"hexaload explore exited with {proc.returncode}: {proc.stderr.read() if proc.stderr else ''}")
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.settimeout(0.5)
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.25)
    raise AssertionError(f"hexaload explore did not listen on 127.0.0.1:{port} within {timeout:g} s")


def _stop_server(proc: subprocess.Popen) -> None:
    """End the server this test started, by its process id: SIGTERM, then SIGKILL after 15 s."""
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)


@pytest.fixture(scope="module")
def explorer(quick_study, tmp_path_factory):
    """``hexaload explore --run QUICK_STUDY`` on a free port; ended by its pid afterwards."""
    pytest.importorskip("dash")
    port = _free_port()
    log = tmp_path_factory.mktemp("explorer") / "server.log"
    with open(log, "w", encoding="utf-8") as fh:
        proc = subprocess.Popen(
            [sys.executable, "-m", "hexaload.cli", "explore", "--port", str(port), "--no-browser", "--run", str(quick_study)],
            stdout=fh, stderr=subprocess.STDOUT, text=True, cwd=log.parent,
        )
    try:
        _wait_listening(port, proc, STARTUP_TIMEOUT_S)
        yield f"http://127.0.0.1:{port}/", proc, log
    finally:
        _stop_server(proc)


@pytest.fixture(scope="module")
def explorer_page(explorer, tmp_path_factory):
    sync_api = pytest.importorskip("playwright.sync_api")
    url, _, _ = explorer
    shots = tmp_path_factory.mktemp("explorer-shots")
    with sync_api.sync_playwright() as pw:
        ctx = chromium_context(pw, tmp_path_factory.mktemp("chromium-profile"), width=1500, height=1000)
        try:
            page = ctx.new_page()
            watch = PageWatch(page, url)
            page.goto(url)
            page.wait_for_selector("#hx-wsi", timeout=60_000)
            page.wait_for_selector("#hx-mechanism .js-plotly-plot", timeout=60_000)
            yield page, watch, shots
        finally:
            ctx.close()


def _evaluate_json(design: str, cwd) -> dict:
    proc = run_cli("evaluate", "--design", design, "--json", cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


_UPDATED = """(want) => {
    const p = document.getElementById('hx-evaluated');
    const g = document.querySelector('#hx-mechanism .js-plotly-plot');
    return !!p && p.dataset.design === want && !!g && !!g.layout && !!g.layout.meta && g.layout.meta.design === want;
}"""


def _set_field(page, name: str, text: str) -> None:
    box = page.locator(f"#in-{name}")
    box.fill(text)
    box.press("Enter")


def test_a_gene_change_shows_the_indices_of_hexaload_evaluate(explorer_page, tmp_path):
    page, watch, shots = explorer_page
    timings = []
    for rod in ("350", "365", "380"):
        want = f"{rod},25,25,0.9,350"
        box = page.locator("#in-rod_length")
        box.fill(rod)
        t0 = time.perf_counter()
        box.press("Enter")
        page.wait_for_function(_UPDATED, arg=want, timeout=30_000)
        timings.append(time.perf_counter() - t0)
        ref = _evaluate_json(want, tmp_path)
        for card, key, fmt in (("hx-wsi", "wsi_deg", "{:.3f}°"), ("hx-gsi", "gsi_kn_per_um", "{:.4f} kN/µm"), ("hx-gli", "gli", "{:.4f}")):
            assert page.inner_text(f"#{card}") == fmt.format(ref[key])
            assert float(page.get_attribute(f"#{card}", "data-value")) == ref[key]
        assert page.inner_text("#hx-limit") == ref["wsi_limit"]["constraint"].replace("_", " ")
    page.screenshot(path=str(shots / "explorer.png"), full_page=True)
    record = {"what": "Enter in the rod_length field until the indices and the mechanism figure show the new design",
              "seconds": timings, "median_s": sorted(timings)[len(timings) // 2]}
    (shots / "latency.json").write_text(json.dumps(record, indent=2), encoding="utf-8")
    print(f"\nexplorer response to a gene change: {', '.join(f'{t:.3f}' for t in timings)} s (goal <= 0.5 s)")
    assert watch.external == [], watch.external
    assert watch.errors == []


def test_a_bad_value_shows_a_message_in_the_page(explorer_page):
    page, watch, shots = explorer_page
    _set_field(page, "rod_length", "abc")
    page.wait_for_selector("#hx-error", timeout=15_000)
    text = page.inner_text("#hx-error")
    assert "rod_length" in text and "> 0 mm" in text and "'abc'" in text
    assert page.get_attribute("#hx-indices", "class") == "hx-stale"
    _set_field(page, "rod_length", "-900")
    page.wait_for_function("() => { const e = document.getElementById('hx-error'); return !!e && e.innerText.includes('-900.0'); }",
                           timeout=15_000)
    _set_field(page, "base_radius", "-5")
    page.wait_for_function("() => document.getElementById('hx-error').innerText.includes('base_radius')", timeout=15_000)
    page.screenshot(path=str(shots / "explorer-error.png"), full_page=True)
    _set_field(page, "base_radius", "600")
    _set_field(page, "rod_length", "300")
    page.wait_for_function(_UPDATED, arg="300,25,25,0.9,350", timeout=30_000)
    assert page.locator("#hx-error").count() == 0
    assert watch.errors == []


def test_clicking_a_front_point_loads_that_design(explorer_page, quick_study):
    page, watch, _ = explorer_page
    rows = []
    for scheme in ("unweighted", "gsi", "wsi", "gli"):
        with open(quick_study / "06_optimisation" / scheme / "front.csv", encoding="utf-8", newline="") as fh:
            rows += [",".join(f"{float(r[g]):.6g}" for g in GENES) for r in csv.DictReader(fh)]
    points = page.locator("#hx-front .scatterlayer .trace .points path")
    assert points.count() == 3 * len(rows)  # three projections of every front point
    target = points.nth(5)
    target.scroll_into_view_if_needed()
    box = target.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.wait_for_timeout(300)  # plotly finds the hovered point on the next frame
    page.mouse.down()
    page.mouse.up()
    page.wait_for_function("(start) => document.getElementById('hx-evaluated').dataset.design !== start",
                           arg="300,25,25,0.9,350", timeout=30_000)
    loaded = page.get_attribute("#hx-evaluated", "data-design")
    assert loaded in rows
    assert page.input_value("#in-rod_length") == loaded.split(",")[0]
    assert watch.errors == []


def test_explore_without_dash_names_the_extra(tmp_path):
    code = ("import sys; sys.modules['dash'] = None\n"
            "from hexaload.cli.main import main\n"
            "sys.exit(main(['explore', '--no-browser']))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2
    assert 'pip install "hexaload[explore]"' in proc.stderr
    assert "Traceback" not in proc.stderr


def test_parse_inputs_names_parameter_range_and_value():
    from hexaload.explorer.state import default_values, parse_inputs

    values = dict(default_values(), theta_base="130", u_joint_max="x", psi_deg="70", rating_N="-1")
    with pytest.raises(ValueError) as err:
        parse_inputs(values)
    msg = str(err.value)
    assert "theta_base must be a number in (0, 120) deg, got 130.0" in msg
    assert "u_joint_max: a number is expected, got the string 'x'" in msg
    assert "psi_deg must be a number in [0, 60] deg, got 70.0" in msg
    assert "rating_N must be a finite number > 0 N, got -1.0" in msg


def test_evaluate_view_is_the_full_model():
    import numpy as np

    from hexaload.explorer.state import default_values, evaluate_view
    from hexaload.model import Design, Rig, compute_indices

    values = dict(default_values(Design.from_name("paper-optimum")), dead_length="120", rating_N="2000")
    view = evaluate_view(values)
    ref = compute_indices(Design.from_name("paper-optimum").to_array(), Rig(dead_length=120.0))
    assert view.indices["wsi_deg"] == float(ref.wsi_deg)
    assert view.indices["gsi_kn_per_um"] == float(ref.gsi_kn_per_um)
    assert view.indices["gli"] == float(ref.gli)
    assert view.pose["senses"] == ["push"]
    over = [i for i in range(6) if abs(view.pose["leg_forces_N"]["push"][i]) > 2000]
    assert [i for i, f in enumerate(view.pose["leg_flags"]) if "over rating" in f] == over
    assert np.all(np.isfinite(view.pose["leg_lengths_mm"]))


def test_explore_on_a_port_in_use_is_refused(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        proc = run_cli("explore", "--port", port, "--no-browser", cwd=tmp_path)
    assert proc.returncode == 2
    assert f"port {port} on 127.0.0.1 is in use" in proc.stderr
    assert "Traceback" not in proc.stderr
