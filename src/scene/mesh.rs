//! Triangle meshes: OBJ loading (tobj), smooth normals, tangents, validation.
//!
//! UV convention: OBJ `vt` values are kept as written (origin at the bottom-left of the image).
//! A texture lookup of `(u, v)` reads image column `u * width` and row `(1 - v) * height`
//! (row 0 = top of the file), so the renderer flips v (or uploads images bottom-up).

use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// Single-indexed triangle mesh. All attribute arrays have one entry per vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<[f32; 3]>,
    /// Unit normals (read from the file, or area-weighted smooth normals where missing).
    pub normals: Vec<[f32; 3]>,
    /// OBJ convention, origin bottom-left; see the module docs.
    pub uvs: Option<Vec<[f32; 2]>>,
    /// Unit tangent along +u in xyz, handedness in w: bitangent = w * cross(normal, tangent)
    /// points along +v. Present exactly when `uvs` is.
    pub tangents: Option<Vec<[f32; 4]>>,
    /// Triangle list, counter-clockwise seen from the front (outside).
    pub indices: Vec<u32>,
}

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
}

/// Why a mesh is unusable (the caller adds the file name).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshProblem(pub String);

impl Mesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Bounds of the positions (zero box at the origin for an empty mesh).
    pub fn bounds(&self) -> Bounds {
        if self.positions.is_empty() {
            return Bounds { min: Vec3::ZERO, max: Vec3::ZERO };
        }
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for p in &self.positions {
            let p = Vec3::from(*p);
            min = min.min(p);
            max = max.max(p);
        }
        Bounds { min, max }
    }

    /// Loads every model of an OBJ file into one mesh (single index, triangulated).
    /// Normals are computed where the file has none; tangents wherever there are UVs.
    pub fn load_obj(path: &Path) -> Result<Mesh, MeshProblem> {
        let bytes = std::fs::read(path).map_err(|e| MeshProblem(format!("cannot read OBJ: {e}")))?;
        let _progress = crate::progress::step(format!(
            "parsing mesh {} ({:.1} MB)",
            path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default(),
            bytes.len() as f64 / 1e6
        ));
        Mesh::parse_obj(&bytes, path)
    }

    /// Parses OBJ text (as [`Mesh::load_obj`] does a file; `path` names it in warnings).
    /// Material libraries (`mtllib`) are not read: Lucent's materials come from the scene.
    pub fn parse_obj(bytes: &[u8], path: &Path) -> Result<Mesh, MeshProblem> {
        check_face_indices(bytes)?;
        let opts = tobj::LoadOptions { single_index: true, triangulate: true, ignore_points: true, ignore_lines: true };
        let (models, _materials) =
            tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &opts, |_| Err(tobj::LoadError::OpenFileFailed))
                .map_err(|e| {
                    MeshProblem(format!("cannot read OBJ: {e}; check that it is a Wavefront OBJ text file"))
                })?;
        let mut out = Mesh::default();
        let mut all_uvs = true;
        let mut any_uvs = false;
        let mut uvs: Vec<[f32; 2]> = Vec::new();
        for model in &models {
            let m = &model.mesh;
            if !m.positions.len().is_multiple_of(3) {
                return Err(MeshProblem(format!("model \"{}\": truncated position list", model.name)));
            }
            let n = m.positions.len() / 3;
            let base = out.positions.len();
            if m.indices.is_empty() {
                continue;
            }
            if !m.indices.len().is_multiple_of(3) {
                return Err(MeshProblem(format!("model \"{}\": index count is not a multiple of 3", model.name)));
            }
            let mut part = Mesh {
                positions: m.positions.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
                normals: Vec::new(),
                uvs: None,
                tangents: None,
                indices: Vec::with_capacity(m.indices.len()),
            };
            for &i in &m.indices {
                if i as usize >= n {
                    return Err(MeshProblem(format!(
                        "model \"{}\": face index {} out of range ({n} vertices)",
                        model.name,
                        i as u64 + 1
                    )));
                }
                part.indices.push(i);
            }
            if m.normals.len() == 3 * n {
                part.normals = m.normals.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            }
            if m.texcoords.len() == 2 * n {
                any_uvs = true;
                uvs.extend(m.texcoords.chunks_exact(2).map(|c| [c[0], c[1]]));
            } else {
                all_uvs = false;
                uvs.extend(std::iter::repeat_n([0.0, 0.0], n));
            }
            part.validate_positions()?;
            if part.normals.is_empty() || !normals_usable(&part.normals) {
                part.normals = compute_smooth_normals(&part.positions, &part.indices);
            } else {
                for nrm in &mut part.normals {
                    *nrm = Vec3::from(*nrm).normalize_or(Vec3::Z).into();
                }
            }
            out.positions.extend_from_slice(&part.positions);
            out.normals.extend_from_slice(&part.normals);
            out.indices.extend(part.indices.iter().map(|i| i + base as u32));
        }
        if out.indices.is_empty() {
            return Err(MeshProblem(
                "has no triangle faces (no `f` lines); export the mesh with faces, not as a point cloud".into(),
            ));
        }
        if any_uvs && !all_uvs {
            log::warn!("{}: some models have UVs and some do not; ignoring the UVs", path.display());
        }
        if any_uvs && all_uvs {
            out.uvs = Some(uvs);
        }
        out.validate()?;
        out.compute_tangents();
        Ok(out)
    }

    fn validate_positions(&self) -> Result<(), MeshProblem> {
        if let Some((i, p)) = self.positions.iter().enumerate().find(|(_, p)| !p.iter().all(|c| c.is_finite())) {
            return Err(MeshProblem(format!(
                "vertex {} has a non-finite position {:?}; fix or remove that `v` line",
                i + 1,
                p
            )));
        }
        Ok(())
    }

    /// Checks the invariants: triangles, indices in range, finite attributes, matching lengths.
    pub fn validate(&self) -> Result<(), MeshProblem> {
        if self.indices.is_empty() {
            return Err(MeshProblem("has no triangle faces".into()));
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(MeshProblem("index count is not a multiple of 3".into()));
        }
        let n = self.positions.len();
        if let Some(i) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(MeshProblem(format!("index {i} out of range ({n} vertices)")));
        }
        self.validate_positions()?;
        if self.normals.len() != n {
            return Err(MeshProblem(format!("{} normals for {n} vertices", self.normals.len())));
        }
        if let Some(uvs) = &self.uvs {
            if uvs.len() != n {
                return Err(MeshProblem(format!("{} UVs for {n} vertices", uvs.len())));
            }
            if let Some(i) = uvs.iter().position(|t| !t[0].is_finite() || !t[1].is_finite()) {
                return Err(MeshProblem(format!("texture coordinate {} is not finite; fix that `vt` line", i + 1)));
            }
        }
        if let Some(t) = &self.tangents {
            if t.len() != n {
                return Err(MeshProblem(format!("{} tangents for {n} vertices", t.len())));
            }
        }
        Ok(())
    }

    /// The share of the UV area (0 to 1) in triangles that reach outside the unit square, where
    /// texture-space maps hold nothing (tiled or offset UVs; 1e-3 of slack for rounding). `None`
    /// without UVs or UV area.
    pub fn uv_area_outside_unit_square(&self) -> Option<f32> {
        let uvs = self.uvs.as_ref()?;
        let (mut total, mut outside) = (0.0f64, 0.0f64);
        for tri in self.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| Vec2::from(uvs[tri[k] as usize]));
            let area = f64::from(((b - a).perp_dot(c - a) * 0.5).abs());
            total += area;
            if [a, b, c].iter().any(|t| t.min_element() < -1e-3 || t.max_element() > 1.0 + 1e-3) {
                outside += area;
            }
        }
        (total > 0.0).then(|| (outside / total) as f32)
    }

    /// Replaces the normals by area-weighted smooth normals (vertices at the same position share).
    pub fn compute_normals(&mut self) {
        self.normals = compute_smooth_normals(&self.positions, &self.indices);
    }

    /// Computes tangents from the UVs (per-triangle accumulation, Gram–Schmidt against the normal,
    /// handedness in w). Sets `tangents = None` when there are no UVs.
    pub fn compute_tangents(&mut self) {
        let Some(uvs) = &self.uvs else {
            self.tangents = None;
            return;
        };
        let n = self.positions.len();
        let mut tan = vec![Vec3::ZERO; n];
        let mut bit = vec![Vec3::ZERO; n];
        for tri in self.indices.chunks_exact(3) {
            let [a, b, c] = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
            let (p0, p1, p2) =
                (Vec3::from(self.positions[a]), Vec3::from(self.positions[b]), Vec3::from(self.positions[c]));
            let (t0, t1, t2) = (Vec2::from(uvs[a]), Vec2::from(uvs[b]), Vec2::from(uvs[c]));
            let (e1, e2) = (p1 - p0, p2 - p0);
            let (d1, d2) = (t1 - t0, t2 - t0);
            let det = d1.x * d2.y - d2.x * d1.y;
            if det.abs() < 1e-20 || !det.is_finite() {
                continue;
            }
            let r = 1.0 / det;
            let t = (e1 * d2.y - e2 * d1.y) * r;
            let bt = (e2 * d1.x - e1 * d2.x) * r;
            // Weight by the triangle's area so slivers count little.
            let w = e1.cross(e2).length();
            let (t, bt) = (t.normalize_or_zero() * w, bt.normalize_or_zero() * w);
            for &i in &[a, b, c] {
                tan[i] += t;
                bit[i] += bt;
            }
        }
        let tangents = (0..n)
            .map(|i| {
                let nrm = Vec3::from(self.normals[i]);
                let mut t = tan[i] - nrm * nrm.dot(tan[i]);
                if t.length_squared() < 1e-24 {
                    t = nrm.any_orthonormal_vector();
                }
                let t = t.normalize();
                let w = if nrm.cross(t).dot(bit[i]) < 0.0 { -1.0 } else { 1.0 };
                [t.x, t.y, t.z, w]
            })
            .collect();
        self.tangents = Some(tangents);
    }
}

