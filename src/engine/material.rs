//! A model resolved for evaluation, once: its variant key, its f32 parameter block and the tables its
//! variant reads. The GPU kernels and the CPU twin both take a [`Material`], so a
//! multiple-scattering model can never be evaluated without its albedo table.

use std::sync::Arc;

use crate::cpu::lut::LutView;
use crate::error::{Error, Result};
use crate::model::{GpuParams, Model, MultiScatter, Output, VariantKey};
use crate::shader::Preamble;
use crate::shader::user::{Precision, USER_INCLUDE, translate};

/// A [`Model`] with everything its variant needs: made by [`crate::Evaluator::prepare`] (which
/// builds the tables a multiple-scattering variant reads) or by [`Material::new`] for variants
/// that read none.
#[derive(Clone, Debug)]
pub struct Material {
    model: Model,
    key: VariantKey,
    params: GpuParams,
    table: Option<Arc<LutView>>,
    /// A user file's translated source, f32 and f64.
    user: Option<Arc<[String; 2]>>,
}

impl Material {
    /// A material of a model whose variant reads no table; an error for a multiple-scattering
    /// model, whose albedo table only [`crate::Evaluator::prepare`] can build.
    ///
    /// ```
    /// use vkbrdf::{Material, Model};
    /// let m = Material::new(&Model::preset("ue4").unwrap()).unwrap();
    /// assert_eq!(m.key(), m.model().variant_key());
    /// assert!(Material::new(&Model::parse("d=ggx,ms=kulla-conty").unwrap()).is_err());
    /// ```
    pub fn new(model: &Model) -> Result<Material> {
        Material::with_table(model, None)
    }

    /// A material with the albedo table `table` (what a multiple-scattering variant reads; `None`
    /// for other variants). An error when the variant needs a table and none is given.
    pub fn with_table(model: &Model, table: Option<Arc<LutView>>) -> Result<Material> {
        let key = model.variant_key();
        let p = &model.params;
        if p.alpha_x.is_some() != p.alpha_y.is_some() {
            return Err(Error::invalid(
                "alpha_x and alpha_y are given together (both axes of the anisotropic lobe)",
            ));
        }
        if (p.anisotropy != 0.0 || p.alpha_x.is_some()) && !key.aniso {
            return Err(Error::invalid(format!(
                "model {}: anisotropy and alpha_x/alpha_y apply to the GGX and Beckmann microfacet lobes (d=ggx, d=beckmann) and to specular=ward, ward-bounded, ashikhmin-shirley",
                model.name
            )));
        }
        let coupled = model.specular == crate::model::Specular::AshikhminShirley
            || model.diffuse == crate::model::Diffuse::AshikhminShirley;
        if coupled && p.specular.iter().any(|&s| s > 1.0) {
            return Err(Error::invalid(format!(
                "model {}: Ashikhmin-Shirley's specular is its reflectance R_s and is at most 1 (got {:?})",
                model.name, p.specular
            )));
        }
        if key.aniso
            && key.specular == crate::model::Specular::AshikhminShirley
            && p.exponent.is_some()
        {
            return Err(Error::invalid(format!(
                "model {}: an anisotropic ashikhmin-shirley lobe takes its exponents from alpha_x, alpha_y (n = 2/alpha^2 - 2), not exponent",
                model.name
            )));
        }
        if key.aniso
            && key.specular == crate::model::Specular::Microfacet
            && (!matches!(
                key.geometry,
                crate::model::Geometry::SmithSeparable | crate::model::Geometry::SmithCorrelated
            ) || key.ms != MultiScatter::None)
        {
            return Err(Error::invalid(format!(
                "model {}: an anisotropic lobe takes g=smith-separable or g=smith-correlated (Λ at the projected roughness) and no ms=",
                model.name
            )));
        }
        if key.ms != MultiScatter::None && table.is_none() {
            return Err(Error::invalid(format!(
                "model {} uses ms={} and needs its albedo table: prepare it with Evaluator::prepare",
                model.name, key.ms
            )));
        }
        let user = match &model.user {
            Some(u) => Some(Arc::new([
                translate(&u.brdf, u.sweep, Precision::F32)?.text,
                translate(&u.brdf, u.sweep, Precision::F64)?.text,
            ])),
            None => None,
        };
        Ok(Material {
            model: model.clone(),
            key,
            user,
            params: model.gpu_params(),
            table: if key.ms == MultiScatter::None {
                None
            } else {
                table
            },
        })
    }

