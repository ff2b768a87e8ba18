//! Barrier derivation: pure code that turns "this image was last used like X, is now used like Y"
//! into a synchronization2 image barrier. The pass runner calls it from the passes' declarations.

use ash::vk;

/// How a pass uses an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Usage {
    ColorAttachment,
    DepthAttachment,
    /// Sampled in a fragment shader.
    SampledFragment,
    /// Sampled in a compute shader.
    SampledCompute,
    /// Sampled in both vertex and fragment stages.
    SampledGraphics,
    /// Written (and maybe read) as a storage image by a compute shader.
    StorageWriteCompute,
    /// Read as a storage image by a compute shader.
    StorageReadCompute,
    TransferSrc,
    TransferDst,
}

/// The synchronisation scope of a usage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scope {
    pub layout: vk::ImageLayout,
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub writes: bool,
}

impl Usage {
    pub fn scope(self) -> Scope {
        use vk::AccessFlags2 as A;
        use vk::ImageLayout as L;
        use vk::PipelineStageFlags2 as S;
        let (layout, stage, access, writes) = match self {
            Usage::ColorAttachment => (L::COLOR_ATTACHMENT_OPTIMAL, S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE, true),
            Usage::DepthAttachment => (
                L::DEPTH_ATTACHMENT_OPTIMAL,
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
                true,
            ),
            Usage::SampledFragment => (L::SHADER_READ_ONLY_OPTIMAL, S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, false),
            Usage::SampledCompute => (L::SHADER_READ_ONLY_OPTIMAL, S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ, false),
            Usage::SampledGraphics => (L::SHADER_READ_ONLY_OPTIMAL, S::VERTEX_SHADER | S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, false),
            Usage::StorageWriteCompute => (L::GENERAL, S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, true),
            Usage::StorageReadCompute => (L::GENERAL, S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, false),
            Usage::TransferSrc => (L::TRANSFER_SRC_OPTIMAL, S::COPY | S::BLIT, A::TRANSFER_READ, false),
            Usage::TransferDst => (L::TRANSFER_DST_OPTIMAL, S::COPY | S::BLIT | S::CLEAR, A::TRANSFER_WRITE, true),
        };
        Scope { layout, stage, access, writes }
    }
}

/// What a barrier must do, independent of the image handle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Transition {
    pub old_layout: vk::ImageLayout,
    pub new_layout: vk::ImageLayout,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
}

/// Derives the barrier between the previous use (`None`: never used, contents undefined) and the
/// next. Returns `None` when no barrier is needed: read after read in the same layout.
/// `preserve` = whether the next use needs the old contents (false lets UNDEFINED discard them).
pub fn transition(prev: Option<Usage>, next: Usage, preserve: bool) -> Option<Transition> {
    let n = next.scope();
    let Some(prev) = prev else {
        return Some(Transition {
            old_layout: vk::ImageLayout::UNDEFINED,
            new_layout: n.layout,
            src_stage: vk::PipelineStageFlags2::NONE,
            src_access: vk::AccessFlags2::NONE,
            dst_stage: n.stage,
            dst_access: n.access,
        });
    };
    let p = prev.scope();
    if !p.writes && !n.writes && p.layout == n.layout {
        return None;
    }
    // Only writes need to be made available; a read before a write needs an execution dependency.
    let src_access = if p.writes { p.access & write_bits() } else { vk::AccessFlags2::NONE };
    Some(Transition {
        old_layout: if preserve { p.layout } else { vk::ImageLayout::UNDEFINED },
        new_layout: n.layout,
        src_stage: p.stage,
        src_access,
        dst_stage: n.stage,
        dst_access: n.access,
    })
}

fn write_bits() -> vk::AccessFlags2 {
    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
        | vk::AccessFlags2::SHADER_STORAGE_WRITE
        | vk::AccessFlags2::TRANSFER_WRITE
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_use_comes_from_undefined() {
        let t = transition(None, Usage::ColorAttachment, true).unwrap();
        assert_eq!(t.old_layout, vk::ImageLayout::UNDEFINED);
        assert_eq!(t.new_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        assert_eq!(t.src_stage, vk::PipelineStageFlags2::NONE);
    }

    #[test]
    fn read_after_read_same_layout_needs_no_barrier() {
        assert!(transition(Some(Usage::SampledFragment), Usage::SampledCompute, true).is_none());
    }

    #[test]
    fn read_after_write_makes_writes_available() {
        let t = transition(Some(Usage::DepthAttachment), Usage::SampledFragment, true).unwrap();
        assert_eq!(t.old_layout, vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
        assert_eq!(t.new_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        assert!(t.src_access.contains(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE));
        assert!(!t.src_access.contains(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ));
        assert_eq!(t.dst_access, vk::AccessFlags2::SHADER_SAMPLED_READ);
    }

    #[test]
    fn write_after_read_is_an_execution_dependency() {
        let t = transition(Some(Usage::SampledCompute), Usage::StorageWriteCompute, false).unwrap();
        assert_eq!(t.src_access, vk::AccessFlags2::NONE);
        assert_eq!(t.src_stage, vk::PipelineStageFlags2::COMPUTE_SHADER);
        assert_eq!(t.old_layout, vk::ImageLayout::UNDEFINED, "contents discarded when not preserved");
    }

    #[test]
    fn write_after_write_in_general_layout_still_barriers() {
        let t = transition(Some(Usage::StorageWriteCompute), Usage::StorageWriteCompute, true).unwrap();
        assert_eq!(t.old_layout, vk::ImageLayout::GENERAL);
        assert!(t.src_access.contains(vk::AccessFlags2::SHADER_STORAGE_WRITE));
    }
}
