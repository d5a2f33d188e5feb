"""`vkbrdf explore` and `vkbrdf report` in a real browser: headless Chromium driven by selenium
(Debian's `chromium` and `chromium-driver`; `cargo xtask test` installs both and selenium). The page
loads with no console error, a slider redraws the polar plot, the numbers behind each plot equal
the CLI's for the same parameters bit for bit, a user file that fails to compile is reported on
the page while the server goes on, and the report renders with every image present.

Every wait is for an event the page records (a view drawn, an answer received), never a sleep.
"""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXE = os.environ.get("VKBRDF_BIN", str(ROOT / "target" / "release" / "vkbrdf"))
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
# Generous: lavapipe on two shared cores compiles a variant in seconds; a wait ends at the event.
WAIT_S = 120

DATA = ROOT / "tests" / "data" / "brdf"


def have_browser():
    return Path(CHROMEDRIVER).exists() and Path(CHROMIUM).exists()


@pytest.fixture(scope="module")
def webdriver_mod():
    try:
        from selenium import webdriver
    except ImportError:
        pytest.fail("selenium is missing: `pip install selenium` (cargo xtask test installs it)")
    if not have_browser():
        pytest.fail(
            "headless Chromium is missing: `apt-get install chromium chromium-driver` "
            "(cargo xtask test installs both)"
        )
    return webdriver


@pytest.fixture(scope="module")
def browser(webdriver_mod):
    from selenium.webdriver.chrome.service import Service

    opts = webdriver_mod.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1500,1300"]:
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver_mod.Chrome(service=Service(CHROMEDRIVER), options=opts)
    yield d
    d.quit()


