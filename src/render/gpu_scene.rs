//! The scene on the GPU: vertex/index buffers per mesh, material textures, and draw records.
//! Uploaded once; owned by the renderer.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat4, Vec3};

use super::gpu_types::{SurfacePush, Vertex};
use crate::scene::{Material, Mesh, Scene, Texture};
use crate::vk::{self, Buffer, Context, Frame, Image, ImageDesc, Sampler, SamplerKind, VkResult};

pub struct GpuMesh {
    pub vertices: Buffer,
    pub indices: Buffer,
    pub index_count: u32,
}

impl GpuMesh {
    /// Binds the mesh's vertex and index buffers and draws it once (pipeline, descriptors and
    /// push constants are the caller's).
    pub fn draw(&self, rec: &mut vk::Recorder) {
        rec.bind_vertex_buffer(&self.vertices);
        rec.bind_index_buffer(&self.indices);
        rec.draw_indexed(self.index_count);
    }
}

/// The textures of one material; `None` slots use the renderer's defaults.
pub struct GpuMaterial {
    pub albedo: Option<Image>,
    pub normal: Option<Image>,
    pub roughness: Option<Image>,
    pub specular: Option<Image>,
    pub albedo_factor: Vec3,
    pub roughness_factor: f32,
    pub eta: f32,
    pub specular_scale: f32,
    /// The boundary's diffuse reflectance from outside (`fresnel::external_diffuse(eta)`),
    /// which normalises the exit distribution (glsl/common/sss.glsl).
    pub boundary_diffuse_reflectance: f32,
    /// Per channel, how much more the medium reflects light entering at an angle
    /// (`profiles::oblique`); zero for a plain diffuse material.
    pub oblique: Vec3,
    /// `profiles::oblique::exit_fresnel_moment(eta)`, for the exit normalisation.
    pub exit_fresnel_moment: f32,
}

pub struct Draw {
    pub mesh: usize,
    pub material: usize,
    pub model: Mat4,
}

/// 1x1 fallback textures bound where a material has none.
pub struct DefaultTextures {
    pub white: Image,
    pub flat_normal: Image,
}

pub struct GpuScene {
    pub meshes: Vec<GpuMesh>,
    pub materials: Vec<GpuMaterial>,
    pub draws: Vec<Draw>,
    pub defaults: DefaultTextures,
    pub material_sampler: Sampler,
    /// World-space bounding sphere of all objects (centre, radius) in mm.
    pub bounds: (Vec3, f32),
    /// World-space bounding box (min, max) of each draw.
    pub draw_bounds: Vec<(Vec3, Vec3)>,
    /// Where each draw's vertices lie in the frames' bounce buffers.
    pub bounce_layout: super::bounce::BounceLayout,
}

fn vertices_of(mesh: &Mesh) -> Vec<Vertex> {
    (0..mesh.positions.len())
        .map(|i| Vertex {
            position: mesh.positions[i],
            normal: mesh.normals[i],
            uv: mesh.uvs.as_ref().map(|u| u[i]).unwrap_or([0.0, 0.0]),
            tangent: mesh.tangents.as_ref().map(|t| t[i]).unwrap_or([1.0, 0.0, 0.0, 1.0]),
        })
        .collect()
}

/// Mip count for a full chain down to 1x1.
pub fn mip_count(w: u32, h: u32) -> u32 {
    32 - w.max(h).max(1).leading_zeros()
}

