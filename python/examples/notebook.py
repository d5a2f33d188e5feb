# %% [markdown]
# # vkbrdf from Python
#
# A notebook in cells (`# %%`: VS Code, Jupyter's jupytext, or `python notebook.py`): evaluate
# GGX on the device, look at a slice, run the white furnace and plot E(μ), compare two models.
# Pictures go to `OUT` (default: the current folder).

# %%
import os
from pathlib import Path

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt
import numpy as np

import vkbrdf

OUT = Path(os.environ.get("OUT", "."))
ev = vkbrdf.Evaluator()
print(ev, "-", ev.device["driver"])

# %% [markdown]
# ## GGX over a grid
# Axes in degrees; the result is `[roughness, θi, θo, φ, rgb]`, float32, written by the device.

# %%
ggx = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick"
theta = np.linspace(0, 90, 91)
f = ev.eval(ggx, theta_i=theta, theta_o=theta, phi="0:360:181", roughness=[0.2, 0.5, 0.8])
print(f.shape, f.dtype, "peak", f.max())

# %% [markdown]
# ## A slice: θi against θo in the mirror plane (φ = 180°), log scale

# %%
fig, axes = plt.subplots(1, 3, figsize=(12, 4.2), constrained_layout=True)
for ax, k, r in zip(axes, range(3), (0.2, 0.5, 0.8)):
    im = ax.imshow(
        np.log10(f[k, :, :, 90, 1] + 1e-4), origin="lower", extent=(0, 90, 0, 90), cmap="magma"
    )
    ax.set(title=f"roughness {r}", xlabel="θo (deg)", ylabel="θi (deg)")
fig.colorbar(im, ax=axes, label="log10 f_r (green)")
fig.savefig(OUT / "slice.png", dpi=100)

# %% [markdown]
# ## The white furnace: directional albedo E(μ) with its Monte Carlo error bar
# The specular lobe alone with F = 1: what single scattering loses at high roughness shows as E < 1.

# %%
lobe = "d=ggx,g=smith-correlated,f=schlick"
furnace = ev.check(lobe, roughness=[0.2, 0.5, 0.8], params={"f0": 1})
print("energy conserving:", furnace["energy_conserving"], "max E", furnace["max_albedo"])
fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
for r in (0.2, 0.5, 0.8):
    rows = [row for row in furnace["albedo"] if abs(row["roughness"] - r) < 1e-9]
    mu = [row["mu"] for row in rows]
    e = [row["albedo"][1] for row in rows]
    err = [3 * row["albedo_err"][1] for row in rows]
    ax.errorbar(mu, e, yerr=err, label=f"r = {r}", capsize=2)
ax.set(xlabel="μ = cos θo", ylabel="E(μ)", title="white furnace of the GGX lobe, F = 1 (±3σ)")
ax.legend()
fig.savefig(OUT / "furnace.png", dpi=100)

# %% [markdown]
# ## Two models side by side: GGX against Beckmann at the same α, and the GPU against f64

# %%
beckmann = "diffuse=lambert,d=beckmann,g=smith-separable,f=schlick"
grid = dict(theta_i=45, theta_o=theta, phi=[0.0, 180.0], alpha=0.25)
a = ev.eval(ggx, **grid)[0, 0, :, 1, 1]
b = ev.eval(beckmann, **grid)[0, 0, :, 1, 1]
ref = ev.eval(ggx, backend="cpu-f64", **grid)[0, 0, :, 1, 1]
print("GGX f32 vs f64, max relative error:", np.max(np.abs(a - ref) / np.maximum(ref, 1e-30)))
p = ev.parity(ggx, roughness=[0.5], theta_i="0:90:31", theta_o="0:90:31", phi="0:360:61")
print("parity:", p["pass"], "max rel", p["max_rel_err"], "tolerance", p["tolerance"])
fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
ax.semilogy(theta, a, label="GGX")
ax.semilogy(theta, b, label="Beckmann")
ax.set(xlabel="θo (deg), mirror plane", ylabel="f_r (green)", title="θi = 45°, α = 0.25")
ax.legend()
fig.savefig(OUT / "compare.png", dpi=100)

# %%
ev.close()
