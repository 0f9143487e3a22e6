//! OBJ models with their own materials: one mesh per material used.
//!
//! A model's `mtllib` statements name its material libraries (relative to the OBJ
//! file) and its `usemtl` statements give each face one of their materials. The
//! renderer draws one material per entity, so [`load_obj_model`] splits the model into
//! [`ModelPart`]s, one mesh per material used (the faces grouped by material, in order
//! of first use); [`ObjModel::spawn`] spawns them as a group of entities with the same
//! transform, mode and spin. The parts are cut from the one mesh [`load_obj`] makes of
//! the whole file, so normals computed across a material boundary are the same as
//! without materials (welded by position), and a file without `usemtl` is one part,
//! the very mesh [`load_obj`] returns.
//!
//! Only the materials the faces use are kept. What does not stop the model loading is
//! a warning ([`ObjWarning`], listed in [`ObjModel::warnings`]; the library prints
//! nothing): a library that cannot be read (its faces get the default material), a
//! `usemtl` naming a material that no library defines (likewise), and what
//! [`parse_mtl`] warns of. A malformed library line is an error naming `file:line`.
//!
//! [`load_obj`]: super::load_obj

use super::mtl::{parse_mtl, MtlLibrary};
use super::{parse_whole, read_text, utf8, ObjError, ObjWarning};
use crate::components::{MeshRef, ShadingMode, Spin, Transform};
use crate::mesh::{BoundingSphere, Mesh};
use crate::optics::Material;
use crate::scene::MaterialOverride;
use glam::Vec3;
use hecs::{Entity, World};
use std::path::Path;

/// The faces of a model that share one material, as a mesh of their own.
#[derive(Debug, Clone)]
pub struct ModelPart {
    /// The `usemtl` name of the material; `None` for the faces drawn in the default
    /// material (before any `usemtl`, or with a material no library defines).
    pub name: Option<String>,
    /// The material from the library, mapped onto the Phong model
    /// ([`mtl_to_phong`](super::mtl_to_phong)); `None` where the file gives none.
    pub material: Option<Material>,
    /// The faces.
    pub mesh: MeshRef,
    /// The material's colour texture (`map_Kd`), decoded, when the file could be read
    /// and the faces have texture coordinates (else a warning says why not, and the
    /// faces are drawn in the `Kd` colour). Bilinear by default.
    pub texture: Option<crate::texture::Texture>,
}

/// A model loaded with its materials: [`load_obj_model`].
#[derive(Debug, Clone)]
pub struct ObjModel {
    /// One part per material used, in order of first use.
    pub parts: Vec<ModelPart>,
    /// What was skipped or could not be found, in the order met.
    pub warnings: Vec<ObjWarning>,
    /// The bounding sphere of the whole model.
    bounds: BoundingSphere,
}

impl ObjModel {
    /// A model of one part, `mesh`, without a material of its own.
    pub fn from_mesh(mesh: Mesh) -> ObjModel {
        ObjModel {
            bounds: mesh.bounds(),
            parts: vec![ModelPart {
                name: None,
                material: None,
                mesh: MeshRef::new(mesh),
                texture: None,
            }],
            warnings: Vec::new(),
        }
    }

    /// A sphere enclosing the whole model (every part), in model space.
    pub fn bounds(&self) -> BoundingSphere {
        self.bounds
    }

    /// The number of triangles over all parts.
    pub fn triangles(&self) -> usize {
        self.parts.iter().map(|p| p.mesh.0.triangles().len()).sum()
    }

    /// The number of vertices over all parts.
    pub fn vertices(&self) -> usize {
        self.parts.iter().map(|p| p.mesh.0.positions().len()).sum()
    }

    /// The model moved and scaled, every part alike, so that the whole model's
    /// bounding sphere is the unit sphere at the origin (what [`Mesh::normalized`] does
    /// to one mesh; a one-part model gets exactly that mesh).
    pub fn normalized(&self) -> ObjModel {
        let parts = self
            .parts
            .iter()
            .map(|p| ModelPart {
                mesh: MeshRef::new(if self.parts.len() == 1 {
                    p.mesh.0.normalized()
                } else {
                    p.mesh.0.framed(self.bounds.center, self.bounds.radius)
                }),
                ..p.clone()
            })
            .collect::<Vec<_>>();
        let bounds = match parts.as_slice() {
            [one] => one.mesh.0.bounds(),
            _ => BoundingSphere {
                center: Vec3::ZERO,
                radius: if self.bounds.radius > 0.0 { 1.0 } else { 0.0 },
            },
        };
        ObjModel {
            parts,
            warnings: self.warnings.clone(),
            bounds,
        }
    }

