//! One frame of the window: acquire an image, run the user interface, submit the frame (the
//! event loop returns at once), and once its fence has signalled, present it and write its
//! screenshot.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use anyhow::Result;
use clap::ValueEnum as _;

use super::gfx::{Capture, UiPass};
use super::{panel, App};
use crate::render::frame::{FrameTarget, Output, FRAMES_IN_FLIGHT, SWAPCHAIN_WAIT_STAGE};
use crate::render::{FrameTicket, Technique};
use crate::vk::swapchain::{Acquire, Presented};
use crate::vk::{raw, SubmitSync};

/// A submitted frame.
pub(super) struct InFlight {
    pub(super) ticket: FrameTicket,
    pub(super) image: u32,
    pub(super) suboptimal: bool,
    pub(super) started: Instant,
    pub(super) capture: Option<Capture>,
    /// Technique, render size, and whether the frame reused the light-dependent maps (only
    /// the camera moved), for the statistics.
    pub(super) key: (Technique, u32, u32, bool),
}

/// Frame times per technique and render size, and how long the event loop's callbacks took
/// (how long the window did not react).
#[derive(Default)]
pub(super) struct Stats {
    pub(super) frames: BTreeMap<(usize, u32, u32, bool), Vec<f64>>,
    /// The longest callback while frames render.
    pub(super) longest_callback: Duration,
    /// The longest callback that recreated the renderer, the swapchain or per-object data.
    pub(super) longest_switch: Duration,
}

impl Stats {
    pub(super) fn add(&mut self, (t, w, h, reused): (Technique, u32, u32, bool), ms: f64) {
        let i = Technique::value_variants().iter().position(|x| *x == t).unwrap_or(0);
        self.frames.entry((i, w, h, reused)).or_default().push(ms);
    }

    pub(super) fn callback(&mut self, took: Duration, switched: bool) {
        let longest = if switched { &mut self.longest_switch } else { &mut self.longest_callback };
        *longest = (*longest).max(took);
    }

    pub(super) fn report(&self) -> String {
        let mut s = String::from("frame time (submit to finished), per technique and render size:\n");
        for ((i, w, h, reused), v) in &self.frames {
            let mut v = v.clone();
            v.sort_by(f64::total_cmp);
            // The first frame of a renderer includes shader compilation (lavapipe JIT).
            let steady = if v.len() > 2 { &v[..v.len() - 1] } else { &v[..] };
            let median = steady[steady.len() / 2];
            let what = if *reused { ", camera only (light-dependent maps reused)" } else { "" };
            s += &format!(
                "  {:<10} {w}x{h}{what}: {} frames, median {median:.1} ms, min {:.1} ms\n",
                Technique::value_variants()[*i].name(),
                v.len(),
                v[0]
            );
        }
        s += &format!(
            "event loop: longest callback {:.1} ms while rendering, {:.1} ms with a renderer, swapchain or settings switch\n",
            self.longest_callback.as_secs_f64() * 1e3,
            self.longest_switch.as_secs_f64() * 1e3
        );
        s
    }
}

impl App {
    /// Presents the frames that finished, in order, and writes their screenshots.
    pub(super) fn collect_finished(&mut self) -> Result<()> {
        while let Some(f) = self.frames.in_flight.front() {
            let s = self.session.as_mut().expect("frames in flight belong to the session");
            if !s.renderer.poll(f.ticket)? {
                break;
            }
            let f = self.frames.in_flight.pop_front().expect("front");
            let ms = f.started.elapsed().as_secs_f64() * 1e3;
            let timings = s.renderer.finish(f.ticket)?;
            if !f.key.3 {
                // The panel shows the cost of a whole frame, maps included.
                self.frames.last_timings = timings;
                self.frames.last_full_ms = Some(ms);
            }
            let gfx = self.gfx.as_mut().expect("frames in flight have a window");
            match gfx.swapchain.present(f.image)? {
                Presented::Done => {}
                Presented::Suboptimal | Presented::OutOfDate => self.swapchain_dirty = true,
            }
            self.swapchain_dirty |= f.suboptimal;
            if let Some(c) = &f.capture {
                match c.write() {
                    Ok(()) => println!("screenshot {}", c.path.display()),
                    Err(e) => self.show_error(&e),
                }
                self.frames.shots += 1;
            }
            self.frames.presented += 1;
            self.frames.last_ms = Some(ms);
            self.frames.stats.add(f.key, ms);
            if self.settings.frames.is_some_and(|n| self.frames.presented >= n) {
                self.quitting = true;
            }
        }
        Ok(())
    }

