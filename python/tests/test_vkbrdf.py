"""The Python module against the CLI, its errors, its device handling and its checks.

Needs a Vulkan device (lavapipe works) and the CLI binary: `VKBRDF_BIN` (default
target/release/vkbrdf). `cargo xtask test` builds both and runs this file in a fresh venv.
"""

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import vkbrdf

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "brdf"
SMALL = dict(theta_i="0:90:7", theta_o="0:90:7", phi="0:360:12")


@pytest.fixture(scope="module")
def ev():
    with vkbrdf.Evaluator() as e:
        yield e


@pytest.fixture(scope="module")
def cli():
    exe = Path(os.environ.get("VKBRDF_BIN", ROOT / "target" / "release" / "vkbrdf"))
    assert exe.is_file(), (
        f"{exe} is missing: build it with `cargo build --release` or set VKBRDF_BIN"
    )
    return exe


def run_cli(cli, *args):
    r = subprocess.run([str(cli), *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


def cli_eval(cli, tmp_path, *args):
    out = tmp_path / "out.npy"
    run_cli(cli, "eval", *args, "--out", str(out))
    return np.load(out)


# --- values identical to the CLI's .npy ---


def test_eval_is_the_cli_bit_for_bit(ev, cli, tmp_path):
    py = ev.eval("ue4", roughness="0.2,0.7", params={"metallic": 0.3, "albedo": (0.8, 0.6, 0.4)}, **SMALL)
    npy = cli_eval(
        cli, tmp_path, "--model", "ue4", "--roughness", "0.2,0.7", "--set", "metallic=0.3",
        "--set", "albedo=0.8,0.6,0.4", "--theta-i", "0:90:7", "--theta-o", "0:90:7", "--phi", "0:360:12",
    )
    assert py.dtype == np.float32 and py.shape == npy.shape == (2, 7, 7, 12, 3)
    assert np.array_equal(py, npy)


def test_eval_terms_alpha_and_f64_backend_match_the_cli(ev, cli, tmp_path):
    spec = "diffuse=lambert,d=beckmann,g=smith-separable,f=schlick"
    py = ev.eval(spec, alpha=[0.01, 0.3], backend="cpu-f64", **SMALL)
    npy = cli_eval(
        cli, tmp_path, "--model", spec, "--alpha", "0.01,0.3", "--backend", "cpu-f64",
        "--theta-i", "0:90:7", "--theta-o", "0:90:7", "--phi", "0:360:12",
    )
    assert py.dtype == np.float64
    assert np.array_equal(py.astype(np.float32), npy)
    d = ev.eval(spec, alpha=[0.3], term="d", **SMALL)
    npy = cli_eval(
        cli, tmp_path, "--model", spec, "--alpha", "0.3", "--term", "d",
        "--theta-i", "0:90:7", "--theta-o", "0:90:7", "--phi", "0:360:12",
    )
    assert np.array_equal(d, npy)


def test_user_file_with_phi_i_and_sweep_matches_the_cli(ev, cli, tmp_path):
    ward = str(DATA / "ward.brdf")
    py = ev.eval(ward, phi_i="0:90:3", sweep=("alpha_x", [0.1, 0.4]), params={"rho_s": 0.3}, **SMALL)
    npy = cli_eval(
        cli, tmp_path, "--model", ward, "--phi-i", "0:90:3", "--sweep", "alpha_x=0.1,0.4",
        "--set", "rho_s=0.3", "--theta-i", "0:90:7", "--theta-o", "0:90:7", "--phi", "0:360:12",
    )
    assert py.shape == npy.shape == (2, 3, 7, 7, 12, 3)
    assert np.array_equal(py, npy)
    # Anisotropic: the φ_i axis changes the values.
    assert not np.array_equal(py[:, 0], py[:, 1])


def test_eval_points_matches_the_cli(ev, cli, tmp_path):
    rng = np.random.default_rng(3)
    wi = rng.normal(size=(50, 3))
    wo = rng.normal(size=(50, 3))
    wi[:, 2] = np.abs(wi[:, 2])
    wo[:, 2] = np.abs(wo[:, 2])
    pts = tmp_path / "pts.npy"
    np.save(pts, np.hstack([wi, wo]))
    for backend in ("gpu", "cpu"):
        py = ev.eval_points("frostbite", wi, wo, roughness=[0.3, 0.9], backend=backend)
        npy = cli_eval(
            cli, tmp_path, "--model", "frostbite", "--points", str(pts), "--roughness", "0.3,0.9",
            "--backend", backend,
        )
        assert py.shape == npy.shape == (2, 50, 3)
        assert np.array_equal(py, npy)
    one = ev.eval_points("frostbite", wi.astype(np.float32).tolist(), wo, roughness=0.3)
    assert one.shape == (50, 3)


def test_eval_points_reads_float32_float64_and_strided_arrays_alike(ev):
    rng = np.random.default_rng(5)
    both = rng.normal(size=(1001, 6)).astype(np.float32)
    both[:, 2] = np.abs(both[:, 2]) + 0.01
    both[:, 5] = np.abs(both[:, 5]) + 0.01
    wi, wo = both[:, :3], both[:, 3:]  # strided views into one (N, 6) array
    assert not wi.flags.c_contiguous
    a = ev.eval_points("ue4", np.ascontiguousarray(wi), np.ascontiguousarray(wo), roughness=0.4)
    b = ev.eval_points("ue4", wi, wo, roughness=0.4)
    c = ev.eval_points("ue4", wi.astype(np.float64), wo.astype(np.float64), roughness=0.4)
    d = ev.eval_points("ue4", wi, wo.astype(np.float64), roughness=0.4)
    assert a.shape == (1001, 3)
    assert np.array_equal(a, b) and np.array_equal(a, c) and np.array_equal(a, d)


def test_linspace_axes_equal_the_range_strings(ev):
    a = ev.eval("classic", theta_i=np.linspace(0, 90, 7), theta_o=np.linspace(0, 90, 7),
                phi=np.linspace(0, 360, 12), roughness=np.array([0.5]))
    b = ev.eval("classic", roughness=0.5, **SMALL)
    assert np.array_equal(a, b)
    c = ev.eval("classic", theta_i=30.0, theta_o="0:90:7", phi=0, roughness=0.5)
    assert c.shape == (1, 1, 7, 1, 3)
    assert np.array_equal(c[0, 0, :, 0], b[0, 2, :, 0])


def test_any_angles_give_the_grids_values_at_those_angles(ev):
    grid = ev.eval("ue4", theta_i="0:90:10", theta_o="0:90:7", phi="0:360:13", roughness=[0.3, 0.8])
    for backend in ("gpu", "cpu-f64"):
        want = ev.eval("ue4", theta_i="0:90:10", theta_o="0:90:7", phi="0:360:13",
                       roughness=[0.3, 0.8], backend=backend)
        got = ev.eval("ue4", theta_i=[0, 10, 40, 80], theta_o=np.linspace(0, 90, 7),
                      phi=[180.0, 0.0, 30.0], roughness=[0.3, 0.8], backend=backend)
        assert got.shape == (2, 4, 7, 3, 3)
        np.testing.assert_allclose(got, want[:, [0, 1, 4, 8]][:, :, :, [6, 0, 1]], rtol=2e-6, atol=1e-9)
    assert grid.dtype == np.float32


# --- the in-place path ---


def test_a_sweep_writes_device_memory_and_keeps_every_result(ev):
    grid = dict(theta_i="0:90:8", theta_o="0:90:8", phi="0:360:8", roughness=0.4)
    kept = [ev.eval("ue4", params={"metallic": m}, **grid) for m in (0.0, 0.25, 0.5, 0.75, 1.0)]
    assert any(isinstance(k.base, vkbrdf.DeviceMemory) for k in kept)
    for m, k in zip((0.0, 0.25, 0.5, 0.75, 1.0), kept):
        want = ev.eval("ue4", params={"metallic": m}, backend="cpu-f64", **grid)
        np.testing.assert_allclose(k, want, rtol=1e-5, atol=1e-7)
    # Distinct values: no result was overwritten by a later one.
    assert len({float(k[0, 3, 3, 0, 0]) for k in kept}) == 5
    del kept  # a result the caller keeps is never written again; dropped, its memory is reused
    f = None
    for m in (0.1, 0.2, 0.3, 0.4):  # rebinding one name: the two kept arrays alternate
        f = ev.eval("ue4", params={"metallic": m}, **grid)
    assert isinstance(f.base, vkbrdf.DeviceMemory)
    want = ev.eval("ue4", params={"metallic": 0.4}, backend="cpu-f64", **grid)
    np.testing.assert_allclose(f, want, rtol=1e-5, atol=1e-7)


def test_pairs_in_a_loop_are_written_in_place_and_every_kept_result_stays(ev):
    rng = np.random.default_rng(3)
    def hemi(n):
        v = rng.normal(size=(n, 3))
        v[:, 2] = np.abs(v[:, 2])
        return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)
    n = 1003  # not a multiple of 8: the last invocation's padding goes into the array's room
    wi, wo = hemi(n), hemi(n)
    alphas = (0.1, 0.2, 0.3, 0.4, 0.5)
    kept = [ev.eval_points("ue4", wi, wo, alpha=[a]) for a in alphas]
    assert any(isinstance(k.base, vkbrdf.DeviceMemory) for k in kept)
    for a, k in zip(alphas, kept):
        assert k.shape == (n, 3)
        want = ev.eval_points("ue4", wi, wo, alpha=[a], backend="cpu-f64")
        np.testing.assert_allclose(k, want, rtol=3e-5, atol=1e-7)
    # Distinct values: no kept result was overwritten by a later evaluation.
    assert len({float(k[7, 0]) for k in kept}) == len(alphas)
    del kept
    f = None
    for a in (0.15, 0.25, 0.35):  # rebinding one name: the kept arrays alternate
        f = ev.eval_points("ue4", wi, wo, alpha=[a])
    assert isinstance(f.base, vkbrdf.DeviceMemory)
    np.testing.assert_allclose(f, ev.eval_points("ue4", wi, wo, alpha=[0.35], backend="cpu-f64"),
                               rtol=3e-5, atol=1e-7)


# --- bad input raises ---


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda e: e.eval("no-such-preset"), "unknown"),
        (lambda e: e.eval("ue4", params={"metalic": 1}), "did you mean `metallic`"),
        (lambda e: e.eval("ue4", params={"metallic": 2}), "metallic"),
        (lambda e: e.eval("ue4", theta_i="0:95:10"), "theta-i"),
        (lambda e: e.parity("ue4", theta_i=[0, 10, 40]), "not evenly spaced"),
        (lambda e: e.eval("ue4", theta_i=[0, 10, 95]), "outside [0, 90]"),
        (lambda e: e.eval("ue4", theta_i=[0, 10, 40], phi_i="0:90:3"), "phi_i"),
        (lambda e: e.eval("ue4", roughness=0.5, alpha=0.5), "not both"),
        (lambda e: e.eval("ue4", backend="tpu"), "unknown backend"),
        (lambda e: e.eval("ue4", term="q"), "q"),
        (lambda e: e.eval("ue4", sweep=("k", [1])), "sweep"),
        (lambda e: e.eval(str(DATA / "broken_syntax.brdf"), roughness=0.5), "broken_syntax.brdf:8"),
        (lambda e: e.eval(str(DATA / "missing.brdf")), "missing.brdf"),
        (lambda e: e.eval_points("ue4", [[0, 0, 1]], [[0, 0, 1], [0, 0, 1]]), "one shape"),
        (lambda e: e.eval_points("ue4", [[0, 0, 0]], [[0, 0, 1]]), "pair 0"),
        (lambda e: e.eval_points("ue4", [[0, 0, np.nan]], [[0, 0, 1]]), "non-finite"),
        (lambda e: e.check("ue4", replicas=1), "replicas"),
        (lambda e: e.chi2("no-such-sampler"), "sampler"),
        (lambda e: e.chi2("ggx-vndf", alpha=[0.2], alpha_y=[0.1]), "alpha_y applies to none"),
        (lambda e: e.chi2_model("ue4", roughness=[0.0]), "roughness"),
        (lambda e: e.chi2_model("ue4", params={"anisotropy": 0.5}), "isotropic"),
        (lambda e: e.bench("ue4", runs=0), "runs"),
        (lambda e: e.cost(model="ue4"), "user file"),
    ],
)
def test_bad_input_raises_value_error_with_the_librarys_line(ev, call, message):
    with pytest.raises(ValueError, match=None) as info:
        call(ev)
    text = str(info.value)
    assert message in text, text
    assert "\n" not in text


