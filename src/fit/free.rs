//! The free parameters of a fit: which a model's terms read, their boxes, and the sets that
//! cannot be told apart.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::model::{Model, PARAMS, TermEnum};

/// One free parameter: a model's `--set` name (or `roughness`, the grid's perceptual r), its
/// channels (one value for all three in an RGB parameter's grey fit is not done: each channel is
/// its own coordinate), its box and whether it is searched in log scale.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Free {
    /// The name `--set` takes, or `roughness`.
    pub name: String,
    /// 1 or 3 coordinates.
    pub channels: usize,
    /// Lower end of the box.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Searched in log scale (a range over decades).
    pub log: bool,
}

impl Free {
    /// The parameter's value at `t` of its unit interval (clamped to it): linear, or geometric
    /// where [`Free::log`], kept inside [lo, hi] (exp(ln hi) can round past hi), its ends exact.
    ///
    /// ```
    /// let f = vkbrdf::fit::Free { name: "specular".into(), channels: 1, lo: 1e-4, hi: 100.0, log: true };
    /// assert_eq!(f.value(1.0), 100.0);
    /// assert!((f.value(0.5) - 0.1).abs() < 1e-12);
    /// ```
    pub fn value(&self, t: f64) -> f64 {
        // The box's faces exactly (exp(ln lo) is not lo).
        if t <= 0.0 {
            return self.lo;
        }
        if t >= 1.0 {
            return self.hi;
        }
        let v = if self.log {
            (self.lo.ln() + t * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + t * (self.hi - self.lo)
        };
        v.clamp(self.lo, self.hi)
    }
}

/// The parameters `model` reads, term by term, in catalogue order.
pub fn model_params(model: &Model) -> Vec<&'static str> {
    let k = model.variant_key();
    let mut names: Vec<&'static str> = Vec::new();
    for list in [
        k.diffuse.params(),
        k.specular.params(),
        if k.specular == crate::model::Specular::Microfacet {
            k.ndf.params()
        } else {
            &[]
        },
        k.fresnel.params(),
        k.weighting.params(),
        k.ms.params(),
    ] {
        for n in list {
            if !names.contains(n) {
                names.push(n);
            }
        }
    }
    names
}