@pytest.fixture(scope="module")
def server():
    broken = DATA / "broken_syntax.brdf"
    p = subprocess.Popen(
        [EXE, "explore", "--port", "0", "--model", "ue4", "--model", str(broken),
         "--model", str(DATA / "ward.brdf")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    # The first line names the address: the server listens before it prints it.
    line = p.stdout.readline()
    assert "serving on http://" in line, line + p.stderr.read()
    url = line.split("serving on ")[1].split("/?")[0].split(" ")[0].rstrip("/")
    yield {"url": url, "broken": str(broken), "proc": p}
    import urllib.request

    try:
        urllib.request.urlopen(urllib.request.Request(url + "/api/quit", method="POST"), timeout=10)
    except OSError:
        pass
    try:
        p.wait(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()


def wait_for(driver, script, what):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, WAIT_S, poll_frequency=0.05).until(
        lambda d: d.execute_script(script), message=f"waiting for {what}"
    )


def floats(driver, view, k=0):
    """Series k's values as the page holds them (f32, read from the binary answer)."""
    v = driver.execute_script(
        f"return Array.from(window.vkbrdf.responses['{view}'].series[{k}].data)")
    return np.array(v, dtype=np.float32)


def severe_logs(driver):
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def dump(tmp_path, view, *args):
    out = tmp_path / f"{view}.npy"
    subprocess.run([EXE, "explore", "--dump", view, *args, "--out", str(out)],
                   check=True, capture_output=True)
    return np.load(out)


def test_the_page_draws_moves_and_matches_the_cli(browser, server, tmp_path):
    browser.get(server["url"] + "/")
    for v in ["polar", "sphere", "rusinkiewicz", "slice", "albedo"]:
        wait_for(browser, f"return (window.vkbrdf.draws['{v}'] || 0) >= 1", f"the {v} view")
    assert severe_logs(browser) == []
    polar = browser.execute_script("return window.vkbrdf.responses.polar")
    ref = dump(tmp_path, "polar", "--model", "ue4", "--theta-i", "45", "--roughness", "0.5")
    np.testing.assert_array_equal(floats(browser, "polar"), ref.reshape(-1))
    assert polar["series"][0]["command"].startswith("vkbrdf explore --dump polar --model ue4")
    before = browser.execute_script("return document.getElementById('polar').toDataURL()")
    draws = browser.execute_script("return window.vkbrdf.draws.polar")
    # Move θi as a user's drag would: the input event on the slider.
    browser.execute_script(
        "const s = document.getElementById('theta_i'); s.value = '70';"
        "s.dispatchEvent(new Event('input'));"
    )
    wait_for(
        browser,
        f"return window.vkbrdf.draws.polar > {draws} && !window.vkbrdf.inflight.polar"
        " && !window.vkbrdf.stale.polar",
        "the polar plot after the slider moved",
    )
    after = browser.execute_script("return document.getElementById('polar').toDataURL()")
    assert after != before, "moving θi redraws the polar plot"
    polar = browser.execute_script("return window.vkbrdf.responses.polar")
    ref70 = dump(tmp_path, "polar", "--model", "ue4", "--theta-i", "70", "--roughness", "0.5")
    np.testing.assert_array_equal(floats(browser, "polar"), ref70.reshape(-1))
    assert not np.array_equal(ref70, ref)
    # The sphere's numbers are `vkbrdf sphere`'s: its command line names the same view.
    wait_for(browser, "return !window.vkbrdf.inflight.sphere && !window.vkbrdf.stale.sphere",
             "the sphere at the new θi")
    sphere = browser.execute_script("return window.vkbrdf.responses.sphere")
    assert "--light-theta 70" in sphere["series"][0]["command"]
    ref_s = dump(tmp_path, "sphere", "--model", "ue4", "--theta-i", "70", "--roughness", "0.5")
    np.testing.assert_array_equal(floats(browser, "sphere"), ref_s.reshape(-1))
    assert severe_logs(browser) == []


def test_a_second_model_overlays_and_a_broken_file_is_reported(browser, server, tmp_path):
    browser.get(server["url"] + "/")
    wait_for(browser, "return (window.vkbrdf.draws.polar || 0) >= 1", "the first polar plot")
    # A second model: the terms chooser's default (Lambert + GGX + Schlick); metrics appear.
    browser.execute_script("document.getElementById('add_model').click()")
    wait_for(browser, "return (window.vkbrdf.draws.metrics || 0) >= 1", "the metrics view")
    m = browser.execute_script("return window.vkbrdf.responses.metrics")
    assert m["metrics"] == ["low-log", "ngan-l2", "log"] and len(m["series"]) == 1
    spec = browser.execute_script("return window.vkbrdf.models[1].spec")
    ref = dump(tmp_path, "metrics", "--model", "ue4", "--model", spec)
    np.testing.assert_array_equal(floats(browser, "metrics"), ref.reshape(-1))
    wait_for(browser, "return window.vkbrdf.responses.polar.series.length == 2", "two polar curves")
    # The broken file: choosing it shows its error on the page; the server keeps serving.
    broken = server["broken"]
    browser.execute_script(
        "const s = document.querySelector('#models select'); s.value = arguments[0];"
        "s.dispatchEvent(new Event('change'));", broken)
    wait_for(browser, "return window.vkbrdf.models[0].error !== null", "the file's error")
    err = browser.execute_script("return window.vkbrdf.models[0].error")
    assert "undefined_name" in err, err
    shown = browser.find_element("css selector", "#models .model .error").text
    assert shown == err
    # The file's 4xx answer is the one error the console shows; the server goes on serving.
    logged = severe_logs(browser)
    assert logged and all("/api/model" in e["message"] and "400" in e["message"] for e in logged), logged
    import urllib.request

    body = json.dumps({"view": "polar", "models": [{"spec": "ue4"}]}).encode()
    r = urllib.request.urlopen(urllib.request.Request(server["url"] + "/api/view", data=body))
    assert r.status == 200


def test_the_report_renders_with_every_image(browser, tmp_path):
    out = tmp_path / "report"
    subprocess.run([EXE, "report", "--run", "--out", str(out)], check=True, capture_output=True)
    browser.get((out / "index.html").as_uri())
    imgs = browser.find_elements("css selector", "img")
    assert len(imgs) >= 3
    for img in imgs:
        ok = browser.execute_script(
            "return arguments[0].complete && arguments[0].naturalWidth > 0", img)
        assert ok, img.get_attribute("src")
    text = browser.find_element("tag name", "body").text
    for section in ["Parity", "Physical checks", "Stability", "Chi-square", "Cost", "Throughput"]:
        assert section in text, section
    assert severe_logs(browser) == []
