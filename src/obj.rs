//! Loading Wavefront OBJ files into a [`Mesh`], or with their materials into an
//! [`ObjModel`].
//!
//! [`load_obj`] reads a file and [`parse_obj`] parses text already in memory. Parsing is
//! done by [`tobj`] (positions, normals, faces and the grouping into models, with
//! `mtllib` ignored); every model of the file is merged into one mesh. [`load_obj_model`]
//! and [`parse_obj_model`] read the file's MTL libraries as well (our own parser,
//! [`parse_mtl`], with `file:line` errors) and split the mesh into one part per
//! material used (see [below](#models-with-their-materials)). Alongside it runs a
//! light scan of the text, one pass over its lines, that does three things tobj cannot:
//!
//! * **It names the line of an error.** tobj's errors carry no position, so the scan
//!   validates each `v`, `vt`, `vn`, `f`, `l` and `usemtl` line itself (field counts,
//!   numbers, face indices including OBJ's negative relative ones) and reports the first
//!   bad one as `file:line: what is wrong`. It is a little stricter than tobj: a face
//!   may only use elements defined on earlier lines, a texture index `0` is an error
//!   rather than silently dropped, and a `vn` line must have exactly three numbers.
//!   NaN and infinite coordinates (which Rust's float parser, and so tobj, accept as
//!   `nan` and `inf`) are caught after loading, for the vertices and normals that faces
//!   use, and reported with the vertex's number and line.
//! * **It keeps each face corner's global position index**, which tobj renumbers per
//!   model, so that computed normals are welded across `o`/`g` groups.
//! * **It knows which corners have a normal**: tobj silently gives a corner without one
//!   the previous corner's normal.
//!
//! # Vertices and normals
//!
//! When faces give normals (`f a//n`, `f a/t/n`) the mesh has one vertex per distinct
//! (position, normal) pair and keeps the file's normals. Corners without a normal get the
//! smooth, area-weighted normal of their position ([`crate::mesh::smooth_normals`] over
//! position indices); when the file gives no normals at all every normal is computed that
//! way ([`Mesh::with_computed_normals`]). Either way computed normals are welded by
//! position index, so texture-coordinate seams (`f a/t`) do not split them.
//!
//! Texture coordinates (`vt`) are kept when faces use them ([`Mesh::uvs`]): a vertex per
//! distinct (position, normal, coordinate), `v` turned to run down the image
//! (`v_mesh = 1 − v_obj`: OBJ puts `v = 0` at the bottom, the texture's row 0 is
//! `v = 0` here), and `(0, 0)` for a corner without one in a file whose other corners
//! have them; a NaN or infinite coordinate a face uses is an [`ObjError::NonFinite`]
//! naming its line; coordinates far outside `[0, 1]` are kept (`u` wraps, `v`
//! clamps). Points (`p`, one- and two-vertex faces) and
//! polylines (`l`) are skipped.
//!
//! # Triangulation
//!
//! Triangles are kept as they are. A polygon of `n > 3` vertices becomes `n − 2`
//! triangles by **ear clipping**: the polygon is projected onto the plane through its
//! Newell normal (the area-weighted normal of a possibly non-planar polygon, which points
//! the way its winding does), and convex corners whose triangle holds no other vertex are
//! cut off one at a time. This is exact for any simple planar polygon, convex or concave,
//! and every triangle keeps the polygon's winding (counter-clockwise stays
//! counter-clockwise). If no ear can be found (a self-intersecting polygon), or the
//! polygon is degenerate (zero Newell normal) or has more than 10 000 vertices, the rest
//! is cut as a fan from its first vertex instead. Ear clipping costs about `n²` tests
//! for `n` vertices, so a file's polygons of more than 16 vertices share a budget of
//! 10⁸ (one polygon of 10 000 vertices, a third of a second): past it, they are cut as
//! fans too, so that a file of many huge polygons loads in seconds, not hours.
//!
//! # Models with their materials
//!
//! An OBJ file's `mtllib` statements name material libraries, relative to the OBJ file,
//! and its `usemtl` statements give each face one of their materials. The renderer
//! draws one material per entity, so [`load_obj_model`] cuts the one mesh above into
//! [`ModelPart`]s, one per material used, that [`ObjModel::spawn`] spawns as a group of
//! entities with one transform. Normals are those of the whole mesh, so material
//! boundaries do not split computed normals. Only the materials the faces use are kept.
//! A library that cannot be read, or a `usemtl` that names no material of the
//! libraries, is an [`ObjWarning`] (the faces are drawn in the default material); a
//! malformed library line is an [`ObjError::Parse`] naming the library and the line.
//! How `Ka`, `Kd`, `Ks`, `Ns` and `illum` map onto the Phong model: [`mtl_to_phong`].

mod model;
mod mtl;

pub use model::{load_obj_model, parse_obj_model, ModelPart, ObjModel};
pub use mtl::{mtl_to_phong, parse_mtl, MapKd, MtlLibrary, MtlMaterial};

use crate::mesh::{smooth_normals, Mesh, MeshError};
use glam::{DVec2, DVec3, Vec3};
use std::collections::HashMap;
use std::fmt;
use std::io::Cursor;
use std::path::Path;

/// Which kind of OBJ element an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjElement {
    /// A vertex position, defined by a `v` line.
    Vertex,
    /// A texture coordinate, defined by a `vt` line.
    TexCoord,
    /// A vertex normal, defined by a `vn` line.
    Normal,
}

impl ObjElement {
    fn singular(self) -> &'static str {
        match self {
            ObjElement::Vertex => "vertex",
            ObjElement::TexCoord => "texture coordinate",
            ObjElement::Normal => "normal",
        }
    }

    fn plural(self) -> &'static str {
        match self {
            ObjElement::Vertex => "vertices",
            ObjElement::TexCoord => "texture coordinates",
            ObjElement::Normal => "normals",
        }
    }
}

impl fmt::Display for ObjElement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.singular())
    }
}

/// Error loading an OBJ file: always names the file, and the line where one can be found.
///
/// `path` is the file's path as given to [`load_obj`], or the name given to
/// [`parse_obj`]. Line numbers start at 1; element numbers are OBJ's own 1-based ones (the
/// first `v` line defines vertex 1).
#[derive(Debug, thiserror::Error)]
pub enum ObjError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why it could not be read.
        source: std::io::Error,
    },
    /// A line is malformed: a wrong number of fields, a number or face corner that does
    /// not parse, a face index `0`, text that is not UTF-8 (a binary file).
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The offending line.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A vertex or normal used by a face has a NaN or infinite coordinate.
    #[error("{path}:{line}: {element} {index} has a non-finite coordinate {value:?}")]
    NonFinite {
        /// The file.
        path: String,
        /// The line that defines the element.
        line: usize,
        /// [`ObjElement::Vertex`] or [`ObjElement::Normal`].
        element: ObjElement,
        /// The element's 1-based OBJ number.
        index: usize,
        /// The offending field as written (or the value it became after division by `w`).
        value: String,
    },
    /// A face refers to an element that is not defined before its line.
    #[error("{path}:{line}: {}", out_of_range_message(.element, .index, .count))]
    IndexOutOfRange {
        /// The file.
        path: String,
        /// The face's line.
        line: usize,
        /// What kind of element the index refers to.
        element: ObjElement,
        /// The index as written in the file (negative ones are relative).
        index: i64,
        /// How many such elements are defined before the face.
        count: usize,
    },
    /// The file has no faces (it is empty, or holds only vertices, points or lines).
    #[error("{path}: no faces")]
    Empty {
        /// The file.
        path: String,
    },
    /// tobj rejected the file for a reason the line scan could not pin to a line.
    #[error("{path}: {message}")]
    Load {
        /// The file.
        path: String,
        /// tobj's complaint.
        message: String,
    },
    /// The loaded data did not make a valid [`Mesh`].
    #[error("{path}: {source}")]
    Mesh {
        /// The file.
        path: String,
        /// Why the mesh was rejected.
        source: MeshError,
    },
}