/// Checks every face corner's indices before the OBJ parser sees them (it trusts them): each
/// must be a non-zero integer referring to an element defined before the line, counting from
/// 1, or from the end when negative.
fn check_face_indices(bytes: &[u8]) -> Result<(), MeshProblem> {
    let (mut counts, names) = ([0i64; 3], ["vertex", "texture coordinate", "normal"]);
    for (line_no, line) in bytes.split(|b| *b == b'\n').enumerate() {
        let line = String::from_utf8_lossy(line);
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") => {
                for corner in words {
                    for (k, idx) in corner.split('/').enumerate().take(3) {
                        if idx.is_empty() {
                            continue;
                        }
                        let n = counts[k];
                        let ok = idx.parse::<i64>().map(|i| (1..=n).contains(&i) || (-n..=-1).contains(&i));
                        if ok != Ok(true) {
                            return Err(MeshProblem(format!(
                                "line {}: face corner `{corner}` refers to {} {idx}, but {n} {} defined before this line (OBJ indices count from 1, or from the end when negative); fix the `f` line",
                                line_no + 1,
                                names[k],
                                if n == 1 { "is" } else { "are" }
                            )));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn normals_usable(normals: &[[f32; 3]]) -> bool {
    normals.iter().all(|n| n.iter().all(|c| c.is_finite()) && Vec3::from(*n).length_squared() > 1e-12)
}

/// Area-weighted smooth normals. Vertices split only by UV seams (same position) share a normal.
pub fn compute_smooth_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let mut key_of: HashMap<[u32; 3], usize> = HashMap::with_capacity(positions.len());
    let group: Vec<usize> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            // +0.0 so that -0.0 and 0.0 weld.
            let k = [(p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits(), (p[2] + 0.0).to_bits()];
            *key_of.entry(k).or_insert(i)
        })
        .collect();
    let mut acc = vec![Vec3::ZERO; positions.len()];
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        let (p0, p1, p2) = (Vec3::from(positions[a]), Vec3::from(positions[b]), Vec3::from(positions[c]));
        // |cross| = 2 * area: the sum is area-weighted.
        let n = (p1 - p0).cross(p2 - p0);
        if !n.is_finite() {
            continue;
        }
        for &i in &[a, b, c] {
            acc[group[i]] += n;
        }
    }
    (0..positions.len()).map(|i| acc[group[i]].normalize_or(Vec3::Y).into()).collect()
}
