"""`chiaro serve`'s page in Debian's Chromium, headless, driven by Playwright.

Opens the page on the lecture scene, toggles perspective correction and a
shadow filter, picks the light-depth view, hovers pixels, and checks that the
image and the readouts change; the screenshot is kept under
target/browser-artifacts/.

The server: CHIARO_SERVE_URL when set (.ci/run starts one), else this file
starts `CHIARO_BIN serve --port 0` (default target/release/chiaro).
"""

import os
import pathlib
import subprocess

import pytest
from playwright.sync_api import sync_playwright

ROOT = pathlib.Path(__file__).resolve().parents[4]
ARTIFACTS = ROOT / "target" / "browser-artifacts"
CHROMIUM = os.environ.get("CHIARO_CHROMIUM", "/usr/bin/chromium")


@pytest.fixture(scope="module")
def url():
    if os.environ.get("CHIARO_SERVE_URL"):
        yield os.environ["CHIARO_SERVE_URL"]
        return
    binary = os.environ.get("CHIARO_BIN", str(ROOT / "target" / "release" / "chiaro"))
    proc = subprocess.Popen([binary, "serve", "--port", "0", "--threads", "2"], stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert " at http://" in line, line
        yield line.rsplit(" at ", 1)[1].strip()
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@pytest.fixture(scope="module")
def page(url):
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1800, "height": 1000})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(url)
        page.wait_for_function("document.body.dataset.generation !== undefined", timeout=60000)
        wait_ready(page)
        yield page
        assert not errors, errors
        browser.close()


def generation(page):
    return int(page.evaluate("document.body.dataset.generation"))


def wait_ready(page):
    page.wait_for_function("document.getElementById('status').textContent === 'ready'", timeout=60000)


def change(page, action):
    """Runs `action` and waits until a newer render is shown."""
    before = generation(page)
    action()
    page.wait_for_function(f"Number(document.body.dataset.generation) > {before}", timeout=60000)
    wait_ready(page)


def pixels(page, img_id):
    """A checksum of the shown image's pixels and its size."""
    return page.evaluate(
        """(id) => {
            const img = document.getElementById(id);
            const c = document.createElement('canvas');
            c.width = img.naturalWidth; c.height = img.naturalHeight;
            const g = c.getContext('2d');
            g.drawImage(img, 0, 0);
            const d = g.getImageData(0, 0, c.width, c.height).data;
            let h = 0;
            for (let i = 0; i < d.length; i++) h = (h * 31 + d[i]) >>> 0;
            return [h, c.width, c.height];
        }""",
        img_id,
    )


def hover(page, img_id, x, y):
    """Moves the mouse over pixel (x, y) of an image and waits for its readout."""
    box = page.locator(f"#{img_id}").bounding_box()
    w, h = page.evaluate(f"[document.getElementById('{img_id}').naturalWidth, document.getElementById('{img_id}').naturalHeight]")
    page.mouse.move(box["x"] + (x + 0.5) * box["width"] / w, box["y"] + (y + 0.5) * box["height"] / h, steps=3)
    g = generation(page)
    page.wait_for_function(
        f"document.getElementById('ro-xy').textContent === '({x}, {y})'"
        f" && document.getElementById('readout').dataset.generation === '{g}'",
        timeout=20000,
    )
    cells = ["ro-object", "ro-uv", "ro-depth", "ro-normal", "ro-light-depth", "ro-stored-depth", "ro-lit"]
    return {c: page.locator(f"#{c}").text_content() for c in cells}


def test_the_page_shows_the_switches_views_and_readouts(page):
    color0 = pixels(page, "color-img")
    assert color0[1:] == [640, 480]
    assert page.locator("#render-ms").text_content() not in ("", "–")

    # Perspective correction off: the floor's uv grid bends (the lecture's artifact).
    floor = hover(page, "color-img", 320, 420)
    assert floor["ro-object"] == "0: floor", floor
    change(page, lambda: page.uncheck("#perspective_correct"))
    color1 = pixels(page, "color-img")
    assert color1 != color0
    affine_floor = hover(page, "color-img", 320, 420)
    assert affine_floor["ro-uv"] != floor["ro-uv"], (floor, affine_floor)

    # A shadow filter: PCF-soft softens the penumbrae.
    change(page, lambda: page.select_option("#shadow_type", "pcf-soft"))
    color2 = pixels(page, "color-img")
    assert color2 != color1

    # The sun's depth map (light K = 0): its own size, not the frame's.
    change(page, lambda: page.select_option("#view", "light_depth"))
    view = pixels(page, "view-img")
    assert view[1:] == [1024, 1024], view
    assert "light_depth" in page.locator("#view-caption").text_content()
    change(page, lambda: page.select_option("#light-k", "1"))
    spot = pixels(page, "view-img")
    assert spot[1:] == [512, 512] and spot != view

    # Hover: a lit floor pixel and one in the cube's shadow read differently.
    readouts = [hover(page, "color-img", x, y) for (x, y) in [(100, 450), (330, 330), (560, 300)]]
    for r in readouts:
        assert r["ro-uv"] != "–" and r["ro-depth"] != "–" and r["ro-light-depth"] != "–", r
    assert len({r["ro-depth"] for r in readouts}) == 3, readouts
    assert len({r["ro-light-depth"] for r in readouts}) == 3, readouts
    # The texel the last surface pixel is compared with is marked on the depth map.
    hover(page, "color-img", 330, 330)
    assert page.locator("#texel-marker").is_visible()
    sky = hover(page, "color-img", 3, 3)
    assert sky["ro-object"] == "background" and sky["ro-uv"] == "–", sky

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "serve-page.png"), full_page=True)