impl ObjError {
    /// The line the error was found on, if it is tied to one.
    pub fn line(&self) -> Option<usize> {
        match self {
            ObjError::Parse { line, .. }
            | ObjError::NonFinite { line, .. }
            | ObjError::IndexOutOfRange { line, .. } => Some(*line),
            ObjError::Io { .. } | ObjError::Empty { .. } | ObjError::Load { .. } | ObjError::Mesh { .. } => {
                None
            }
        }
    }
}

/// Something in an OBJ or MTL file that was skipped or could not be found, but does
/// not stop the model loading: a material library that cannot be read, a material no
/// library defines, an MTL statement that is not supported. Displayed as
/// `file:line: message` (or `file: message`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObjWarning {
    /// The file (the OBJ, or the MTL library) as named in messages.
    pub path: String,
    /// The line, when the warning is about one.
    pub line: Option<usize>,
    /// What was skipped, and what is done instead.
    pub message: String,
}

impl fmt::Display for ObjWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}: {}", self.path, self.message),
            None => write!(f, "{}: {}", self.path, self.message),
        }
    }
}

fn out_of_range_message(element: &ObjElement, index: &i64, count: &usize) -> String {
    let defined = match count {
        0 => format!("no {} are defined", element.plural()),
        1 => format!("only 1 {} is defined", element.singular()),
        n => format!("only {n} {} are defined", element.plural()),
    };
    let relative = if *index < 0 { " (relative)" } else { "" };
    format!("face refers to {element} {index}{relative}, but {defined} before this line")
}

/// Loads the OBJ file at `path` as one [`Mesh`], merging all its objects and groups.
///
/// See the [module documentation](self) for how vertices, normals and polygons are
/// handled. Fails with [`ObjError::Io`] if the file cannot be read and otherwise as
/// [`parse_obj`] does, with the path in every message.
pub fn load_obj(path: impl AsRef<Path>) -> Result<Mesh, ObjError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let text = read_text(path, &name)?;
    parse_obj(&text, &name)
}

/// The file at `path` as UTF-8 text; `name` stands for it in errors.
fn read_text(path: &Path, name: &str) -> Result<String, ObjError> {
    let bytes = crate::input_file::read(path).map_err(|source| ObjError::Io {
        path: name.to_owned(),
        source,
    })?;
    utf8(bytes, name)
}

/// `bytes` as UTF-8 text, or an error naming the line of the first bad byte.
fn utf8(bytes: Vec<u8>, name: &str) -> Result<String, ObjError> {
    String::from_utf8(bytes).map_err(|e| {
        let valid = e.utf8_error().valid_up_to();
        let bytes = e.into_bytes();
        let good = bytes.get(..valid).unwrap_or_default();
        let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
        ObjError::Parse {
            path: name.to_owned(),
            line,
            message: format!("not UTF-8 text (bad byte at offset {valid}); is this a binary file?"),
        }
    })
}

/// Parses OBJ text held in memory as one [`Mesh`]; `name` stands for the file's path in
/// error messages.
///
/// ```
/// let m = phong_raster::obj::parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", "quad")
///     .unwrap();
/// assert_eq!(m.triangles().len(), 2);
/// assert!(!m.normals_given());
/// let e = phong_raster::obj::parse_obj("v 0 0 0\nf 1 2 3\n", "bad.obj").unwrap_err();
/// assert_eq!(e.to_string(), "bad.obj:2: face refers to vertex 2, but only 1 vertex is defined before this line");
/// ```
pub fn parse_obj(text: &str, name: &str) -> Result<Mesh, ObjError> {
    parse_whole(text, name).map(|whole| whole.mesh)
}

/// A whole OBJ file parsed: the scan, the mesh of all its faces and each triangle's
/// material.
struct Whole {
    scan: Scan,
    mesh: Mesh,
    tri_material: Vec<Option<u32>>,
}

fn parse_whole(text: &str, name: &str) -> Result<Whole, ObjError> {
    // A byte-order mark would hide the first line's keyword from tobj.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let scan = scan(text, name)?;

    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _materials) = tobj::load_obj_buf(&mut Cursor::new(text.as_bytes()), &options, |_| {
        Ok((Vec::new(), Default::default()))
    })
    .map_err(|e| ObjError::Load {
        path: name.to_owned(),
        message: format!("tobj: {e}"),
    })?;

    let (positions, normals) = gather(&models, &scan, name)?;
    check_finite(text, name, &scan, &positions, &normals)?;
    let mut tri_material = Vec::new();
    let mesh = build(&scan, &positions, &normals, name, &mut tri_material)?;
    Ok(Whole {
        scan,
        mesh,
        tri_material,
    })
}

// ---------------------------------------------------------------------------------------
// The line scan
// ---------------------------------------------------------------------------------------

/// What the line scan learns: where each element is defined and, for every face tobj
/// exports (in tobj's order), its corners' global indices.
struct Scan {
    /// Line of each `v`, by 0-based vertex index.
    vertex_lines: Vec<usize>,
    /// Line of each `vn`, by 0-based normal index.
    normal_lines: Vec<usize>,
    /// Each `vt`'s `(u, v)` as the file gives them, and its line, by 0-based index.
    texcoords: Vec<([f32; 2], usize)>,
    /// The faces tobj exports: `f` lines, and `l` lines of 0 or 3+ vertices (tobj reads
    /// `l` like `f`; those are flagged and dropped from the mesh).
    faces: Vec<ScanFace>,
    /// The corners of all faces, in order.
    corners: Vec<Corner>,
    /// The material names given by `usemtl`, in order of first use, each with the line
    /// of its first `usemtl`.
    materials: Vec<(String, usize)>,
    /// The `mtllib` statements: the rest of the line and its line number.
    libraries: Vec<(String, usize)>,
}

struct ScanFace {
    first: usize,
    len: usize,
    polyline: bool,
    /// Index into [`Scan::materials`] of the `usemtl` in force, if any.
    material: Option<u32>,
}

#[derive(Debug, Clone, Copy)]
struct Corner {
    /// 0-based global vertex index.
    v: usize,
    /// 0-based global normal index, if the corner gives one.
    vn: Option<usize>,
    /// 0-based texture coordinate index, if the corner gives one.
    vt: Option<usize>,
}

fn parse_error(path: &str, line: usize, message: String) -> ObjError {
    ObjError::Parse {
        path: path.to_owned(),
        line,
        message,
    }
}

