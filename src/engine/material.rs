//! A model resolved for evaluation, once: its variant key, its f32 parameter block and the tables its
//! variant reads. The GPU kernels and the CPU twin both take a [`Material`], so a
//! multiple-scattering model can never be evaluated without its albedo table.

use std::sync::Arc;

use crate::cpu::lut::LutView;
use crate::error::{Error, Result};
use crate::model::{GpuParams, Model, MultiScatter, Output, VariantKey};

/// A [`Model`] with everything its variant needs: made by [`crate::Evaluator::prepare`] (which
/// builds the tables a multiple-scattering variant reads) or by [`Material::new`] for variants
/// that read none.
#[derive(Clone, Debug)]
pub struct Material {
    model: Model,
    key: VariantKey,
    params: GpuParams,
    table: Option<Arc<LutView>>,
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
        if key.ms != MultiScatter::None && table.is_none() {
            return Err(Error::invalid(format!(
                "model {} uses ms={} and needs its albedo table: prepare it with Evaluator::prepare",
                model.name, key.ms
            )));
        }
        Ok(Material {
            model: model.clone(),
            key,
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

    /// The albedo table, for multiple-scattering variants.
    pub fn table(&self) -> Option<&LutView> {
        self.table.as_deref()
    }
}
