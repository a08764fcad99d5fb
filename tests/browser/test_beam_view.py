"""The 3D view as a reader sees it (issue 28, item 3): viser's panel never over the beam, folded or
opened, and its labels whole and clear of the panel, at a phone's, a laptop's and a wide width.

The beam is found by its colour in the canvas (tests/browser/test_stumbles.py: with the panel
hidden for the moment, what is under it); the labels (drawn in WebGL, not in the DOM) by
projecting their scene positions with the camera app.beam3d sets (a pinhole camera with viser's
vertical field of view), checked first against the beam as drawn; their size from the text in
viser's label font (12 px).
"""
from __future__ import annotations

import io
import time

import numpy as np
import pytest

from app.beam3d import CAMERA_FOV_DEG, CAMERA_LOOK_AT, CAMERA_POSITION, LABELS
from pages import open_page, wait_for
from test_stumbles import CLOSE_NOTICE, PANEL_JS, _beam_pixels, _without_panel

try:
    from selenium.webdriver.common.by import By
except ImportError:  # the browser_installed fixture fails with a clear message
    By = None

FOLDER = "animation and overlay"
#: viser's label font (its label/GlyphAtlas.ts: the DOM's font stack at 12 px a line)
LABEL_FONT = ('12px -apple-system, BlinkMacSystemFont, "Segoe UI", "Roboto", "Helvetica Neue", Arial, '
              'sans-serif')
WIDTH_JS = "var c = document.createElement('canvas').getContext('2d'); c.font = arguments[0];" \
           "return arguments[1].map(function (t) { return c.measureText(t).width; });"
LINE, PAD = 12 * 1.2, 0.2 * 12 * 1.2  #: a label's line height and its background's padding (px)


def project(points, width: float, height: float) -> np.ndarray:
    """(n, 2) canvas pixels of scene points seen by app.beam3d's camera (up +z)."""
    pos, look = np.asarray(CAMERA_POSITION, float), np.asarray(CAMERA_LOOK_AT, float)
    f = (look - pos) / np.linalg.norm(look - pos)
    r = np.cross(f, (0.0, 0.0, 1.0))
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.atleast_2d(np.asarray(points, float)) - pos
    scale = height / 2 / np.tan(np.radians(CAMERA_FOV_DEG) / 2)
    return np.column_stack([width / 2 + (d @ r) / (d @ f) * scale, height / 2 - (d @ u) / (d @ f) * scale])


def _beam_box(png: bytes, size: dict) -> tuple[float, float, int]:
    """(left, right, pixels) of the beam's blue (app.beam3d.BEAM_COLOUR, darker where the light
    falls obliquely) right of the hinge (the flow arrows, also blue, are left of it), in CSS px."""
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    sx = img.shape[1] / size["width"]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    hinge = project([(0.0, 0.0, 0.0)], size["width"], size["height"])[0, 0]
    _, x = np.nonzero((b - r > 80) & (b - g > 40))
    x = x[x / sx > hinge + 3] / sx
    return (float(x.min()), float(x.max()), int(x.size)) if x.size else (np.nan, np.nan, 0)


def _overlap(a, b) -> bool:
    return min(a["x1"], b["x1"]) > max(a["x0"], b["x0"]) and min(a["y1"], b["y1"]) > max(a["y0"], b["y0"])


def _opened(d) -> bool:
    """Whether the panel's folder is open (its play / pause button shown)."""
    return any(b.is_displayed() for b in d.find_elements(
        By.XPATH, "//button[normalize-space(.)='Pause' or normalize-space(.)='Play']"))


def _folder(d, opened: bool):
    """Open or close the panel's folder; the panel's rectangle once it has its new height."""
    before = d.execute_script(PANEL_JS)
    d.find_element(By.XPATH, f"//*[text()='{FOLDER}']").click()
    wait_for(lambda: (lambda p: p and (p["y0"] < before["y0"] - 20 if opened else p["y0"] > before["y0"] + 20))(
        d.execute_script(PANEL_JS)), f"the folder {'opened' if opened else 'closed'}", timeout=60)
    last = [None]

    def steady():  # its height animates: the same rectangle twice, 0.3 s apart
        now = d.execute_script(PANEL_JS)
        same, last[0] = now == last[0], now
        if not same:
            time.sleep(0.3)
        return now if same else None
    return wait_for(steady, "the panel at rest", timeout=60)