    /// The model with every part's faces in spatial order
    /// ([`Mesh::spatially_ordered`]): the same surfaces, bounds and materials, drawn
    /// faster where the file lists its faces in no spatial order.
    pub fn spatially_ordered(&self) -> ObjModel {
        ObjModel {
            parts: self
                .parts
                .iter()
                .map(|p| ModelPart {
                    mesh: MeshRef::new(p.mesh.0.spatially_ordered()),
                    ..p.clone()
                })
                .collect(),
            warnings: self.warnings.clone(),
            bounds: self.bounds,
        }
    }

    /// Each part's material: its own with `overrides` applied, or `default` (with them
    /// too) where it has none.
    pub fn materials(&self, default: Material, overrides: &MaterialOverride) -> Vec<Material> {
        self.parts
            .iter()
            .map(|p| overrides.apply(p.material.unwrap_or(default)))
            .collect()
    }

    /// Spawns the model into `world` as a group of entities, one per part, each with
    /// `transform`, `mode`, `spin` (if any) and its material (see
    /// [`ObjModel::materials`]). The meshes are shared, not copied: spawning a model
    /// many times costs one mesh per part. Returns the entities, in the parts' order.
    pub fn spawn(
        &self,
        world: &mut World,
        transform: Transform,
        mode: ShadingMode,
        spin: Option<Spin>,
        default: Material,
        overrides: &MaterialOverride,
    ) -> Vec<Entity> {
        self.parts
            .iter()
            .zip(self.materials(default, overrides))
            .map(|(part, material)| {
                let e = world.spawn((part.mesh.clone(), transform, material, mode));
                if let Some(texture) = &part.texture {
                    // The entity was just spawned.
                    let _ = world.insert_one(e, texture.clone());
                }
                if let Some(spin) = spin {
                    // The entity was just spawned.
                    let _ = world.insert_one(e, spin);
                }
                e
            })
            .collect()
    }
}

/// Loads the OBJ file at `path` with its materials: the `mtllib` files are read
/// relative to the OBJ file's folder. See [models with their
/// materials](crate::obj#models-with-their-materials).
///
/// Fails as [`load_obj`](super::load_obj) does, and with [`ObjError::Parse`] naming the
/// library and line where a material library is malformed.
pub fn load_obj_model(path: impl AsRef<Path>) -> Result<ObjModel, ObjError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let text = read_text(path, &name)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    parse_obj_model(&text, &name, |lib| {
        let p = dir.join(lib);
        (p.display().to_string(), crate::input_file::read(&p))
    })
}

