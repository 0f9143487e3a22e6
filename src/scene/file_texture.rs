//! Textures on a loaded [`Scene`]: one texture for every surface that can take it (the
//! command line's `--texture`), and one filter for every texture (`--texture-filter`).

use super::file::Scene;
use crate::components::MeshRef;
use crate::mesh::Mesh;
use crate::texture::{Filter, Texture};
use std::collections::HashMap;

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