    /// Acquires an image, builds the user interface and submits one frame. Returns at once.
    pub(super) fn start_frame(&mut self) -> Result<()> {
        // `--frames N`: no frame after the Nth (with two in flight, a frame started before the
        // Nth was presented would be presented and counted too).
        if self.settings.frames.is_some_and(|n| self.frames.started >= n) {
            return Ok(());
        }
        let size = self.render_size();
        let (Some(gfx), Some(s)) = (self.gfx.as_mut(), self.session.as_mut()) else { return Ok(()) };
        let color_size = gfx.color.as_ref().map(|c| (c.desc.width, c.desc.height));
        if (s.renderer.size() != size || color_size != Some(size)) && !self.frames.in_flight.is_empty() {
            // Resizing waits for the GPU: start this frame when the one in flight is done.
            return Ok(());
        }
        if s.renderer.size() != size {
            s.renderer.resize(size.0, size.1)?;
        }
        if let Some(old) = gfx.color_target(size.0, size.1)? {
            s.renderer.forget(&old);
        }
        let slot = (self.frames.started % FRAMES_IN_FLIGHT as u64) as usize;
        let acquired = match gfx.swapchain.acquire(slot, 0)? {
            Acquire::Image(a) => a,
            Acquire::OutOfDate => {
                self.swapchain_dirty = true;
                return Ok(());
            }
            Acquire::NotReady => return Ok(()),
        };
        // From here on the acquired image must be drawn and presented.
        let (primitives, pixels_per_point) = self.build_ui()?;
        let capture = match self.frames.capture_request.take() {
            Some(path) => {
                let gfx = self.gfx.as_ref().expect("window");
                if gfx.swapchain.can_capture() {
                    Some(Capture::new(&self.ctx, gfx.swapchain.image(acquired.index), path)?)
                } else {
                    self.show_error(&anyhow::anyhow!("this swapchain's images cannot be copied: no screenshot"));
                    None
                }
            }
            None => None,
        };
        let (Some(gfx), Some(s)) = (self.gfx.as_ref(), self.session.as_mut()) else { return Ok(()) };
        let aspect = size.0 as f32 / size.1 as f32;
        s.renderer.set_camera(self.view.orbit.fitted_camera(aspect, &s.scene.objects));
        let mut rig = self.view.rig.clone();
        rig.intensity_scale = self.params.intensity;
        s.renderer.set_lights(&rig.lights())?;
        s.renderer.set_exposure(self.params.exposure);
        let image = gfx.swapchain.image(acquired.index);
        let ui = UiPass { ui: &gfx.ui, target: image, primitives: &primitives, pixels_per_point };
        let target = FrameTarget {
            color: gfx.color.as_ref().expect("colour target made above"),
            output: Output::Swapchain { image, capture: capture.as_ref().map(|c| &c.buffer) },
            overlay: if primitives.is_empty() { None } else { Some(&ui) },
            sync: SubmitSync { wait: vec![(acquired.acquired, SWAPCHAIN_WAIT_STAGE)], signal: vec![acquired.rendered] },
            acquired: true,
        };
        let ticket = s.renderer.render_into(&target)?;
        self.frames.in_flight.push_back(InFlight {
            ticket,
            image: acquired.index,
            suboptimal: acquired.suboptimal,
            started: Instant::now(),
            capture,
            key: (self.technique, size.0, size.1, s.renderer.reused_light_work()),
        });
        self.frames.started += 1;
        self.dirty = false;
        Ok(())
    }

