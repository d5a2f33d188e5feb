"""The explorer's latency in a real browser: headless Chromium moves ue4's metallic slider
MOVES times and waits, each time, until the default views (polar plot, 256² sphere, 128² (θh, θd)
image) are redrawn at the new position; prints the median and 90th percentile of a move, from
the input event to the last view drawn (the server's share is `vkbrdf bench --explore`).

    python3 benches/explore_latency.py [MOVES]      (needs chromium, chromium-driver, selenium)
"""

import os
import subprocess
import sys
import time
from pathlib import Path

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait

ROOT = Path(__file__).resolve().parents[1]
EXE = os.environ.get("VKBRDF_BIN", str(ROOT / "target" / "release" / "vkbrdf"))
VIEWS = ["polar", "sphere", "rusinkiewicz"]


def main():
    moves = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    p = subprocess.Popen([EXE, "explore", "--port", "0", "--model", "ue4"],
                         stdout=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    url = line.split("serving on ")[1].split("/?")[0]
    o = webdriver.ChromeOptions()
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1500,1300"]:
        o.add_argument(a)
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
    try:
        d.get(url + "/")
        wait = WebDriverWait(d, 120, poll_frequency=0.002)
        done = " && ".join(f"(window.vkbrdf.draws['{v}'] || 0) >= {{n}}" for v in VIEWS)
        idle = " && ".join(f"!window.vkbrdf.inflight['{v}']" for v in VIEWS)
        wait.until(lambda d: d.execute_script("return " + done.format(n=1) + " && " + idle))
        # The metallic slider of the first model.
        times = []
        for k in range(moves):
            n = {v: d.execute_script(f"return window.vkbrdf.draws['{v}']") for v in VIEWS}
            t0 = time.perf_counter()
            d.execute_script(
                "const s = document.querySelector('input[data-param=metallic]');"
                "s.value = String(arguments[0]); s.dispatchEvent(new Event('input'));",
                (k * 37) % 1000)
            wait.until(lambda d: d.execute_script(
                "return " + " && ".join(f"window.vkbrdf.draws['{v}'] > {n[v]}" for v in VIEWS)
                + " && " + idle))
            times.append((time.perf_counter() - t0) * 1e3)
        timing = d.execute_script("return window.vkbrdf.timing")
        times.sort()
        dev = d.execute_script("return window.vkbrdf.index.device")
        print(f"explore in headless Chromium on {dev}: {moves} slider moves, "
              f"median {times[len(times) // 2]:.1f} ms, p90 {times[int(0.9 * (len(times) - 1))]:.1f} ms "
              "from the input event to the three default views redrawn "
              "(includes the driver's 2 ms polling)")
        for v in VIEWS:
            t = timing[v]
            print(f"  last {v}: server {t['server_ms']:.1f} ms, answer {t['answer_ms']:.1f} ms "
                  f"(request to floats in hand), draw {t['draw_ms']:.1f} ms")
    finally:
        d.quit()
        import urllib.request
        urllib.request.urlopen(urllib.request.Request(url + "/api/quit", method="POST"))
        p.wait(timeout=30)


if __name__ == "__main__":
    main()