/// Uploads tightly packed texels into mip 0 of a new image and leaves it in
/// SHADER_READ_ONLY_OPTIMAL, readable by any shader stage (mips generated when `desc` has them).
pub fn upload_image(
    ctx: &Arc<Context>,
    frame: &mut Frame,
    mut desc: ImageDesc,
    data: &[u8],
    name: &str,
) -> VkResult<Image> {
    desc.usage |= vk::raw::ImageUsageFlags::TRANSFER_DST;
    if desc.mip_levels > 1 {
        desc.usage |= vk::raw::ImageUsageFlags::TRANSFER_SRC;
    }
    let image = Image::new(ctx, desc, name)?;
    let staging = Buffer::with_data(ctx, data, vk::raw::BufferUsageFlags::TRANSFER_SRC, &format!("{name}.staging"))?;
    let mut rec = frame.record()?;
    let (t, s) = vk::transition(None, vk::Usage::TransferDst, false);
    let t = t.expect("first use");
    rec.image_barrier(&image, &t);
    rec.copy_buffer_to_image(&staging, &image);
    if desc.mip_levels > 1 {
        rec.generate_mips_to_shader_read(&image);
    } else {
        let t = vk::transition(Some(s), vk::Usage::SAMPLED_ANY, true).0.expect("write then read");
        rec.image_barrier(&image, &t);
    }
    rec.finish()?;
    frame.submit_and_wait()?;
    drop(staging);
    Ok(image)
}

/// Uploads RGBA8 texels into a sampled image with a full mip chain, in SHADER_READ_ONLY_OPTIMAL.
pub fn upload_rgba8(
    ctx: &Arc<Context>,
    frame: &mut Frame,
    width: u32,
    height: u32,
    srgb: bool,
    rgba: &[u8],
    name: &str,
) -> VkResult<Image> {
    let format = if srgb { vk::raw::Format::R8G8B8A8_SRGB } else { vk::raw::Format::R8G8B8A8_UNORM };
    let mut desc = ImageDesc::new_2d(width, height, format, vk::raw::ImageUsageFlags::SAMPLED);
    desc.mip_levels = mip_count(width, height);
    upload_image(ctx, frame, desc, rgba, name)
}

fn upload_texture(ctx: &Arc<Context>, frame: &mut Frame, t: &Texture, name: &str) -> VkResult<Image> {
    upload_rgba8(ctx, frame, t.width, t.height, t.srgb, &t.rgba8, name)
}

impl GpuScene {
    /// Draws every object with pipeline `p` (already bound, with its descriptors pushed): each
    /// with its material's push constants and its draw index in `extra[1]`, for passes that
    /// write per-pixel object ids.
    pub fn draw_with_ids(&self, rec: &mut vk::Recorder, p: &vk::Pipeline) -> VkResult<()> {
        for (di, d) in self.draws.iter().enumerate() {
            rec.push_constants(p, bytemuck::bytes_of(&self.push_with_id(di)))?;
            self.meshes[d.mesh].draw(rec);
        }
        Ok(())
    }

    /// Draw `di`'s material push constants with its draw index in `extra[1]`.
    pub fn push_with_id(&self, di: usize) -> SurfacePush {
        let d = &self.draws[di];
        let mut push = self.materials[d.material].push(d.model);
        push.extra[1] = di as u32;
        push
    }

