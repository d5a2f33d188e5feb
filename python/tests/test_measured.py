"""Measured files (RGL-EPFL .bsdf, MERL .binary) through the Python module, and the RGL
reconstruction against Mitsuba 3's `measured` plugin when Mitsuba is installed (an optional oracle,
never a dependency): the seven shared RGL files are read from ../shared/data/rgl (or
VKBRDF_RGL_DIR).
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import vkbrdf

ROOT = Path(__file__).resolve().parents[2]
RGL = Path(os.environ.get("VKBRDF_RGL_DIR", ROOT.parent / "shared" / "data" / "rgl"))
SMALL = dict(theta_i="0:90:7", theta_o="0:90:7", phi="0:360:12")


def rgl_files():
    files = sorted(RGL.glob("*.bsdf"))
    assert len(files) == 7, f"the seven RGL-EPFL files are read from {RGL} (VKBRDF_RGL_DIR)"
    return files


@pytest.fixture(scope="module")
def ev():
    with vkbrdf.Evaluator() as e:
        yield e


def hemisphere(n, seed):
    rng = np.random.default_rng(seed)
    z = rng.random(n)
    p = 2 * np.pi * rng.random(n)
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(p), r * np.sin(p), z], 1).astype(np.float32)


def test_an_rgl_file_is_a_model_on_a_grid_and_at_pairs(ev, tmp_path):
    f = str(rgl_files()[4])
    v = ev.eval(f, **SMALL)
    assert v.shape == (1, 7, 7, 12, 3)
    assert np.isfinite(v).all() and (v >= 0).all()
    # The CLI gives the same values.
    exe = os.environ.get("VKBRDF_BIN", str(ROOT / "target" / "release" / "vkbrdf"))
    out = tmp_path / "v.npy"
    args = [exe, "eval", "--model", f, "--out", str(out)]
    for k, a in SMALL.items():
        args += ["--" + k.replace("_", "-"), a]
    subprocess.run(args, check=True, capture_output=True)
    np.testing.assert_array_equal(np.load(out), v)
    wi, wo = hemisphere(500, 1), hemisphere(500, 2)
    p = ev.eval_points(f, wi, wo)
    assert p.shape == (500, 3) and np.isfinite(p).all()
    with pytest.raises(ValueError, match="takes only lookup"):
        ev.eval(f, params={"albedo": 0.5}, **SMALL)


def test_rgl_matches_mitsubas_measured_plugin(ev):
    mi = pytest.importorskip("mitsuba", reason="Mitsuba 3 is an optional oracle (pip install mitsuba)")
    mi.set_variant("scalar_rgb")
    n = 3000
    wi, wo = hemisphere(n, 3), hemisphere(n, 4)
    for f in rgl_files():
        b = mi.load_dict({"type": "measured", "filename": str(f)})
        si = mi.SurfaceInteraction3f()
        ctx = mi.BSDFContext()
        ref = np.zeros((n, 3))
        for k in range(n):
            si.wi = mi.Vector3f(*wi[k].tolist())
            # Mitsuba returns f_r cos θo and keeps out-of-gamut negatives, which powitacq clips.
            ref[k] = np.maximum(np.array(b.eval(ctx, si, mi.Vector3f(*wo[k].tolist()))), 0)
        ref /= wo[:, 2:3].astype(np.float64)
        got = ev.eval_points(str(f), wi, wo).astype(np.float64)
        floor = 1e-4 * ref.max()
        rel = np.abs(got - ref) / np.maximum(ref, floor)
        assert np.percentile(rel, 99) <= 1e-3, (f.name, np.percentile(rel, 99))
        assert rel.max() <= 1e-2, (f.name, rel.max())


def test_fit_from_python_and_over_an_executor(ev):
    truth = dict(albedo=[0.2, 0.4, 0.6], f0=[0.05, 0.05, 0.05])
    spec = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick"
    r = ev.fit(spec, spec, data_params=truth, data_roughness=0.45, samples=2048)
    assert abs(r["params"]["roughness"][0] - 0.45) < 1e-3
    np.testing.assert_allclose(r["params"]["albedo"], truth["albedo"], rtol=2e-3)
    assert set(r["errors"]) == {"low-log", "ngan-l2", "log"}
    with pytest.raises(ValueError, match="unknown metric"):
        ev.fit(spec, spec, metric="l3")
    # The same fits through an executor's map: a process pool here (each worker its own
    # Evaluator), which a Dask Client's map replaces across machines.
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    files = [str(f) for f in rgl_files()[:2]]
    kw = dict(samples=1024, starts=2, iterations=150, theta_max=80.0)
    here = vkbrdf.fit_many(files, [spec], **kw)
    # Spawned, not forked: a child forked from a process holding a Vulkan device inherits its
    # driver's threads and locks half-taken.
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=spawn) as pool:
        there = vkbrdf.fit_many(files, [spec], map=pool.map, **kw)
    assert [f["data"] for f in there] == files
    for a, b in zip(here, there):
        assert a["params"] == b["params"] and a["error"] == b["error"]


def test_fit_many_over_a_dask_cluster():
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] is installed by `cargo xtask test`")
    spec = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick"
    files = [str(f) for f in rgl_files()[:2]]
    kw = dict(samples=1024, starts=2, iterations=150, theta_max=80.0)
    here = vkbrdf.fit_many(files, [spec], **kw)
    # Two worker processes on this machine: what a cluster's scheduler address would spread over
    # machines; each worker opens its own Evaluator.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            there = vkbrdf.fit_many(
                files, [spec], map=lambda f, xs: client.gather(client.map(f, list(xs))), **kw
            )
    assert [f["data"] for f in there] == files
    for a, b in zip(here, there):
        assert a["params"] == b["params"] and a["error"] == b["error"]
