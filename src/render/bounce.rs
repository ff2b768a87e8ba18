//! Interreflection: light that leaves one surface and lights another (the cheek lit by the nose,
//! the skull by the ear, a floor by the wall beside it). No subsurface technique carries it, and
//! on the path-traced comparisons it is 2-8 % of the light, up to 70 % in the eye corners and
//! nostrils (`tools/reference.py --no-reentry` measures it).
//!
//! As Enlighten does it: a transfer computed once from the geometry, and the light moved
//! through it on the CPU whenever the lights change.
//! - **Transfer** (`Interreflection::new`): from every vertex of every object, `rays`
//!   cosine-distributed rays over its hemisphere (stratified, the same set for vertices at the
//!   same place, so UV seams do not show); each that meets the front of a surface gives the
//!   three vertices of the triangle it hit a share of its weight, by barycentric coordinates,
//!   times the exit shape towards it (the boundary's `1 - s F`, normalised to the exitance).
//!   A vertex's bounce irradiance is then `E = sum_j W_ij M_j` over the exitance M_j at the
//!   vertices j (cosine-weighted rays: E = pi mean(L), L = M / pi).
//! - **Light** (`vertex_irradiance`): each vertex's exitance under the direct light, `M =
//!   rho (1 - s F(n.l)) E_direct` with shadow rays on the same BVH, scattered over the
//!   neighbouring vertices by the material's profile, plus (for subsurface materials under a
//!   subsurface technique) the light through thin parts where the vertex faces away from the
//!   light: the translucency term of `glsl/common/tsm_back.glsl`, with the back point found by
//!   a ray towards the light. rho is the total diffuse
//!   reflectance the active technique gives the material (the sum of the Gaussians' weights,
//!   or the baseline's colour) times the albedo texture at the vertex; then `bounces` passes of
//!   the transfer, each bounce's irradiance entering with the boundary's diffuse transmission
//!   `1 - s F_mean` for the next.
//! - **Shading**: the surface pass's vertex shader reads each vertex's E (`surface.vert`,
//!   BOUNCE) and every technique's surface shader adds it as diffuse light that entered the
//!   surface locally: `rho E shape(n.v) / pi` (`glsl/surface.frag`). The bounce light is smooth
//!   over the profile's width, so its scattering is not blurred again.
//!
//! - The light the boundary reflects (`s F(n.l)`) is a source too: it goes where the mirror
//!   ray lands (the lobe of GGX alpha 0.05 is a few degrees wide), spread under the surface
//!   there. At the receiver the boundary reflects `s F(n.v)` of the bounce light towards the
//!   viewer, as if it came evenly from the hemisphere.
//!
//! Checked against closed forms (`tests/interreflection.rs`: a floor beside a lit wall, by the
//! wall's form factor, within 2 %) and the path tracer: on two skin balls 6 mm apart the light
//! that re-enters (`tools/reference.py` with and without `--no-reentry`) is 1.7 / 1.0 / 0.7 %
//! of the image, and this gives 1.7 / 1.2 / 1.1 %. Within one object it gives less: on a torus
//! lighting itself across its hole 1.3 / 0.9 / 0.8 % against 1.7 / 1.1 / 0.9 %, on the
//! front-lit head 2.6 / 1.9 / 1.7 % against 4.0 / 2.5 / 1.9 %; on back-lit skin green and blue
//! match and two thirds of red's, the rest is in the ear (README, "Light that meets the surface
//! twice").
//!
//! What it leaves out: the light varies linearly between vertices (a coarse mesh, a 12-triangle
//! box, gets coarse bounce light), and the receiver's reflection of the bounce light has no
//! direction. The ear's folds get half of the red light that crosses them (the light through a
//! thin part is what the translucency term gives, itself about half the path tracer's in the
//! ear).

use std::time::Duration;

use glam::{Mat3, Vec3};
use glam_bvh::Vec3A;
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::bvh2::Bvh2;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use rayon::prelude::*;

use crate::profiles::{fresnel, translucency};
use crate::scene::{Light, LightKind, Material, Scene};

/// Rays per vertex for the transfer, in 12 x 12 strata of the cosine-weighted hemisphere (a
/// count that is not a square is rounded up to one). On the floor beside a wall the bounce
/// light at a vertex is then within a few per cent where the wall fills a tenth of the
/// hemisphere or more (`tests/interreflection.rs`).
pub const DEFAULT_RAYS: u32 = 144;
/// At most this many transfer rays in all (about 3 s on two cores): a mesh with more than
/// RAY_BUDGET / DEFAULT_RAYS vertices (55k) gets fewer rays per vertex, down to 16.
pub const RAY_BUDGET: u64 = 8_000_000;
/// Scattering under the surface is left out for an object whose vertices would have more
/// neighbours within the profile's reach than this in all (a dense mesh against a wide
/// profile); the bounce light then enters where it lands.
const MAX_SCATTER_ENTRIES: f64 = 3e7;

/// A triangle edge longer than this fraction of the scene's extent gets a warning.
const COARSE_EDGE: f32 = 0.1;

/// Rays per vertex for `vertices` vertices: `requested` within the budget, a square number of
/// strata, at least 16.
pub fn rays_per_vertex(vertices: usize, requested: u32) -> u32 {
    let budget = (RAY_BUDGET / vertices.max(1) as u64).min(u32::MAX as u64) as u32;
    let side = (requested.min(budget) as f32).sqrt().floor().max(4.0) as u32;
    side * side
}