    /// Runs the user interface for this frame, applies the user's changes, uploads egui's
    /// texture changes, and returns what to draw.
    pub(super) fn build_ui(&mut self) -> Result<(Vec<egui::ClippedPrimitive>, f32)> {
        let (Some(gfx), Some(state), Some(s)) = (self.gfx.as_ref(), self.ui.state.as_mut(), self.session.as_mut())
        else {
            return Ok((Vec::new(), 1.0));
        };
        let input = state.take_egui_input(&gfx.window);
        let labels = self.scenes.labels();
        let e = gfx.swapchain.extent();
        let busy = self.pending.loading.as_ref().map(|l| format!("loading {} ...", self.scenes.entries[l.index].label));
        let info = panel::Info {
            scenes: &labels,
            device: &self.ctx.info.name,
            cpu_device: self.ctx.info.device_type == raw::PhysicalDeviceType::CPU,
            frame_ms: self.frames.last_ms,
            full_frame_ms: self.frames.last_full_ms,
            timings: &self.frames.last_timings,
            render_size: s.renderer.size(),
            window_size: (e.width, e.height),
            present_mode: format!("{:?}", gfx.swapchain.present_mode()),
            error: self.error.as_deref(),
            busy: busy.as_deref(),
        };
        let before = panel::Edit {
            technique: self.pending.technique.unwrap_or(self.technique),
            scene: self.pending.loading.as_ref().map_or(s.index, |l| l.index),
            params: self.params.clone(),
            light: self.view.rig.camera_relative(&self.view.orbit),
            tunables: self.tunables.clone(),
            continuous: self.continuous,
        };
        let mut edit = before.clone();
        let visible = self.ui.visible;
        let mut out = self.ui.ctx.run_ui(input, |ui| {
            if visible {
                panel::show(ui.ctx(), &info, &mut edit);
            }
        });
        state.handle_platform_output(&gfx.window, std::mem::take(&mut out.platform_output));
        // egui lays a window out unseen on its first pass: count the passes it was shown in.
        self.ui.passes = if visible { self.ui.passes + 1 } else { 0 };
        self.ui.repaint =
            out.viewport_output.get(&egui::ViewportId::ROOT).and_then(|v| Instant::now().checked_add(v.repaint_delay));
        let mut delta = std::mem::take(&mut out.textures_delta);
        if !delta.set.is_empty() || !delta.free.is_empty() {
            // Texture uploads wait for the queue; no frame in flight may sample what changes.
            s.renderer.wait_idle()?;
            let mut ui = gfx.ui.borrow_mut();
            for (id, deltas) in delta.set.drain() {
                for d in &deltas {
                    ui.set_texture(id, d)?;
                }
            }
            for id in delta.free.drain() {
                ui.free_texture(id)?;
            }
        }
        let primitives = self.ui.ctx.tessellate(std::mem::take(&mut out.shapes), out.pixels_per_point);
        if edit != before {
            self.apply_edit(&before, edit);
        }
        Ok((primitives, out.pixels_per_point))
    }

    pub(super) fn apply_edit(&mut self, before: &panel::Edit, edit: panel::Edit) {
        if edit.technique != before.technique {
            self.pending.technique = Some(edit.technique);
        }
        if edit.scene != before.scene {
            self.start_loading(edit.scene);
        }
        if edit.light != before.light {
            self.view.rig.set_camera_relative(&self.view.orbit, edit.light.0, edit.light.1);
            self.input.moved = Some(Instant::now());
        }
        self.params = edit.params;
        self.tunables = edit.tunables;
        self.continuous = edit.continuous;
        self.dirty = true;
    }
}