/// Parses OBJ text held in memory with its materials; `name` stands for the file in
/// errors and warnings. `read_library(name)` returns the library's name for messages
/// and its bytes, for each name an `mtllib` statement gives.
///
/// ```
/// use phong_raster::obj::parse_obj_model;
/// let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n\
///            usemtl red\nf 1 2 3\nusemtl blue\nf 2 4 3\nusemtl red\nf 3 2 1\n";
/// let mtl = "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\nnewmtl unused\nKd 0 1 0\n";
/// let model = parse_obj_model(obj, "m.obj", |lib| (lib.to_string(), Ok(mtl.as_bytes().to_vec()))).unwrap();
/// assert_eq!(model.parts.len(), 2); // red (2 faces) and blue; "unused" is dropped
/// assert_eq!(model.parts[0].mesh.0.triangles().len(), 2);
/// assert_eq!(model.parts[1].material.unwrap().color, phong_raster::glam::Vec3::Z);
/// assert!(model.warnings.is_empty());
/// ```
pub fn parse_obj_model<F>(text: &str, name: &str, mut read_library: F) -> Result<ObjModel, ObjError>
where
    F: FnMut(&str) -> (String, std::io::Result<Vec<u8>>),
{
    let whole = parse_whole(text, name)?;
    let mut warnings = Vec::new();
    let mut libraries: Vec<MtlLibrary> = Vec::new();
    let mut all_read = true;
    if !whole.scan.materials.is_empty() {
        for (statement, line) in &whole.scan.libraries {
            // A name with spaces is tried whole first, then as several names.
            let mut names = vec![statement.as_str()];
            let (lib_name, bytes) = read_library(statement);
            let mut reads = vec![(statement.as_str(), lib_name, bytes)];
            if statement.contains(char::is_whitespace)
                && matches!(&reads[0].2, Err(e) if e.kind() == std::io::ErrorKind::NotFound)
            {
                names = statement.split_whitespace().collect();
                reads = names
                    .iter()
                    .map(|n| {
                        let (lib_name, bytes) = read_library(n);
                        (*n, lib_name, bytes)
                    })
                    .collect();
            }
            for (_, lib_name, bytes) in reads {
                match bytes {
                    Ok(bytes) => {
                        let text = utf8(bytes, &lib_name)?;
                        let lib = parse_mtl(&text, &lib_name)?;
                        warnings.extend(lib.warnings.iter().cloned());
                        libraries.push(lib);
                    }
                    Err(e) => {
                        all_read = false;
                        warnings.push(ObjWarning {
                            path: name.to_owned(),
                            line: Some(*line),
                            message: format!(
                                "cannot read the material library {lib_name}: {e}; its materials are drawn in the default material"
                            ),
                        });
                    }
                }
            }
        }
    }
    // Each used material's library entry, or None.
    let resolved: Vec<Option<Resolved>> = whole
        .scan
        .materials
        .iter()
        .map(|(mat, line)| {
            let found = libraries
                .iter()
                .find_map(|lib| lib.get(mat).map(|m| (m, lib.name.clone())));
            if found.is_none() && all_read {
                let why = if whole.scan.libraries.is_empty() {
                    "the file names no material library (mtllib)".to_owned()
                } else {
                    "no material library defines it".to_owned()
                };
                warnings.push(ObjWarning {
                    path: name.to_owned(),
                    line: Some(*line),
                    message: format!("usemtl {mat:?}: {why}; its faces are drawn in the default material"),
                });
            }
            found.map(|(m, lib)| (m.name.clone(), m.material, m.texture.clone().map(|t| (t, lib))))
        })
        .collect();
    // Parts: one per material found, and one for all faces without, in order of first
    // use by a triangle.
    let mut part_of_material: Vec<Option<usize>> = vec![None; resolved.len()];
    let mut default_part: Option<usize> = None;
    let mut part_keys: Vec<Option<Resolved>> = Vec::new();
    let mut part_of_triangle = Vec::with_capacity(whole.tri_material.len());
    for m in &whole.tri_material {
        let found = m
            .map(|i| i as usize)
            .filter(|&i| resolved.get(i).is_some_and(|r| r.is_some()));
        let slot = match found {
            Some(i) => &mut part_of_material[i],
            None => &mut default_part,
        };
        let part = *slot.get_or_insert_with(|| {
            part_keys.push(found.and_then(|i| resolved[i].clone()));
            part_keys.len() - 1
        });
        part_of_triangle.push(part);
    }
    let bounds = whole.mesh.bounds();
    let parts = if part_keys.len() <= 1 {
        let key = part_keys.pop().flatten();
        let mesh = MeshRef::new(whole.mesh);
        vec![ModelPart {
            name: key.as_ref().map(|k| k.0.clone()),
            material: key.as_ref().map(|k| k.1),
            texture: key.and_then(|k| load_texture(k.2, &k.0, &mesh, &mut warnings)),
            mesh,
        }]
    } else {
        split(&whole.mesh, &part_of_triangle, part_keys.len())
            .into_iter()
            .zip(part_keys)
            .map(|(mesh, key)| {
                let mesh = MeshRef::new(mesh);
                ModelPart {
                    name: key.as_ref().map(|k| k.0.clone()),
                    material: key.as_ref().map(|k| k.1),
                    texture: key.and_then(|k| load_texture(k.2, &k.0, &mesh, &mut warnings)),
                    mesh,
                }
            })
            .collect()
    };
    Ok(ObjModel {
        parts,
        warnings,
        bounds,
    })
}

/// A used material found in a library: its name, the Phong material, and its
/// `map_Kd` with the library's name.
type Resolved = (String, Material, Option<(super::mtl::MapKd, String)>);

/// The texture of `map` for the faces of material `material` in `mesh`: decoded when
/// the faces have texture coordinates and the file reads, else `None` and a warning
/// naming the library line, the file and the fallback (the `Kd` colour).
fn load_texture(
    map: Option<(super::mtl::MapKd, String)>,
    material: &str,
    mesh: &MeshRef,
    warnings: &mut Vec<ObjWarning>,
) -> Option<crate::texture::Texture> {
    let (map, lib) = map?;
    let mut warn = |message: String| {
        warnings.push(ObjWarning {
            path: lib.clone(),
            line: Some(map.line),
            message,
        })
    };
    if mesh.0.uvs().is_none() {
        warn(format!(
            "map_Kd {}: the faces of material {material:?} have no texture coordinates (vt); they are drawn in its Kd colour",
            map.file
        ));
        return None;
    }
    match crate::texture::TextureImage::load(&map.path) {
        Ok(image) => Some(crate::texture::Texture::new(
            image,
            crate::texture::Filter::default(),
        )),
        Err(e) => {
            warn(format!(
                "map_Kd: {e}; the faces of material {material:?} are drawn in its Kd colour"
            ));
            None
        }
    }
}

/// Cuts `mesh` into `count` meshes, triangle `t` going to `part_of_triangle[t]`
/// ([`Mesh::submesh`]: positions and normals bit for bit).
fn split(mesh: &Mesh, part_of_triangle: &[usize], count: usize) -> Vec<Mesh> {
    let mut triangles_of: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (t, &part) in part_of_triangle.iter().enumerate() {
        if let Some(list) = triangles_of.get_mut(part) {
            list.push(t);
        }
    }
    triangles_of.iter().map(|list| mesh.submesh(list)).collect()
}
