//! Command recording and submission.
//!
//! A `Frame` owns a command pool, one primary command buffer, a fence and a timestamp query pool.
//! `Frame::record` hands out a `Recorder`, whose safe methods wrap the `vkCmd*` calls the passes
//! need. Invariant for every method: the resources it is given must stay alive until the frame's
//! fence has signalled. `Frame::submit_and_wait` waits on that fence before returning, and the
//! renderer owns every resource it records for at least that long; `Frame::drop` waits too.

use std::sync::Arc;

use ash::vk;

use super::buffer::Buffer;
use super::context::Context;
use super::error::{Check, VkError, VkResult};
use super::image::{full_range, Image, Sampler};
use super::pipeline::Pipeline;
use super::sync::Transition;

/// A descriptor for push-descriptor binding `i` (the position in the slice).
pub enum Descriptor<'a> {
    Uniform(&'a Buffer),
    Storage(&'a Buffer),
    /// Combined image sampler in SHADER_READ_ONLY_OPTIMAL.
    Sampled(&'a Image, &'a Sampler),
    /// An array of combined image samplers in SHADER_READ_ONLY_OPTIMAL.
    SampledArray(Vec<(&'a Image, &'a Sampler)>),
    /// Storage image in GENERAL layout.
    StorageImage(&'a Image),
}

pub struct Frame {
    ctx: Arc<Context>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queries: vk::QueryPool,
    max_queries: u32,
    scopes: Vec<(String, u32, u32)>,
    used_queries: u32,
    pending: bool,
    /// Submit and wait around every timed scope, and time each scope on the host (wall clock).
    /// For devices whose timestamps do not cover all work (lavapipe's compute dispatches).
    pub serialize_scopes: bool,
    host_times: Vec<(String, f64)>,
}

impl Frame {
    pub fn new(ctx: &Arc<Context>, max_scopes: u32, name: &str) -> VkResult<Frame> {
        let d = &ctx.device;
        let max_queries = max_scopes * 2;
        // SAFETY: objects created here are destroyed in Drop; on failure, what was created so far
        // is destroyed before returning.
        unsafe {
            let pool = d
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .queue_family_index(ctx.queue_family)
                        .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                    None,
                )
                .check("vkCreateCommandPool")?;
            let cmd = match d
                .allocate_command_buffers(&vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(1))
                .check("vkAllocateCommandBuffers")
            {
                Ok(c) => c[0],
                Err(e) => {
                    d.destroy_command_pool(pool, None);
                    return Err(e);
                }
            };
            let fence = match d.create_fence(&vk::FenceCreateInfo::default(), None).check("vkCreateFence") {
                Ok(f) => f,
                Err(e) => {
                    d.destroy_command_pool(pool, None);
                    return Err(e);
                }
            };
            let queries = match d
                .create_query_pool(&vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(max_queries.max(2)), None)
                .check("vkCreateQueryPool")
            {
                Ok(q) => q,
                Err(e) => {
                    d.destroy_fence(fence, None);
                    d.destroy_command_pool(pool, None);
                    return Err(e);
                }
            };
            ctx.set_name(pool, &format!("{name}.pool"));
            ctx.set_name(cmd, &format!("{name}.cmd"));
            ctx.set_name(fence, &format!("{name}.fence"));
            ctx.set_name(queries, &format!("{name}.timestamps"));
            Ok(Frame {
                ctx: ctx.clone(),
                pool,
                cmd,
                fence,
                queries,
                max_queries,
                scopes: Vec::new(),
                used_queries: 0,
                pending: false,
                serialize_scopes: false,
                host_times: Vec::new(),
            })
        }
    }

    /// Begins recording (resets the previous recording, which must have completed).
    pub fn record(&mut self) -> VkResult<Recorder<'_>> {
        self.wait()?;
        let d = &self.ctx.device;
        // SAFETY: the fence has signalled (or nothing was submitted), so the buffer is not in use.
        unsafe {
            d.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty()).check("vkResetCommandBuffer")?;
            d.begin_command_buffer(self.cmd, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
                .check("vkBeginCommandBuffer")?;
            d.cmd_reset_query_pool(self.cmd, self.queries, 0, self.max_queries.max(2));
        }
        self.scopes.clear();
        self.host_times.clear();
        self.used_queries = 0;
        Ok(Recorder { frame: self, open_scope: None, scope_start: None })
    }

    /// Host wall-clock time per scope (ms) of the last recording, when `serialize_scopes` is on.
    pub fn host_timings(&self) -> Vec<(String, f64)> {
        self.host_times.clone()
    }

    /// Submits the recorded commands and waits for them to finish.
    pub fn submit_and_wait(&mut self) -> VkResult<()> {
        self.submit(&[], &[], &[])?;
        self.wait()
    }

    /// Submits with optional wait/signal semaphores (for presentation).
    pub fn submit(&mut self, wait: &[vk::Semaphore], wait_stages: &[vk::PipelineStageFlags], signal: &[vk::Semaphore]) -> VkResult<()> {
        let cmds = [self.cmd];
        let info = vk::SubmitInfo::default().command_buffers(&cmds).wait_semaphores(wait).wait_dst_stage_mask(wait_stages).signal_semaphores(signal);
        let _q = self.ctx.queue_lock.lock().unwrap();
        // SAFETY: recording ended in Recorder::finish; queue access is serialised by queue_lock;
        // the fence is unsignalled (reset after the last wait).
        unsafe {
            self.ctx.device.reset_fences(&[self.fence]).check("vkResetFences")?;
            self.ctx.device.queue_submit(self.ctx.queue, &[info], self.fence).check("vkQueueSubmit")?;
        }
        self.pending = true;
        Ok(())
    }

    /// Waits for the last submission, if any.
    pub fn wait(&mut self) -> VkResult<()> {
        if self.pending {
            // SAFETY: the fence belongs to this device and was submitted.
            unsafe { self.ctx.device.wait_for_fences(&[self.fence], true, u64::MAX) }.check("vkWaitForFences")?;
            self.pending = false;
        }
        Ok(())
    }

    /// GPU time per scope of the last completed submission, in milliseconds, in recording order.
    pub fn timings(&mut self) -> VkResult<Vec<(String, f64)>> {
        self.wait()?;
        if self.used_queries == 0 {
            return Ok(Vec::new());
        }
        let mut data = vec![0u64; self.used_queries as usize];
        // SAFETY: queries [0, used) were written by the completed submission.
        unsafe {
            self.ctx
                .device
                .get_query_pool_results(self.queries, 0, &mut data, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
                .check("vkGetQueryPoolResults")?;
        }
        let bits = self.ctx.info.timestamp_valid_bits;
        let mask = if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 };
        let period = self.ctx.info.timestamp_period_ns as f64;
        Ok(self
            .scopes
            .iter()
            .map(|(n, a, b)| {
                let t0 = data[*a as usize] & mask;
                let t1 = data[*b as usize] & mask;
                (n.clone(), t1.wrapping_sub(t0) as f64 * period * 1e-6)
            })
            .collect())
    }
}

