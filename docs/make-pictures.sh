#!/usr/bin/env bash
# Regenerates the README's pictures (PNG previews of the EXR outputs) on the default device.
set -euo pipefail
cd "$(dirname "$0")/.."
B=target/release/vkbrdf
cargo build --release -q
out=docs/img
tmp=$(mktemp -d)
for m in classic oren-nayar-blinn frostbite ue4; do
  $B sphere --model $m --light-theta 45 --roughness 0.4 --size 192 --out "$tmp/$m.exr" --png "$out/sphere-$m.png" >/dev/null
done
# A user file, anisotropic: Ward 1992 brushed along the image x axis.
$B sphere --model tests/data/brdf/ward.brdf --set alpha_x=0.05 --set alpha_y=0.4 --light-theta 40 --size 256 --out "$out/sphere-ward-file.png" >/dev/null
for m in ue4 frostbite; do
  $B slice --model $m --rusinkiewicz --phi-d 90 --size 192 --fix roughness=0.4 --out "$tmp/r-$m.exr" --png "$out/rusinkiewicz-$m.png" >/dev/null
done
for d in gaussian beckmann ggx berry; do
  $B slice --model "d=$d,g=smith-correlated,f=none" --term d --rusinkiewicz --size 192 --fix roughness=0.4 --out "$tmp/d-$d.exr" --png "$out/d-$d.png" >/dev/null
done
$B slice --model ue4 --x theta-o --y phi --theta-o 0:90:181 --phi 0:360:361 --fix theta-i=60 --fix roughness=0.3 --out "$tmp/ue4-to-phi.exr" --png "$out/ue4-theta-o-phi.png" >/dev/null
# The throughput table as bars, and the cost report's table and plot (both time the device).
$B bench --runs 5 --json "$tmp/bench.json" --plot "$out/bench.png" >/dev/null
$B cost --json docs/cost.json --md docs/cost.md --plot "$out/cost.png" >/dev/null
# Fits (docs/fitting.md): a measured file's spheres and θh slices, the seven files × four models.
rgl=${VKBRDF_RGL_DIR:-../shared/data/rgl}
$B fit --data "$rgl/cc_iris_purple_gem_rgb.bsdf" --theta-max 80 --png "$out/fit_spheres.png" --plot "$out/fit_slices.png" >/dev/null
$B fit --data "$rgl" --model diffuse=lambert,d=ggx,g=smith-correlated,f=schlick \
  --model diffuse=lambert,d=beckmann,g=smith-correlated,f=schlick --model ue4 \
  --model diffuse=ashikhmin-shirley,specular=ashikhmin-shirley --theta-max 80 --heatmap "$out/fit_heatmap.png" >/dev/null
# The explorer and the report, in headless Chromium (chromium, chromium-driver, selenium).
python3 docs/screenshots.py >/dev/null
rm -rf "$tmp"
echo "pictures in $out/"
