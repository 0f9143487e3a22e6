//! Mesh data: positions, unit vertex normals and triangles, plus the generators and
//! normal computation that fill them.
//!
//! A [`Mesh`] is immutable once built and shared between entities through an
//! `Arc` (see [`crate::components::MeshRef`]), so a thousand spheres cost one vertex array.
//! Every constructor validates its input: indices in range, finite coordinates, so the
//! raster stages downstream never see a NaN that came from the mesh itself.

use crate::face_cones::{face_runs, FaceRuns};
use glam::{DVec3, Vec2, Vec3};
use std::f64::consts::PI;

/// The most vertices [`Mesh::uv_sphere`] makes (2²⁴, about 0.8 GB with its triangles):
/// beyond it the request is an error rather than an allocation that may not succeed.
pub const MAX_SPHERE_VERTICES: u64 = 1 << 24;

/// The most triangles a mesh may have, 2³⁰ − 1 (12 GiB of indices): the renderer keeps
/// two flags in the top bits of each face's index while it draws.
pub const MAX_TRIANGLES: usize = (1 << 30) - 1;

/// Why a mesh could not be built. Indices name the offending vertex or triangle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// A UV sphere needs at least 3 slices and 2 stacks.
    #[error("a UV sphere needs at least 3 slices and 2 stacks, got {slices} slices and {stacks} stacks")]
    SphereTooCoarse {
        /// Requested slices.
        slices: u32,
        /// Requested stacks.
        stacks: u32,
    },
    /// The sphere would have more vertices than a `u32` index can address.
    #[error("a {slices}x{stacks} sphere would have more than 16 777 216 vertices")]
    SphereTooFine {
        /// Requested slices.
        slices: u32,
        /// Requested stacks.
        stacks: u32,
    },
    /// `positions` and `normals` differ in length.
    #[error("{positions} positions but {normals} normals")]
    NormalCountMismatch {
        /// Number of positions.
        positions: usize,
        /// Number of normals.
        normals: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {index}, but there are only {vertices} vertices")]
    IndexOutOfRange {
        /// Triangle index.
        triangle: usize,
        /// The bad vertex index.
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// The texture coordinates are not one per position.
    #[error("{uvs} texture coordinates for {positions} positions")]
    UvCountMismatch {
        /// Number of positions.
        positions: usize,
        /// Number of texture coordinates.
        uvs: usize,
    },
    /// A texture coordinate is NaN or infinite.
    #[error("vertex {index} has a non-finite texture coordinate {value:?}")]
    NonFiniteUv {
        /// Vertex index.
        index: usize,
        /// The offending value.
        value: [f32; 2],
    },
    /// A position is NaN or infinite.
    #[error("vertex {index} has a non-finite position {value:?}")]
    NonFinitePosition {
        /// Vertex index.
        index: usize,
        /// The offending value.
        value: [f32; 3],
    },
    /// The mesh has no triangles.
    #[error("the mesh has no triangles")]
    Empty,
    /// The mesh has more than [`MAX_TRIANGLES`] triangles.
    #[error("{triangles} triangles, more than a mesh may have ({MAX_TRIANGLES})")]
    TooManyTriangles {
        /// Number of triangles.
        triangles: usize,
    },
}

/// A sphere enclosing a mesh, in the mesh's own (model) space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundingSphere {
    /// Centre of the sphere.
    pub center: Vec3,
    /// Radius of the sphere (0 for a single point).
    pub radius: f32,
}

/// An indexed triangle mesh with one unit normal per vertex.
///
/// Triangles are counter-clockwise when seen from outside (right-handed, front faces
/// CCW), the same convention as OBJ files.
///
/// ```
/// use phong_raster::prelude::*;
/// // A quad in the z = 0 plane, facing +Z; normals computed from the faces.
/// let positions = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
/// let quad = Mesh::with_computed_normals(positions, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
/// assert_eq!(quad.normals()[2], Vec3::Z);
/// // Bad input is an error, not a silent wrong picture.
/// assert!(Mesh::with_computed_normals(vec![Vec3::NAN; 3], vec![[0, 1, 2]]).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct Mesh {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    face_normals: Vec<Vec3>,
    /// The normal cones of runs of faces ([`crate::face_cones`]).
    face_runs: FaceRuns,
    bounds: BoundingSphere,
    convex: bool,
    /// Unique per distinct mesh content (see [`Mesh::id`]).
    id: u64,
    /// Set when the normals were given by the source (file, generator) rather than computed.
    normals_given: bool,
    /// Set by [`Mesh::uv_sphere`]: a tessellation of the unit sphere at the origin.
    unit_sphere: bool,
    /// Texture coordinates, one per position, or none (empty): see [`Mesh::uvs`].
    uvs: Vec<Vec2>,
}

