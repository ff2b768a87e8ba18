//! Readback pass: copies images into host-visible buffers.
//! Reads: each source image (TransferSrc). Writes: the readback buffers.

use crate::render::graph::{Access, Pass};
use crate::vk::{Buffer, Image, Recorder, Usage};

pub struct ReadbackPass;

pub struct ReadbackIo<'a> {
    pub copies: Vec<(&'a Image, &'a Buffer)>,
}

impl Pass for ReadbackPass {
    type Io<'a> = ReadbackIo<'a>;

    fn name(&self) -> String {
        "readback".into()
    }

    fn accesses<'a>(&'a self, io: &ReadbackIo<'a>) -> Vec<Access<'a>> {
        io.copies.iter().map(|(i, _)| Access::read(i, Usage::TransferSrc)).collect()
    }

    fn record(&self, rec: &mut Recorder, io: &ReadbackIo) {
        for (img, buf) in &io.copies {
            rec.copy_image_to_buffer(img, buf);
        }
        rec.transfer_to_host_barrier();
    }
}