/// Bounces carried (the second adds about rho times the first's share: 4-8 % more on skin).
pub const DEFAULT_BOUNCES: u32 = 2;

/// Where each draw's vertices lie in the GPU buffer of per-vertex bounce irradiance (one vec4
/// per vertex): every draw's range starts at a multiple of 16 vertices (256 bytes, the largest
/// storage-buffer offset alignment Vulkan allows).
#[derive(Clone, Debug, PartialEq)]
pub struct BounceLayout {
    /// First vec4 of each draw (scene object).
    pub first: Vec<usize>,
    /// Vertex count of each draw.
    pub count: Vec<usize>,
    /// Length of the buffer in vec4s (at least one).
    pub len: usize,
}

const ALIGN_VERTICES: usize = 16;

impl BounceLayout {
    pub fn of(scene: &Scene) -> BounceLayout {
        let mut first = Vec::new();
        let mut count = Vec::new();
        let mut at = 0usize;
        for o in &scene.objects {
            first.push(at);
            let n = o.mesh.vertex_count();
            count.push(n);
            at += n.div_ceil(ALIGN_VERTICES).max(1) * ALIGN_VERTICES;
        }
        BounceLayout { first, count, len: at.max(ALIGN_VERTICES) }
    }

    /// Per-vertex values of every draw, in scene order (as `Interreflection::vertex_irradiance`
    /// gives them), in the buffer's layout: a vec4 per vertex, alpha unused.
    pub fn pack(&self, per_vertex: &[Vec3]) -> Vec<[f32; 4]> {
        let mut out = vec![[0.0f32; 4]; self.len];
        let mut at = 0;
        for (first, count) in self.first.iter().zip(&self.count) {
            for (o, v) in out[*first..*first + count].iter_mut().zip(&per_vertex[at..at + count]) {
                *o = [v.x, v.y, v.z, 0.0];
            }
            at += count;
        }
        out
    }

    /// Byte offset and size of draw `d`'s range.
    pub fn range(&self, d: usize) -> (u64, u64) {
        let size = self.count[d].div_ceil(ALIGN_VERTICES).max(1) * ALIGN_VERTICES;
        ((self.first[d] * 16) as u64, (size * 16) as u64)
    }
}

/// The boundary a vertex's material gives the light entering and leaving it.
#[derive(Clone, Copy)]
struct Boundary {
    /// Specular strength s (0: none).
    spec: f32,
    eta: f32,
    /// `1 - s F_mean`: the share of diffuse irradiance that enters.
    diffuse_entry: f32,
}

impl Boundary {
    fn of(m: &Material) -> Boundary {
        let spec = m.specular.clamp(0.0, 1.0);
        let f_mean = fresnel::external_diffuse(m.eta as f64) as f32;
        Boundary { spec, eta: m.eta, diffuse_entry: 1.0 - spec * f_mean }
    }

    /// `1 - s F(c)`.
    fn entry(&self, c: f32) -> f32 {
        1.0 - self.spec * fresnel::dielectric(c.clamp(0.0, 1.0) as f64, 1.0, self.eta as f64) as f32
    }
}

pub struct Interreflection {
    pos: Vec<Vec3>,
    nrm: Vec<Vec3>,
    /// Exitance per unit of entered irradiance.
    rho: Vec<Vec3>,
    /// Each vertex's share of its object's area (mm^2): a third of each triangle's around it.
    area: Vec<f32>,
    /// The albedo tint (and texture) at each vertex, for the light through thin parts.
    tint: Vec<Vec3>,
    /// Each vertex's object (draw).
    vertex_draw: Vec<u32>,
    /// Per object: light through thin parts, for subsurface materials under a subsurface
    /// technique (`Translucency`).
    translucency: Vec<Option<Translucency>>,
    boundary: Vec<Boundary>,
    /// Scattering under the surface of subsurface materials, one row per vertex: the exitance
    /// at vertex j from the light that entered at vertex k, per channel. A vertex outside them
    /// has an empty row and keeps its own exitance.
    scattering: Sparse<Vec3>,
    /// The transfer, one row per receiving vertex.
    transfer: Sparse<f32>,
    rays: Rays,
    bounces: u32,
}

/// A sparse matrix in compressed rows.
struct Sparse<W> {
    start: Vec<u32>,
    cols: Vec<u32>,
    weights: Vec<W>,
}

impl<W: Copy> Sparse<W> {
    fn from_rows(rows: Vec<Vec<(u32, W)>>) -> Sparse<W> {
        let mut start = Vec::with_capacity(rows.len() + 1);
        let (mut cols, mut weights) = (Vec::new(), Vec::new());
        start.push(0u32);
        for r in rows {
            for (c, w) in r {
                cols.push(c);
                weights.push(w);
            }
            start.push(cols.len() as u32);
        }
        Sparse { start, cols, weights }
    }

    /// Row i's (column, weight) entries.
    fn row(&self, i: usize) -> impl Iterator<Item = (usize, W)> + '_ {
        let (a, b) = (self.start[i] as usize, self.start[i + 1] as usize);
        (a..b).map(|k| (self.cols[k] as usize, self.weights[k]))
    }
}

/// The scene's triangles in a BVH, for the transfer's, the shadows' and the back points' rays.
struct Rays {
    tris: Vec<Triangle>,
    /// Each triangle's global vertex indices.
    tri_vertices: Vec<[u32; 3]>,
    bvh: Bvh2,
    /// Ray offset from a surface (mm), against self-intersection.
    eps: f32,
}

