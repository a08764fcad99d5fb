"""Retake the dashboard's screenshots of the docs: the page (docs/screenshot.png, the README's)
and each card (docs/cards/<card>.png, docs/dashboard.md's).

    python docs/screenshots.py

Starts `python -m app` on free loopback ports with a fresh cache (bench/_serve.py) and drives a
headless Chromium (Debian's `chromium` and `chromium-driver`, as the browser tests) at 1600 px:
case 3 at (0.85, 5) for the page and the study's cards, then a fin (mu = 0.5, phi = -1) for the
end body card and a saturated run (2 c_cr, S = 0.1) for the simulate card; the design card after
a search at its default speed, the units card opened.  The 3D view's
software-WebGL notice (a browser without a GPU) is closed before the shots.
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path[:0] = [str(ROOT / "bench"), str(ROOT / "tests"), str(ROOT / "tests" / "browser")]
from _serve import App  # noqa: E402
from pages import open_page, text, wait_for  # noqa: E402
from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402

WIDTH = 1600
PAGE_HEIGHT = 714  #: the README's shot: the header, the controls and the first row of cards
HOME = "/?case=3&gamma=0.85&u_e=5"
FIN = "/?case=3&gamma=0.55&u_e=3&mu=0.5&phi=-1"
SIMULATE = HOME + "&c_ratio=2&limit=0.1"
CARDS = ("map", "argand", "beam", "inspector", "metrics", "propulsion", "stability", "design", "units")
#: viser's notice that it draws without a GPU, closed (in the 3D view's frame); the notices left
CLOSE_NOTICE = """
var b = document.querySelector('.mantine-Notification-root .mantine-Notification-closeButton, .mantine-Notification-root button');
if (b) { b.click(); }
return document.querySelectorAll('.mantine-Notification-root').length;"""


def browser(height: int):
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", f"--window-size={WIDTH},{height}",
                 f"--user-data-dir={tempfile.mkdtemp(prefix='chromium-shots-')}"):
        opts.add_argument(flag)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)


def beam_drawn(d) -> None:
    """Wait for the 3D view's frame to draw the beam, and close its software-WebGL notice."""
    frame = d.find_element(By.CSS_SELECTOR, ".area-beam iframe")
    d.switch_to.frame(frame)
    try:
        wait_for(lambda: d.execute_script(CLOSE_NOTICE) == 0 and d.execute_script(
            "return document.querySelectorAll('canvas').length") > 0, "the 3D view", timeout=120)
    finally:
        d.switch_to.default_content()
    time.sleep(2.0)  # a few frames of the animation


def shoot(d, card: str, name: str | None = None) -> None:
    el = d.find_element(By.CSS_SELECTOR, f".area-{card}")
    d.execute_script("arguments[0].scrollIntoView({block: 'start'});", el)
    time.sleep(0.5)
    out = DOCS / "cards" / f"{name or card}.png"
    el.screenshot(str(out))
    print(f"wrote {out.relative_to(ROOT)}")


def main() -> int:
    (DOCS / "cards").mkdir(exist_ok=True)
    with App() as app:
        d = browser(PAGE_HEIGHT)
        try:
            open_page(d, app.base + HOME)
            beam_drawn(d)
            d.save_screenshot(str(DOCS / "screenshot.png"))
            print("wrote docs/screenshot.png")
            d.set_window_size(WIDTH, 2400)
            d.find_element(By.ID, "units-summary").click()
            wait_for(lambda: "U" in text(d, "units-point"), "the units card's table")
            d.find_element(By.ID, "design-run").click()  # the design search at its default u_e
            wait_for(lambda: d.execute_script("return document.querySelectorAll('#design-table tr').length") > 2,
                     "the design search's candidates", timeout=300)
            for card in CARDS:
                shoot(d, card)
            d.find_element(By.ID, "units-summary").click()
            d.get(app.base + FIN)
            wait_for(lambda: "end body" in text(d, "end-text") and "branch k" in text(d, "inspector-text"),
                     "the fin's page", timeout=300)
            shoot(d, "endbody")
            d.get(app.base + SIMULATE)
            wait_for(lambda: "fitted after the transient" in text(d, "simulate-status"), "the simulation",
                     timeout=300)
            shoot(d, "simulate")
        finally:
            d.quit()
    return 0


if __name__ == "__main__":
    sys.exit(main())
