//! The albedo tables as files engines load: EXR (R = E(μ, α), G = E_avg(α)) and `.npy` with a JSON
//! sidecar naming the axes.

use crate::cpu::lut::LutView;
use crate::engine::tables::{MU_MIN, axis, single_scatter};
use crate::error::Result;
use crate::model::Model;

/// Writes a table: EXR (R = E(μ, α), G = E_avg(α); x = μ node, y = α node, bottom row α = 0) and/or
/// `.npy` (float32 [n_alpha, n_mu]) with a JSON sidecar naming the axes and E_avg.
pub fn write(
    t: &LutView,
    model: &Model,
    exr: Option<&std::path::Path>,
    npy: Option<&std::path::Path>,
) -> Result<()> {
    let (nm, na) = (t.n_mu, t.n_alpha);
    let x_nodes = axis(nm, false);
    let alpha_nodes = axis(na, t.alpha_r);
    let axes = format!(
        "x: mu nodes {} ({} endpoints in {}); y: alpha nodes ({} endpoints in {}), bottom row alpha = 0; R = E(mu, alpha) with F = 1, G = E_avg(alpha)",
        nm,
        nm,
        ["mu", "sqrt(mu)", "sqrt(t), t = mu/(mu + alpha sin(theta))"][t.mu_axis.min(2) as usize],
        na,
        if t.alpha_r {
            "r = sqrt(alpha)"
        } else {
            "alpha"
        }
    );
    if let Some(p) = exr {
        let mut rgb = vec![0f32; nm * na * 3];
        for j in 0..na {
            let row = na - 1 - j;
            for i in 0..nm {
                rgb[(row * nm + i) * 3] = 1.0 - t.data[j * nm + i];
                rgb[(row * nm + i) * 3 + 1] = 1.0 - t.data[na * nm + j];
            }
        }
        super::exr::Slice {
            width: nm,
            height: na,
            layers: vec![(String::new(), rgb)],
            attributes: vec![
                (
                    "model".into(),
                    single_scatter(model).variant_key().to_string(),
                ),
                ("axes".into(), axes.clone()),
                ("mu_min".into(), MU_MIN.to_string()),
            ],
        }
        .write(p)?;
    }
    if let Some(p) = npy {
        let e: Vec<f32> = t.data[..na * nm].iter().map(|c| 1.0 - c).collect();

        let mu_axis_doc = [
            "x = mu",
            "x = sqrt(mu)",
            "x = sqrt(t), t = mu / (mu + alpha sqrt(1 - mu^2)), mu nodes per alpha row",
        ][t.mu_axis.min(2) as usize];
        let side = serde_json::json!({
            "model": single_scatter(model).variant_key().to_string(),
            "shape": [na, nm],
            "layout": "E[alpha_index][mu_index], float32, C order",
            "x_nodes": x_nodes,
            "alpha_nodes": alpha_nodes,
            "mu_axis": mu_axis_doc,
            "alpha_axis": if t.alpha_r { "uniform in r = sqrt(alpha), endpoints" } else { "uniform in alpha, endpoints" },
            "mu_min_integrated": MU_MIN,
            "e_avg": t.data[na * nm..].iter().map(|c| 1.0 - c).collect::<Vec<f32>>(),
            "interpolation": "bilinear in (axis coordinate of mu, axis coordinate of alpha)",
        });
        super::write_npy_with_sidecar(
            p,
            &[na as u64, nm as u64],
            &e,
            Some(&p.with_extension("json")),
            side,
        )?;
    }
    Ok(())
}

/// Writes a split-sum DFG table as engines load it: EXR with R = DFG.x (∫ Fc Gv) and
/// G = DFG.y (∫ Gv = E with F = 1), x = μ texel, y = perceptual roughness texel with r = 0 at the
/// bottom row (f32, or f16 with `half`), and/or `.npy` float32 [r, μ, 2] with a JSON sidecar.
pub fn write_dfg(
    t: &crate::analysis::dfg::DfgTable,
    exr: Option<&std::path::Path>,
    half: bool,
    npy: Option<&std::path::Path>,
) -> Result<()> {
    let n = t.n;
    let about = "split-sum DFG of GGX with height-correlated Smith (Karis 2013; Filament's multiple-scattering form): R = DFG.x = integral of Fc Gv, G = DFG.y = integral of Gv = E(mu) with F = 1; specular albedo = mix(DFG.x, DFG.y, f0), energy compensation 1 + f0 (1/DFG.y - 1)";
    let axes = format!(
        "texel centres: x = mu = (i + 0.5)/{n}, y = perceptual roughness r = (j + 0.5)/{n} (alpha = r^2), r = 0 at the bottom row"
    );
    if let Some(p) = exr {
        let (mut r, mut g) = (vec![0f32; n * n], vec![0f32; n * n]);
        for j in 0..n {
            // EXR rows run top to bottom: roughness row j is image row n - 1 - j.
            let row = n - 1 - j;
            for i in 0..n {
                r[row * n + i] = t.values[j * n + i][0];
                g[row * n + i] = t.values[j * n + i][1];
            }
        }
        super::exr::write_channels(
            p,
            n,
            n,
            &[("R", &r), ("G", &g)],
            half,
            &[
                ("table".into(), about.into()),
                ("axes".into(), axes.clone()),
                ("quadrature_panels".into(), t.panels.to_string()),
            ],
        )?;
    }
    if let Some(p) = npy {
        let flat: Vec<f32> = t.values.iter().flat_map(|v| [v[0], v[1]]).collect();
        let side = serde_json::json!({
            "table": about,
            "shape": [n, n, 2],
            "layout": "dfg[r_index][mu_index][x, y], float32, C order",
            "axes": axes,
            "mu_nodes": (0..n).map(|i| crate::analysis::dfg::node(i, n)).collect::<Vec<_>>(),
            "r_nodes": (0..n).map(|j| crate::analysis::dfg::node(j, n)).collect::<Vec<_>>(),
            "quadrature_panels": t.panels,
            "interpolation": "bilinear at texel centres, clamp to edge",
        });
        super::write_npy_with_sidecar(
            p,
            &[n as u64, n as u64, 2],
            &flat,
            Some(&p.with_extension("json")),
            side,
        )?;
    }
    Ok(())
}