/// Where a ray first meets a triangle.
struct Hit {
    t: f32,
    /// The triangle's global vertex indices and the hit's barycentric coordinates.
    vertices: [u32; 3],
    bc: [f32; 3],
    /// The interpolated vertex normal there.
    normal: Vec3,
}

impl Rays {
    fn closest(&self, origin: Vec3, dir: Vec3, t_max: f32, nrm: &[Vec3]) -> Option<Hit> {
        let ray = Ray::new(v3a(origin), v3a(dir), self.eps, t_max);
        let mut hit = RayHit::none();
        if !self
            .bvh
            .ray_traverse(ray, &mut hit, |r, id| self.tris[self.bvh.primitive_indices[id] as usize].intersect(r))
        {
            return None;
        }
        let f = self.bvh.primitive_indices[hit.primitive_id as usize] as usize;
        let vertices = self.tri_vertices[f];
        let bc = barycentrics(&self.tris[f], origin, dir, hit.t);
        let normal = vertices.iter().zip(bc).map(|(v, w)| nrm[*v as usize] * w).sum::<Vec3>().normalize_or_zero();
        Some(Hit { t: hit.t, vertices, bc, normal })
    }

    fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        let ray = Ray::new(v3a(origin), v3a(dir), self.eps, t_max);
        let mut hit = RayHit::none();
        self.bvh.ray_traverse(ray, &mut hit, |r, id| self.tris[self.bvh.primitive_indices[id] as usize].intersect(r))
    }
}

fn v3a(v: Vec3) -> Vec3A {
    Vec3A::new(v.x, v.y, v.z)
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A 32-bit hash of a position quantised to 1/64 mm, so vertices duplicated along UV seams get
/// the same rays.
fn position_hash(p: Vec3) -> u32 {
    let q = (p * 64.0).round();
    let mut h: u32 = 0x9e37_79b9;
    for c in [q.x as i32, q.y as i32, q.z as i32] {
        h ^= c as u32;
        h = h.wrapping_mul(0x85eb_ca6b);
        h ^= h >> 13;
        h = h.wrapping_mul(0xc2b2_ae35);
        h ^= h >> 16;
    }
    h
}

/// Two jitters in [0, 1) from a hash and a sample index.
fn jitter(h: u32, k: u32) -> (f32, f32) {
    let mut x = h ^ k.wrapping_mul(0x27d4_eb2d);
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        (x >> 8) as f32 / (1u32 << 24) as f32
    };
    (next(), next())
}

/// Barycentric coordinates (of v0, v1, v2) of the point where the ray meets the triangle's plane.
fn barycentrics(t: &Triangle, origin: Vec3, dir: Vec3, dist: f32) -> [f32; 3] {
    let p = origin + dir * dist;
    let (a, b, c) = (Vec3::from(t.v0.to_array()), Vec3::from(t.v1.to_array()), Vec3::from(t.v2.to_array()));
    let (e0, e1, ep) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
    let (d20, d21) = (ep.dot(e0), ep.dot(e1));
    let den = d00 * d11 - d01 * d01;
    if den.abs() < 1e-30 {
        return [1.0 / 3.0; 3];
    }
    let v = ((d11 * d20 - d01 * d21) / den).clamp(0.0, 1.0);
    let w = ((d00 * d21 - d01 * d20) / den).clamp(0.0, 1.0 - v);
    [1.0 - v - w, v, w]
}