/// The free set: `names` as given (`all`, or none given: every continuous parameter the model's
/// terms read, and roughness), each checked against the model. Returns the set and notes on what
/// was fixed: `metallic` at its value where `f0` is free (f0 replaces the metallic mix, so the two
/// cannot be identified together) or the model has no f0 (metallic then only scales the diffuse,
/// as albedo does), `exponent` unless named (it overrides the roughness map), the
/// anisotropic parameters unless named (an isotropic fit). These rules are the catalogue's: a user
/// file's parameters are all free unless `names` picks some.
pub fn free_set(model: &Model, names: Option<&[String]>) -> Result<(Vec<Free>, Vec<String>)> {
    if model.is_measured() {
        return Err(Error::invalid(format!(
            "{}: a measured file has no parameters to fit (it is the data: --data)",
            model.name
        )));
    }
    let mut notes = Vec::new();
    let reads: Vec<String> = match &model.user {
        Some(u) => u
            .brdf
            .params
            .iter()
            .filter(|p| {
                matches!(
                    p.kind,
                    crate::model::user::UserKind::Float { .. }
                        | crate::model::user::UserKind::Color
                )
            })
            .map(|p| p.name.clone())
            .collect(),
        None => {
            let mut v: Vec<String> = model_params(model)
                .into_iter()
                .filter(|n| {
                    PARAMS
                        .iter()
                        .find(|p| p.name == *n)
                        .is_some_and(|p| !p.choice)
                })
                .map(String::from)
                .collect();
            v.push("roughness".into());
            v
        }
    };
    let wanted: Vec<String> = match names {
        Some(n) if !(n.len() == 1 && n[0] == "all") => {
            for x in n {
                if !reads.contains(x) {
                    return Err(Error::invalid(format!(
                        "--free {x}: model {} does not read it (it reads {})",
                        model.name,
                        reads.join(", ")
                    )));
                }
            }
            n.to_vec()
        }
        // A user file's parameters mean what its author wrote: every one is free.
        _ if model.user.is_some() => reads.clone(),
        given => {
            let mut v = reads.clone();
            let f0 = v.iter().any(|x| x == "f0");
            let albedo = v.iter().any(|x| x == "albedo");
            // metallic where f0 is free (f0 replaces the metallic mix) or where the model has no
            // f0 (metallic then only scales the diffuse, as albedo does), then, unless `all`, the
            // parameters a default fit leaves as they are.
            let mut fixed: Vec<&str> = if f0 || albedo {
                vec!["metallic"]
            } else {
                vec![]
            };
            if given.is_none() {
                fixed.extend([
                    "exponent",
                    "anisotropy",
                    "alpha_x",
                    "alpha_y",
                    "f90",
                    "oren_nayar_l2",
                    "blinn_norm",
                    "tangent_rotation",
                    "gamma",
                ]);
            }
            for d in fixed {
                if v.iter().any(|x| x == d) {
                    v.retain(|x| x != d);
                    notes.push(format!("{d} fixed at its value"));
                }
            }
            v
        }
    };
    let catalogue = model.user.is_none();
    if catalogue && wanted.iter().any(|x| x == "f0") && wanted.iter().any(|x| x == "metallic") {
        return Err(Error::invalid(
            "--free f0 and metallic together: f0 replaces the metallic mix, so they cannot be told apart (free one)",
        ));
    }
    if catalogue
        && !reads.iter().any(|x| x == "f0")
        && wanted.iter().any(|x| x == "albedo")
        && wanted.iter().any(|x| x == "metallic")
    {
        return Err(Error::invalid(format!(
            "--free albedo and metallic together: model {} has no f0, so metallic only scales the diffuse, as albedo does, and they cannot be told apart (free one)",
            model.name
        )));
    }
    if catalogue
        && wanted.iter().any(|x| x == "exponent")
        && wanted.iter().any(|x| x == "roughness")
    {
        return Err(Error::invalid(
            "--free exponent and roughness together: the exponent overrides the roughness map (free one)",
        ));
    }
    let mut out = Vec::new();
    for name in wanted {
        if name == "roughness" {
            out.push(Free {
                name,
                channels: 1,
                lo: 0.01,
                hi: 1.0,
                log: true,
            });
            continue;
        }
        if let Some(u) = &model.user {
            let (_, p) = u.brdf.param(&name)?;
            let (lo, hi, ch) = match p.kind {
                crate::model::user::UserKind::Float { min, max } => (min, max, 1),
                _ => (0.0, 1.0, 3),
            };
            out.push(Free {
                log: lo > 0.0 && hi / lo > 100.0,
                name,
                channels: ch,
                lo,
                hi,
            });
            continue;
        }
        let p = PARAMS
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| Error::invalid(format!("--free {name}: no such parameter")))?;
        let lo = if p.min_exclusive || (p.min <= 0.0 && p.max / 1e-3 > 1e4) {
            p.min.max(1e-4)
        } else {
            p.min
        };
        // Ashikhmin-Shirley's specular is its reflectance R_s, at most 1 (the material refuses more).
        let coupled = matches!(model.specular, crate::model::Specular::AshikhminShirley)
            || matches!(model.diffuse, crate::model::Diffuse::AshikhminShirley);
        let hi = if name == "specular" && coupled {
            1.0
        } else {
            p.max
        };
        out.push(Free {
            log: lo > 0.0 && hi / lo > 100.0,
            name,
            channels: p.channels,
            lo,
            hi,
        });
    }
    if out.is_empty() {
        return Err(Error::invalid("nothing to fit: the free set is empty"));
    }
    Ok((out, notes))
}