def test_device_selection_errors():
    with pytest.raises(ValueError, match="no Vulkan device matches"):
        vkbrdf.Evaluator(device="no-such-device")
    # No driver at all: the loader finds no ICD, which is a device error, not bad input.
    code = "import vkbrdf\ntry:\n    vkbrdf.Evaluator()\nexcept vkbrdf.DeviceError as e:\n    print('DeviceError', e)\n"
    env = dict(os.environ, VK_ICD_FILENAMES="/nonexistent.json", VK_DRIVER_FILES="/nonexistent.json")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("DeviceError"), r.stdout + r.stderr


# --- hostile inputs: the interpreter survives, the error says what is wrong ---


HOSTILE_HEADER = "analytic\n::begin parameters\nfloat k 0 2 1\n::end parameters\n::begin shader\n"
BRDF_SIG = "vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y)"


@pytest.mark.parametrize(
    "decl, body, message",
    [
        ("layout(binding = 3) uniform sampler2D t;", "texture(t, vec2(0.5)).rgb * k", "declares a resource"),
        ("layout(binding = 5, rgba32f) uniform image2D im;", "imageLoad(im, ivec2(0)).rgb", "declares a resource"),
        ('#include "user/brdf.glsl"', "vec3(k)", "cannot include other files"),
        ("", "vec3(" + "+".join(["k"] * 3000) + ")", None),
    ],
)
def test_a_hostile_user_file_raises_and_the_interpreter_survives(ev, tmp_path, decl, body, message):
    f = tmp_path / "h.brdf"
    f.write_text(HOSTILE_HEADER + decl + "\n" + BRDF_SIG + " { return " + body + "; }\n::end shader\n")
    if message is None:
        # 3000 terms overflowed a Python thread's stack before; the compiler has its own now.
        v = ev.eval(str(f), **SMALL)
        assert np.isfinite(v).all()
    else:
        with pytest.raises(ValueError, match=message):
            ev.eval(str(f), **SMALL)
    assert np.isfinite(ev.eval("ue4", roughness=0.5, **SMALL)).all()


