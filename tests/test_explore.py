"""rbh explore: the page's model is rbh's, and in a real browser its numbers follow the sliders.

The browser test drives the system Chromium (Debian package ``chromium``; ``.ci/run`` installs it)
with Playwright's Python API; Playwright's own browsers are never downloaded.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

import rbh
from rbh.explore import explore_data, layer_coefficients

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.mark.parametrize("law", ["paper", "equivalent-viscous", "hysteretic"])
@pytest.mark.parametrize("t_mm", [1.0, 2.0, 3.5])
def test_layer_law_of_the_page_is_rbh_s(law, t_mm):
    m = rbh.load_machine("paper", {"support.damping": law, "support.thickness": f"{t_mm} mm"})
    K, C = np.asarray(m.system().K(0.0)).reshape(4, 4), np.asarray(m.system().C(0.0)).reshape(4, 4)
    k, c = layer_coefficients(60e6, 0.49, 0.12, 5.408e-3, t_mm * 1e-3, law, "outer", 140.0, 115.0)
    kb = 1.0833e8
    assert K[3, 3] - kb == pytest.approx(k, rel=1e-12)
    assert C[3, 3] - 4926.0 == pytest.approx(c, rel=1e-12, abs=1e-9)


def test_refuses_what_the_page_cannot_evaluate(cli, tmp_path):
    r = cli("explore", "bushing", "--out", "x.html")
    assert r.returncode == 2 and "shear-pad" in r.stderr and not (tmp_path / "x.html").exists()
    r = cli("explore", "paper_extended", "--out", "x.html")
    assert r.returncode == 2 and "model.dofs" in r.stderr


def _chromium() -> str:
    path = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
    if path is None:
        pytest.skip("system Chromium not installed (apt-get install chromium; .ci/run installs it)")
    return path


def _modal_cli(cli, *sets):
    args = ["modal", "paper", "--json"]
    for s in sets:
        args += ["--set", s]
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    return [m["f_n_hz"] for m in json.loads(r.stdout)["modes"]]


@pytest.mark.parametrize("law", ["paper", "hysteretic"])
def test_browser_thickness_slider_gives_rbh_modal(cli, tmp_path, law):
    """Moving the thickness slider: the displayed f_1 and mode table equal ``rbh modal`` at that thickness.

    Tolerance: the page prints f_n to 4 decimals (compared exactly with rbh's value rounded the same
    way) and keeps the full value in ``data-value`` (compared to 1e-7 relative: Aberth roots of the
    characteristic polynomial against LAPACK's eigenvalues of the state matrix).
    """
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is in the test extra")
    chromium = _chromium()
    page_file = tmp_path / "explore.html"
    r = cli("explore", "paper", "--out", page_file, "--set", f"support.damping={law}")
    assert r.returncode == 0, r.stderr
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            tempfile.mkdtemp(dir=tmp_path), executable_path=chromium, headless=True, args=CHROMIUM_ARGS
        )
        try:
            page = ctx.new_page()
            page.set_viewport_size({"width": 1300, "height": 900})
            errors, requests = [], []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda req: requests.append(req.url))
            page.goto(page_file.as_uri())
            page.wait_for_function("document.body.dataset.updates >= 1")
            base = _modal_cli(cli, f"support.damping={law}")
            assert float(page.get_attribute("#f1", "data-value")) == pytest.approx(base[0], rel=1e-7)
            # move the slider: 100 steps of 0.01 mm to the right, as a user with the keyboard
            page.focus("#thickness")
            for _ in range(100):
                page.keyboard.press("ArrowRight")
            t_mm = page.inner_text("#thickness_val")
            assert t_mm == "3.00"
            ref = _modal_cli(cli, f"support.damping={law}", f'support.thickness="{t_mm} mm"')
            assert page.inner_text("#f1") == f"{ref[0]:.4f}"
            assert float(page.get_attribute("#f1", "data-value")) == pytest.approx(ref[0], rel=1e-7)
            shown = [
                float(x)
                for x in page.eval_on_selector_all(
                    "#modes tbody td[data-value]", "els => els.map(e => e.dataset.value)"
                )
            ]
            np.testing.assert_allclose(shown, ref, rtol=1e-7)
            assert ref[0] < base[0]  # a thicker layer is softer
            # the running speed onto the first mode: the separation margin turns red
            page.fill("#speed", str(round(60 * ref[0], -1)))
            assert "TOO CLOSE" in page.inner_text("#sep")
            page.screenshot(path=str(tmp_path / f"explore-{law}.png"))
            assert errors == []
            assert all(u.startswith(("file:", "data:", "about:")) for u in requests), requests
        finally:
            ctx.close()
    assert (tmp_path / f"explore-{law}.png").stat().st_size > 10_000
    print(f"screenshot: {tmp_path / f'explore-{law}.png'}")


def test_page_embeds_its_script_and_data(tmp_path):
    data = explore_data(rbh.load_machine("paper"))
    from rbh.explore import render_page

    page = render_page(data)
    assert "<script src" not in page and "http://" not in page and "https://" not in page
    assert json.dumps(data["layer"])[:20] in page


def test_browser_coupled_bearing_modes(cli, tmp_path, paper_toml):
    """A bearing with cross stiffness couples x and y: the page solves the full 4-DOF problem."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is in the test extra")
    chromium = _chromium()
    text = paper_toml.read_text().replace(
        'k = "1.0833e8 N/m"', 'kx = "1.0833e8 N/m"\nky = "1.5e8 N/m"\nkxy = "2e7 N/m"\nkyx = "2e7 N/m"'
    )
    config = tmp_path / "cross.toml"
    config.write_text(text)
    r = cli("explore", config, "--out", tmp_path / "cross.html")
    assert r.returncode == 0, r.stderr
    r = cli("modal", config, "--json")
    ref = [m["f_n_hz"] for m in json.loads(r.stdout)["modes"]]
    assert len({round(f, 3) for f in ref}) == 4  # no repeated pair: the coupling is real
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            tempfile.mkdtemp(dir=tmp_path), executable_path=chromium, headless=True, args=CHROMIUM_ARGS
        )
        try:
            page = ctx.new_page()
            page.goto((tmp_path / "cross.html").as_uri())
            page.wait_for_function("document.body.dataset.updates >= 1")
            shown = [
                float(x)
                for x in page.eval_on_selector_all(
                    "#modes tbody td[data-value]", "els => els.map(e => e.dataset.value)"
                )
            ]
            dirs = page.eval_on_selector_all("#modes tbody tr td:last-child", "els => els.map(e => e.textContent)")
        finally:
            ctx.close()
    np.testing.assert_allclose(shown, ref, rtol=1e-7)
    assert dirs == ["xy"] * 4