/// What a constructor gives [`Mesh::from_parts`]: the arrays and what is known of them;
/// the runs' cones and the identifier are made there, so that no constructor can keep
/// cones of another face order or an identifier of other content.
struct Parts {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    face_normals: Vec<Vec3>,
    bounds: BoundingSphere,
    convex: bool,
    normals_given: bool,
    unit_sphere: bool,
    uvs: Vec<Vec2>,
}

impl Mesh {
    /// The mesh of `p`, with the cones of its runs of faces ([`crate::face_cones`]) built
    /// in its face order and a new [`Mesh::id`].
    fn from_parts(p: Parts) -> Mesh {
        let face_runs = face_runs(&p.positions, &p.triangles, &p.face_normals);
        Mesh {
            positions: p.positions,
            normals: p.normals,
            triangles: p.triangles,
            face_normals: p.face_normals,
            face_runs,
            bounds: p.bounds,
            convex: p.convex,
            id: next_id(),
            normals_given: p.normals_given,
            unit_sphere: p.unit_sphere,
            uvs: p.uvs,
        }
    }

    /// A mesh from positions, per-vertex normals and triangles.
    ///
    /// Normals are renormalized; a zero or non-finite normal is replaced by the
    /// area-weighted normal of the faces around its vertex (or +Z if it has none), so the
    /// stored normals are always unit length.
    pub fn new(
        positions: Vec<Vec3>,
        normals: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Mesh, MeshError> {
        if positions.len() != normals.len() {
            return Err(MeshError::NormalCountMismatch {
                positions: positions.len(),
                normals: normals.len(),
            });
        }
        validate(&positions, &triangles)?;
        let mut normals = normals;
        let bad: Vec<usize> = normals
            .iter()
            .enumerate()
            .filter(|(_, n)| crate::math::try_unit(**n).is_none())
            .map(|(i, _)| i)
            .collect();
        if !bad.is_empty() {
            let computed = smooth_normals(&positions, &triangles);
            for i in bad {
                normals[i] = computed[i];
            }
        }
        for n in &mut normals {
            *n = crate::math::unit_or(*n, Vec3::Z);
        }
        let bounds = bounding_sphere(&positions);
        let face_normals = face_normals(&positions, &triangles);
        let convex = is_convex(&positions, &triangles, &face_normals, bounds.radius);
        Ok(Mesh::from_parts(Parts {
            positions,
            normals,
            triangles,
            face_normals,
            bounds,
            convex,
            normals_given: true,
            unit_sphere: false,
            uvs: Vec::new(),
        }))
    }

    /// A mesh from positions and triangles, with smooth vertex normals computed as the
    /// area-weighted average of the adjacent face normals (the sum of the unnormalized
    /// cross products `(b − a) × (c − a)`, then normalized).
    pub fn with_computed_normals(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Mesh, MeshError> {
        validate(&positions, &triangles)?;
        let normals = smooth_normals(&positions, &triangles);
        let bounds = bounding_sphere(&positions);
        let face_normals = face_normals(&positions, &triangles);
        let convex = is_convex(&positions, &triangles, &face_normals, bounds.radius);
        Ok(Mesh::from_parts(Parts {
            positions,
            normals,
            triangles,
            face_normals,
            bounds,
            convex,
            normals_given: false,
            unit_sphere: false,
            uvs: Vec::new(),
        }))
    }

    /// Loads an OBJ file as one mesh: [`crate::obj::load_obj`].
    ///
    /// ```no_run
    /// let teapot = phong_raster::Mesh::from_obj_file("teapot.obj")?.normalized();
    /// # Ok::<(), phong_raster::ObjError>(())
    /// ```
    pub fn from_obj_file(path: impl AsRef<std::path::Path>) -> Result<Mesh, crate::obj::ObjError> {
        crate::obj::load_obj(path)
    }

    /// Parses OBJ text held in memory as one mesh, `name` standing for the file in error
    /// messages: [`crate::obj::parse_obj`].
    pub fn from_obj_str(text: &str, name: &str) -> Result<Mesh, crate::obj::ObjError> {
        crate::obj::parse_obj(text, name)
    }

    /// The UV sphere of the seed scene: radius 1 at the origin, `slices` segments around
    /// Y and `stacks` bands from pole to pole.
    ///
    /// Vertices: one per pole plus `slices` on each of the `stacks − 1` rings, so
    /// `slices·(stacks − 1) + 2`. Triangles: `2·slices·(stacks − 1)` (each quad two
    /// triangles, the pole bands one triangle per slice). Vertex normals are the
    /// normalized positions. Ring `k` sits at polar angle `θ = π·k/stacks` from +Y and
    /// vertex `s` on it at azimuth `φ = 2π·s/slices`, computed in f64 and rounded once.
    ///
    /// ```
    /// let m = phong_raster::mesh::Mesh::uv_sphere(128, 64).unwrap();
    /// assert_eq!(m.triangles().len(), 2 * 128 * 63);
    /// assert_eq!(m.positions().len(), 128 * 63 + 2);
    /// ```
    pub fn uv_sphere(slices: u32, stacks: u32) -> Result<Mesh, MeshError> {
        if slices < 3 || stacks < 2 {
            return Err(MeshError::SphereTooCoarse { slices, stacks });
        }
        let vertices = u64::from(slices) * u64::from(stacks - 1) + 2;
        if vertices > MAX_SPHERE_VERTICES {
            return Err(MeshError::SphereTooFine { slices, stacks });
        }
        let mut positions = Vec::with_capacity(vertices as usize);
        positions.push(Vec3::Y);
        for k in 1..stacks {
            let theta = PI * f64::from(k) / f64::from(stacks);
            let (st, ct) = theta.sin_cos();
            for s in 0..slices {
                let phi = 2.0 * PI * f64::from(s) / f64::from(slices);
                let (sp, cp) = phi.sin_cos();
                // Azimuth runs from +X towards −Z, so that with the index order below the
                // triangles are counter-clockwise seen from outside.
                positions.push(DVec3::new(st * cp, ct, -st * sp).as_vec3());
            }
        }
        positions.push(Vec3::NEG_Y);
        let south = (positions.len() - 1) as u32;
        let ring = |k: u32, s: u32| 1 + (k - 1) * slices + (s % slices);
        let mut triangles = Vec::with_capacity(2 * slices as usize * (stacks as usize - 1));
        for s in 0..slices {
            triangles.push([0, ring(1, s), ring(1, s + 1)]);
        }
        for k in 1..stacks - 1 {
            for s in 0..slices {
                let (a, b) = (ring(k, s), ring(k, s + 1));
                let (c, d) = (ring(k + 1, s), ring(k + 1, s + 1));
                triangles.push([a, c, d]);
                triangles.push([a, d, b]);
            }
        }
        for s in 0..slices {
            triangles.push([ring(stacks - 1, s), south, ring(stacks - 1, s + 1)]);
        }
        Ok(Self::unit_sphere(positions, triangles, Vec::new()))
    }

    /// The unit sphere with texture coordinates, for textured entities (issue 15): the
    /// vertex at polar angle `φ = π·k/stacks` from +Y and azimuth `λ = 2π·s/slices`,
    /// at `(sin φ sin λ, cos φ, sin φ cos λ)`, has `u = λ/2π = s/slices`,
    /// `v = φ/π = k/stacks` (texture row 0 at the north pole). The seam is duplicated:
    /// each ring has `slices + 1` vertices, the last at `u = 1` with the first one's
    /// position (bit for bit, so the seam has no crack), so `u` runs from 0 to 1 with no
    /// wrap inside a triangle; each pole is duplicated per slice, at the `u` of the
    /// middle of its triangle's far edge, `(s + ½)/slices`.
    ///
    /// The triangles and their winding are those of [`Mesh::uv_sphere`] (the same count,
    /// `2·slices·(stacks − 1)`), but the vertices are not: [`Mesh::uv_sphere`] stays as it
    /// was (untextured images do not change), and this mesh is only for textured
    /// entities. It is a unit sphere for [`Mesh::is_unit_sphere`] (the exact references
    /// accept it).
    ///
    /// ```
    /// let m = phong_raster::mesh::Mesh::uv_sphere_textured(8, 4).unwrap();
    /// assert_eq!(m.triangles().len(), 2 * 8 * 3);
    /// assert_eq!(m.positions().len(), 9 * 3 + 2 * 8);
    /// let uvs = m.uvs().unwrap();
    /// assert!(uvs.iter().all(|t| (0.0..=1.0).contains(&t.x) && (0.0..=1.0).contains(&t.y)));
    /// ```
    pub fn uv_sphere_textured(slices: u32, stacks: u32) -> Result<Mesh, MeshError> {
        if slices < 3 || stacks < 2 {
            return Err(MeshError::SphereTooCoarse { slices, stacks });
        }
        let vertices = (u64::from(slices) + 1) * u64::from(stacks - 1) + 2 * u64::from(slices);
        if vertices > MAX_SPHERE_VERTICES {
            return Err(MeshError::SphereTooFine { slices, stacks });
        }
        let n = vertices as usize;
        let (mut positions, mut uvs) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let (fs, ft) = (f64::from(slices), f64::from(stacks));
        for s in 0..slices {
            positions.push(Vec3::Y);
            uvs.push(Vec2::new(((f64::from(s) + 0.5) / fs) as f32, 0.0));
        }
        for k in 1..stacks {
            let phi = PI * f64::from(k) / ft;
            let (sp, cp) = phi.sin_cos();
            let first = positions.len();
            for s in 0..=slices {
                let p = if s == slices {
                    positions[first]
                } else {
                    let lambda = 2.0 * PI * f64::from(s) / fs;
                    let (sl, cl) = lambda.sin_cos();
                    DVec3::new(sp * sl, cp, sp * cl).as_vec3()
                };
                positions.push(p);
                uvs.push(Vec2::new((f64::from(s) / fs) as f32, (f64::from(k) / ft) as f32));
            }
        }
        let south0 = positions.len() as u32;
        for s in 0..slices {
            positions.push(Vec3::NEG_Y);
            uvs.push(Vec2::new(((f64::from(s) + 0.5) / fs) as f32, 1.0));
        }
        let ring = |k: u32, s: u32| slices + (k - 1) * (slices + 1) + s;
        let mut triangles = Vec::with_capacity(2 * slices as usize * (stacks as usize - 1));
        for s in 0..slices {
            triangles.push([s, ring(1, s), ring(1, s + 1)]);
        }
        for k in 1..stacks - 1 {
            for s in 0..slices {
                let (a, b) = (ring(k, s), ring(k, s + 1));
                let (c, d) = (ring(k + 1, s), ring(k + 1, s + 1));
                triangles.push([a, c, d]);
                triangles.push([a, d, b]);
            }
        }
        for s in 0..slices {
            triangles.push([ring(stacks - 1, s), south0 + s, ring(stacks - 1, s + 1)]);
        }
        Ok(Self::unit_sphere(positions, triangles, uvs))
    }

    /// A mesh whose vertices all lie on the unit sphere (the UV spheres): normals are
    /// the positions normalized (in f64), and the polyhedron is convex.
    fn unit_sphere(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>, uvs: Vec<Vec2>) -> Mesh {
        let normals = positions
            .iter()
            .map(|p| {
                let d = p.as_dvec3();
                (d / d.length()).as_vec3()
            })
            .collect();
        let face_normals = face_normals(&positions, &triangles);
        Mesh::from_parts(Parts {
            positions,
            normals,
            triangles,
            face_normals,
            bounds: BoundingSphere {
                center: Vec3::ZERO,
                radius: 1.0,
            },
            // Every vertex lies on the unit sphere, so the polyhedron is convex.
            convex: true,
            normals_given: true,
            unit_sphere: true,
            uvs,
        })
    }

    /// The same mesh with texture coordinates `uvs`, one per position (a new
    /// [`Mesh::id`]). Errors: a count that is not the positions', a NaN or infinite
    /// coordinate (a coordinate far outside `[0, 1]` is fine: `u` wraps, `v` clamps).
    /// The result is not a [`Mesh::is_unit_sphere`] (its mapping is its own).
    pub fn with_uvs(mut self, uvs: Vec<Vec2>) -> Result<Mesh, MeshError> {
        if uvs.len() != self.positions.len() {
            return Err(MeshError::UvCountMismatch {
                positions: self.positions.len(),
                uvs: uvs.len(),
            });
        }
        if let Some((index, t)) = uvs.iter().enumerate().find(|(_, t)| !t.is_finite()) {
            return Err(MeshError::NonFiniteUv {
                index,
                value: t.to_array(),
            });
        }
        self.uvs = uvs;
        self.id = next_id();
        // Coordinates of its own: no longer the sphere whose mapping the exact
        // references know (that is [`Mesh::uv_sphere_textured`]'s).
        self.unit_sphere = false;
        Ok(self)
    }

    /// The texture coordinates `(u, v)`, one per position, or `None` for a mesh without
    /// them (then a [`Texture`](crate::texture::Texture) on its entity is not drawn).
    #[inline]
    pub fn uvs(&self) -> Option<&[Vec2]> {
        (!self.uvs.is_empty()).then_some(&self.uvs[..])
    }

    /// Vertex positions in model space.
    #[inline]
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Unit vertex normals in model space, one per position.
    #[inline]
    pub fn normals(&self) -> &[Vec3] {
        &self.normals
    }

    /// Triangles as triples of vertex indices, counter-clockwise from outside.
    #[inline]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Unit geometric normals of the triangles, `unit((b − a) × (c − a))` computed in
    /// f64, in model space; the zero vector for a degenerate (zero-area) triangle.
    #[inline]
    pub fn face_normals(&self) -> &[Vec3] {
        &self.face_normals
    }

    /// The normal cones of the runs of [`crate::face_cones::RUN`] faces.
    #[inline]
    pub(crate) fn face_runs(&self) -> &FaceRuns {
        &self.face_runs
    }

    /// The same mesh moved and uniformly scaled so that its bounding sphere is the unit
    /// sphere at the origin (how a loaded model is framed). Normals are unchanged.
    pub fn normalized(&self) -> Mesh {
        let BoundingSphere { center, radius } = self.bounds;
        self.framed(center, radius)
    }

    /// The same surface with its faces in spatial order (the Morton order of their
    /// centroids, [`crate::mesh_order`]) and its vertices in order of first use, the
    /// vertices no face uses last: positions, normals and texture coordinates copied
    /// bit for bit, so the same bounds and the same face normals. The renderer's
    /// per-face passes then read memory in order and its back-face test decides whole
    /// runs of faces: a scanned model whose file lists its faces in no spatial order
    /// (the Stanford bunny) draws 9–16 % faster. The binary orders every OBJ model it
    /// loads this way (`--obj`, scene files).
    ///
    /// The picture is the same except where two faces tie in depth at a pixel (equal
    /// `z`): the depth test keeps the one drawn first, and the order of drawing is the
    /// order of the faces.
    ///
    /// ```
    /// use phong_raster::Mesh;
    /// let m = Mesh::uv_sphere(16, 8).unwrap();
    /// let s = m.spatially_ordered();
    /// assert_eq!(s.triangles().len(), m.triangles().len());
    /// assert_eq!(s.bounds(), m.bounds());
    /// ```
    pub fn spatially_ordered(&self) -> Mesh {
        let order = crate::mesh_order::morton_order(&self.positions, &self.triangles);
        let (positions, normals, uvs, triangles) = self.faces_in_order(&order, true);
        // The same points and faces: the bounds, the convexity (an `O(faces·vertices)`
        // test) and each face's normal carry over; only the runs follow the new order.
        let face_normals: Vec<Vec3> = order.iter().map(|&f| self.face_normals[f]).collect();
        Mesh::from_parts(Parts {
            positions,
            normals,
            triangles,
            face_normals,
            bounds: self.bounds,
            convex: self.convex,
            normals_given: self.normals_given,
            // The same sphere (the same vertices, faces and mapping), listed otherwise.
            unit_sphere: self.unit_sphere,
            uvs,
        })
    }

    /// The mesh of the triangles `triangles` (indices into [`Mesh::triangles`]), in that
    /// order, with the vertices they use in order of first use: positions and normals
    /// copied bit for bit (how a model is cut into one mesh per material).
    pub(crate) fn submesh(&self, triangles: &[usize]) -> Mesh {
        let (positions, normals, uvs, tris) = self.faces_in_order(triangles, false);
        let bounds = bounding_sphere(&positions);
        let face_normals = face_normals(&positions, &tris);
        let convex = is_convex(&positions, &tris, &face_normals, bounds.radius);
        Mesh::from_parts(Parts {
            positions,
            normals,
            triangles: tris,
            face_normals,
            bounds,
            convex,
            normals_given: self.normals_given,
            unit_sphere: false,
            uvs,
        })
    }

    /// The positions, normals, texture coordinates (empty without them) and vertex
    /// indices of the triangles `triangles`, in that order, their vertices in order of
    /// first use and copied bit for bit; with `keep_unused` the vertices no face uses
    /// follow, in their order.
    #[allow(clippy::type_complexity)]
    fn faces_in_order(
        &self,
        triangles: &[usize],
        keep_unused: bool,
    ) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec2>, Vec<[u32; 3]>) {
        let mut index: Vec<u32> = vec![u32::MAX; self.positions.len()];
        let (mut positions, mut normals) = (Vec::new(), Vec::new());
        let mut uvs = Vec::new();
        let mut tris = Vec::with_capacity(triangles.len());
        // Vertex `v` copied to the end; returns its new index.
        let mut copy = |v: usize| {
            positions.push(self.positions[v]);
            normals.push(self.normals[v]);
            if let Some(uv) = self.uvs.get(v) {
                uvs.push(*uv);
            }
            (positions.len() - 1) as u32
        };
        for &t in triangles {
            let mut out = [0u32; 3];
            for (slot, &v) in out.iter_mut().zip(&self.triangles[t]) {
                let v = v as usize;
                if index[v] == u32::MAX {
                    index[v] = copy(v);
                }
                *slot = index[v];
            }
            tris.push(out);
        }
        if keep_unused {
            for (v, i) in index.iter().enumerate() {
                if *i == u32::MAX {
                    copy(v);
                }
            }
        }
        (positions, normals, uvs, tris)
    }

    /// The same mesh moved by `−center` and scaled by `1 / radius` (by 1 if `radius` is
    /// not positive), as [`Mesh::normalized`] does with the mesh's own bounds (the parts
    /// of a model are framed by the whole model's).
    pub(crate) fn framed(&self, center: Vec3, radius: f32) -> Mesh {
        let scale = if radius > 0.0 {
            1.0 / f64::from(radius)
        } else {
            1.0
        };
        let c = center.as_dvec3();
        let positions = self
            .positions
            .iter()
            .map(|p| ((p.as_dvec3() - c) * scale).as_vec3())
            .collect::<Vec<_>>();
        let bounds = bounding_sphere(&positions);
        // The same normals; the runs' balls move with the positions.
        let face_runs = face_runs(&positions, &self.triangles, &self.face_normals);
        Mesh {
            positions,
            bounds,
            face_runs,
            id: next_id(),
            // The unit sphere is already framed: its positions come back unchanged.
            unit_sphere: self.unit_sphere && center == Vec3::ZERO && scale == 1.0,
            ..self.clone()
        }
    }

    /// An identifier unique to this mesh's content within the process: every
    /// constructor draws a new one (a clone keeps it, as it keeps the content). The
    /// renderer keys its per-entity caches on it, so a mesh replaced by another is never
    /// mistaken for it, even at the same address.
    #[inline]
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Whether the mesh is known to be convex: every vertex lies on or behind the plane
    /// of every face. Then, with back faces culled, no two drawn triangles overlap on
    /// screen and the renderer may skip the depth buffer. The UV sphere is convex by
    /// construction; other meshes are checked when built (an `O(faces·vertices)` test,
    /// run only below 2·10⁷ pairs; larger meshes are reported as not convex).
    #[inline]
    pub fn is_convex(&self) -> bool {
        self.convex
    }

    /// A sphere enclosing every vertex, in model space.
    #[inline]
    pub fn bounds(&self) -> BoundingSphere {
        self.bounds
    }

    /// Whether the vertex normals came from the source (an OBJ file's `vn`, the sphere
    /// generator) rather than being computed from the faces.
    #[inline]
    pub fn normals_given(&self) -> bool {
        self.normals_given
    }

    /// Whether this mesh is a tessellation of the unit sphere at the origin made by
    /// [`Mesh::uv_sphere`] (of any slices and stacks). The exact references
    /// ([`crate::reference::ExactScene`]) draw such a mesh as the true sphere it
    /// approximates; a mesh built any other way, even with the same vertices, is not
    /// one.
    ///
    /// ```
    /// use phong_raster::Mesh;
    /// let s = Mesh::uv_sphere(16, 8).unwrap();
    /// assert!(s.is_unit_sphere() && s.normalized().is_unit_sphere());
    /// let copy = Mesh::new(s.positions().to_vec(), s.normals().to_vec(), s.triangles().to_vec());
    /// assert!(!copy.unwrap().is_unit_sphere());
    /// ```
    #[inline]
    pub fn is_unit_sphere(&self) -> bool {
        self.unit_sphere
    }
}

fn validate(positions: &[Vec3], triangles: &[[u32; 3]]) -> Result<(), MeshError> {
    check_count(triangles.len())?;
    if let Some((index, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(MeshError::NonFinitePosition {
            index,
            value: p.to_array(),
        });
    }
    for (t, tri) in triangles.iter().enumerate() {
        if let Some(&index) = tri.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(MeshError::IndexOutOfRange {
                triangle: t,
                index,
                vertices: positions.len(),
            });
        }
    }
    Ok(())
}

/// [`MeshError::Empty`] or [`MeshError::TooManyTriangles`] for a mesh of `triangles`
/// triangles that has too few or too many.
fn check_count(triangles: usize) -> Result<(), MeshError> {
    if triangles == 0 {
        Err(MeshError::Empty)
    } else if triangles > MAX_TRIANGLES {
        Err(MeshError::TooManyTriangles { triangles })
    } else {
        Ok(())
    }
}

/// Area-weighted vertex normals: each vertex gets the normalized sum of the unnormalized
/// face normals `(b − a) × (c − a)` of its faces; a vertex on no face (or only on
/// degenerate ones) gets +Z. Indices must be in range.
///
/// ```
/// use glam::Vec3;
/// let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
/// let n = phong_raster::mesh::smooth_normals(&p, &[[0, 1, 2]]);
/// assert_eq!(n, vec![Vec3::Z; 3]);
/// ```
pub fn smooth_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sum = vec![DVec3::ZERO; positions.len()];
    for &[a, b, c] in triangles {
        let (pa, pb, pc) = (
            positions[a as usize].as_dvec3(),
            positions[b as usize].as_dvec3(),
            positions[c as usize].as_dvec3(),
        );
        let n = (pb - pa).cross(pc - pa);
        if n.is_finite() {
            for i in [a, b, c] {
                sum[i as usize] += n;
            }
        }
    }
    sum.into_iter()
        .map(|n| {
            let len = n.length();
            if len > 0.0 && len.is_finite() {
                (n / len).as_vec3()
            } else {
                Vec3::Z
            }
        })
        .collect()
}