def test_flags_that_apply_to_nothing_and_bad_declarations_raise(ev, tmp_path):
    with pytest.raises(ValueError, match="gamma applies to none of this run's samplers"):
        ev.chi2("ggx-vndf", theta_i=[30.0], alpha=[0.3], gamma=1.5, samples=1000)
    for decl, message in [
        ("float exp 0 2 1", "`exp` cannot name a parameter"),
        ("float k 0 1 5", "DEFAULT 5 is outside its range"),
    ]:
        f = tmp_path / "d.brdf"
        f.write_text(
            "analytic\n::begin parameters\n" + decl + "\n::end parameters\n::begin shader\n"
            + BRDF_SIG + " { return vec3(1.0); }\n::end shader\n"
        )
        with pytest.raises(ValueError, match=message):
            ev.eval(str(f), **SMALL)


def test_sizes_over_the_memory_budget_raise_memory_error(ev):
    wi = np.broadcast_to(np.array([0.0, 0.0, 1.0]), (10**9, 3))
    with pytest.raises(MemoryError, match="memory budget"):
        ev.eval_points("ue4", wi, wi, roughness=0.5)
    pairs = np.tile(np.array([0.0, 0.0, 1.0]), (10**4, 1))
    try:
        assert vkbrdf.set_memory_budget(1 << 20) == 1 << 20
        with pytest.raises(MemoryError):
            ev.eval_points("ue4", pairs, pairs, roughness=0.5)  # 1.28 MB at 128 B a pair
        assert ev.eval_points("ue4", pairs[:100], pairs[:100], roughness=0.5).shape == (100, 3)
    finally:
        assert vkbrdf.set_memory_budget(None) > 1 << 20
    with pytest.raises(ValueError):
        ev.eval_points("ue4", np.zeros((4, 2)), np.zeros((4, 2)))


