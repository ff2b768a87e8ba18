//! The pass runner: walks passes in order, derives the barriers from each pass's declared reads
//! and writes, and wraps every pass in a debug label and a GPU timestamp scope under its name.

use std::collections::HashMap;

use crate::vk::{self, Image, ImageState, Recorder, Usage, VkResult};

/// One declared use of an image by a pass.
pub struct Access<'a> {
    pub image: &'a Image,
    pub usage: Usage,
    /// Whether the pass needs the image's previous contents (false for clear/overwrite).
    pub preserve: bool,
}

impl<'a> Access<'a> {
    pub fn read(image: &'a Image, usage: Usage) -> Self {
        Access { image, usage, preserve: true }
    }
    /// Written without reading the old contents (cleared or fully overwritten).
    pub fn write(image: &'a Image, usage: Usage) -> Self {
        Access { image, usage, preserve: false }
    }
    /// Read and written (e.g. loaded attachment, read-modify-write storage).
    pub fn modify(image: &'a Image, usage: Usage) -> Self {
        Access { image, usage, preserve: true }
    }
}

/// A GPU pass: a name, its declared accesses, and the commands it records.
pub trait Pass {
    /// The resources a pass reads and writes this frame.
    type Io<'a>;
    fn name(&self) -> String;
    fn accesses<'a>(&'a self, io: &Self::Io<'a>) -> Vec<Access<'a>>;
    fn record(&self, rec: &mut Recorder, io: &Self::Io<'_>);
}

/// Tracks the last usage of every image across passes of one recording.
#[derive(Default)]
pub struct PassRunner {
    state: HashMap<vk::raw::Image, ImageState>,
}

impl PassRunner {
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets an image that is about to be destroyed (a new image may reuse its handle).
    pub fn forget(&mut self, image: &Image) {
        self.state.remove(&image.handle());
    }

    /// Declares that `image` is already in the layout of `usage` (e.g. uploaded textures).
    pub fn assume(&mut self, image: &Image, usage: Usage) {
        self.state.insert(image.handle(), ImageState { usage, last_write: None, readers: usage.scope().stage });
    }

    /// Emits barriers for the accesses.
    pub fn prepare(&mut self, rec: &mut Recorder, accesses: &[Access]) {
        for a in accesses {
            let prev = self.state.get(&a.image.handle()).copied();
            let (t, next) = vk::transition(prev, a.usage, a.preserve && prev.is_some());
            if let Some(t) = t {
                rec.image_barrier(a.image, &t);
            }
            self.state.insert(a.image.handle(), next);
        }
    }

    /// Runs one pass: barriers, label + timestamps, record.
    pub fn run<'a, P: Pass>(&mut self, rec: &mut Recorder, pass: &'a P, io: &P::Io<'a>) -> VkResult<()> {
        let accesses = pass.accesses(io);
        self.prepare(rec, &accesses);
        rec.begin_scope(&pass.name())?;
        pass.record(rec, io);
        rec.end_scope()
    }
}