/// Meshes are equal when their geometry is: positions, normals, triangles and texture
/// coordinates (the identifier is not compared).
impl PartialEq for Mesh {
    fn eq(&self, o: &Mesh) -> bool {
        self.positions == o.positions
            && self.normals == o.normals
            && self.triangles == o.triangles
            && self.uvs == o.uvs
    }
}

fn next_id() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// The most face × vertex pairs the convexity test examines.
const CONVEXITY_BUDGET: usize = 20_000_000;

fn is_convex(positions: &[Vec3], triangles: &[[u32; 3]], normals: &[Vec3], radius: f32) -> bool {
    if positions.len().saturating_mul(triangles.len()) > CONVEXITY_BUDGET {
        return false;
    }
    let tol = 1e-5 * f64::from(radius.max(f32::MIN_POSITIVE));
    triangles.iter().zip(normals).all(|(t, n)| {
        if *n == Vec3::ZERO {
            return true;
        }
        let n = n.as_dvec3();
        let p0 = positions[t[0] as usize].as_dvec3();
        positions.iter().all(|p| n.dot(p.as_dvec3() - p0) <= tol)
    })
}

fn face_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    triangles
        .iter()
        .map(|&[a, b, c]| {
            let (pa, pb, pc) = (
                positions[a as usize].as_dvec3(),
                positions[b as usize].as_dvec3(),
                positions[c as usize].as_dvec3(),
            );
            (pb - pa).cross(pc - pa).normalize_or_zero().as_vec3()
        })
        .collect()
}