/// Splits `words` into at most `N` fields, returning them and how many there were.
fn fields<'a, const N: usize>(words: impl Iterator<Item = &'a str>) -> ([&'a str; N], usize) {
    let mut out = [""; N];
    let mut n = 0;
    for w in words {
        if let Some(slot) = out.get_mut(n) {
            *slot = w;
        }
        n += 1;
    }
    (out, n)
}

fn parse_numbers(fields: &[&str], what: &str, path: &str, line: usize) -> Result<Vec<f32>, ObjError> {
    fields
        .iter()
        .map(|s| {
            s.parse::<f32>()
                .map_err(|_| parse_error(path, line, format!("cannot read {s:?} as a number in {what}")))
        })
        .collect()
}

/// One pass over the lines, validating what tobj would choke on (and a little more) and
/// recording the face corners. The first bad line is the error.
fn scan(text: &str, path: &str) -> Result<Scan, ObjError> {
    let mut scan = Scan {
        vertex_lines: Vec::new(),
        normal_lines: Vec::new(),
        texcoords: Vec::new(),
        faces: Vec::new(),
        corners: Vec::new(),
        materials: Vec::new(),
        libraries: Vec::new(),
    };
    let mut material: Option<u32> = None;
    let mut material_ids: HashMap<String, u32> = HashMap::new();
    let mut texcoords = 0usize;
    // Whether the first vertex had a colour, and its line: tobj cannot load a file that
    // mixes coloured and uncoloured vertices (its colour array no longer lines up).
    let mut coloured: Option<(bool, usize)> = None;

    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let mut words = raw.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let (f, n) = fields::<7>(words);
                if !matches!(n, 3 | 4 | 6) {
                    return Err(parse_error(
                        path,
                        line,
                        format!(
                            "a vertex needs 3 numbers (x y z), 4 (x y z w) or 6 (x y z r g b), \
                             found {n}"
                        ),
                    ));
                }
                let values = parse_numbers(&f[..n], "a vertex", path, line)?;
                if n == 4 && values.get(3) == Some(&0.0) {
                    return Err(parse_error(
                        path,
                        line,
                        "vertex has w = 0 (its coordinates are divided by w)".to_owned(),
                    ));
                }
                let has_colour = n == 6;
                match coloured {
                    None => coloured = Some((has_colour, line)),
                    Some((first, first_line)) if first != has_colour => {
                        return Err(parse_error(
                            path,
                            line,
                            format!(
                                "vertex {} {} a colour (r g b) but vertex 1 (line {first_line}) \
                                 has {}; mixing coloured and uncoloured vertices is not supported",
                                scan.vertex_lines.len() + 1,
                                if first { "lacks" } else { "has" },
                                if first { "one" } else { "none" },
                            ),
                        ));
                    }
                    Some(_) => {}
                }
                scan.vertex_lines.push(line);
            }
            "vt" => {
                let (f, n) = fields::<4>(words);
                if !(2..=3).contains(&n) {
                    return Err(parse_error(
                        path,
                        line,
                        format!("a texture coordinate needs 2 or 3 numbers (u v [w]), found {n}"),
                    ));
                }
                let t = parse_numbers(&f[..n], "a texture coordinate", path, line)?;
                scan.texcoords.push(([t[0], t[1]], line));
                texcoords += 1;
            }
            "vn" => {
                let (f, n) = fields::<4>(words);
                if n != 3 {
                    return Err(parse_error(
                        path,
                        line,
                        format!("a normal needs 3 numbers (x y z), found {n}"),
                    ));
                }
                parse_numbers(&f[..n], "a normal", path, line)?;
                scan.normal_lines.push(line);
            }
            "f" | "l" => {
                let polyline = keyword == "l";
                let first = scan.corners.len();
                let counts = [scan.vertex_lines.len(), texcoords, scan.normal_lines.len()];
                for word in words {
                    scan.corners.push(parse_corner(word, counts, path, line)?);
                }
                let len = scan.corners.len() - first;
                if !polyline && len < 3 {
                    return Err(parse_error(
                        path,
                        line,
                        format!("a face needs at least 3 vertices, found {len}"),
                    ));
                }
                if len == 0 || len >= 3 {
                    scan.faces.push(ScanFace {
                        first,
                        len,
                        polyline,
                        material,
                    });
                } else {
                    // tobj ignores one- and two-vertex lines (ignore_lines).
                    scan.corners.truncate(first);
                }
            }
            // The same test tobj makes (it splits at the first space).
            "usemtl" if raw.split_once(' ').unwrap_or_default().1.trim().is_empty() => {
                return Err(parse_error(path, line, "usemtl needs a material name".to_owned()));
            }
            "usemtl" => {
                let name = raw.split_once(' ').unwrap_or_default().1.trim();
                let next = u32::try_from(scan.materials.len()).unwrap_or(u32::MAX);
                let id = *material_ids.entry(name.to_owned()).or_insert_with(|| {
                    scan.materials.push((name.to_owned(), line));
                    next
                });
                material = Some(id);
            }
            "mtllib" => {
                let rest = raw.trim_start().strip_prefix("mtllib").unwrap_or_default().trim();
                if !rest.is_empty() {
                    scan.libraries.push((rest.to_owned(), line));
                }
            }
            _ => {}
        }
    }
    Ok(scan)
}

/// Parses one face corner (`v`, `v/vt`, `v//vn`, `v/vt/vn`) against the numbers of
/// vertices, texture coordinates and normals defined so far.
fn parse_corner(word: &str, counts: [usize; 3], path: &str, line: usize) -> Result<Corner, ObjError> {
    let elements = [ObjElement::Vertex, ObjElement::TexCoord, ObjElement::Normal];
    if word.split('/').nth(3).is_some() {
        return Err(parse_error(
            path,
            line,
            format!("face corner {word:?} has more than 3 parts (expected v, v/vt, v//vn or v/vt/vn)"),
        ));
    }
    if word.split('/').next().unwrap_or_default().is_empty() {
        return Err(parse_error(
            path,
            line,
            format!("face corner {word:?} has no vertex index"),
        ));
    }
    let mut resolved = [None; 3];
    for (slot, part) in word.split('/').enumerate().take(3) {
        if part.is_empty() {
            continue;
        }
        let index: i64 = part.parse().map_err(|e: std::num::ParseIntError| {
            use std::num::IntErrorKind::{NegOverflow, PosOverflow};
            let what = if matches!(e.kind(), PosOverflow | NegOverflow) {
                "is an index far beyond any element"
            } else {
                "is not an integer index"
            };
            parse_error(
                path,
                line,
                format!(
                    "cannot read face corner {word:?}: {part:?} {what} (expected v, v/vt, v//vn or v/vt/vn)"
                ),
            )
        })?;
        let count = counts[slot];
        let element = elements[slot];
        let at = match index {
            0 => {
                return Err(parse_error(
                    path,
                    line,
                    format!(
                        "face corner {word:?} uses {element} index 0, but OBJ indices start at 1 \
                         (or count back from -1)"
                    ),
                ))
            }
            i if i > 0 => usize::try_from(i - 1).ok().filter(|&k| k < count),
            i => usize::try_from(i.unsigned_abs())
                .ok()
                .and_then(|back| count.checked_sub(back)),
        };
        match at {
            Some(k) => resolved[slot] = Some(k),
            None => {
                return Err(ObjError::IndexOutOfRange {
                    path: path.to_owned(),
                    line,
                    element,
                    index,
                    count,
                })
            }
        }
    }
    match resolved[0] {
        Some(v) => Ok(Corner {
            v,
            vn: resolved[2],
            vt: resolved[1],
        }),
        None => Err(parse_error(
            path,
            line,
            format!("face corner {word:?} has no vertex index"),
        )),
    }
}

// ---------------------------------------------------------------------------------------
// Matching tobj's output with the scan
// ---------------------------------------------------------------------------------------

fn to_f32<T: Into<f64>>(x: T) -> f32 {
    x.into() as f32
}

fn triple<T: Copy + Into<f64>>(values: &[T], i: usize) -> Option<Vec3> {
    let s = values.get(i.checked_mul(3)?..i.checked_mul(3)?.checked_add(3)?)?;
    Some(Vec3::new(to_f32(s[0]), to_f32(s[1]), to_f32(s[2])))
}

fn same(a: Vec3, b: Vec3) -> bool {
    a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)
}

/// Walks tobj's models face by face alongside the scan's faces, which come in the same
/// order, and files each corner's position and normal under its global index. Returns the
/// positions and normals by global index (`None` where no face uses one).
#[allow(clippy::type_complexity)]
fn gather(
    models: &[tobj::Model],
    scan: &Scan,
    path: &str,
) -> Result<(Vec<Option<Vec3>>, Vec<Option<Vec3>>), ObjError> {
    let mismatch = |what: &str| ObjError::Load {
        path: path.to_owned(),
        message: format!("internal error: tobj's faces do not match the file's ({what})"),
    };
    let mut positions = vec![None; scan.vertex_lines.len()];
    let mut normals = vec![None; scan.normal_lines.len()];
    let mut faces = scan.faces.iter();
    for model in models {
        let m = &model.mesh;
        let arities: Box<dyn Iterator<Item = usize>> = if m.face_arities.is_empty() {
            Box::new(std::iter::repeat_n(3, m.indices.len() / 3))
        } else {
            Box::new(m.face_arities.iter().map(|&a| a as usize))
        };
        let mut k = 0usize;
        for arity in arities {
            let face = faces.next().ok_or_else(|| mismatch("more faces"))?;
            if face.len != arity {
                return Err(mismatch("face size"));
            }
            for c in 0..arity {
                let corner = scan
                    .corners
                    .get(face.first + c)
                    .ok_or_else(|| mismatch("corner"))?;
                let local = *m.indices.get(k).ok_or_else(|| mismatch("index"))? as usize;
                let p = triple(&m.positions, local).ok_or_else(|| mismatch("position"))?;
                let slot = positions
                    .get_mut(corner.v)
                    .ok_or_else(|| mismatch("vertex index"))?;
                match slot {
                    Some(q) if !same(*q, p) => return Err(mismatch("position value")),
                    _ => *slot = Some(p),
                }
                if let Some(vn) = corner.vn {
                    let local = *m.normal_indices.get(k).ok_or_else(|| mismatch("normal index"))? as usize;
                    let n = triple(&m.normals, local).ok_or_else(|| mismatch("normal"))?;
                    let slot = normals.get_mut(vn).ok_or_else(|| mismatch("normal index"))?;
                    match slot {
                        Some(q) if !same(*q, n) => return Err(mismatch("normal value")),
                        _ => *slot = Some(n),
                    }
                }
                k += 1;
            }
        }
        if k != m.indices.len() {
            return Err(mismatch("corner count"));
        }
    }
    if faces.next().is_some() {
        return Err(mismatch("fewer faces"));
    }
    Ok((positions, normals))
}