impl Interreflection {
    /// The transfer of `scene`'s geometry. `subsurface`: whether the active technique scatters
    /// light under the surface of materials with Gaussians (every technique but the baseline).
    pub fn new(scene: &Scene, subsurface: bool, rays: u32, bounces: u32) -> Interreflection {
        let mut vertex_first = Vec::new();
        let (mut pos, mut nrm, mut rho, mut boundary) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut tint, mut vertex_draw, mut translucency) = (Vec::new(), Vec::new(), Vec::new());
        let mut tri_vertices: Vec<[u32; 3]> = Vec::new();
        let mut tris = Vec::new();
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for o in &scene.objects {
            let first = pos.len();
            vertex_first.push(first);
            let m = &scene.materials[o.material];
            let nmat = Mat3::from_mat4(o.transform).inverse().transpose();
            let base = reflectance(m, subsurface);
            let b = Boundary::of(m);
            translucency.push(Translucency::of(m, subsurface));
            for (i, p) in o.mesh.positions.iter().enumerate() {
                let w = o.transform.transform_point3(Vec3::from(*p));
                lo = lo.min(w);
                hi = hi.max(w);
                pos.push(w);
                nrm.push((nmat * Vec3::from(o.mesh.normals[i])).normalize_or_zero());
                let uv = o.mesh.uvs.as_ref().map(|u| u[i]);
                rho.push(base * texture_at(m, uv));
                tint.push(m.albedo * texture_at(m, uv));
                vertex_draw.push(vertex_first.len() as u32 - 1);
                boundary.push(b);
            }
            for t in o.mesh.indices.chunks_exact(3) {
                let g = [t[0] + first as u32, t[1] + first as u32, t[2] + first as u32];
                tris.push(Triangle {
                    v0: v3a(pos[g[0] as usize]),
                    v1: v3a(pos[g[1] as usize]),
                    v2: v3a(pos[g[2] as usize]),
                });
                tri_vertices.push(g);
            }
        }
        let mut area = vec![0.0f32; pos.len()];
        for g in &tri_vertices {
            let [a, b, c] = g.map(|i| pos[i as usize]);
            let third = (b - a).cross(c - a).length() / 6.0;
            for v in g {
                area[*v as usize] += third;
            }
        }
        let scattering = scattering(scene, subsurface, &vertex_first, &pos, &area);
        let extent = if lo.x.is_finite() { (hi - lo).max_element() } else { 1.0 };
        let eps = (extent * 1e-5).max(1e-4);
        let bvh = build_bvh2_from_tris(&tris, BvhBuildParams::medium_build(), &mut Duration::default());
        let rays_bvh = Rays { tris, tri_vertices, bvh, eps };
        let n_rays = rays_per_vertex(pos.len(), (rays.max(1) as f32).sqrt().ceil().powi(2) as u32);
        if n_rays < rays {
            log::warn!(
                "interreflection: {} vertices, so {n_rays} rays from each instead of {rays} (at most {RAY_BUDGET} in all): \
                 its bounce light is noisier",
                pos.len()
            );
        }
        let side = (n_rays as f32).sqrt().round() as u32;
        let rows: Vec<Vec<(u32, f32)>> = (0..pos.len())
            .into_par_iter()
            .map(|i| {
                let (p, n) = (pos[i], nrm[i]);
                if n == Vec3::ZERO {
                    return Vec::new();
                }
                let (t, b) = n.any_orthonormal_pair();
                let h = position_hash(p);
                let origin = p + n * eps;
                let mut row: Vec<(u32, f32)> = Vec::new();
                for k in 0..n_rays {
                    let (jx, jy) = jitter(h, k);
                    let u1 = ((k % side) as f32 + jx) / side as f32;
                    let u2 = ((k / side) as f32 + jy) / side as f32;
                    let r = u1.sqrt();
                    let phi = std::f32::consts::TAU * u2;
                    let dir = (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize();
                    let Some(hit) = rays_bvh.closest(origin, dir, f32::INFINITY, &nrm) else {
                        continue;
                    };
                    let c = -hit.normal.dot(dir);
                    if c <= 0.0 {
                        continue; // the back of a surface (inside an open mesh): it sends no light here
                    }
                    let src = boundary[hit.vertices[0] as usize];
                    let shape = src.entry(c) / src.diffuse_entry.max(1e-4);
                    for (v, w) in hit.vertices.iter().zip(hit.bc) {
                        row.push((*v, w * shape / n_rays as f32));
                    }
                }
                row.sort_unstable_by_key(|e| e.0);
                let mut merged: Vec<(u32, f32)> = Vec::with_capacity(row.len());
                for (v, w) in row {
                    match merged.last_mut() {
                        Some(last) if last.0 == v => last.1 += w,
                        _ => merged.push((v, w)),
                    }
                }
                merged
            })
            .collect();
        Interreflection {
            pos,
            nrm,
            rho,
            area,
            tint,
            vertex_draw,
            translucency,
            boundary,
            scattering,
            transfer: Sparse::from_rows(rows),
            rays: rays_bvh,
            bounces,
        }
    }

    /// `sum_j W_ij m_j` for every vertex i.
    fn transfer(&self, m: &[Vec3]) -> Vec<Vec3> {
        (0..self.pos.len()).into_par_iter().map(|i| self.transfer.row(i).map(|(k, w)| m[k] * w).sum()).collect()
    }

    /// The direct light at each vertex, one shadow ray per light: what enters (`rho (1 - s F)
    /// E n.l`), and what the boundary reflects, sent along the mirror direction (the lobe of GGX
    /// alpha 0.05 is a few degrees wide): the power `s F(n.l) E n.l A_j`, given to the three
    /// vertices of the triangle the mirror ray meets, by barycentric coordinates.
    fn direct(&self, j: usize, lights: &[Light]) -> (Vec3, Vec<(u32, Vec3)>) {
        let (p, n) = (self.pos[j], self.nrm[j]);
        let b = self.boundary[j];
        let origin = p + n * self.rays.eps;
        let mut entered = Vec3::ZERO;
        let mut mirrored = Vec::new();
        for l in lights {
            let (to_light, irr, dist) = light_at(l, p);
            let c = n.dot(to_light);
            if c <= 0.0 || irr == Vec3::ZERO {
                continue;
            }
            if l.cast_shadows && self.rays.occluded(origin, to_light, dist) {
                continue;
            }
            let t = b.entry(c);
            entered += irr * c * t;
            if b.spec <= 0.0 {
                continue;
            }
            let r = (2.0 * c * n - to_light).normalize();
            let Some(hit) = self.rays.closest(origin, r, f32::INFINITY, &self.nrm) else {
                continue;
            };
            if hit.normal.dot(r) >= 0.0 {
                continue;
            }
            let power = irr * (c * (1.0 - t) * self.area[j]);
            mirrored.extend(hit.vertices.iter().zip(hit.bc).map(|(v, w)| (*v, power * w)));
        }
        (self.rho[j] * entered, mirrored)
    }