# --- the device is released ---


def test_close_releases_the_device_once_no_array_views_it():
    base = vkbrdf.open_devices()
    with vkbrdf.Evaluator() as e:
        assert vkbrdf.open_devices() == base + 1
        grid = dict(theta_i="0:90:8", theta_o="0:90:8", phi="0:360:8", roughness=0.5)
        a = e.eval("ue4", **grid)
        b = e.eval("ue4", **grid)  # the repeat size: device memory
        assert isinstance(b.base, vkbrdf.DeviceMemory)
    assert e.closed
    assert vkbrdf.open_devices() == base + 1  # b still views device memory
    saved = b.copy()
    del b
    assert vkbrdf.open_devices() == base
    assert np.array_equal(a, saved)
    with pytest.raises(ValueError, match="closed"):
        e.eval("ue4")
    e.close()  # idempotent


# --- interrupt and the GIL ---


def test_ctrl_c_stops_a_long_evaluation_and_the_evaluator_stays_usable():
    main = threading.main_thread().ident
    with vkbrdf.Evaluator(chunk_bytes=1 << 16, _test_gate=True) as e:  # ~4400 dispatches
        small = e.eval("ue4", roughness=0.5, **SMALL)
        e._test_arm_gate()

        def interrupt():
            # The run is provably in flight: it waits at its gate after its first dispatch.
            assert e._test_wait_started(60.0)
            signal.pthread_kill(main, signal.SIGINT)

        t = threading.Thread(target=interrupt)
        t.start()
        try:
            with pytest.raises(KeyboardInterrupt):
                e.eval("ue4")
        finally:
            t.join()
        assert np.array_equal(e.eval("ue4", roughness=0.5, **SMALL), small)


