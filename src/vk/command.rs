//! One dispatch: descriptors written, the command buffer recorded, submitted, waited on with a
//! timeout, and timed by timestamps.

use ash::vk;

use super::conv::descriptor_type;
use super::device::Gpu;
use super::fault::Fault;
use super::memory::{Bind, Buffer};
use super::pipeline::Pipeline;
use super::vkerr;
use crate::error::{Error, Result};

impl Gpu {
    /// (from timestamps where the queue has them, else the wall time of submit + wait).
    pub fn dispatch(
        &self,
        p: &Pipeline,
        buffers: &[&Buffer],
        push: &[u8],
        groups: [u32; 3],
    ) -> Result<f64> {
        let binds: Vec<Bind<'_>> = buffers.iter().map(|&b| b.into()).collect();
        self.dispatch_bound(p, &binds, push, groups)
    }

    /// [`Gpu::dispatch`] with each binding a part of its buffer.
    pub fn dispatch_bound(
        &self,
        p: &Pipeline,
        binds: &[Bind<'_>],
        push: &[u8],
        groups: [u32; 3],
    ) -> Result<f64> {
        self.check_dispatch(p, binds, push, groups)?;
        if self.shared.is_abandoned() {
            return Err(Error::invalid(
                "the device was abandoned after a fence timeout: open a new evaluator",
            ));
        }
        let _turn = self
            .submit
            .lock()
            .map_err(|_| Error::invalid("a previous dispatch panicked"))?;
        let d = &self.shared.device;
        let uniforms = p.uniform_mask.count_ones();
        let sizes = [
            vk::DescriptorPoolSize::default()
                .ty(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count((p.bindings - uniforms).max(1)),
            vk::DescriptorPoolSize::default()
                .ty(vk::DescriptorType::UNIFORM_BUFFER)
                .descriptor_count(uniforms.max(1)),
        ];
        let dpinfo = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid device; the pool is destroyed at the end of this call, after the fence.
        let dpool = unsafe { d.create_descriptor_pool(&dpinfo, None) }
            .map_err(vkerr("vkCreateDescriptorPool"))?;
        struct PoolGuard<'a>(
            &'a ash::Device,
            vk::DescriptorPool,
            &'a super::device::Shared,
        );
        impl Drop for PoolGuard<'_> {
            fn drop(&mut self) {
                if self.2.is_abandoned() {
                    return; // the timed-out dispatch may still read its set
                }
                // SAFETY: the dispatch using its set finished (or never started).
                unsafe { self.0.destroy_descriptor_pool(self.1, None) };
            }
        }
        let _guard = PoolGuard(d, dpool, &self.shared);
        let layouts = [p.set_layout];
        let sinfo = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(dpool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for one set of this layout.
        let set = unsafe { d.allocate_descriptor_sets(&sinfo) }
            .map_err(vkerr("vkAllocateDescriptorSets"))?[0];
        let infos: Vec<[vk::DescriptorBufferInfo; 1]> = binds
            .iter()
            .map(|b| {
                [vk::DescriptorBufferInfo::default()
                    .buffer(b.buffer.buffer)
                    .offset(b.offset)
                    .range(b.range)]
            })
            .collect();
        let writes: Vec<_> = infos
            .iter()
            .enumerate()
            .map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(i as u32)
                    .descriptor_type(descriptor_type(p.uniform_mask, i as u32))
                    .buffer_info(info)
            })
            .collect();
        let cmd = self.cmd;
        // SAFETY: the set and buffers are valid; the command buffer is idle (previous dispatch
        // waited on the fence) and is re-recorded from scratch; the fence is unsignalled.
        unsafe {
            d.update_descriptor_sets(&writes, &[]);
            d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .map_err(vkerr("vkResetCommandBuffer"))?;
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            d.begin_command_buffer(cmd, &begin)
                .map_err(vkerr("vkBeginCommandBuffer"))?;
            // Host writes to the inputs happen before submit, which makes them visible to the device.
            if let Some(q) = self.queries {
                d.cmd_reset_query_pool(cmd, q, 0, 2);
                d.cmd_write_timestamp(cmd, vk::PipelineStageFlags::TOP_OF_PIPE, q, 0);
            }
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, p.pipeline);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                p.layout,
                0,
                &[set],
                &[],
            );
            if !push.is_empty() {
                d.cmd_push_constants(cmd, p.layout, vk::ShaderStageFlags::COMPUTE, 0, push);
            }
            d.cmd_dispatch(cmd, groups[0], groups[1], groups[2]);
            if let Some(q) = self.queries {
                d.cmd_write_timestamp(cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, q, 1);
            }
            // Make shader writes available to the host before the fence signals.
            let barrier = vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ);
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            );
            d.end_command_buffer(cmd)
                .map_err(vkerr("vkEndCommandBuffer"))?;
        }
        self.submit_and_wait(cmd)
    }

    /// Checks a dispatch against its pipeline layout and the device limits before anything is
    /// recorded: every binding of this device, within its range and alignment, the push block within
    /// its size, the workgroup counts within the limit.
    fn check_dispatch(
        &self,
        p: &Pipeline,
        binds: &[Bind<'_>],
        push: &[u8],
        groups: [u32; 3],
    ) -> Result<()> {
        if binds.len() != p.bindings as usize || push.len() > p.push_size.max(4) as usize {
            return Err(Error::invalid(
                "dispatch does not match its pipeline layout",
            ));
        }
        for (i, b) in binds.iter().enumerate() {
            if !self.owns(b.buffer) {
                return Err(Error::invalid(format!(
                    "binding {i} is a buffer of another device"
                )));
            }
            let uniform =
                descriptor_type(p.uniform_mask, i as u32) == vk::DescriptorType::UNIFORM_BUFFER;
            let (kind, max) = if uniform {
                ("uniform", self.info.max_uniform_buffer_range)
            } else {
                ("storage", self.info.max_storage_buffer_range)
            };
            if b.range > max {
                return Err(Error::invalid(format!(
                    "{kind} binding {i} is {} bytes, over the device's range of {max}",
                    b.range
                )));
            }
            let align = self.info.min_storage_buffer_offset_alignment.max(1);
            if b.range == 0
                || b.offset
                    .checked_add(b.range)
                    .is_none_or(|e| e > b.buffer.size)
                || (!uniform && b.offset % align != 0)
                || (uniform && b.offset != 0)
            {
                return Err(Error::invalid(format!(
                    "{kind} binding {i}: bytes {}..+{} of a {}-byte buffer are not a valid binding",
                    b.offset, b.range, b.buffer.size
                )));
            }
        }
        let max = self.info.max_workgroup_count_x;
        if groups.iter().any(|&g| g == 0 || g > max) {
            return Err(Error::invalid(format!(
                "workgroup count {groups:?} outside the device limit 1..={max}"
            )));
        }
        Ok(())
    }

    /// Submits the recorded command buffer, waits on the fence with the timeout, and returns the
    /// kernel time (timestamps where the queue has them, else the wall time of submit + wait).
    fn submit_and_wait(&self, cmd: vk::CommandBuffer) -> Result<f64> {
        let d = &self.shared.device;
        let cmds = [cmd];
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        if self
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(std::sync::atomic::Ordering::Acquire))
        {
            return Err(Error::Cancelled);
        }
        let t0 = std::time::Instant::now();
        // SAFETY: the command buffer is fully recorded; the fence is unsignalled and owned by us.
        unsafe {
            if self.faults.hit(Fault::Submit) {
                return Err(Error::Vk {
                    call: "vkQueueSubmit",
                    result: vk::Result::ERROR_DEVICE_LOST,
                });
            }
            d.queue_submit(self.queue, &submit, self.fence)
                .map_err(vkerr("vkQueueSubmit"))?;
            let mut waited = d.wait_for_fences(
                &[self.fence],
                true,
                self.fence_timeout_s.saturating_mul(1_000_000_000),
            );
            if self.faults.hit(Fault::Fence) {
                waited = Err(vk::Result::TIMEOUT);
            } else if self.faults.hit(Fault::Lost) {
                waited = Err(vk::Result::ERROR_DEVICE_LOST);
            }
            match waited {
                Ok(()) => {}
                Err(vk::Result::TIMEOUT) => {
                    // The device may still run it (a loop that never ends): waiting could take
                    // forever, so the device is abandoned, with every handle of it.
                    self.shared
                        .abandoned
                        .store(true, std::sync::atomic::Ordering::Release);
                    return Err(Error::Timeout(self.fence_timeout_s));
                }
                Err(r) => {
                    return Err(Error::Vk {
                        call: "vkWaitForFences",
                        result: r,
                    });
                }
            }
            d.reset_fences(&[self.fence])
                .map_err(vkerr("vkResetFences"))?;
        }
        let wall = t0.elapsed().as_secs_f64();
        if let Some(q) = self.queries {
            let mut ts = [0u64; 2];
            // SAFETY: both queries were written by the finished submission.
            let ok =
                unsafe { d.get_query_pool_results(q, 0, &mut ts, vk::QueryResultFlags::TYPE_64) };
            if ok.is_ok() && ts[1] >= ts[0] {
                return Ok((ts[1] - ts[0]) as f64
                    * f64::from(self.info.timestamp_period_ns)
                    * 1e-9);
            }
        }
        Ok(wall)
    }
}