    /// The exitance at vertex j of the light that came through the part from its light-facing
    /// side: the translucency term every technique with translucent shadow maps evaluates
    /// (`glsl/common/tsm_back.glsl`, `surface.frag` `transmitted_exitance`), at the vertex, with
    /// the back point found by a ray instead of a map and without the shaders' filtering.
    fn transmitted(&self, j: usize, lights: &[Light]) -> Vec3 {
        self.transmitted_at(self.pos[j], self.nrm[j], self.vertex_draw[j] as usize, self.boundary[j], lights)
            * self.tint[j]
    }

    /// `transmitted` at a point p with normal n on object d, before the albedo tint.
    fn transmitted_at(&self, p: Vec3, n: Vec3, d: usize, boundary: Boundary, lights: &[Light]) -> Vec3 {
        let Some(tr) = &self.translucency[d] else {
            return Vec3::ZERO;
        };
        let mut out = Vec3::ZERO;
        for l in lights {
            let (to_light, irr, dist) = light_at(l, p);
            let away = (-10.0 * n.dot(to_light)).clamp(0.0, 1.0);
            if away <= 0.0 || irr == Vec3::ZERO {
                continue;
            }
            // The back point: where the ray towards the light leaves the part.
            let origin = p - n * self.rays.eps;
            let Some(hit) = self.rays.closest(origin, to_light, dist, &self.nrm) else {
                continue;
            };
            let nb = hit.normal;
            let c_back = nb.dot(to_light);
            if self.vertex_draw[hit.vertices[0] as usize] as usize != d || c_back <= 0.0 {
                continue;
            }
            let q = origin + to_light * hit.t;
            if l.cast_shadows && self.rays.occluded(q + nb * self.rays.eps, to_light, dist - hit.t) {
                continue;
            }
            let m = hit.t;
            // As tsm_back.glsl: the thickness across the part, the fades at grazing back faces.
            let thick = (m * (1.0 + (c_back - 1.0) * (-n.dot(nb)).clamp(0.0, 1.0))).max(tr.d_min);
            let graze = smoothstep(0.05, 0.3, c_back) * smoothstep(0.2, 0.6, m) * away;
            let t = translucency::evaluate(&tr.weights, &tr.variances, thick);
            out += irr * c_back * boundary.entry(c_back) * t * graze;
        }
        out
    }

    /// Light that entered at each vertex, as the exitance it gives after scattering under the
    /// surface (identity outside subsurface materials).
    fn scatter(&self, m: &[Vec3]) -> Vec<Vec3> {
        (0..self.pos.len())
            .into_par_iter()
            .map(|j| {
                let mut row = self.scattering.row(j).peekable();
                if row.peek().is_none() {
                    return m[j];
                }
                row.map(|(k, w)| m[k] * w).sum()
            })
            .collect()
    }

    /// The bounce irradiance at every vertex (mm, the lights' units), in scene order.
    pub fn vertex_irradiance(&self, lights: &[Light]) -> Vec<Vec3> {
        let (entered, deposits): (Vec<Vec3>, Vec<Vec<(u32, Vec3)>>) =
            (0..self.pos.len()).into_par_iter().map(|j| self.direct(j, lights)).unzip();
        // The exitance: the entered light scattered under the surface, plus what came through
        // thin parts.
        let through: Vec<Vec3> = (0..self.pos.len()).into_par_iter().map(|j| self.transmitted(j, lights)).collect();
        let m: Vec<Vec3> = self.scatter(&entered).into_iter().zip(through).map(|(a, c)| a + c).collect();
        let mut bounce = self.transfer(&m);
        // The light the boundary reflects, where its mirror rays land, as irradiance: spread
        // under the surface there like any entering light (one mirror ray per vertex would
        // otherwise show as blotches).
        let mut mirrored = vec![Vec3::ZERO; self.pos.len()];
        for (v, power) in deposits.into_iter().flatten() {
            mirrored[v as usize] += power;
        }
        for (e, a) in mirrored.iter_mut().zip(&self.area) {
            *e /= a.max(1e-12);
        }
        let mirrored = self.scatter(&mirrored);
        for (b, e) in bounce.iter_mut().zip(&mirrored) {
            *b += *e;
        }
        let mut total = bounce.clone();
        for _ in 1..self.bounces.max(1) {
            let m2: Vec<Vec3> =
                bounce.iter().enumerate().map(|(j, e)| self.rho[j] * self.boundary[j].diffuse_entry * *e).collect();
            bounce = self.transfer(&self.scatter(&m2));
            for (t, b) in total.iter_mut().zip(&bounce) {
                *t += *b;
            }
        }
        total
    }
}

