//! Automatic culling under an accuracy budget: for each optional effect or approximation a material
//! uses, measure what dropping or approximating it changes on the scene's own grid against the f64
//! reference of the full material, and keep the cheapest configuration whose error stays under the
//! budget. Never drops an effect whose measured effect exceeds it.

use serde::Serialize;

use crate::analysis::parity::max_rel;
use crate::engine::{Evaluator, Material, rounded_dirs, try_eval_cpu};
use crate::error::Result;
use crate::grid::Grid;
use crate::model::{Diffuse, Fresnel, Geometry, Model, MultiScatter, Ndf, Specular};

/// One decision.
#[derive(Clone, Debug, Serialize)]
pub struct Decision {
    /// The axis: "multiple scattering", "fresnel", "masking-shadowing", "diffuse", "precision".
    pub axis: &'static str,
    /// From → to.
    pub change: String,
    /// Max relative error of the candidate configuration against the full material in f64.
    pub error: f64,
    /// Median GPU kernel time before, s.
    pub time_before_s: f64,
    /// Median GPU kernel time of the candidate, s.
    pub time_after_s: f64,
    /// Whether the change was kept.
    pub kept: bool,
    /// Why.
    pub why: String,
}

fn kernel_time(ev: &Evaluator, m: &Material, grid: &Grid) -> Result<f64> {
    let mut t: Vec<f64> = (0..3)
        .map(|_| ev.eval(m, grid).map(|r| r.kernel_s))
        .collect::<Result<_>>()?;
    t.sort_by(f64::total_cmp);
    Ok(t[1])
}

/// The candidates for one model, in the order they are tried.
fn candidates(m: &Model) -> Vec<(&'static str, Model, String)> {
    let mut out = Vec::new();
    let k = m.variant_key();
    if k.specular == Specular::Microfacet && k.ms != MultiScatter::None {
        let mut c = m.clone();
        c.ms = MultiScatter::None;
        out.push(("multiple scattering", c, format!("ms={} -> none", k.ms)));
    }
    if k.specular == Specular::Microfacet
        && matches!(k.fresnel, Fresnel::Dielectric | Fresnel::Conductor)
    {
        let mut c = m.clone();
        let (_, f1) = crate::engine::tables::fresnel_averages(m);
        c.fresnel = Fresnel::Schlick;
        let _ = c.set("f0", &f1.map(f64::from));
        let _ = c.set("f90", &[1.0]);
        out.push((
            "fresnel",
            c,
            format!("f={} -> schlick (F0 = exact F(1))", k.fresnel),
        ));
    }
    if k.specular == Specular::Microfacet && k.geometry == Geometry::SmithCorrelated {
        let mut alts = vec![Geometry::SmithSeparable];
        if k.ndf == Ndf::Ggx {
            alts.push(Geometry::SmithCorrelatedFast);
            alts.push(Geometry::Schlick);
        }
        for g in alts {
            let mut c = m.clone();
            c.geometry = g;
            out.push(("masking-shadowing", c, format!("g=smith-correlated -> {g}")));
        }
    }
    if k.diffuse == Diffuse::OrenNayar {
        let mut c = m.clone();
        c.diffuse = Diffuse::OrenNayarFast;
        out.push(("diffuse", c, "diffuse=oren-nayar -> oren-nayar-fast".into()));
    }
    out
}

/// Culls `m` under `tolerance` on `grid`; returns the chosen material and the decisions.
pub fn cull(
    ev: &Evaluator,
    m: &Model,
    grid: &Grid,
    tolerance: f64,
) -> Result<(Material, Vec<Decision>)> {
    let full = ev.prepare(m)?;
    let reference: Vec<f64> = try_eval_cpu(&full, grid, &rounded_dirs(grid))?;
    let (dirs, roughs) = (grid.dirs(), grid.roughness.len());
    let err_of = |c: &Material| -> Result<f64> {
        let v = ev.eval(c, grid)?.values;
        let v: Vec<f64> = v.into_iter().map(f64::from).collect();
        Ok(max_rel(&v, &reference, dirs, roughs))
    };
    let mut decisions = Vec::new();
    // Precision: the GPU path is f32; what f32 itself costs against f64.
    let f32_err = err_of(&full)?;
    decisions.push(Decision {
        axis: "precision",
        change: "f64 -> f32 (GPU)".into(),
        error: f32_err,
        time_before_s: 0.0,
        time_after_s: 0.0,
        kept: f32_err <= tolerance,
        why: if f32_err <= tolerance {
            "f32 is within the budget".into()
        } else {
            "f32 alone exceeds the budget: evaluate this material with --backend cpu-f64".into()
        },
    });
    let mut current = full.clone();
    let mut t_cur = kernel_time(ev, &current, grid)?;
    for (axis, proposal, change) in candidates(full.model()) {
        // Apply the proposal's change to the current configuration (earlier changes may be kept).
        let mut cand = current.model().clone();
        match axis {
            "multiple scattering" => cand.ms = proposal.ms,
            "fresnel" => {
                cand.fresnel = proposal.fresnel;
                cand.params.f0 = proposal.params.f0;
                cand.params.f90 = proposal.params.f90;
            }
            "masking-shadowing" => {
                // One replacement of the height-correlated term at most: the first that fits.
                if current.model().geometry != full.model().geometry {
                    continue;
                }
                cand.geometry = proposal.geometry;
            }
            _ => cand.diffuse = proposal.diffuse,
        }
        let cand = ev.prepare(&cand)?;
        let e = err_of(&cand)?;
        let t = kernel_time(ev, &cand, grid)?;
        let (kept, why) = if e > tolerance {
            (
                false,
                format!("its effect {e:.2e} exceeds the budget {tolerance:.0e}"),
            )
        } else if t > t_cur {
            (
                false,
                format!(
                    "within budget ({e:.2e}) but not faster here ({:.1} ms vs {:.1} ms)",
                    t * 1e3,
                    t_cur * 1e3
                ),
            )
        } else {
            (
                true,
                format!(
                    "within budget ({e:.2e}), saves {:.1} ms ({:.0}%)",
                    (t_cur - t) * 1e3,
                    100.0 * (t_cur - t) / t_cur.max(1e-12)
                ),
            )
        };
        decisions.push(Decision {
            axis,
            change,
            error: e,
            time_before_s: t_cur,
            time_after_s: t,
            kept,
            why,
        });
        if kept {
            current = cand;
            t_cur = t;
        }
    }
    Ok((current, decisions))
}