/// The smallest axis-aligned box's centre and the farthest vertex from it: not the
/// minimal sphere, but within a factor √3 of it and exact for symmetric meshes.
fn bounding_sphere(positions: &[Vec3]) -> BoundingSphere {
    if positions.is_empty() {
        return BoundingSphere {
            center: Vec3::ZERO,
            radius: 0.0,
        };
    }
    let (center, radius) = bounding_ball(positions.iter().map(|p| p.as_dvec3()));
    BoundingSphere {
        center: center.as_vec3(),
        radius: radius as f32,
    }
}

/// The centre of the smallest axis-aligned box around `points` (not empty) and the
/// distance to the farthest of them, in f64: [`bounding_sphere`]'s ball, and the ball of
/// a run's first vertices in [`crate::face_cones`].
pub(crate) fn bounding_ball(points: impl Iterator<Item = DVec3> + Clone) -> (DVec3, f64) {
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for p in points.clone() {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let center = (lo + hi) * 0.5;
    let radius = points.map(|p| p.distance(center)).fold(0.0f64, f64::max);
    (center, radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The counts at the extremes are errors, not overflows (a debug build's panic).
    #[test]
    fn spheres_too_fine_are_errors_at_every_extreme() {
        for (s, t) in [
            (u32::MAX, 2),
            (u32::MAX, u32::MAX),
            (3, u32::MAX),
            (1 << 20, 1 << 20),
        ] {
            assert!(
                matches!(Mesh::uv_sphere(s, t), Err(MeshError::SphereTooFine { .. })),
                "{s}x{t}"
            );
            assert!(
                matches!(
                    Mesh::uv_sphere_textured(s, t),
                    Err(MeshError::SphereTooFine { .. })
                ),
                "{s}x{t}"
            );
        }
    }

    #[test]
    fn sphere_counts_match_the_seed_scene() {
        for (s, t) in [(3, 2), (16, 8), (128, 64), (7, 3)] {
            let m = Mesh::uv_sphere(s, t).unwrap();
            assert_eq!(m.triangles().len() as u32, 2 * s * (t - 1));
            assert_eq!(m.positions().len() as u32, s * (t - 1) + 2);
        }
        assert!(Mesh::uv_sphere(2, 8).is_err());
        assert!(Mesh::uv_sphere(8, 1).is_err());
    }

    #[test]
    fn sphere_is_wound_counter_clockwise_from_outside() {
        let m = Mesh::uv_sphere(16, 8).unwrap();
        for &[a, b, c] in m.triangles() {
            let p = m.positions();
            let (pa, pb, pc) = (p[a as usize], p[b as usize], p[c as usize]);
            let n = (pb - pa).cross(pc - pa);
            let centroid = (pa + pb + pc) / 3.0;
            assert!(n.dot(centroid) > 0.0, "triangle {a} {b} {c} faces inwards");
        }
    }

    #[test]
    fn sphere_normals_are_unit_positions() {
        let m = Mesh::uv_sphere(32, 16).unwrap();
        for (p, n) in m.positions().iter().zip(m.normals()) {
            assert!((n.length() - 1.0).abs() < 1e-6);
            assert!((*p - *n).length() < 1e-6);
        }
    }

    #[test]
    fn bad_indices_and_nan_are_errors() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(matches!(
            Mesh::with_computed_normals(p.clone(), vec![[0, 1, 3]]),
            Err(MeshError::IndexOutOfRange { index: 3, .. })
        ));
        let mut q = p.clone();
        q[1].x = f32::NAN;
        assert!(matches!(
            Mesh::with_computed_normals(q, vec![[0, 1, 2]]),
            Err(MeshError::NonFinitePosition { index: 1, .. })
        ));
        assert_eq!(Mesh::with_computed_normals(p, vec![]), Err(MeshError::Empty));
        // A mesh of 2³⁰ triangles would need 12 GiB: the count's check on its own.
        assert_eq!(check_count(MAX_TRIANGLES), Ok(()));
        assert_eq!(
            check_count(MAX_TRIANGLES + 1),
            Err(MeshError::TooManyTriangles {
                triangles: MAX_TRIANGLES + 1
            })
        );
        // No face index reaches the renderer's flag bits.
        assert_eq!(MAX_TRIANGLES as u32 & !crate::systems::FACE_INDEX, 0);
    }

    #[test]
    fn convexity() {
        assert!(Mesh::uv_sphere(16, 8).unwrap().is_convex());
        let s = Mesh::uv_sphere(12, 6).unwrap();
        let again = Mesh::with_computed_normals(s.positions().to_vec(), s.triangles().to_vec()).unwrap();
        assert!(again.is_convex());
        // Push one vertex inwards: a dent.
        let mut p = s.positions().to_vec();
        p[20] *= 0.5;
        let dented = Mesh::with_computed_normals(p, s.triangles().to_vec()).unwrap();
        assert!(!dented.is_convex());
    }

    #[test]
    fn zero_normals_are_replaced_by_computed_ones() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let m = Mesh::new(p, vec![Vec3::ZERO, Vec3::NAN, Vec3::Z * 3.0], vec![[0, 1, 2]]).unwrap();
        assert_eq!(m.normals(), &[Vec3::Z; 3]);
    }
}