/// Scattering under the surface between the vertices of each subsurface object (compressed
/// sparse rows): the light entering at vertex k spreads over the vertices j within 3 sigma of
/// the widest Gaussian by the profile R(|p_j - p_k|) times their area, normalised so that all
/// of it leaves again (the reflectance is in rho); straight-line distances stand in for those
/// along the surface. Empty rows for every other vertex.
fn scattering(scene: &Scene, subsurface: bool, vertex_first: &[usize], pos: &[Vec3], area: &[f32]) -> Sparse<Vec3> {
    use std::collections::HashMap;
    let n = pos.len();
    let mut rows: Vec<Vec<(u32, Vec3)>> = vec![Vec::new(); n];
    for (d, o) in scene.objects.iter().enumerate() {
        let (Some(g), true) = (&scene.materials[o.material].sog, subsurface) else {
            continue;
        };
        let first = vertex_first[d];
        let count = o.mesh.vertex_count();
        let area = &area[first..first + count];
        let v_max = g.iter().map(|g| g.variance).fold(0.0f32, f32::max).max(1e-8);
        let reach = 3.0 * v_max.sqrt();
        let total_area: f32 = area.iter().sum();
        let neighbours =
            (count as f64 * std::f64::consts::PI * (reach * reach) as f64 / total_area.max(1e-12) as f64).max(1.0);
        if count as f64 * neighbours > MAX_SCATTER_ENTRIES {
            log::warn!(
                "interreflection: object \"{}\" has {count} vertices, about {neighbours:.0} within its profile's reach \
                 ({reach:.1} mm) each: its bounce light is not scattered under the surface",
                o.name
            );
            continue;
        }
        let profile = |r2: f32| -> Vec3 {
            g.iter().map(|g| g.weight * ((-r2 / (2.0 * g.variance)).exp() / (std::f32::consts::TAU * g.variance))).sum()
        };
        let cell = |p: Vec3| ((p / reach).floor().as_ivec3()).to_array();
        let mut grid: HashMap<[i32; 3], Vec<usize>> = HashMap::new();
        for k in 0..count {
            grid.entry(cell(pos[first + k])).or_default().push(k);
        }
        // Per source k: its neighbours' weights A_j R(d_jk), normalised over j.
        let columns: Vec<Vec<(usize, Vec3)>> = (0..count)
            .into_par_iter()
            .map(|k| {
                let pk = pos[first + k];
                let c = cell(pk);
                let mut col = Vec::new();
                let mut sum = Vec3::ZERO;
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                                continue;
                            };
                            for &j in list {
                                let r2 = pos[first + j].distance_squared(pk);
                                if r2 > reach * reach {
                                    continue;
                                }
                                // A vertex's own share: the profile's mass within its area's
                                // radius, where the narrow Gaussians sit.
                                let w = if j == k {
                                    let r0 = (area[k] / std::f32::consts::PI).sqrt();
                                    g.iter().map(|g| g.weight * (1.0 - (-r0 * r0 / (2.0 * g.variance)).exp())).sum()
                                } else {
                                    profile(r2) * area[j]
                                };
                                sum += w;
                                col.push((j, w));
                            }
                        }
                    }
                }
                let inv = Vec3::select(sum.cmpgt(Vec3::ZERO), sum.recip(), Vec3::ZERO);
                col.into_iter().map(|(j, w)| (j, w * inv * area[k] / area[j].max(1e-12))).collect()
            })
            .collect();
        // Exitance at j = sum_k (entered at k) A_k f_jk / A_j: transpose the columns into rows.
        for (k, col) in columns.into_iter().enumerate() {
            for (j, w) in col {
                rows[first + j].push(((first + k) as u32, w));
            }
        }
    }
    Sparse::from_rows(rows)
}

/// The translucency weights of a subsurface object (`render::subsurface::translucency_weights`).
struct Translucency {
    weights: Vec<Vec3>,
    variances: Vec<f32>,
    /// The thinnest thickness the weights were fitted for (mm).
    d_min: f32,
}

impl Translucency {
    fn of(m: &Material, subsurface: bool) -> Option<Translucency> {
        let g = m.sog.as_ref().filter(|_| subsurface)?;
        Some(Translucency {
            weights: super::subsurface::translucency_weights(m, g),
            variances: g.iter().map(|g| g.variance).collect(),
            d_min: super::subsurface::translucency_min_thickness(m),
        })
    }
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// An object whose bounce light is coarse: a tenth of its area or more lies in triangles wider
/// than a tenth of the scene, across which the light is interpolated between the corners.
#[derive(Clone, Debug, PartialEq)]
pub struct CoarseObject {
    pub name: String,
    /// Share of the object's area in those triangles.
    pub area_fraction: f32,
    /// Their longest edge (mm), and the scene's extent (mm).
    pub longest_mm: f32,
    pub scene_mm: f32,
}

/// The objects whose bounce light would be coarse (`CoarseObject`), for a warning.
pub fn coarse_objects(scene: &Scene) -> Vec<CoarseObject> {
    let world: Vec<Vec<Vec3>> = scene
        .objects
        .iter()
        .map(|o| o.mesh.positions.iter().map(|p| o.transform.transform_point3(Vec3::from(*p))).collect())
        .collect();
    let (lo, hi) = world
        .iter()
        .flatten()
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(l, h), p| (l.min(*p), h.max(*p)));
    let extent = if lo.x.is_finite() { (hi - lo).max_element() } else { return Vec::new() };
    let mut out = Vec::new();
    for (o, pos) in scene.objects.iter().zip(&world) {
        let (mut total, mut coarse, mut longest) = (0.0f32, 0.0f32, 0.0f32);
        for t in o.mesh.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| pos[i as usize]);
            let area = 0.5 * (b - a).cross(c - a).length();
            let edge = a.distance(b).max(b.distance(c)).max(c.distance(a));
            total += area;
            if edge > COARSE_EDGE * extent {
                coarse += area;
                longest = longest.max(edge);
            }
        }
        if coarse > 0.1 * total {
            out.push(CoarseObject {
                name: o.name.clone(),
                area_fraction: coarse / total,
                longest_mm: longest,
                scene_mm: extent,
            });
        }
    }
    out
}

