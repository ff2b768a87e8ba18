//! Tone-mapping pass (compute): linear HDR -> sRGB-encoded RGBA8 with an exposure.
//! Reads: the HDR target (SampledCompute). Writes: the LDR target (StorageWriteCompute).

use std::sync::Arc;

use crate::render::graph::{Access, Pass};
use crate::vk::{raw, shaders, BindingKind, Context, Descriptor, Image, Pipeline, PipelineLayout, Recorder, Sampler, Usage, VkResult};

pub const LDR_FORMAT: raw::Format = raw::Format::R8G8B8A8_UNORM;

pub struct TonemapPass {
    pipeline: Pipeline,
    pub exposure: f32,
}

pub struct TonemapIo<'a> {
    pub hdr: &'a Image,
    pub ldr: &'a Image,
    pub sampler: &'a Sampler,
}

impl TonemapPass {
    pub fn new(ctx: &Arc<Context>, exposure: f32) -> VkResult<Self> {
        let layout = Arc::new(PipelineLayout::new(
            ctx,
            raw::ShaderStageFlags::COMPUTE,
            &[BindingKind::Sampled { count: 1 }, BindingKind::StorageImage],
            4,
            "tonemap.layout",
        )?);
        let pipeline = Pipeline::compute(ctx, &layout, shaders::TONEMAP_COMP, "tonemap.pipeline")?;
        Ok(TonemapPass { pipeline, exposure })
    }
}

impl Pass for TonemapPass {
    type Io<'a> = TonemapIo<'a>;

    fn name(&self) -> String {
        "tonemap".into()
    }

    fn accesses<'a>(&'a self, io: &TonemapIo<'a>) -> Vec<Access<'a>> {
        vec![Access::read(io.hdr, Usage::SampledCompute), Access::write(io.ldr, Usage::StorageWriteCompute)]
    }

    fn record(&self, rec: &mut Recorder, io: &TonemapIo) {
        let p = &self.pipeline;
        rec.bind_pipeline(p);
        rec.push_descriptors(p, &[Descriptor::Sampled(io.hdr, io.sampler), Descriptor::StorageImage(io.ldr)]);
        rec.push_constants(p, bytemuck::bytes_of(&self.exposure));
        let e = io.ldr.extent();
        rec.dispatch(e.width.div_ceil(8), e.height.div_ceil(8), 1);
    }
}