def test_the_gil_is_released_while_the_device_works():
    with vkbrdf.Evaluator(chunk_bytes=1 << 16, _test_gate=True) as e:
        e._test_arm_gate()
        ran = []

        def other():
            # The run waits at its gate until this thread opens it, which it can only do while
            # the run has released the GIL (a closed gate cancels the run after 60 s instead).
            ran.append(e._test_wait_started(60.0))
            e._test_open_gate()

        t = threading.Thread(target=other)
        t.start()
        try:
            v = e.eval("ue4", roughness="0.05:1:4")
        finally:
            t.join()
        assert ran == [True]
        assert v.shape[0] == 4 and np.isfinite(v).all()


# --- the checks ---


def test_parity_check_stress_cost_bench_chi2(ev):
    p = ev.parity("ue4", roughness="0.1,0.9", **SMALL)
    assert p["pass"] and p["max_rel_err"] <= p["tolerance"]
    c = ev.check("ue4", roughness="0.3,0.8", samples=4096, replicas=8, **SMALL)
    assert c["pass"] and c["negative"] == 0 and c["nan"] == 0
    row = c["albedo"][0]
    assert len(row["albedo"]) == 3 and all(0 < a <= 1.05 for a in row["albedo"])
    s = ev.stress(["classic"])
    assert s["failures"] == 0 and len(s["rows"]) > 0
    rows = ev.cost(model=str(DATA / "ggx_burley.brdf"), theta_i="0:90:5", theta_o="0:90:5", phi="0:360:8")
    assert rows and all(r["time_s"] > 0 and r["max_rel_err"] >= 0 for r in rows)
    b = ev.bench("ue4", theta_i="0:90:16", theta_o="0:90:16", phi="0:360:16", roughness=0.5, runs=1)
    assert b["gpu_evals_per_s"] > 0 and 0 < b["fraction_of_roofline"]
    x = ev.chi2("ggx-vndf", theta_i=[30.0], alpha=[0.5], samples=200_000)
    assert x["pass"] and x["rows"][0]["dof"] > 100
    y = ev.chi2("ggx-vndf-aniso", alpha=[0.2], alpha_y=[0.05], wi=(1.0, 1.0, 1.0), samples=200_000)
    assert y["pass"] and y["rows"][0]["alpha_y"] == 0.05
    g = ev.chi2(["gtr", "phong", "mix"], theta_i=[30.0], alpha=[0.3], gamma=1.5, weight=0.3, samples=200_000)
    assert g["pass"] and g["rows"][0]["gamma"] == 1.5 and g["rows"][1]["gamma"] is None
    assert g["rows"][2]["weight"] == 0.3
    # The three ran as one batch: each row keeps its own sampler and times.
    assert [r["sampler"] for r in g["rows"]] == ["gtr", "phong", "mix"]
    assert all(r["integrals_s"] > 0 and r["gpu_s"] > 0 for r in g["rows"])
    m = ev.chi2_model("ue4", theta_i=[40.0], roughness=[0.5], params={"metallic": 0.5}, samples=200_000)
    ms = m["rows"][0]["model_sampler"]
    assert m["pass"] and ms["lobe"]["sampler"] == "ggx-bounded" and 0.05 < ms["weight"] < 0.95
    bad = ev.parity("ue4", roughness=0.5, tolerance=1e-12, **SMALL)
    assert not bad["pass"]