/// Direction to the light, its irradiance at normal incidence, and the distance to it (infinite
/// for a directional light); as `glsl/common/lights.glsl` `light_at`.
fn light_at(l: &Light, p: Vec3) -> (Vec3, Vec3, f32) {
    let radiance = l.color * l.intensity;
    match l.kind {
        LightKind::Directional { direction } => (-direction.normalize(), radiance, f32::INFINITY),
        LightKind::Point { position } => {
            let d = position - p;
            let d2 = d.length_squared().max(1e-6);
            (d / d2.sqrt(), radiance / d2, d2.sqrt())
        }
        LightKind::Spot { position, direction, inner_cone_deg, outer_cone_deg } => {
            let d = position - p;
            let d2 = d.length_squared().max(1e-6);
            let to = d / d2.sqrt();
            let c = (-to).dot(direction.normalize());
            let (co, ci) = (outer_cone_deg.to_radians().cos(), inner_cone_deg.to_radians().cos());
            let x = ((c - co) / (ci - co).max(1e-6)).clamp(0.0, 1.0);
            (to, radiance / d2 * (x * x * (3.0 - 2.0 * x)), d2.sqrt())
        }
    }
}

/// The total diffuse reflectance the active technique gives the material, before its albedo
/// texture: the Gaussians' summed weights times the albedo for subsurface materials under a
/// subsurface technique, otherwise the baseline's colour (`gpu_scene.rs`: the plain albedo
/// under a texture, else the material's diffuse albedo).
fn reflectance(m: &Material, subsurface: bool) -> Vec3 {
    match (&m.sog, subsurface) {
        (Some(g), true) => g.iter().map(|g| g.weight).sum::<Vec3>() * m.albedo,
        _ if m.albedo_texture.is_some() => m.albedo,
        _ => m.diffuse_albedo(),
    }
}