    pub fn new(ctx: &Arc<Context>, scene: &Scene) -> VkResult<GpuScene> {
        let mut frame = Frame::new(ctx, "upload")?;
        let usage_v = vk::raw::BufferUsageFlags::VERTEX_BUFFER;
        let usage_i = vk::raw::BufferUsageFlags::INDEX_BUFFER;

        let mut mesh_index: HashMap<*const Mesh, usize> = HashMap::new();
        let mut meshes = Vec::new();
        let mut draws = Vec::new();
        let mut draw_bounds = Vec::new();
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for obj in &scene.objects {
            let key = Arc::as_ptr(&obj.mesh);
            let mi = match mesh_index.get(&key) {
                Some(i) => *i,
                None => {
                    let verts = vertices_of(&obj.mesh);
                    let vb = Buffer::with_data(
                        ctx,
                        bytemuck::cast_slice(&verts),
                        usage_v,
                        &format!("{}.vertices", obj.name),
                    )?;
                    let ib = Buffer::with_data(
                        ctx,
                        bytemuck::cast_slice(&obj.mesh.indices),
                        usage_i,
                        &format!("{}.indices", obj.name),
                    )?;
                    meshes.push(GpuMesh { vertices: vb, indices: ib, index_count: obj.mesh.indices.len() as u32 });
                    mesh_index.insert(key, meshes.len() - 1);
                    meshes.len() - 1
                }
            };
            let (mut olo, mut ohi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for p in &obj.mesh.positions {
                let w = obj.transform.transform_point3(Vec3::from(*p));
                olo = olo.min(w);
                ohi = ohi.max(w);
            }
            lo = lo.min(olo);
            hi = hi.max(ohi);
            draw_bounds.push((olo, ohi));
            draws.push(Draw { mesh: mi, material: obj.material, model: obj.transform });
        }
        let bounds =
            if lo.x.is_finite() { ((lo + hi) * 0.5, ((hi - lo) * 0.5).length().max(1e-3)) } else { (Vec3::ZERO, 1.0) };

        let mut materials = Vec::new();
        for m in &scene.materials {
            materials.push(upload_material(ctx, &mut frame, m)?);
        }
        let white = upload_rgba8(ctx, &mut frame, 1, 1, false, &[255, 255, 255, 255], "default.white")?;
        let flat_normal = upload_rgba8(ctx, &mut frame, 1, 1, false, &[128, 128, 255, 255], "default.flat_normal")?;
        let material_sampler = Sampler::new(ctx, SamplerKind::LinearRepeat, "material.sampler")?;
        Ok(GpuScene {
            meshes,
            materials,
            draws,
            defaults: DefaultTextures { white, flat_normal },
            material_sampler,
            bounds,
            draw_bounds,
            bounce_layout: super::bounce::BounceLayout::of(scene),
        })
    }
}

impl GpuScene {
    /// World-space bounding sphere (centre, radius) of some draws.
    pub fn bounds_of(&self, draws: &[usize]) -> (Vec3, f32) {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for &d in draws {
            let (a, b) = self.draw_bounds[d];
            lo = lo.min(a);
            hi = hi.max(b);
        }
        if lo.x.is_finite() {
            ((lo + hi) * 0.5, ((hi - lo) * 0.5).length().max(1e-3))
        } else {
            self.bounds
        }
    }
}

fn upload_material(ctx: &Arc<Context>, frame: &mut Frame, m: &Material) -> VkResult<GpuMaterial> {
    let up = |frame: &mut Frame, t: &Option<Arc<Texture>>, slot: &str| -> VkResult<Option<Image>> {
        t.as_ref().map(|t| upload_texture(ctx, frame, t, &format!("{}.{slot}", m.name))).transpose()
    };
    Ok(GpuMaterial {
        albedo: up(frame, &m.albedo_texture, "albedo")?,
        normal: up(frame, &m.normal_texture, "normal")?,
        roughness: up(frame, &m.roughness_texture, "roughness")?,
        specular: up(frame, &m.specular_texture, "specular")?,
        // With an albedo texture, the texture is the diffuse colour; without, the material's
        // total diffuse reflectance R_d (times its albedo tint) is.
        albedo_factor: if m.albedo_texture.is_some() { m.albedo } else { m.diffuse_albedo() },
        roughness_factor: m.roughness,
        eta: m.eta,
        specular_scale: m.specular,
        boundary_diffuse_reflectance: crate::profiles::fresnel::external_diffuse(m.eta as f64) as f32,
        oblique: if m.is_scattering() { crate::profiles::oblique::slopes(&m.physical()) } else { Vec3::ZERO },
        exit_fresnel_moment: crate::profiles::oblique::exit_fresnel_moment(m.eta),
    })
}

impl GpuMaterial {
    pub fn push(&self, model: Mat4) -> SurfacePush {
        SurfacePush {
            model: model.to_cols_array_2d(),
            albedo: [
                self.albedo_factor.x,
                self.albedo_factor.y,
                self.albedo_factor.z,
                self.boundary_diffuse_reflectance,
            ],
            params: [self.roughness_factor, self.eta, self.specular_scale, 0.0],
            oblique: [self.oblique.x, self.oblique.y, self.oblique.z, self.exit_fresnel_moment],
            extra: [
                0,
                0,
                self.albedo.is_some() as u32
                    | (self.normal.is_some() as u32) << 1
                    | (self.roughness.is_some() as u32) << 2
                    | (self.specular.is_some() as u32) << 3,
                0,
            ],
        }
    }
}