def test_models_and_devices():
    m = vkbrdf.models()
    assert any(p["name"] == "ue4" for p in m["presets"])
    assert any(d["name"] == "ggx" and "Walter" in d["citation"] for d in m["d"])
    assert any(s["name"] == "ggx-vndf" for s in m["samplers"])
    assert any(s["name"] == "ward" and "beckmann-ndf-aniso" in s["samplers"] for s in m["specular"])
    assert any(p["name"] == "metallic" for p in m["params"])
    devs = vkbrdf.devices()
    assert devs and all("name" in d for d in devs)
    f = vkbrdf.file_params(DATA / "ward.brdf")
    assert [p["name"] for p in f["params"]] == ["alpha_x", "alpha_y", "rho_s", "rho_d"]


def test_fresh_venv_imports_the_wheel(tmp_path):
    wheel = os.environ.get("VKBRDF_WHEEL")
    assert wheel and Path(wheel).is_file(), (
        "VKBRDF_WHEEL names the built wheel (cargo xtask test builds it: pip wheel ./python)"
    )
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", wheel], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    code = (
        "import vkbrdf\n"
        "with vkbrdf.Evaluator() as e:\n"
        "    f = e.eval('ue4', theta_i='0:90:3', theta_o='0:90:3', phi='0:360:4', roughness=0.5)\n"
        "print(f.shape, vkbrdf.__version__)\n"
    )
    r = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "(1, 3, 3, 4, 3)" in r.stdout


def test_the_example_notebook_runs(tmp_path):
    example = ROOT / "python" / "examples" / "notebook.py"
    env = dict(os.environ, OUT=str(tmp_path), MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(example)], capture_output=True, text=True, env=env,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "energy conserving: True" in r.stdout and "parity: True" in r.stdout, r.stdout
    for png in ("slice.png", "furnace.png", "compare.png"):
        assert (tmp_path / png).stat().st_size > 10_000