    /// The same material evaluating one term alone; an error when the model has no such term.
    pub fn with_output(&self, output: Output) -> Result<Material> {
        if self.is_user() {
            return match output {
                Output::Brdf => Ok(self.clone()),
                _ => Err(Error::invalid(format!(
                    "{}: a user file is one BRDF() function: its terms cannot be evaluated alone",
                    self.model.name
                ))),
            };
        }
        let mut m = self.clone();
        m.key = m.key.with_output(output)?;
        Ok(m)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The variant key: which code is compiled.
    pub fn key(&self) -> VariantKey {
        self.key
    }

    /// The parameters as the shaders see them.
    pub fn params(&self) -> GpuParams {
        self.params
    }

    /// Whether `user.comp` evaluates this material: a user's file (no CPU twin) or a measured
    /// file ([`Material::is_measured`]).
    pub fn is_user(&self) -> bool {
        self.user.is_some() || self.model.measured.is_some()
    }

    /// Whether this is a measured file: `user.comp` with its reconstruction, and a CPU twin.
    pub fn is_measured(&self) -> bool {
        self.model.measured.is_some()
    }

    /// The measured file's table, for a measured material.
    pub fn measured(&self) -> Option<&dyn crate::model::measured::Tabulated> {
        self.model.measured.as_ref().map(|m| &*m.table)
    }

    /// Whether the kernel builds this material's reconstruction in f64 (`MEASURED_F64`): a
    /// measured table that asks for it, on a device with shaderFloat64 (`float64`), unless
    /// `extra` keeps it in f32 (`MEASURED_F32`, the cost report's other row).
    pub fn measured_f64(&self, float64: bool, extra: &Preamble) -> bool {
        self.measured().is_some_and(|t| t.wants_f64()) && float64 && !extra.defines("MEASURED_F32")
    }

    /// The bytes binding 0 holds: the catalogue's parameter block, or a user file's values.
    pub fn param_bytes(&self) -> Vec<u8> {
        if let Some(t) = self.measured() {
            return bytemuck::cast_slice(&t.header()).to_vec();
        }
        match &self.model.user {
            Some(u) => bytemuck::cast_slice(&u.param_block()).to_vec(),
            None => bytemuck::bytes_of(&self.params).to_vec(),
        }
    }

    /// The defines (and, for a user file, the translated source) that select this material's code.
    pub fn preamble(&self, precision: Precision) -> Preamble {
        if let Some(t) = self.measured() {
            let p = Preamble::new().flag(t.define(), true);
            return t.flags().into_iter().fold(p, |p, f| p.flag(f, true));
        }
        match &self.user {
            Some(src) => {
                let p = Preamble::new().source(
                    USER_INCLUDE,
                    src[usize::from(precision == Precision::F64)].clone(),
                );
                p.flag("USER_F64", precision == Precision::F64)
            }
            None => Preamble::for_variant(&self.key),
        }
    }

    /// A compile error of a user file in the file's terms (its lines, the offending line); any
    /// other error as it is.
    pub fn explain(&self, e: Error) -> Error {
        match (&self.model.user, e) {
            (Some(u), Error::Shader { log, .. })
                if log.contains(crate::shader::reflect::FOREIGN) =>
            {
                Error::invalid(crate::shader::user::explain_foreign(&u.brdf, &log))
            }
            (Some(u), Error::Shader { log, .. }) if log.trim() == "internal error" => {
                Error::invalid(format!(
                    "{}: the compiler gave up (`internal error`): it ran out of the {} MiB it may use (a macro that expands without bound?) or met a construct it cannot handle",
                    u.path,
                    crate::shader::USER_COMPILE_LIMITS.memory_bytes >> 20
                ))
            }
            (Some(u), Error::Shader { log, .. }) => Error::invalid(format!(
                "GLSL error: {}",
                crate::shader::user::map_log(&u.brdf, &log)
            )),
            (Some(u), Error::Timeout(s)) => Error::invalid(format!(
                "{}: its shader ran past the {s} s fence timeout (a loop that never ends?); the device was abandoned (VKBRDF_FENCE_TIMEOUT_S sets the limit)",
                u.path
            )),
            (_, e) => e,
        }
    }

    /// A name for the compiled variant in messages: the variant key, or the file.
    pub fn label(&self) -> String {
        if let Some(m) = &self.model.measured {
            return m.path.clone();
        }
        match &self.model.user {
            Some(u) => u.path.clone(),
            None => self.key.to_string(),
        }
    }

    /// The albedo table, for multiple-scattering variants.
    pub fn table(&self) -> Option<&LutView> {
        self.table.as_deref()
    }
}
