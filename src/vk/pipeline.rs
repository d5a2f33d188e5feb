//! Compute pipelines: a module, its descriptor-set and pipeline layouts, created through the
//! device's pipeline cache.

use std::sync::Arc;

use ash::vk;

use super::conv::descriptor_type;
use super::device::{Gpu, Shared};
use super::vkerr;
use crate::error::{Error, Result};

/// A compute pipeline with its layout: `bindings` buffers at set 0 (each a uniform or storage
/// buffer) and a push-constant block.
pub struct Pipeline {
    shared: Arc<Shared>,
    module: vk::ShaderModule,
    pub(super) set_layout: vk::DescriptorSetLayout,
    pub(super) layout: vk::PipelineLayout,
    pub(super) pipeline: vk::Pipeline,
    pub(super) bindings: u32,
    /// Bit b set: binding b is a uniform buffer (else a storage buffer).
    pub(super) uniform_mask: u32,
    pub(super) push_size: u32,
}

/// How a shader reads one binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Binding {
    /// A storage buffer (`buffer` block).
    Storage,
    /// A uniform buffer (`uniform` block): small read-only inputs, which llvmpipe loads without its
    /// per-lane storage-buffer loop.
    Uniform,
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        if self.shared.is_abandoned() {
            return;
        }
        // SAFETY: no dispatch is in flight (dispatch waits), so the handles are unused; each is
        // destroyed once.
        unsafe {
            let d = &self.shared.device;
            d.destroy_pipeline(self.pipeline, None);
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_descriptor_set_layout(self.set_layout, None);
            d.destroy_shader_module(self.module, None);
        }
    }
}

impl Gpu {
    /// A compute pipeline from SPIR-V words with `bindings` storage buffers and a push block.
    pub fn pipeline(&self, spirv: &[u32], bindings: u32, push_size: u32) -> Result<Pipeline> {
        let kinds = vec![Binding::Storage; bindings as usize];
        self.pipeline_with(spirv, &kinds, push_size)
    }

    /// A compute pipeline whose set-0 bindings are `kinds`, in order.
    pub fn pipeline_with(
        &self,
        spirv: &[u32],
        kinds: &[Binding],
        push_size: u32,
    ) -> Result<Pipeline> {
        let bindings = kinds.len() as u32;
        let uniform_mask = kinds
            .iter()
            .enumerate()
            .filter(|(_, k)| **k == Binding::Uniform)
            .fold(0u32, |m, (i, _)| m | (1 << i));
        let d = &self.shared.device;
        let minfo = vk::ShaderModuleCreateInfo::default().code(spirv);
        // SAFETY: `spirv` is a complete module produced by shaderc.
        let module = unsafe { d.create_shader_module(&minfo, None) }
            .map_err(vkerr("vkCreateShaderModule"))?;
        let binds: Vec<_> = (0..bindings)
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(descriptor_type(uniform_mask, b))
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let slinfo = vk::DescriptorSetLayoutCreateInfo::default().bindings(&binds);
        // Build the rest into a Pipeline as we go, so an error drops what exists.
        let mut p = Pipeline {
            shared: self.shared.clone(),
            module,
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            bindings,
            uniform_mask,
            push_size,
        };
        // SAFETY: valid device; destroying null handles in Drop is allowed.
        p.set_layout = unsafe { d.create_descriptor_set_layout(&slinfo, None) }
            .map_err(vkerr("vkCreateDescriptorSetLayout"))?;
        let ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(push_size.max(4))];
        let layouts = [p.set_layout];
        let linfo = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&layouts)
            .push_constant_ranges(&ranges);
        // SAFETY: as above.
        p.layout = unsafe { d.create_pipeline_layout(&linfo, None) }
            .map_err(vkerr("vkCreatePipelineLayout"))?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(p.module)
            .name(c"main");
        let cinfo = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(p.layout)];
        // SAFETY: module and layout are valid and match the shader's interface.
        p.pipeline = unsafe { d.create_compute_pipelines(self.pipeline_cache, &cinfo, None) }
            .map_err(|(_, r)| Error::Vk {
                call: "vkCreateComputePipelines",
                result: r,
            })?[0];
        Ok(p)
    }
}