/// Reports the first vertex or normal (by line) that a face uses and that is not finite.
fn check_finite(
    text: &str,
    path: &str,
    scan: &Scan,
    positions: &[Option<Vec3>],
    normals: &[Option<Vec3>],
) -> Result<(), ObjError> {
    let first_bad = |values: &[Option<Vec3>], lines: &[usize], element| {
        values
            .iter()
            .position(|v| v.is_some_and(|v| !v.is_finite()))
            .and_then(|i| Some((*lines.get(i)?, element, i)))
    };
    let bad = [
        first_bad(positions, &scan.vertex_lines, ObjElement::Vertex),
        first_bad(normals, &scan.normal_lines, ObjElement::Normal),
    ]
    .into_iter()
    .flatten()
    .min_by_key(|&(line, _, _)| line);
    let Some((line, element, i)) = bad else {
        return Ok(());
    };
    let raw = text.lines().nth(line - 1).unwrap_or_default();
    let value = raw
        .split_whitespace()
        .skip(1)
        .find(|s| s.parse::<f32>().is_ok_and(|x| !x.is_finite()))
        .map(str::to_owned)
        .or_else(|| {
            let v = match element {
                ObjElement::Normal => normals.get(i),
                _ => positions.get(i),
            };
            v.copied().flatten().map(|v| format!("{v} after division by w"))
        })
        .unwrap_or_default();
    Err(ObjError::NonFinite {
        path: path.to_owned(),
        line,
        element,
        index: i + 1,
        value,
    })
}

// ---------------------------------------------------------------------------------------
// Building the mesh
// ---------------------------------------------------------------------------------------

/// The mesh of every face of the file; `tri_material` receives, per triangle of the
/// mesh and in its order, the face's material (an index into [`Scan::materials`]).
fn build(
    scan: &Scan,
    positions: &[Option<Vec3>],
    normals: &[Option<Vec3>],
    path: &str,
    tri_material: &mut Vec<Option<u32>>,
) -> Result<Mesh, ObjError> {
    let too_many = || ObjError::Load {
        path: path.to_owned(),
        message: "too many vertices for 32-bit indices".to_owned(),
    };
    let missing = || ObjError::Load {
        path: path.to_owned(),
        message: "internal error: a face uses a vertex tobj did not load".to_owned(),
    };
    // Compact the used positions, in order of first use.
    let mut compact: Vec<Option<u32>> = vec![None; positions.len()];
    let mut mesh_positions: Vec<Vec3> = Vec::new();
    // Per triangle: the compact position indices, and the corner indices into scan.corners.
    let mut pos_triangles: Vec<[u32; 3]> = Vec::new();
    let mut corner_triangles: Vec<[usize; 3]> = Vec::new();
    let mut points = Vec::new();
    let mut any_normal = false;
    let mut all_normals = true;
    let mut any_texcoord = false;
    let mut budget = EAR_CLIP_BUDGET;

    for face in scan.faces.iter().filter(|f| !f.polyline && f.len >= 3) {
        let corners = scan
            .corners
            .get(face.first..face.first + face.len)
            .ok_or_else(missing)?;
        let mut ids = Vec::with_capacity(corners.len());
        points.clear();
        for c in corners {
            let id = match compact.get(c.v).copied().flatten() {
                Some(id) => id,
                None => {
                    let p = positions.get(c.v).copied().flatten().ok_or_else(missing)?;
                    let id = u32::try_from(mesh_positions.len()).map_err(|_| too_many())?;
                    mesh_positions.push(p);
                    if let Some(slot) = compact.get_mut(c.v) {
                        *slot = Some(id);
                    }
                    id
                }
            };
            ids.push(id);
            points.push(mesh_positions[id as usize]);
            any_normal |= c.vn.is_some();
            all_normals &= c.vn.is_some();
            any_texcoord |= c.vt.is_some();
        }
        for [a, b, c] in triangulate_within(&points, &mut budget) {
            pos_triangles.push([ids[a], ids[b], ids[c]]);
            corner_triangles.push([face.first + a, face.first + b, face.first + c]);
            tri_material.push(face.material);
        }
    }
    if pos_triangles.is_empty() {
        return Err(ObjError::Empty {
            path: path.to_owned(),
        });
    }
    let mesh_error = |source| ObjError::Mesh {
        path: path.to_owned(),
        source,
    };
    if !any_normal && !any_texcoord {
        return Mesh::with_computed_normals(mesh_positions, pos_triangles).map_err(mesh_error);
    }
    if let Some(&(_, line, index)) = corner_triangles
        .iter()
        .flatten()
        .filter_map(|&c| scan.corners.get(c)?.vt)
        .filter_map(|t| Some((scan.texcoords.get(t)?.0, scan.texcoords.get(t)?.1, t)))
        .filter(|(uv, _, _)| !(uv[0].is_finite() && uv[1].is_finite()))
        .collect::<Vec<_>>()
        .iter()
        .min_by_key(|(_, line, _)| *line)
    {
        return Err(ObjError::NonFinite {
            path: path.to_owned(),
            line,
            element: ObjElement::TexCoord,
            index: index + 1,
            value: format!("{:?}", scan.texcoords[index].0),
        });
    }

    // One vertex per distinct (position, normal, texture coordinate); corners without a
    // normal share their position's smooth normal.
    let smooth = if all_normals && any_normal {
        Vec::new()
    } else {
        smooth_normals(&mesh_positions, &pos_triangles)
    };
    let mut vertex_of: HashMap<(u32, Option<usize>, Option<usize>), u32> = HashMap::new();
    let mut vertex_positions = Vec::new();
    let mut vertex_normals = Vec::new();
    let mut vertex_uvs = Vec::new();
    let mut triangles = Vec::with_capacity(corner_triangles.len());
    for (tri, ptri) in corner_triangles.iter().zip(&pos_triangles) {
        let mut out = [0u32; 3];
        for ((slot, &corner), &pid) in out.iter_mut().zip(tri).zip(ptri) {
            let Corner { vn, vt, .. } = *scan.corners.get(corner).ok_or_else(missing)?;
            let key = (pid, vn, vt);
            *slot = match vertex_of.get(&key) {
                Some(&v) => v,
                None => {
                    let normal = match vn {
                        Some(n) => normals.get(n).copied().flatten().ok_or_else(missing)?,
                        None => smooth.get(pid as usize).copied().ok_or_else(missing)?,
                    };
                    let v = u32::try_from(vertex_positions.len()).map_err(|_| too_many())?;
                    vertex_positions.push(mesh_positions[pid as usize]);
                    vertex_normals.push(normal);
                    // OBJ's v runs up the image; texture row 0 is v = 0 here.
                    let uv = vt.and_then(|t| scan.texcoords.get(t)).map_or([0.0, 0.0], |t| t.0);
                    vertex_uvs.push(glam::Vec2::new(uv[0], 1.0 - uv[1]));
                    vertex_of.insert(key, v);
                    v
                }
            };
        }
        triangles.push(out);
    }
    let mesh = Mesh::new(vertex_positions, vertex_normals, triangles).map_err(mesh_error)?;
    if any_texcoord {
        mesh.with_uvs(vertex_uvs).map_err(mesh_error)
    } else {
        Ok(mesh)
    }
}

// ---------------------------------------------------------------------------------------
// Triangulation
// ---------------------------------------------------------------------------------------

/// Polygons larger than this are cut as a fan: ear clipping is quadratic.
const MAX_EAR_CLIP: usize = 10_000;