@pytest.fixture(scope="module")
def view(page_server, browsers):
    d = browsers.take()
    d.set_window_size(1600, 1400)
    open_page(d, page_server + "/")
    yield d
    d.switch_to.default_content()
    browsers.give(d)


@pytest.mark.parametrize("width", [390, 1280, 1920])
def test_the_panel_never_covers_the_beam_and_the_labels_are_whole(view, width, artifacts):
    d = view
    d.switch_to.default_content()
    d.set_window_size(width, 1400)
    wait_for(lambda: d.execute_script("return innerWidth;") == width, f"the window at {width} px")
    frame = d.find_element(By.ID, "beam-frame")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", frame)
    d.switch_to.frame(frame)
    wait_for(lambda: d.execute_script(PANEL_JS), "viser's panel with the beam's label")
    wait_for(lambda: d.execute_script(CLOSE_NOTICE) == 0, "the software-WebGL notice closed", timeout=60)
    if _opened(d):  # left open by an earlier test that failed
        _folder(d, False)
    canvas = d.find_element(By.TAG_NAME, "canvas")
    size = wait_for(lambda: (lambda s: s if s["width"] == d.execute_script("return innerWidth;") else None)(
        canvas.size), "the canvas at the frame's width", timeout=60)
    widths = d.execute_script(WIDTH_JS, LABEL_FONT, [t for _, t, _ in LABELS])
    anchors = project([p for _, _, p in LABELS], size["width"], size["height"])
    labels = [{"text": t, "x0": a[0], "y0": a[1], "x1": a[0] + w + PAD, "y1": a[1] + LINE + PAD}
              for (_, t, _), a, w in zip(LABELS, anchors, widths)]
    u = np.linspace(0.0, 1.0, 41)  # the beam's envelope: any deflection up to the default amplitude
    env = project([(x, y, z) for x in u for y in (-0.15, 0.15) for z in (-0.06, 0.06)], size["width"], size["height"])
    for opened in (False, True):
        panel = _folder(d, True) if opened else d.execute_script(PANEL_JS)
        png = wait_for(lambda: (lambda p: p if _beam_box(p, size)[2] > 400 else None)(_without_panel(d, canvas)),
                       "the beam drawn")
        left, right, _ = _beam_box(png, size)
        free, blue = _beam_pixels(png, size, panel)
        # the projection is the camera the view uses: the beam as drawn within its envelope
        assert env[:, 0].min() - 4 <= left and right <= env[:, 0].max() + 4, (left, right, env[:, 0])
        assert right - left > 0.8 * (project([(1, 0, 0)], size["width"], size["height"])[0, 0]
                                     - project([(0, 0, 0)], size["width"], size["height"])[0, 0])
        beam = {"x0": env[:, 0].min(), "x1": env[:, 0].max(), "y0": env[:, 1].min(), "y1": env[:, 1].max()}
        state = "opened" if opened else "folded"
        assert not _overlap(beam, panel), (width, state, beam, panel)  # the beam's whole envelope
        assert free == blue, (width, state, free, blue)  # not one pixel of the beam under the panel
        for lab in labels:
            assert lab["x0"] >= 0 and lab["x1"] <= size["width"] and lab["y0"] >= 0 and lab["y1"] <= size["height"], \
                (width, lab)  # whole: not cut by the view's edges ("w Uₑ" at 1920 px)
            assert not _overlap(lab, panel), (width, state, lab, panel)  # not under the panel
    d.switch_to.default_content()
    frame.screenshot(str(artifacts / f"beam-{width}-opened.png"))
    d.switch_to.frame(frame)
    _folder(d, False)
    d.switch_to.default_content()
    assert not _overlap(labels[0], labels[1]), labels
