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
    /// Sampled by any shader stage (static textures).
    SampledAny,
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
            Usage::SampledAny => (L::SHADER_READ_ONLY_OPTIMAL, S::VERTEX_SHADER | S::FRAGMENT_SHADER | S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ, false),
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

/// What the runner remembers of an image between passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageState {
    /// The last use.
    pub usage: Usage,
    /// The last write since which the contents have not changed (None: written by the host or
    /// before tracking started, e.g. uploads that ended with their own barrier).
    pub last_write: Option<Usage>,
    /// Stages that may already read the last write (they had a barrier from it).
    pub readers: vk::PipelineStageFlags2,
}

/// Derives the barrier between the previous state (`None`: never used, contents undefined) and
/// the next use, and the new state. No barrier for a read in the same layout by stages that
/// already see the last write. A read by a new stage gets a barrier from the last write, so that
/// the write is made visible to that stage too. `preserve` = whether the next use needs the old
/// contents (false lets UNDEFINED discard them).
pub fn transition(prev: Option<ImageState>, next: Usage, preserve: bool) -> (Option<Transition>, ImageState) {
    let n = next.scope();
    let state_after = |readers: vk::PipelineStageFlags2, last_write: Option<Usage>| ImageState {
        usage: next,
        last_write: if n.writes { Some(next) } else { last_write },
        readers: if n.writes { vk::PipelineStageFlags2::NONE } else { readers | n.stage },
    };
    let Some(prev) = prev else {
        let t = Transition {
            old_layout: vk::ImageLayout::UNDEFINED,
            new_layout: n.layout,
            src_stage: vk::PipelineStageFlags2::NONE,
            src_access: vk::AccessFlags2::NONE,
            dst_stage: n.stage,
            dst_access: n.access,
        };
        return (Some(t), state_after(vk::PipelineStageFlags2::NONE, None));
    };
    let p = prev.usage.scope();
    if !p.writes && !n.writes && p.layout == n.layout {
        if prev.readers.contains(n.stage) {
            return (None, state_after(prev.readers, prev.last_write));
        }
        // The source scope includes the stages that already read: the layout transition of
        // their barrier is ordered before them, so this chains after it too.
        let (src_stage, src_access) = match prev.last_write {
            Some(w) => (w.scope().stage | prev.readers, w.scope().access & write_bits()),
            None => (p.stage | prev.readers, vk::AccessFlags2::NONE),
        };
        let t = Transition { old_layout: p.layout, new_layout: n.layout, src_stage, src_access, dst_stage: n.stage, dst_access: n.access };
        return (Some(t), state_after(prev.readers, prev.last_write));
    }
    // A write, or a layout change: wait for every stage that used the image since the last
    // write (the readers), or for the previous writer; only writes need to be made available.
    let (src_stage, src_access) = if p.writes {
        (p.stage, p.access & write_bits())
    } else {
        let w_access = prev.last_write.map(|w| w.scope().access & write_bits()).unwrap_or(vk::AccessFlags2::NONE);
        let w_stage = prev.last_write.map(|w| w.scope().stage).unwrap_or(vk::PipelineStageFlags2::NONE);
        (prev.readers | p.stage | w_stage, w_access)
    };
    let t = Transition {
        old_layout: if preserve { p.layout } else { vk::ImageLayout::UNDEFINED },
        new_layout: n.layout,
        src_stage,
        src_access,
        dst_stage: n.stage,
        dst_access: n.access,
    };
    (Some(t), state_after(vk::PipelineStageFlags2::NONE, prev.last_write))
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

    fn after(prev: Option<ImageState>, next: Usage, preserve: bool) -> (Option<Transition>, ImageState) {
        transition(prev, next, preserve)
    }

    #[test]
    fn first_use_comes_from_undefined() {
        let (t, s) = after(None, Usage::ColorAttachment, true);
        let t = t.unwrap();
        assert_eq!(t.old_layout, vk::ImageLayout::UNDEFINED);
        assert_eq!(t.new_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        assert_eq!(t.src_stage, vk::PipelineStageFlags2::NONE);
        assert_eq!(s.last_write, Some(Usage::ColorAttachment));
    }

    #[test]
    fn read_after_write_makes_writes_available() {
        let (_, s) = after(None, Usage::DepthAttachment, false);
        let (t, s2) = after(Some(s), Usage::SampledFragment, true);
        let t = t.unwrap();
        assert_eq!(t.old_layout, vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
        assert_eq!(t.new_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        assert!(t.src_access.contains(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE));
        assert!(!t.src_access.contains(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ));
        assert_eq!(t.dst_access, vk::AccessFlags2::SHADER_SAMPLED_READ);
        assert!(s2.readers.contains(vk::PipelineStageFlags2::FRAGMENT_SHADER));
    }

    #[test]
    fn second_read_by_the_same_stage_needs_no_barrier() {
        let (_, s) = after(None, Usage::StorageWriteCompute, false);
        let (_, s) = after(Some(s), Usage::SampledCompute, true);
        let (t, _) = after(Some(s), Usage::SampledCompute, true);
        assert!(t.is_none());
    }

    #[test]
    fn read_by_a_new_stage_gets_the_write_made_visible() {
        // Written by compute, read by compute, then sampled in a fragment shader: the fragment
        // read needs its own barrier from the compute write (sync validation's RAW hazard).
        let (_, s) = after(None, Usage::StorageWriteCompute, false);
        let (_, s) = after(Some(s), Usage::SampledCompute, true);
        let (t, _) = after(Some(s), Usage::SampledFragment, true);
        let t = t.expect("barrier for the new reader");
        assert!(t.src_stage.contains(vk::PipelineStageFlags2::COMPUTE_SHADER));
        assert!(t.src_access.contains(vk::AccessFlags2::SHADER_STORAGE_WRITE));
        assert_eq!(t.dst_stage, vk::PipelineStageFlags2::FRAGMENT_SHADER);
        assert_eq!(t.old_layout, t.new_layout);
    }

    #[test]
    fn new_reader_after_a_layout_transition_chains_after_it() {
        // Colour attachment, sampled by compute (the barrier transitions the layout), then
        // sampled by a fragment shader: the second barrier must wait for the compute stage,
        // after which the transition is complete, not only for the attachment write.
        let (_, s) = after(None, Usage::ColorAttachment, false);
        let (_, s) = after(Some(s), Usage::SampledCompute, true);
        let (t, _) = after(Some(s), Usage::SampledFragment, true);
        let t = t.unwrap();
        assert!(t.src_stage.contains(vk::PipelineStageFlags2::COMPUTE_SHADER | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT));
        assert_eq!(t.old_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
    }

    #[test]
    fn write_after_reads_waits_for_every_reader() {
        let (_, s) = after(None, Usage::StorageWriteCompute, false);
        let (_, s) = after(Some(s), Usage::SampledCompute, true);
        let (_, s) = after(Some(s), Usage::SampledFragment, true);
        let (t, s) = after(Some(s), Usage::StorageWriteCompute, false);
        let t = t.unwrap();
        assert!(t.src_stage.contains(vk::PipelineStageFlags2::COMPUTE_SHADER | vk::PipelineStageFlags2::FRAGMENT_SHADER));
        assert_eq!(t.old_layout, vk::ImageLayout::UNDEFINED, "contents discarded when not preserved");
        assert_eq!(s.readers, vk::PipelineStageFlags2::NONE);
    }

    #[test]
    fn write_after_write_in_general_layout_still_barriers() {
        let (_, s) = after(None, Usage::StorageWriteCompute, false);
        let (t, _) = after(Some(s), Usage::StorageWriteCompute, true);
        let t = t.unwrap();
        assert_eq!(t.old_layout, vk::ImageLayout::GENERAL);
        assert!(t.src_access.contains(vk::AccessFlags2::SHADER_STORAGE_WRITE));
    }
}