/// Polygons of at most this many vertices are ear-clipped outside the budget
/// ([`EAR_CLIP_BUDGET`]): their cost is bounded per face.
const SMALL_POLYGON: usize = 16;

/// The `n²` a file's larger polygons may spend on ear clipping together: a 9 999-vertex
/// star took 0.35 s, and a file of 200 of them, before the budget, did not load within
/// 60 s (0.86 s with it).
const EAR_CLIP_BUDGET: u64 = 100_000_000;

/// Splits a polygon into `n − 2` triangles of indices into `points`, keeping its winding.
#[cfg(test)]
fn triangulate(points: &[Vec3]) -> Vec<[usize; 3]> {
    let mut unlimited = u64::MAX;
    triangulate_within(points, &mut unlimited)
}

/// [`triangulate`], a polygon of more than [`SMALL_POLYGON`] vertices taking its `n²`
/// from `budget`, or cut as a fan when the budget has not that much left.
fn triangulate_within(points: &[Vec3], budget: &mut u64) -> Vec<[usize; 3]> {
    let n = points.len();
    if n < 3 {
        return Vec::new();
    }
    if n == 3 {
        return vec![[0, 1, 2]];
    }
    let ring: Vec<usize> = (0..n).collect();
    let cost = (n as u64).pow(2);
    let affordable = n <= SMALL_POLYGON || cost <= *budget;
    match project(points) {
        Some((flat, delta)) if n <= MAX_EAR_CLIP && affordable => {
            if n > SMALL_POLYGON {
                *budget -= cost;
            }
            ear_clip(&flat, delta)
        }
        _ => fan(&ring),
    }
}

/// Triangles `(r0, ri, ri+1)`.
fn fan(ring: &[usize]) -> Vec<[usize; 3]> {
    match ring.split_first() {
        Some((&first, rest)) => rest.windows(2).map(|w| [first, w[0], w[1]]).collect(),
        None => Vec::new(),
    }
}

/// The polygon in 2D coordinates of the plane through its Newell normal, oriented so that
/// the polygon's winding is counter-clockwise (positive area), and the rounding error of
/// its coordinates. `None` if degenerate.
fn project(points: &[Vec3]) -> Option<(Vec<DVec2>, f64)> {
    let origin = points.first()?.as_dvec3();
    let rel: Vec<DVec3> = points.iter().map(|p| p.as_dvec3() - origin).collect();
    let mut normal = DVec3::ZERO;
    let mut extent: f64 = 0.0;
    let mut magnitude: f64 = 0.0;
    for (i, (a, p)) in rel.iter().zip(points).enumerate() {
        let b = rel[(i + 1) % rel.len()];
        normal += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
        extent = extent.max(a.abs().max_element());
        magnitude = magnitude.max(f64::from(p.abs().max_element()));
    }
    let len = normal.length();
    if !len.is_finite() || len <= extent * extent * 1e-12 {
        return None;
    }
    let n = normal / len;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u); // u × v = n, so the winding about n is counter-clockwise in (u, v)
    let flat = rel.iter().map(|p| DVec2::new(p.dot(u), p.dot(v))).collect();
    // The input is f32: positions are only known to about this much.
    let delta = 4.0 * f64::from(f32::EPSILON) * magnitude.max(extent);
    Some((flat, delta))
}

/// Twice the signed area of the triangle `o a b`, and how far from zero it must be to
/// be trusted given coordinates known to within `delta`.
fn turn(o: DVec2, a: DVec2, b: DVec2, delta: f64) -> (f64, f64) {
    let (oa, ob) = (a - o, b - o);
    (oa.perp_dot(ob), delta * (oa.length() + ob.length()))
}

/// Ear clipping of a counter-clockwise polygon whose coordinates are known to within
/// `delta`.
///
/// Each round cuts the first ear found, trying in order: a convex corner whose triangle
/// has no other vertex inside or on it; one with none strictly inside; a collinear corner
/// (a zero-area cut). If there is none the rest is cut as a fan.
fn ear_clip(flat: &[DVec2], delta: f64) -> Vec<[usize; 3]> {
    let mut ring: Vec<usize> = (0..flat.len()).collect();
    let mut out = Vec::with_capacity(flat.len().saturating_sub(2));
    let mut start = 0;
    'clip: while ring.len() > 3 {
        let m = ring.len();
        for level in 0..3 {
            for step in 0..m {
                let i = (start + step) % m;
                if is_ear(flat, &ring, i, level, delta) {
                    out.push([ring[(i + m - 1) % m], ring[i], ring[(i + 1) % m]]);
                    ring.remove(i);
                    start = (i + ring.len() - 1) % ring.len();
                    continue 'clip;
                }
            }
        }
        out.extend(fan(&ring));
        return out;
    }
    out.push([ring[0], ring[1], ring[2]]);
    out
}