impl Drop for Frame {
    fn drop(&mut self) {
        let _ = self.wait();
        // SAFETY: the last submission has completed.
        unsafe {
            self.ctx.device.destroy_query_pool(self.queries, None);
            self.ctx.device.destroy_fence(self.fence, None);
            self.ctx.device.destroy_command_pool(self.pool, None);
        }
    }
}

/// Records into a `Frame`'s command buffer. Call `finish` to end recording.
pub struct Recorder<'f> {
    frame: &'f mut Frame,
    open_scope: Option<(String, u32)>,
    scope_start: Option<std::time::Instant>,
}

impl Recorder<'_> {
    fn d(&self) -> &ash::Device {
        &self.frame.ctx.device
    }
    fn cmd(&self) -> vk::CommandBuffer {
        self.frame.cmd
    }

    /// Serialised mode: submits what was recorded so far, waits for it, and starts a new
    /// recording in the same command buffer (state such as bound pipelines does not carry over;
    /// every pass binds its own).
    fn flush_chunk(&mut self) -> VkResult<()> {
        // SAFETY: recording state; after the wait the buffer is no longer in use and may be reset.
        unsafe { self.d().end_command_buffer(self.cmd()) }.check("vkEndCommandBuffer")?;
        self.frame.submit(&[], &[], &[])?;
        self.frame.wait()?;
        unsafe {
            self.d().reset_command_buffer(self.cmd(), vk::CommandBufferResetFlags::empty()).check("vkResetCommandBuffer")?;
            self.d()
                .begin_command_buffer(self.cmd(), &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
                .check("vkBeginCommandBuffer")?;
        }
        Ok(())
    }

    /// Opens a named, timed scope: a debug label and a timestamp pair.
    pub fn begin_scope(&mut self, name: &str) -> VkResult<()> {
        if self.frame.serialize_scopes {
            self.flush_chunk()?;
            self.scope_start = Some(std::time::Instant::now());
        }
        if self.open_scope.is_some() {
            return Err(VkError::Other(format!("scope {name:?} opened inside another scope")));
        }
        if self.frame.used_queries + 2 > self.frame.max_queries {
            return Err(VkError::Other(format!("too many timed scopes (max {})", self.frame.max_queries / 2)));
        }
        let q = self.frame.used_queries;
        self.frame.used_queries += 2;
        if let Some(du) = &self.frame.ctx.debug_utils_device {
            let cname = std::ffi::CString::new(name).unwrap_or_default();
            // SAFETY: recording state; label popped in end_scope.
            unsafe { du.cmd_begin_debug_utils_label(self.cmd(), &vk::DebugUtilsLabelEXT::default().label_name(&cname)) };
        }
        // SAFETY: query q is within the pool and was reset at the start of recording.
        unsafe { self.d().cmd_write_timestamp2(self.cmd(), vk::PipelineStageFlags2::TOP_OF_PIPE, self.frame.queries, q) };
        self.open_scope = Some((name.to_string(), q));
        Ok(())
    }

    pub fn end_scope(&mut self) -> VkResult<()> {
        let (name, q) = self.open_scope.take().ok_or_else(|| VkError::Other("end_scope without begin_scope".into()))?;
        // SAFETY: as in begin_scope.
        unsafe { self.d().cmd_write_timestamp2(self.cmd(), vk::PipelineStageFlags2::BOTTOM_OF_PIPE, self.frame.queries, q + 1) };
        if let Some(du) = &self.frame.ctx.debug_utils_device {
            unsafe { du.cmd_end_debug_utils_label(self.cmd()) };
        }
        if let Some(t0) = self.scope_start.take() {
            self.flush_chunk()?;
            self.frame.host_times.push((name.clone(), t0.elapsed().as_secs_f64() * 1e3));
        }
        self.frame.scopes.push((name, q, q + 1));
        Ok(())
    }

    /// Records one image barrier.
    pub fn image_barrier(&mut self, image: &Image, t: &Transition) {
        let b = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(t.src_stage)
            .src_access_mask(t.src_access)
            .dst_stage_mask(t.dst_stage)
            .dst_access_mask(t.dst_access)
            .old_layout(t.old_layout)
            .new_layout(t.new_layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(image.raw)
            .subresource_range(full_range(image.desc.format, image.desc.mip_levels))];
        let dep = vk::DependencyInfo::default().image_memory_barriers(&b);
        // SAFETY: recording state; `image` outlives the submission (module invariant).
        unsafe { self.d().cmd_pipeline_barrier2(self.cmd(), &dep) };
    }

    /// Begins dynamic rendering into the given targets (all the same size) and sets the viewport
    /// and scissor to cover them. `clear`: `Some` clears, `None` loads.
    pub fn begin_rendering(&mut self, colors: &[(&Image, Option<[f32; 4]>)], depth: Option<(&Image, Option<f32>)>) {
        let extent = colors.first().map(|c| c.0.extent()).or(depth.map(|d| d.0.extent())).unwrap_or_default();
        let color_atts: Vec<_> = colors
            .iter()
            .map(|(img, clear)| {
                vk::RenderingAttachmentInfo::default()
                    .image_view(img.view)
                    .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                    .load_op(if clear.is_some() { vk::AttachmentLoadOp::CLEAR } else { vk::AttachmentLoadOp::LOAD })
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: clear.unwrap_or([0.0; 4]) } })
            })
            .collect();
        let depth_att = depth.map(|(img, clear)| {
            vk::RenderingAttachmentInfo::default()
                .image_view(img.view)
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(if clear.is_some() { vk::AttachmentLoadOp::CLEAR } else { vk::AttachmentLoadOp::LOAD })
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: clear.unwrap_or(1.0), stencil: 0 } })
        });
        let mut info = vk::RenderingInfo::default()
            .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
            .layer_count(1)
            .color_attachments(&color_atts);
        if let Some(d) = depth_att.as_ref() {
            info = info.depth_attachment(d);
        }
        // SAFETY: recording state; attachments are in the layouts named above (the pass runner's
        // barriers put them there) and outlive the submission.
        unsafe {
            self.d().cmd_begin_rendering(self.cmd(), &info);
            self.d().cmd_set_viewport(
                self.cmd(),
                0,
                &[vk::Viewport { x: 0.0, y: 0.0, width: extent.width as f32, height: extent.height as f32, min_depth: 0.0, max_depth: 1.0 }],
            );
            self.d().cmd_set_scissor(self.cmd(), 0, &[vk::Rect2D { offset: vk::Offset2D::default(), extent }]);
        }
    }

    pub fn end_rendering(&mut self) {
        // SAFETY: matches begin_rendering.
        unsafe { self.d().cmd_end_rendering(self.cmd()) };
    }

    pub fn bind_pipeline(&mut self, p: &Pipeline) {
        // SAFETY: pipeline outlives the submission.
        unsafe { self.d().cmd_bind_pipeline(self.cmd(), p.bind_point, p.raw) };
    }

    /// Pushes set 0 of `p`'s layout; binding i = descriptors[i].
    pub fn push_descriptors(&mut self, p: &Pipeline, descriptors: &[Descriptor]) {
        let mut buffer_infos: Vec<[vk::DescriptorBufferInfo; 1]> = Vec::new();
        let mut image_infos: Vec<Vec<vk::DescriptorImageInfo>> = Vec::new();
        for d in descriptors {
            match d {
                Descriptor::Uniform(b) | Descriptor::Storage(b) => buffer_infos.push([vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: vk::WHOLE_SIZE }]),
                Descriptor::Sampled(i, s) => image_infos.push(vec![vk::DescriptorImageInfo {
                    sampler: s.raw,
                    image_view: i.view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }]),
                Descriptor::SampledArray(v) => image_infos.push(
                    v.iter()
                        .map(|(i, s)| vk::DescriptorImageInfo { sampler: s.raw, image_view: i.view, image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL })
                        .collect(),
                ),
                Descriptor::StorageImage(i) => image_infos.push(vec![vk::DescriptorImageInfo {
                    sampler: vk::Sampler::null(),
                    image_view: i.view,
                    image_layout: vk::ImageLayout::GENERAL,
                }]),
            }
        }
        let (mut bi, mut ii) = (0, 0);
        let writes: Vec<_> = descriptors
            .iter()
            .enumerate()
            .map(|(binding, d)| {
                let w = vk::WriteDescriptorSet::default().dst_binding(binding as u32);
                match d {
                    Descriptor::Uniform(_) => {
                        bi += 1;
                        w.descriptor_type(vk::DescriptorType::UNIFORM_BUFFER).buffer_info(&buffer_infos[bi - 1])
                    }
                    Descriptor::Storage(_) => {
                        bi += 1;
                        w.descriptor_type(vk::DescriptorType::STORAGE_BUFFER).buffer_info(&buffer_infos[bi - 1])
                    }
                    Descriptor::Sampled(..) | Descriptor::SampledArray(_) => {
                        ii += 1;
                        w.descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(&image_infos[ii - 1])
                    }
                    Descriptor::StorageImage(_) => {
                        ii += 1;
                        w.descriptor_type(vk::DescriptorType::STORAGE_IMAGE).image_info(&image_infos[ii - 1])
                    }
                }
            })
            .collect();
        // SAFETY: the layout was created with PUSH_DESCRIPTOR for these bindings; the referenced
        // buffers, views and samplers outlive the submission.
        unsafe { self.frame.ctx.push_descriptor.cmd_push_descriptor_set(self.cmd(), p.bind_point, p.layout.raw, 0, &writes) };
    }

    pub fn push_constants(&mut self, p: &Pipeline, data: &[u8]) {
        debug_assert!(data.len() as u32 <= p.layout.push_constant_size);
        // SAFETY: range within the layout's push-constant range.
        unsafe { self.d().cmd_push_constants(self.cmd(), p.layout.raw, p.layout.stages, 0, data) };
    }

    pub fn bind_vertex_buffer(&mut self, b: &Buffer) {
        // SAFETY: buffer outlives the submission.
        unsafe { self.d().cmd_bind_vertex_buffers(self.cmd(), 0, &[b.raw], &[0]) };
    }

    pub fn bind_index_buffer(&mut self, b: &Buffer) {
        // SAFETY: as above.
        unsafe { self.d().cmd_bind_index_buffer(self.cmd(), b.raw, 0, vk::IndexType::UINT32) };
    }

    pub fn draw_indexed(&mut self, index_count: u32) {
        // SAFETY: a pipeline and buffers are bound by the caller.
        unsafe { self.d().cmd_draw_indexed(self.cmd(), index_count, 1, 0, 0, 0) };
    }

    pub fn dispatch(&mut self, x: u32, y: u32, z: u32) {
        // SAFETY: a compute pipeline is bound by the caller.
        unsafe { self.d().cmd_dispatch(self.cmd(), x, y, z) };
    }

    /// Copies a tightly packed buffer into mip 0 of `image` (in TRANSFER_DST_OPTIMAL).
    pub fn copy_buffer_to_image(&mut self, src: &Buffer, image: &Image) {
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers { aspect_mask: image.aspect(), mip_level: 0, base_array_layer: 0, layer_count: 1 })
            .image_extent(vk::Extent3D { width: image.desc.width, height: image.desc.height, depth: 1 });
        // SAFETY: the buffer holds width*height texels; image layout as documented.
        unsafe { self.d().cmd_copy_buffer_to_image(self.cmd(), src.raw, image.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &[region]) };
    }

    /// Copies mip 0 of `image` (in TRANSFER_SRC_OPTIMAL) into a tightly packed buffer.
    pub fn copy_image_to_buffer(&mut self, image: &Image, dst: &Buffer) {
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers { aspect_mask: image.aspect(), mip_level: 0, base_array_layer: 0, layer_count: 1 })
            .image_extent(vk::Extent3D { width: image.desc.width, height: image.desc.height, depth: 1 });
        // SAFETY: the buffer is large enough (checked by callers via size); layout as documented.
        unsafe { self.d().cmd_copy_image_to_buffer(self.cmd(), image.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, dst.raw, &[region]) };
    }

    /// Fills every mip level below 0 by successive linear blits. Expects the whole image in
    /// TRANSFER_DST_OPTIMAL with mip 0 written; leaves every level in SHADER_READ_ONLY_OPTIMAL
    /// (visible to fragment and compute shaders).
    pub fn generate_mips_to_shader_read(&mut self, image: &Image) {
        let aspect = image.aspect();
        let level_barrier = |level: u32, old, new, src_stage, src_access, dst_stage, dst_access| {
            vk::ImageMemoryBarrier2::default()
                .src_stage_mask(src_stage)
                .src_access_mask(src_access)
                .dst_stage_mask(dst_stage)
                .dst_access_mask(dst_access)
                .old_layout(old)
                .new_layout(new)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image.raw)
                .subresource_range(vk::ImageSubresourceRange { aspect_mask: aspect, base_mip_level: level, level_count: 1, base_array_layer: 0, layer_count: 1 })
        };
        use vk::AccessFlags2 as A;
        use vk::ImageLayout as L;
        use vk::PipelineStageFlags2 as S;
        let (mut w, mut h) = (image.desc.width as i32, image.desc.height as i32);
        for level in 1..image.desc.mip_levels {
            let b = [level_barrier(level - 1, L::TRANSFER_DST_OPTIMAL, L::TRANSFER_SRC_OPTIMAL, S::COPY | S::BLIT, A::TRANSFER_WRITE, S::BLIT, A::TRANSFER_READ)];
            // SAFETY: recording state; levels addressed exist.
            unsafe { self.d().cmd_pipeline_barrier2(self.cmd(), &vk::DependencyInfo::default().image_memory_barriers(&b)) };
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let blit = vk::ImageBlit2::default()
                .src_subresource(vk::ImageSubresourceLayers { aspect_mask: aspect, mip_level: level - 1, base_array_layer: 0, layer_count: 1 })
                .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: w, y: h, z: 1 }])
                .dst_subresource(vk::ImageSubresourceLayers { aspect_mask: aspect, mip_level: level, base_array_layer: 0, layer_count: 1 })
                .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: nw, y: nh, z: 1 }]);
            let blits = [blit];
            let info = vk::BlitImageInfo2::default()
                .src_image(image.raw)
                .src_image_layout(L::TRANSFER_SRC_OPTIMAL)
                .dst_image(image.raw)
                .dst_image_layout(L::TRANSFER_DST_OPTIMAL)
                .regions(&blits)
                .filter(vk::Filter::LINEAR);
            unsafe { self.d().cmd_blit_image2(self.cmd(), &info) };
            let b = [level_barrier(level - 1, L::TRANSFER_SRC_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL, S::BLIT, A::NONE, S::FRAGMENT_SHADER | S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)];
            unsafe { self.d().cmd_pipeline_barrier2(self.cmd(), &vk::DependencyInfo::default().image_memory_barriers(&b)) };
            w = nw;
            h = nh;
        }
        let last = image.desc.mip_levels - 1;
        let b = [level_barrier(last, L::TRANSFER_DST_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL, S::COPY | S::BLIT, A::TRANSFER_WRITE, S::FRAGMENT_SHADER | S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)];
        unsafe { self.d().cmd_pipeline_barrier2(self.cmd(), &vk::DependencyInfo::default().image_memory_barriers(&b)) };
    }

    /// Makes transfer writes to a host-visible buffer visible to the host.
    pub fn transfer_to_host_barrier(&mut self) {
        let mb = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)];
        // SAFETY: recording state.
        unsafe { self.d().cmd_pipeline_barrier2(self.cmd(), &vk::DependencyInfo::default().memory_barriers(&mb)) };
    }

    /// Ends recording.
    pub fn finish(self) -> VkResult<()> {
        if let Some((n, _)) = &self.open_scope {
            return Err(VkError::Other(format!("scope {n:?} left open")));
        }
        // SAFETY: recording state.
        unsafe { self.d().end_command_buffer(self.cmd()) }.check("vkEndCommandBuffer")
    }
}
