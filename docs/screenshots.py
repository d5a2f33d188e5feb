"""Screenshots of `vkbrdf explore` (two models overlaid) and of `vkbrdf report --run` for the README
and docs/explore.md, taken in headless Chromium (chromium, chromium-driver, selenium).

    python3 docs/screenshots.py      (docs/make-pictures.sh runs it)
"""

import os
import subprocess
import tempfile
import urllib.request
from pathlib import Path

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait

ROOT = Path(__file__).resolve().parents[1]
EXE = os.environ.get("VKBRDF_BIN", str(ROOT / "target" / "release" / "vkbrdf"))
OUT = ROOT / "docs" / "img"


def browser(width, height):
    o = webdriver.ChromeOptions()
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", f"--window-size={width},{height}",
              "--hide-scrollbars"]:
        o.add_argument(a)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


def explore():
    p = subprocess.Popen([EXE, "explore", "--port", "0", "--model", "ue4"],
                         stdout=subprocess.PIPE, text=True)
    url = p.stdout.readline().split("serving on ")[1].split("/?")[0]
    d = browser(1900, 1060)
    try:
        d.get(url + "/")
        wait = WebDriverWait(d, 120, poll_frequency=0.05)
        views = ["polar", "sphere", "rusinkiewicz", "slice", "albedo"]
        wait.until(lambda d: d.execute_script(
            "return " + " && ".join(f"(window.vkbrdf.draws['{v}'] || 0) >= 1" for v in views)))
        # A second model, the terms chooser's Lambert + GGX + Schlick, made metallic.
        d.execute_script("document.getElementById('add_model').click()")
        wait.until(lambda d: d.execute_script("return (window.vkbrdf.draws.metrics || 0) >= 1"))
        d.execute_script(
            "const s = document.querySelectorAll('input[data-param=metallic]')[1];"
            "s.value = '800'; s.dispatchEvent(new Event('input'));"
            "const t = document.getElementById('theta_i'); t.value = '60';"
            "t.dispatchEvent(new Event('input'));")
        wait.until(lambda d: d.execute_script(
            "return Object.values(window.vkbrdf.inflight).every((x) => !x)"
            " && Object.values(window.vkbrdf.stale).every((x) => !x)"))
        d.save_screenshot(str(OUT / "explore.png"))
    finally:
        d.quit()
        urllib.request.urlopen(urllib.request.Request(url + "/api/quit", method="POST"))
        p.wait(timeout=30)


def report():
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([EXE, "report", "--run", "--out", tmp], check=True, capture_output=True)
        d = browser(1400, 1400)
        try:
            d.get(Path(tmp, "index.html").as_uri())
            d.save_screenshot(str(OUT / "report.png"))
        finally:
            d.quit()


if __name__ == "__main__":
    explore()
    report()
    print(f"screenshots in {OUT}/")