fn is_ear(flat: &[DVec2], ring: &[usize], i: usize, level: u8, delta: f64) -> bool {
    let m = ring.len();
    let (ip, inext) = ((i + m - 1) % m, (i + 1) % m);
    let (a, b, c) = (flat[ring[ip]], flat[ring[i]], flat[ring[inext]]);
    let (t, tol) = turn(b, c, a, delta);
    if level == 2 {
        return t.abs() <= tol;
    }
    if t <= tol {
        return false;
    }
    ring.iter().enumerate().all(|(j, &q)| {
        if j == i || j == ip || j == inext {
            return true;
        }
        let p = flat[q];
        if p == a || p == b || p == c {
            return true; // a repeated position, not an obstacle
        }
        let sides = [turn(a, b, p, delta), turn(b, c, p, delta), turn(c, a, p, delta)];
        let inside = if level == 0 {
            sides.iter().all(|&(d, tol)| d >= -tol)
        } else {
            sides.iter().all(|&(d, tol)| d > tol)
        };
        !inside
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn data(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/obj")
            .join(name)
    }

    fn parse(text: &str) -> Mesh {
        match parse_obj(text, "test.obj") {
            Ok(m) => m,
            Err(e) => panic!("unexpected error: {e}"),
        }
    }

    fn parse_err(text: &str) -> ObjError {
        match parse_obj(text, "models/x.obj") {
            Ok(m) => panic!("expected an error, got {} triangles", m.triangles().len()),
            Err(e) => e,
        }
    }

    /// The error names the file and, when given, the line as `file:line:`.
    fn assert_names(e: &ObjError, line: Option<usize>) {
        let msg = e.to_string();
        assert_eq!(e.line(), line, "{msg}");
        match line {
            Some(l) => assert!(msg.starts_with(&format!("models/x.obj:{l}: ")), "{msg}"),
            None => assert!(msg.starts_with("models/x.obj: "), "{msg}"),
        }
    }

    /// Unnormalized normal (twice the area) of a mesh triangle.
    fn tri_normal(m: &Mesh, t: [u32; 3]) -> Vec3 {
        let p = m.positions();
        let [a, b, c] = t.map(|i| p[i as usize]);
        (b - a).cross(c - a)
    }

    fn total_area(m: &Mesh) -> f32 {
        m.triangles()
            .iter()
            .map(|&t| tri_normal(m, t).length() / 2.0)
            .sum()
    }

    fn assert_unit_finite(m: &Mesh) {
        assert_eq!(m.normals().len(), m.positions().len());
        for n in m.normals() {
            assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-4, "{n}");
        }
    }

    // --- basic shapes and triangulation -------------------------------------------------

    #[test]
    fn a_triangle() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        assert_eq!(m.triangles(), &[[0, 1, 2]]);
        assert_eq!(m.positions(), &[Vec3::ZERO, Vec3::X, Vec3::Y]);
        assert_eq!(m.normals(), &[Vec3::Z; 3]);
        assert!(!m.normals_given());
    }

    #[test]
    fn a_quad_gives_two_triangles_with_its_winding() {
        let m = load_obj(data("quad.obj")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.triangles().len(), 2);
        assert_eq!(m.positions().len(), 4);
        assert!((total_area(&m) - 1.0).abs() < 1e-6);
        for &t in m.triangles() {
            assert!(tri_normal(&m, t).z > 0.0);
        }
        // Clockwise stays clockwise.
        let m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 4 3 2 1\n");
        assert_eq!(m.triangles().len(), 2);
        for &t in m.triangles() {
            assert!(tri_normal(&m, t).z < 0.0);
        }
        assert_eq!(m.normals(), &[Vec3::NEG_Z; 4]);
    }

    /// Large polygons share the file's ear-clipping budget; past it they are fans (the
    /// concave star's fan covers more than its area), small ones are clipped whatever
    /// is left.
    #[test]
    fn large_polygons_are_clipped_within_the_budget() {
        let star = |n: usize| -> Vec<Vec3> {
            (0..n)
                .map(|i| {
                    let r = if i % 2 == 0 { 3.0 } else { 1.0 };
                    let a = std::f32::consts::TAU * i as f32 / n as f32;
                    Vec3::new(r * a.cos(), r * a.sin(), 0.0)
                })
                .collect()
        };
        let area = |poly: &[Vec3], tris: &[[usize; 3]]| -> f32 {
            tris.iter()
                .map(|t| (poly[t[1]] - poly[t[0]]).cross(poly[t[2]] - poly[t[0]]).length() / 2.0)
                .sum()
        };
        let (big, small) = (star(100), star(14));
        let exact = shoelace(&big) / 2.0;
        let mut budget = 100 * 100 + 5;
        let clipped = triangulate_within(&big, &mut budget);
        assert_eq!((clipped.len(), budget), (98, 5));
        assert!((area(&big, &clipped) - exact).abs() < 1e-3 * exact);
        let fanned = triangulate_within(&big, &mut budget);
        assert_eq!((fanned.len(), budget), (98, 5));
        assert!(area(&big, &fanned) > 1.1 * exact);
        let small_exact = shoelace(&small) / 2.0;
        let tris = triangulate_within(&small, &mut budget);
        assert_eq!((tris.len(), budget), (12, 5));
        assert!((area(&small, &tris) - small_exact).abs() < 1e-3 * small_exact);
    }

    /// The L-shaped hexagon (area 3) in every rotation of its vertex list, in the z = 0
    /// plane and tilted in 3D: 4 triangles covering exactly its area, all wound as it is.
    #[test]
    fn concave_l_hexagon_is_ear_clipped() {
        let l = [
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(1.0, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
        ];
        let tilt = glam::Quat::from_euler(glam::EulerRot::XYZ, 0.7, -1.1, 0.3);
        for rot in 0..6 {
            for reversed in [false, true] {
                let mut poly: Vec<Vec3> = (0..6).map(|i| l[(i + rot) % 6]).collect();
                if reversed {
                    poly.reverse();
                }
                for q in [glam::Quat::IDENTITY, tilt] {
                    let pts: Vec<Vec3> = poly.iter().map(|&p| q * p + Vec3::splat(5.0)).collect();
                    let axis = q * if reversed { Vec3::NEG_Z } else { Vec3::Z };
                    let tris = triangulate(&pts);
                    assert_eq!(tris.len(), 4);
                    let mut area = 0.0;
                    for [a, b, c] in tris {
                        let n = (pts[b] - pts[a]).cross(pts[c] - pts[a]);
                        assert!(
                            n.dot(axis) > 1e-4,
                            "rotation {rot} reversed {reversed}: triangle {a} {b} {c} flipped"
                        );
                        area += n.length() / 2.0;
                    }
                    assert!((area - 3.0).abs() < 1e-4, "area {area}");
                }
            }
        }
        // And through the loader.
        let m = load_obj(data("l_hexagon.obj")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.triangles().len(), 4);
        assert!((total_area(&m) - 3.0).abs() < 1e-5);
        for &t in m.triangles() {
            assert!(tri_normal(&m, t).z > 0.0);
        }
        assert_eq!(m.normals(), &[Vec3::Z; 6]);
    }

    /// Twice the signed area of a polygon in the xy plane.
    fn shoelace(p: &[Vec3]) -> f32 {
        (0..p.len())
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % p.len()]);
                a.x * b.y - b.x * a.y
            })
            .sum()
    }

    #[test]
    fn comb_and_star_polygons_are_covered_exactly() {
        // A comb: a base with 5 teeth (many reflex corners).
        let mut comb = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(10.0, 0.0, 0.0)];
        for k in (0..5).rev() {
            let x = 2.0 * k as f32;
            comb.push(Vec3::new(x + 2.0, 3.0, 0.0));
            comb.push(Vec3::new(x + 1.0, 3.0, 0.0));
            comb.push(Vec3::new(x + 1.0, 1.0, 0.0));
            if k > 0 {
                comb.push(Vec3::new(x, 1.0, 0.0));
            }
        }
        comb.push(Vec3::new(0.0, 3.0, 0.0));
        // A 7-pointed star.
        let star: Vec<Vec3> = (0..14)
            .map(|i| {
                let r = if i % 2 == 0 { 3.0 } else { 1.0 };
                let a = std::f32::consts::PI * i as f32 / 7.0;
                Vec3::new(r * a.cos(), r * a.sin(), 0.0)
            })
            .collect();
        for poly in [comb, star] {
            let expected = shoelace(&poly) / 2.0;
            assert!(expected > 0.0);
            let tris = triangulate(&poly);
            assert_eq!(tris.len(), poly.len() - 2);
            let mut area = 0.0;
            for [a, b, c] in tris {
                let n = (poly[b] - poly[a]).cross(poly[c] - poly[a]);
                assert!(n.z > 0.0);
                area += n.z / 2.0;
            }
            assert!((area - expected).abs() < 1e-3, "{area} vs {expected}");
        }
    }

    #[test]
    fn degenerate_and_self_intersecting_polygons_fall_back_to_a_fan() {
        // Collinear: zero Newell normal.
        let line: Vec<Vec3> = (0..5).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
        assert_eq!(triangulate(&line), vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        // A bow tie and a pentagram: n − 2 triangles, whatever they are, and no panic.
        let bow = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ];
        assert_eq!(triangulate(&bow).len(), 2);
        let pentagram: Vec<Vec3> = (0..5)
            .map(|i| {
                let a = 4.0 * std::f32::consts::PI * i as f32 / 5.0;
                Vec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        assert_eq!(triangulate(&pentagram).len(), 3);
        // Repeated vertices and a collinear corner on an edge.
        let square_with_midpoint = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ];
        let tris = triangulate(&square_with_midpoint);
        assert_eq!(tris.len(), 4);
        let area: f32 = tris
            .iter()
            .map(|&[a, b, c]| {
                let p = &square_with_midpoint;
                (p[b] - p[a]).cross(p[c] - p[a]).z / 2.0
            })
            .sum();
        assert!((area - 4.0).abs() < 1e-5);
        // Through the loader, a self-intersecting face still loads.
        let m = parse("v 0 0 0\nv 2 2 0\nv 2 0 0\nv 0 2 0\nf 1 2 3 4\n");
        assert_eq!(m.triangles().len(), 2);
        assert_unit_finite(&m);
    }

    // --- normals ------------------------------------------------------------------------

    #[test]
    fn normals_given_by_the_file_are_kept_and_split_vertices() {
        let m = load_obj(data("cube_flat_normals.obj")).unwrap_or_else(|e| panic!("{e}"));
        assert!(m.normals_given());
        assert_eq!(m.triangles().len(), 12);
        assert_eq!(m.positions().len(), 24);
        for &t in m.triangles() {
            let n = tri_normal(&m, t).normalize();
            for i in t {
                assert!((m.normals()[i as usize] - n).length() < 1e-6);
            }
        }
        // Given normals are renormalized, and shared (position, normal) pairs are one vertex.
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 2\nf 1//1 2//1 3//1\nf 2//1 4//1 3//1\n");
        assert!(m.normals_given());
        assert_eq!(m.positions().len(), 4);
        assert_eq!(m.normals(), &[Vec3::Z; 4]);
    }

    #[test]
    fn normals_are_computed_when_the_file_has_none() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
        let m = parse(text);
        assert!(!m.normals_given());
        assert_eq!(m.positions().len(), 4);
        assert_eq!(
            m.normals(),
            smooth_normals(m.positions(), m.triangles()).as_slice()
        );
        let n0 = m.normals()[0];
        assert!((n0 - Vec3::splat(-1.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn texture_seams_do_not_split_computed_normals() {
        // Two triangles folded along the edge 1–3, each with its own texture coordinates:
        // the vertices split (each keeps its coordinate), the computed normals do not.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 1\n\
                    vt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0\nvt 0.5 1\nvt 0 0.5\n\
                    f 1/1 2/2 3/3\nf 1/4 3/5 4/6\n";
        let m = parse(text);
        assert_eq!(m.positions().len(), 6, "one vertex per (position, coordinate)");
        let uvs = m.uvs().expect("the coordinates are kept");
        // v is turned to run down the image.
        assert_eq!(uvs[0].to_array(), [0.0, 1.0]);
        assert_eq!(uvs[3].to_array(), [0.5, 1.0]);
        let (f1, f2) = (tri_normal(&m, m.triangles()[0]), tri_normal(&m, m.triangles()[1]));
        // The shared vertices' normal is the average of both faces, on both sides.
        let t = m.triangles();
        for (a, b) in [(t[0][0], t[1][0]), (t[0][2], t[1][1])] {
            assert_eq!(m.positions()[a as usize], m.positions()[b as usize]);
            assert_eq!(m.normals()[a as usize], m.normals()[b as usize]);
            assert!((m.normals()[a as usize] - (f1 + f2).normalize()).length() < 1e-6);
        }
    }

    #[test]
    fn texture_coordinates_that_are_not_finite_are_errors_naming_their_line() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt nan 0\nvt 0 1\nf 1/1 2/2 3/3\n";
        let e = parse_err(text);
        assert_names(&e, Some(5));
        // Far outside [0, 1] is fine (u wraps, v clamps); out-of-range vt indices are
        // errors naming the face line.
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 1e6 -7\nvt 0 0\nvt 1 1\nf 1/1 2/2 3/3\n");
        assert_eq!(m.uvs().unwrap()[0].to_array(), [1e6, 8.0]);
        let e = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/9\n");
        assert_names(&e, Some(5));
    }

    #[test]
    fn computed_normals_are_welded_across_objects_and_groups() {
        let m = load_obj(data("cube_groups.obj")).unwrap_or_else(|e| panic!("{e}"));
        assert!(!m.normals_given());
        assert_eq!(m.positions().len(), 8);
        assert_eq!(m.triangles().len(), 12);
        for (p, n) in m.positions().iter().zip(m.normals()) {
            assert!(n.dot(p.normalize()) > 0.5, "{p} {n}");
        }
        for &t in m.triangles() {
            let p = m.positions();
            let c = (p[t[0] as usize] + p[t[1] as usize] + p[t[2] as usize]) / 3.0;
            assert!(tri_normal(&m, t).dot(c) > 0.0, "triangle {t:?} faces inwards");
        }
    }

    #[test]
    fn missing_normals_are_filled_from_smooth_position_normals() {
        // Face 1 gives a (deliberately odd) normal; face 2, sharing the edge 1–3, gives none.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 1\nvn 1 0 0\n\
                    f 1//1 2//1 3//1\nf 1 3 4\n";
        let m = parse(text);
        assert!(m.normals_given());
        // Vertices: (1,n) (2,n) (3,n) from face 1; (1,-) (3,-) (4,-) from face 2.
        assert_eq!(m.positions().len(), 6);
        let positions = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(-1.0, 0.0, 1.0)];
        let smooth = smooth_normals(&positions, &[[0, 1, 2], [0, 2, 3]]);
        for (p, n) in m.positions().iter().zip(m.normals()) {
            let k = positions.iter().position(|q| q == p).unwrap();
            let from_file = *n == Vec3::X;
            assert!(from_file || (*n - smooth[k]).length() < 1e-6, "{p} {n}");
        }
        assert_eq!(m.normals().iter().filter(|&&n| n == Vec3::X).count(), 3);
    }

    #[test]
    fn negative_indices_are_relative() {
        let a = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n");
        let b = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf -3//-1 -2//-1 -1//-1\n");
        assert_eq!(a, b);
        // Relative to the vertices defined so far, not to the whole file.
        let c = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n");
        assert_eq!(c.triangles().len(), 2);
        assert_eq!(c.positions().len(), 6);
        let e = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 -2 -1\n");
        assert!(matches!(
            e,
            ObjError::IndexOutOfRange {
                line: 4,
                index: -4,
                count: 3,
                element: ObjElement::Vertex,
                ..
            }
        ));
        assert_names(&e, Some(4));
        assert!(e.to_string().contains("vertex -4 (relative)"), "{e}");
    }

    #[test]
    fn polylines_points_comments_and_unknown_lines_are_skipped() {
        let text = "\u{feff}# comment\r\nmtllib a b.mtl\r\no thing\r\ns 1\r\nvp 1 2\r\n\
                    v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nl 1 2 3\r\nl 1 2\r\np 1\r\nf 1 2 3\r\n";
        let m = parse(text);
        assert_eq!(m.triangles().len(), 1);
        let e = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n");
        assert!(matches!(e, ObjError::Empty { .. }));
        assert_eq!(e.to_string(), "models/x.obj: no faces");
    }

    // --- bad input ----------------------------------------------------------------------

    #[test]
    fn missing_file_is_an_io_error_naming_it() {
        let path = data("no such file.obj");
        let e = load_obj(&path).unwrap_err();
        assert!(matches!(e, ObjError::Io { .. }));
        assert!(e.to_string().contains("no such file.obj"), "{e}");
        assert_eq!(e.line(), None);
        // A directory is not a file either.
        assert!(matches!(load_obj(data("")), Err(ObjError::Io { .. })));
    }

    #[test]
    fn empty_files_and_files_without_faces() {
        for text in [
            "",
            "\n\n",
            "# nothing\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
            "vn 0 0 1\n",
        ] {
            let e = parse_err(text);
            assert!(matches!(e, ObjError::Empty { .. }), "{e}");
            assert_names(&e, None);
        }
    }

    #[test]
    fn malformed_lines_are_parse_errors_with_their_line() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let cases: &[(&str, usize, &str)] = &[
            ("v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", 2, "\"x\""),
            ("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", 2, "found 2"),
            ("v 0 0 0 1 2\n", 1, "found 5"),
            ("v 0 0 0 0\n", 1, "w = 0"),
            ("v 0 0 0\nv 1 0 0 0.5 0.5 0.5\n", 2, "colour"),
            (
                "v 0 0 0 1 1 1\nv 1 0 0\n",
                2,
                "vertex 2 lacks a colour (r g b) but vertex 1 (line 1) has one",
            ),
            (
                "v 0 0 0\nv 1 0 0 1 1 1\n",
                2,
                "vertex 2 has a colour (r g b) but vertex 1 (line 1) has none",
            ),
            ("v 0 0 0\nv 1 0 0 1 1 zz\n", 2, "\"zz\""),
            ("vn 0 0\n", 1, "found 2"),
            ("vn 0 0 1 1\n", 1, "found 4"),
            ("vn 0 0 y\n", 1, "\"y\""),
            ("vt 0.5\n", 1, "found 1"),
            (&format!("{tri}f 1 2 0\n"), 4, "index 0"),
            (&format!("{tri}f 1 2 a\n"), 4, "\"a\""),
            (&format!("{tri}f 1 2 3.0\n"), 4, "\"3.0\""),
            (
                &format!("{tri}f 1 2 99999999999999999999\n"),
                4,
                "far beyond any element",
            ),
            (&format!("{tri}f 1 2\n"), 4, "at least 3"),
            (&format!("{tri}f\n"), 4, "found 0"),
            (&format!("{tri}f 1/1/1/1 2 3\n"), 4, "more than 3 parts"),
            (&format!("{tri}f /1/ 2 3\n"), 4, "no vertex index"),
            (
                &format!("{tri}vt 0 0\nf 1/0 2/1 3/1\n"),
                5,
                "texture coordinate index 0",
            ),
            (&format!("{tri}vn 0 0 1\nf 1//0 2//1 3//1\n"), 5, "normal index 0"),
            (&format!("{tri}usemtl\nf 1 2 3\n"), 4, "material name"),
        ];
        for &(text, line, needle) in cases {
            let e = parse_err(text);
            assert!(matches!(e, ObjError::Parse { .. }), "{text:?}: {e}");
            assert_names(&e, Some(line));
            assert!(e.to_string().contains(needle), "{text:?}: {e}");
        }
    }

    #[test]
    fn out_of_range_indices_name_the_face_line() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let e = parse_err(&format!("{tri}\n# gap\nf 1 2 4\n"));
        assert!(matches!(
            e,
            ObjError::IndexOutOfRange {
                line: 6,
                index: 4,
                count: 3,
                element: ObjElement::Vertex,
                ..
            }
        ));
        assert_eq!(
            e.to_string(),
            "models/x.obj:6: face refers to vertex 4, but only 3 vertices are defined before this line"
        );
        // A vertex defined only after the face.
        let e = parse_err("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n");
        assert!(
            matches!(
                e,
                ObjError::IndexOutOfRange {
                    line: 3,
                    count: 2,
                    ..
                }
            ),
            "{e}"
        );
        // Normals and texture coordinates, including indices that would overflow tobj.
        let cases = [
            (
                format!("{tri}vn 0 0 1\nf 1//1 2//2 3//1\n"),
                ObjElement::Normal,
                2i64,
            ),
            (format!("{tri}f 1//1 2//1 3//1\n"), ObjElement::Normal, 1),
            (format!("{tri}vt 0 0\nf 1/2 2/1 3/1\n"), ObjElement::TexCoord, 2),
            (format!("{tri}f 1/1 2/1 3/1\n"), ObjElement::TexCoord, 1),
            (
                format!("{tri}vt 0 0\nf 1/9223372036854775807 2/1 3/1\n"),
                ObjElement::TexCoord,
                i64::MAX,
            ),
            (
                format!("{tri}vn 0 0 1\nf 1//-1000 2//1 3//1\n"),
                ObjElement::Normal,
                -1000,
            ),
            (
                format!("{tri}f 1 2 -9223372036854775808\n"),
                ObjElement::Vertex,
                i64::MIN,
            ),
        ];
        for (text, element, index) in cases {
            let e = parse_err(&text);
            match &e {
                ObjError::IndexOutOfRange {
                    element: el,
                    index: i,
                    ..
                } => {
                    assert_eq!((*el, *i), (element, index), "{e}")
                }
                _ => panic!("{text:?}: {e}"),
            }
            assert!(e.line().is_some());
            assert_names(&e, e.line());
        }
    }

    #[test]
    fn non_finite_coordinates_name_the_vertex_and_its_line() {
        let e = load_obj(data("nan_vertex.obj")).unwrap_err();
        assert!(matches!(
            e,
            ObjError::NonFinite {
                line: 4,
                index: 3,
                element: ObjElement::Vertex,
                ..
            }
        ));
        let msg = e.to_string();
        assert!(
            msg.ends_with("nan_vertex.obj:4: vertex 3 has a non-finite coordinate \"nan\""),
            "{msg}"
        );

        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nv 1 1 0\nv 2 inf 0\nf 1 2 7\n";
        let e = parse_err(text);
        assert_eq!(
            e.to_string(),
            "models/x.obj:7: vertex 7 has a non-finite coordinate \"inf\""
        );
        let e = parse_err("v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n");
        assert!(
            matches!(e, ObjError::NonFinite { line: 2, index: 2, ref value, .. } if value == "1e39"),
            "{e}"
        );
        // Finite numbers that overflow when divided by w.
        let e = parse_err("v 0 0 0\nv 1e30 0 0 1e-30\nv 0 1 0\nf 1 2 3\n");
        assert!(
            matches!(
                e,
                ObjError::NonFinite {
                    line: 2,
                    index: 2,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("division by w"), "{e}");
        // Normals too.
        let e = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn NaN 0 1\nf 1//1 2//2 3//1\n");
        assert!(
            matches!(
                e,
                ObjError::NonFinite {
                    line: 5,
                    index: 2,
                    element: ObjElement::Normal,
                    ..
                }
            ),
            "{e}"
        );
        assert_names(&e, Some(5));
        // The earliest line wins.
        let e = parse_err("vn nan 0 1\nv 0 0 0\nv 1 0 0\nv 0 1 -inf\nf 1//1 2//1 3//1\n");
        assert!(
            matches!(
                e,
                ObjError::NonFinite {
                    line: 1,
                    element: ObjElement::Normal,
                    ..
                }
            ),
            "{e}"
        );
        // A non-finite vertex no face uses does not matter.
        let m = parse("v nan nan nan\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 2 3 4\n");
        assert_eq!(m.positions().len(), 3);
    }

    #[test]
    fn binary_garbage_is_rejected_without_panicking() {
        let path = std::env::temp_dir().join(format!("phong_raster_obj_garbage_{}.obj", std::process::id()));
        let mut bytes = b"v 0 0 0\nv 1 0 0\n".to_vec();
        bytes.extend((0u32..512).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8));
        std::fs::write(&path, &bytes).unwrap();
        let result = load_obj(&path);
        let _ = std::fs::remove_file(&path);
        let e = result.unwrap_err();
        assert!(matches!(e, ObjError::Parse { line, .. } if line >= 3), "{e}");
        assert!(e.to_string().contains("not UTF-8"), "{e}");
        assert!(e.to_string().contains("phong_raster_obj_garbage_"), "{e}");
        // Control characters and NULs that happen to be valid UTF-8 are just unknown lines.
        let e = parse_err("\0\u{1}\u{7f}\nELF\u{2}\u{1}\u{1}\0\0\n\u{fffd}\u{fffd}\n");
        assert!(matches!(e, ObjError::Empty { .. }), "{e}");
    }

    /// Random single-byte edits of a valid file: each gives a mesh or an error, never a
    /// panic, and every error that points at a line points at a real one.
    #[test]
    fn mutated_files_never_panic() {
        let base = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 1\nvn 0 0 1\n\
                    g a\nf 1/1/1 2/2/1 3/1/1 4/2/1\nf -4//1 -2//1 -1//1\nusemtl m\nf 1 2 4\n";
        let alphabet = b"0123456789-+/ .\nvnftl#eaxi";
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let lines = base.lines().count() + 1;
        for _ in 0..3000 {
            let mut bytes = base.as_bytes().to_vec();
            for _ in 0..1 + next() % 3 {
                let at = (next() % bytes.len() as u64) as usize;
                let c = alphabet[(next() % alphabet.len() as u64) as usize];
                match next() % 3 {
                    0 => bytes[at] = c,
                    1 => bytes.insert(at, c),
                    _ => {
                        bytes.remove(at);
                    }
                }
            }
            let Ok(text) = std::str::from_utf8(&bytes) else {
                continue;
            };
            match parse_obj(text, "m.obj") {
                Ok(m) => assert_unit_finite(&m),
                Err(e) => {
                    assert!(e.to_string().starts_with("m.obj"));
                    assert!(
                        !matches!(e, ObjError::Load { .. } | ObjError::Mesh { .. }),
                        "{text:?}: {e}"
                    );
                    if let Some(l) = e.line() {
                        assert!(l >= 1 && l <= lines, "{text:?}: {e}");
                    }
                }
            }
        }
    }

    // --- the shared real-world models --------------------------------------------------

    #[test]
    fn shared_models_load() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
        let Ok(entries) = std::fs::read_dir(&dir) else {
            println!("note: {} not found, skipping the shared models", dir.display());
            return;
        };
        let mut paths: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("obj")))
            .collect();
        paths.sort();
        for path in paths {
            let m = load_obj(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(!m.triangles().is_empty() && !m.positions().is_empty());
            assert_unit_finite(&m);
            // Independent count: a face of n corners gives n − 2 triangles.
            let text = std::fs::read_to_string(&path).unwrap();
            let expected: usize = text
                .lines()
                .filter_map(|l| l.strip_prefix("f "))
                .map(|l| l.split_whitespace().count() - 2)
                .sum();
            assert_eq!(m.triangles().len(), expected, "{}", path.display());
            println!(
                "{}: {} vertices, {} triangles, normals {}",
                path.file_name().unwrap_or_default().to_string_lossy(),
                m.positions().len(),
                m.triangles().len(),
                if m.normals_given() { "given" } else { "computed" }
            );
        }
    }
}
