"""`fit` against another optimiser on the same samples (benches/fit_oracle.py): scipy's bounded
least_squares from a scrambled-Sobol multistart, its metric written in numpy from Löw et al.'s
formula. vkbrdf's fitted error must be within 1 % of the oracle's best. scipy is installed by
`cargo xtask test`; the full table over the seven files and four models is in docs/fitting.md."""

import os
import sys
from pathlib import Path

import numpy as np
import pytest

import vkbrdf

ROOT = Path(__file__).resolve().parents[2]
RGL = Path(os.environ.get("VKBRDF_RGL_DIR", ROOT.parent / "shared" / "data" / "rgl"))
sys.path.insert(0, str(ROOT / "benches"))
fit_oracle = pytest.importorskip("fit_oracle", reason="benches/fit_oracle.py needs scipy")


@pytest.mark.parametrize(
    "name,model",
    [
        ("colodur_napoli_4f_rgb.bsdf", "diffuse=lambert,d=beckmann,g=smith-correlated,f=schlick"),
        ("paper_white_rgb.bsdf", "ue4"),
    ],
)
def test_fit_is_within_a_percent_of_scipy(name, model):
    path = str(RGL / name)
    assert Path(path).is_file(), f"the RGL-EPFL files are read from {RGL} (VKBRDF_RGL_DIR)"
    samples, theta_max = 2048, 80.0
    wi, wo = vkbrdf.fit_samples(samples, theta_max, 1)
    with vkbrdf.Evaluator() as ev:
        r = ev.fit(path, model, samples=samples, theta_max=theta_max)
        data = np.asarray(ev.eval_points(path, wi, wo), dtype=np.float64).reshape(-1, 3)
        # The same metric in numpy at vkbrdf's fitted point, from its own values.
        fitted = dict(r["params"])
        rough = fitted.pop("roughness")[0]
        params = {k: (v if len(v) > 1 else v[0]) for k, v in fitted.items()}
        vals = np.asarray(ev.eval_points(model, wi, wo, roughness=[rough], params=params))
        mine = float(np.sum(fit_oracle.low_log(vals.reshape(-1, 3), data, wi[:, 2:3]) ** 2))
        assert mine == pytest.approx(r["error"], rel=1e-4)
        best, calls = fit_oracle.oracle(ev, model, {}, r["free"], wi, wo, data, 8, 0)
    assert calls > 100
    assert r["error"] <= 1.01 * best, (r["error"], best)


def test_the_sample_set_is_fits():
    wi, wo = vkbrdf.fit_samples(1000, 80.0, 1)
    assert wi.shape == wo.shape == (1000, 3) and wi.dtype == np.float32
    assert np.all(wi[:, 2] >= np.cos(np.radians(80.0)) - 1e-6)
    assert np.allclose(np.linalg.norm(wo, axis=1), 1.0, atol=1e-6)
    with pytest.raises(ValueError):
        vkbrdf.fit_samples(0)


def test_fit_on_merls_bins_from_python():
    spec = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick"
    with vkbrdf.Evaluator() as ev:
        r = ev.fit(spec, spec, data_roughness=0.45, samples="bins", theta_max=40.0, starts=4)
        assert "MERL's bins" in r["samples"]
        assert abs(r["params"]["roughness"][0] - 0.45) < 1e-3
        with pytest.raises(ValueError, match="bins"):
            ev.fit(spec, spec, samples="all")