/// The albedo texture at a vertex's UV (nearest texel, wrapped; sRGB decoded), or 1.
fn texture_at(m: &Material, uv: Option<[f32; 2]>) -> Vec3 {
    let (Some(t), Some(uv)) = (&m.albedo_texture, uv) else {
        return Vec3::ONE;
    };
    if t.width == 0 || t.height == 0 {
        return Vec3::ONE;
    }
    let x = ((uv[0].rem_euclid(1.0) * t.width as f32) as u32).min(t.width - 1);
    let y = (((1.0 - uv[1]).rem_euclid(1.0) * t.height as f32) as u32).min(t.height - 1);
    let i = ((y * t.width + x) * 4) as usize;
    let px = &t.rgba8[i..i + 3];
    if t.srgb {
        Vec3::new(srgb_to_linear(px[0]), srgb_to_linear(px[1]), srgb_to_linear(px[2]))
    } else {
        Vec3::new(px[0] as f32, px[1] as f32, px[2] as f32) / 255.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::LoadOptions;

    #[test]
    fn scattering_under_the_surface_keeps_the_light_that_entered() {
        // A skin ball lit on one side: what enters at a vertex leaves again over its neighbours
        // (the reflectance is rho's, applied before), so the exitance integrated over the
        // surface equals the entered power, and light reaches vertices that had none.
        let text = r#"
[camera]
position = [0.0, 0.0, 200.0]
target = [0.0, 0.0, 0.0]
fov_y = 30.0
[[material]]
name = "skin"
preset = "skin1"
gaussians = "skin-deon-2007"
[[object]]
name = "ball"
shape = { type = "sphere", radius = 20.0, segments = 48 }
material = "skin"
[[light]]
type = "directional"
direction = [0.0, 0.0, -1.0]
intensity = 1.0
"#;
        let scene = Scene::from_toml_str(text, std::path::Path::new("ball.toml"), &LoadOptions::default()).unwrap();
        let ir = Interreflection::new(&scene, true, 16, 1);
        // One object: its vertices are the scene's, in order.
        let area = &ir.area;
        // Light entering the front half, none at the back.
        let entered: Vec<Vec3> =
            ir.pos.iter().map(|p| if p.z > 0.0 { Vec3::new(1.0, 0.5, 0.25) } else { Vec3::ZERO }).collect();
        let out = ir.scatter(&entered);
        let power = |m: &[Vec3]| m.iter().zip(area).map(|(m, a)| *m * *a).sum::<Vec3>();
        let (p_in, p_out) = (power(&entered), power(&out));
        // Exact up to float sums over ~2300 vertices.
        assert!(((p_out - p_in) / p_in).abs().max_element() < 1e-3, "entered {p_in}, left {p_out}");
        // Red spreads past the terminator: the widest Gaussian (sigma 2.7 mm) reaches vertices
        // 2 mm behind it.
        let behind =
            ir.pos.iter().zip(&out).filter(|(p, _)| p.z < -2.0 && p.z > -3.0).map(|(_, m)| m.x).fold(0.0, f32::max);
        assert!(behind > 1e-3, "no light 2 mm past the terminator: {behind}");
        // The baseline does not scatter.
        let flat = Interreflection::new(&scene, false, 16, 1).scatter(&entered);
        assert_eq!(flat, entered);
    }

    #[test]
    fn light_through_a_slab_follows_the_translucency_weights() {
        // A 4 mm skin slab lit from above at normal incidence: the bottom face's vertices get
        // what came through, E (1 - F(1)) T(4 mm) with T the translucency weights' sum (the
        // shaders' term at a flat part, no fades); the baseline gets none.
        let text = r#"
[camera]
position = [0.0, 100.0, 200.0]
target = [0.0, 0.0, 0.0]
fov_y = 30.0
[[material]]
name = "skin"
preset = "skin1"
eta = 1.4
gaussians = "skin-deon-2007"
[[object]]
name = "slab"
shape = { type = "slab", size_x = 100.0, size_z = 100.0, thickness = 4.0 }
material = "skin"
[[light]]
type = "directional"
direction = [0.0, -1.0, 0.0]
intensity = 2.0
"#;
        let scene = Scene::from_toml_str(text, std::path::Path::new("slab.toml"), &LoadOptions::default()).unwrap();
        let m = &scene.materials[0];
        let g = m.sog.as_ref().unwrap();
        let weights = crate::render::subsurface::translucency_weights(m, g);
        let variances: Vec<f32> = g.iter().map(|g| g.variance).collect();
        let t = crate::profiles::translucency::evaluate(&weights, &variances, 4.0);
        let entry = 1.0 - fresnel::dielectric(1.0, 1.0, m.eta as f64) as f32;
        let want = 2.0 * entry * t;
        assert!(want.x > 1e-3, "skin lets red through 4 mm: {want}");
        let ir = Interreflection::new(&scene, true, 16, 1);
        let b = Boundary::of(m);
        // Points on the bottom face (the slab's vertices are its corners, where the ray runs
        // along the side faces), off the top face's diagonal (the ray-triangle test is not
        // watertight along a shared edge).
        for (x, z) in [(1.3, 2.7), (20.0, -10.0), (-30.0, 35.0)] {
            let got = ir.transmitted_at(Vec3::new(x, 0.0, z), Vec3::NEG_Y, 0, b, &scene.lights);
            // The ray finds the top face 4 mm up, less the 0.001 mm it starts inside (the offset
            // against self-intersection): 0.05-0.2 % more light, blue's the most (its widest
            // weighted Gaussian is the narrowest). 0.5 % allows that and nothing else.
            assert!(((got - want) / want).abs().max_element() < 5e-3, "at ({x}, {z}): {got} against {want}");
        }
        // Nothing comes through from a light below (the face is lit, not facing away).
        let below = [Light { kind: LightKind::Directional { direction: Vec3::Y }, ..scene.lights[0] }];
        let p = Vec3::new(1.3, 0.0, 2.7);
        assert_eq!(ir.transmitted_at(p, Vec3::NEG_Y, 0, b, &below), Vec3::ZERO);
        let flat = Interreflection::new(&scene, false, 16, 1);
        assert_eq!(flat.transmitted_at(p, Vec3::NEG_Y, 0, b, &scene.lights), Vec3::ZERO);
    }

    #[test]
    fn the_ray_count_follows_the_budget() {
        assert_eq!(rays_per_vertex(9_279, DEFAULT_RAYS), 144, "the head gets every ray");
        assert_eq!(rays_per_vertex(100_000, 144), 64, "8e6 / 1e5 = 80: the square below");
        assert_eq!(rays_per_vertex(10_000_000, 144), 16, "never below 16");
        assert_eq!(rays_per_vertex(0, 144), 144);
    }

    #[test]
    fn a_glossy_floor_sends_its_reflection_to_the_ceiling() {
        // A black glossy floor (no diffuse light, the boundary's reflection only) under a
        // black ceiling 30 mm above, lit at 45 degrees (shadows off, so the ceiling does not
        // shade the floor): the ceiling's underside gets what the floor reflects, F(cos 45) E
        // cos 45 per unit area, shifted along the mirror direction.
        let text = r#"
[camera]
position = [0.0, 15.0, 300.0]
target = [0.0, 15.0, 0.0]
fov_y = 30.0
[[material]]
name = "glossy"
diffuse = [0.0, 0.0, 0.0]
specular = 1.0
eta = 1.5
[[object]]
name = "floor"
shape = { type = "plane", size_x = 200.0, size_z = 200.0, segments = 20 }
material = "glossy"
[[object]]
name = "ceiling"
shape = { type = "plane", size_x = 200.0, size_z = 200.0, segments = 20 }
material = "glossy"
rotate_deg = [180.0, 0.0, 0.0]
translate = [0.0, 30.0, 0.0]
[[light]]
type = "directional"
direction = [0.70710678, -0.70710678, 0.0]
intensity = 2.0
cast_shadows = false
"#;
        let scene = Scene::from_toml_str(text, std::path::Path::new("mirror.toml"), &LoadOptions::default()).unwrap();
        let ir = Interreflection::new(&scene, false, 16, 1);
        let e = ir.vertex_irradiance(&scene.lights);
        let c = std::f32::consts::FRAC_1_SQRT_2;
        let want = 2.0 * c * fresnel::dielectric(c as f64, 1.0, 1.5) as f32;
        let first = scene.objects[0].mesh.vertex_count();
        let mut checked = 0;
        for k in 0..scene.objects[1].mesh.vertex_count() {
            let p = ir.pos[first + k];
            // Away from the edges, where every vertex has a full share of area and of mirror rays.
            if p.x.abs() > 50.0 || p.z.abs() > 50.0 {
                continue;
            }
            let got = e[first + k];
            // The mirror rays of the 10 mm grid land on the ceiling's vertices 30 mm along
            // (45 degrees, 30 mm up), each on one: exact up to float rounding.
            assert!(
                ((got - Vec3::splat(want)) / want).abs().max_element() < 1e-3,
                "ceiling at {p}: {got} against {want}"
            );
            checked += 1;
        }
        assert!(checked >= 50, "{checked} ceiling vertices");
    }
}
