//! Textures on a loaded [`Scene`]: one texture for every surface that can take it (the
//! command line's `--texture`), and one filter for every texture (`--texture-filter`).

use super::file::Scene;
use crate::components::MeshRef;
use crate::mesh::Mesh;
use crate::texture::{Filter, Texture};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// The textures a scene file's entities name, each decoded once (and the failures, so
/// each is warned about per entity but read once).
#[derive(Default)]
pub(super) struct Textures {
    images: HashMap<String, Result<Arc<crate::texture::TextureImage>, String>>,
    spheres: HashMap<(u32, u32), MeshRef>,
}

impl Textures {
    /// An entity's `texture = "file"` on the entities `spawned` from its table: a sphere
    /// (`sphere` its tessellation) redrawn with texture coordinates, a model's parts
    /// that have them textured; the warnings (a file that cannot be read or decoded,
    /// parts without `vt`) name the file and the fallback, the entity's own colour.
    pub(super) fn apply(
        &mut self,
        world: &mut hecs::World,
        spawned: &[hecs::Entity],
        sphere: Option<(u32, u32)>,
        dir: &Path,
        file: &str,
        filter: Filter,
    ) -> Result<Vec<String>, crate::mesh::MeshError> {
        let image = self
            .images
            .entry(file.to_owned())
            .or_insert_with(|| {
                crate::texture::TextureImage::load(dir.join(file))
                    .map(Arc::new)
                    .map_err(|e| e.to_string())
            })
            .clone();
        let image = match image {
            Ok(image) => image,
            Err(e) => return Ok(vec![format!("{e}; the entity is drawn in its colour")]),
        };
        let texture = Texture { image, filter };
        let mut warnings = Vec::new();
        for &e in spawned {
            let Ok(mut mesh) = world.get::<&mut MeshRef>(e) else {
                continue;
            };
            if let Some(t) = sphere {
                let m = match self.spheres.get(&t) {
                    Some(m) => m.clone(),
                    None => {
                        let m = MeshRef::new(Mesh::uv_sphere_textured(t.0, t.1)?);
                        self.spheres.insert(t, m.clone());
                        m
                    }
                };
                *mesh = m;
            } else if mesh.0.uvs().is_none() {
                if warnings.is_empty() {
                    warnings.push(format!(
                        "texture {file}: the model has no texture coordinates (vt); drawn in its colour"
                    ));
                }
                continue;
            }
            drop(mesh);
            let _ = world.insert_one(e, texture.clone());
        }
        Ok(warnings)
    }
}

impl Scene {
    /// Gives every drawable entity `texture`: the spheres (`sphere = ...`, the seed's) are
    /// redrawn as [`Mesh::uv_sphere_textured`] of their tessellation, entities whose mesh
    /// has texture coordinates take it as they are; the others (a model without `vt`)
    /// stay untextured, and each is named in the warnings returned.
    pub fn set_texture(&mut self, texture: &Texture) -> Result<Vec<String>, crate::mesh::MeshError> {
        let mut spheres: HashMap<(u32, u32), MeshRef> = HashMap::new();
        let mut warnings = Vec::new();
        for (k, e) in self.entities.iter().enumerate() {
            let Ok(mut mesh) = self.world.get::<&mut MeshRef>(e.entity) else {
                continue;
            };
            if let Some(t) = e.sphere {
                let m = match spheres.get(&t) {
                    Some(m) => m.clone(),
                    None => {
                        let m = MeshRef::new(Mesh::uv_sphere_textured(t.0, t.1)?);
                        spheres.insert(t, m.clone());
                        m
                    }
                };
                *mesh = m;
            } else if mesh.0.uvs().is_none() {
                warnings.push(format!(
                    "entity {} has no texture coordinates (no vt in its OBJ): drawn in its colour without the texture {}",
                    k + 1,
                    texture.image.name()
                ));
                continue;
            }
            drop(mesh);
            self.world
                .insert_one(e.entity, texture.clone())
                .expect("the entity exists");
        }
        Ok(warnings)
    }

    /// Samples every texture of the scene with `filter`.
    pub fn set_texture_filter(&mut self, filter: Filter) {
        for t in self.world.query_mut::<&mut Texture>() {
            t.filter = filter;
        }
    }
}
