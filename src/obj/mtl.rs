//! Wavefront MTL material libraries, mapped onto the Phong model: [`parse_mtl`] and
//! [`mtl_to_phong`] (re-exported by [`crate::obj`], where their documentation is).

use super::{ObjError, ObjWarning};
use crate::optics::Material;
use glam::Vec3;

/// One material of a library.
#[derive(Debug, Clone, PartialEq)]
pub struct MtlMaterial {
    /// Its `newmtl` name.
    pub name: String,
    /// The line of its `newmtl`.
    pub line: usize,
    /// The material mapped onto the Phong model ([`mtl_to_phong`]).
    pub material: Material,
    /// Its colour texture (`map_Kd`), if it names one (the last, if several).
    pub texture: Option<MapKd>,
}

/// A `map_Kd` statement: the texture that gives `C_s` (times `Kd`) per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct MapKd {
    /// The file as the statement names it (its last word; options such as `-s` are
    /// ignored).
    pub file: String,
    /// The file relative to the library's folder.
    pub path: std::path::PathBuf,
    /// The statement's line.
    pub line: usize,
}

/// A parsed MTL file: its materials in file order, and what was questionable.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MtlLibrary {
    /// The materials, in the order of their `newmtl` (a name given twice is kept once,
    /// the first time, with a warning).
    pub materials: Vec<MtlMaterial>,
    /// Statements that were skipped, with their lines.
    pub warnings: Vec<ObjWarning>,
    /// The library's name as messages give it (the `name` it was parsed with).
    pub name: String,
}

impl MtlLibrary {
    /// The material called `name`.
    pub fn get(&self, name: &str) -> Option<&MtlMaterial> {
        self.materials.iter().find(|m| m.name == name)
    }
}

/// What an MTL material states, before it is mapped.
#[derive(Debug, Clone, Copy, Default)]
struct Statements {
    ka: Option<Vec3>,
    kd: Option<Vec3>,
    ks: Option<Vec3>,
    ns: Option<f32>,
    illum: Option<u32>,
}

/// The Phong material of an MTL material's statements.
///
/// The Phong model here has one surface colour `C_s` for the ambient and diffuse terms
/// and a specular colour `C_spec`, each with a coefficient ([`Material`]). An MTL
/// material has three colours. They are mapped so that the diffuse and the specular
/// terms are exactly the file's:
///
/// | MTL | Phong |
/// |---|---|
/// | `Kd` | `color = Kd / max(Kd)`, `kd = max(Kd)`: `color·kd = Kd` |
/// | `Ks` | `specular = Ks / max(Ks)`, `ks = max(Ks)`: `specular·ks = Ks` |
/// | `Ka` | `ka = max(Ka)`: the ambient term takes `Kd`'s hue at `Ka`'s brightest channel |
/// | `Ns` | `shininess = Ns` |
/// | `illum 0` or `illum 1` | `ks = 0` (the format's "no highlights") |
///
/// A statement a material lacks keeps the default material's term (the lecture's: `Kd`
/// absent is cyan with `kd = 0.6`, `Ka` absent is `ka = 0.4`, `Ks` absent is white with
/// `ks = 0.7`, `Ns` absent is 4). A black `Kd` keeps `kd = 0` and takes its colour from
/// `Ka` (so the ambient term still shows it).
///
/// ```
/// use phong_raster::glam::Vec3;
/// use phong_raster::obj::mtl_to_phong;
/// let m = mtl_to_phong(Some(Vec3::splat(0.1)), Some(Vec3::new(0.8, 0.4, 0.0)), Some(Vec3::splat(0.5)), Some(32.0), None);
/// assert_eq!((m.color, m.kd), (Vec3::new(1.0, 0.5, 0.0), 0.8));
/// assert_eq!((m.specular, m.ks, m.ka, m.shininess), (Vec3::ONE, 0.5, 0.1, 32.0));
/// ```
pub fn mtl_to_phong(
    ka: Option<Vec3>,
    kd: Option<Vec3>,
    ks: Option<Vec3>,
    ns: Option<f32>,
    illum: Option<u32>,
) -> Material {
    let d = Material::default();
    let split = |c: Vec3| {
        let m = c.max_element();
        (m > 0.0).then(|| (c / m, m))
    };
    let (color, kd_coef) = match kd {
        None => (d.color, d.kd),
        Some(kd) => match (split(kd), ka.and_then(split)) {
            (Some((color, k)), _) => (color, k),
            (None, Some((color, _))) => (color, 0.0),
            (None, None) => (Vec3::ZERO, 0.0),
        },
    };
    let (specular, mut ks_coef) = match ks {
        None => (d.specular, d.ks),
        Some(ks) => split(ks).unwrap_or((Vec3::ONE, 0.0)),
    };
    if matches!(illum, Some(0 | 1)) {
        ks_coef = 0.0;
    }
    Material {
        color,
        ka: ka.map_or(d.ka, |c| c.max_element()),
        kd: kd_coef,
        ks: ks_coef,
        shininess: ns.unwrap_or(d.shininess),
        specular,
    }
}

/// Statements of the format that are skipped without a warning: they are valid MTL,
/// but nothing this renderer draws.
fn known_but_skipped(keyword: &str) -> bool {
    keyword.starts_with("map_")
        || matches!(
            keyword,
            "d" | "Tr"
                | "Tf"
                | "Ni"
                | "Ke"
                | "sharpness"
                | "bump"
                | "disp"
                | "decal"
                | "refl"
                | "norm"
                | "Pr"
                | "Pm"
                | "Ps"
                | "Pc"
                | "Pcr"
                | "aniso"
                | "anisor"
        )
}

/// Parses the MTL text `text`; `name` stands for the file in errors and warnings.
///
/// Read are `newmtl`, `Ka`, `Kd`, `Ks`, `Ns` and `illum` ([`mtl_to_phong`]); the rest of
/// the format (textures, transparency, refraction, emission, the PBR extension) cannot be
/// drawn by this renderer and is skipped without a word, and a statement the format does
/// not know is a warning (once per keyword), as are `Ka spectral`/`xyz` colours, a
/// statement before any `newmtl` and a material defined twice (the first is used). A
/// malformed line (a number that does not parse, a negative or non-finite value, a wrong
/// number of fields, `illum` outside 0..=10, `newmtl` without a name) is an
/// [`ObjError::Parse`] naming `file:line`. `#` starts a comment.
///
/// ```
/// use phong_raster::obj::parse_mtl;
/// let lib = parse_mtl("newmtl red\nKd 0.8 0 0\nNs 32\n", "m.mtl").unwrap();
/// assert_eq!(lib.get("red").unwrap().material.kd, 0.8);
/// let e = parse_mtl("newmtl red\nKd 0.8 zero 0\n", "m.mtl").unwrap_err();
/// assert_eq!(e.to_string(), "m.mtl:2: cannot read \"zero\" as a number in Kd (expected Kd r g b, each a number >= 0)");
/// ```
pub fn parse_mtl(text: &str, name: &str) -> Result<MtlLibrary, ObjError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let err = |line: usize, message: String| ObjError::Parse {
        path: name.to_owned(),
        line,
        message,
    };
    let mut lib = MtlLibrary {
        name: name.to_owned(),
        ..MtlLibrary::default()
    };
    // The material being read: its name, line, statements, and whether it is a repeat.
    let mut current: Option<(String, usize, Statements, bool)> = None;
    let mut texture: Option<MapKd> = None;
    let mut warned_keywords: Vec<String> = Vec::new();
    let finish =
        |lib: &mut MtlLibrary, current: Option<(String, usize, Statements, bool)>, texture: Option<MapKd>| {
            if let Some((mat_name, line, st, repeat)) = current {
                if !repeat {
                    lib.materials.push(MtlMaterial {
                        name: mat_name,
                        line,
                        material: mtl_to_phong(st.ka, st.kd, st.ks, st.ns, st.illum),
                        texture,
                    });
                }
            }
        };
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or_default();
        let mut words = content.split_whitespace();
        let Some(keyword) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        if keyword == "newmtl" {
            let mat_name = content
                .trim_start()
                .strip_prefix("newmtl")
                .unwrap_or_default()
                .trim();
            if mat_name.is_empty() {
                return Err(err(line, "newmtl needs a material name".into()));
            }
            finish(&mut lib, current.take(), texture.take());
            let first = lib.materials.iter().find(|m| m.name == mat_name).map(|m| m.line);
            if let Some(first) = first {
                lib.warnings.push(ObjWarning {
                    path: name.to_owned(),
                    line: Some(line),
                    message: format!(
                        "material {mat_name:?} is defined again (first on line {first}); the first definition is used"
                    ),
                });
            }
            current = Some((mat_name.to_owned(), line, Statements::default(), first.is_some()));
            continue;
        }
        if keyword == "map_Kd" {
            match (current.is_some(), rest.last()) {
                (true, Some(file)) => {
                    let dir = std::path::Path::new(name)
                        .parent()
                        .unwrap_or(std::path::Path::new(""));
                    texture = Some(MapKd {
                        file: (*file).to_owned(),
                        path: dir.join(file),
                        line,
                    });
                }
                (false, _) => lib.warnings.push(ObjWarning {
                    path: name.to_owned(),
                    line: Some(line),
                    message: "map_Kd before any newmtl is skipped".to_owned(),
                }),
                (true, None) => return Err(err(line, "map_Kd needs a file name".into())),
            }
            continue;
        }
        let is_colour = matches!(keyword, "Ka" | "Kd" | "Ks");
        let is_known = is_colour || matches!(keyword, "Ns" | "illum");
        if !is_known {
            // The other valid statements this renderer does not draw pass silently.
            if !known_but_skipped(keyword) && !warned_keywords.iter().any(|k| k == keyword) {
                warned_keywords.push(keyword.to_owned());
                let message = format!("unknown statement {keyword:?} skipped (and any later ones)");
                lib.warnings.push(ObjWarning {
                    path: name.to_owned(),
                    line: Some(line),
                    message,
                });
            }
            continue;
        }
        let Some((_, _, st, _)) = current.as_mut() else {
            lib.warnings.push(ObjWarning {
                path: name.to_owned(),
                line: Some(line),
                message: format!("{keyword} before any newmtl is skipped"),
            });
            continue;
        };
        let number = |s: &str, what: &str| -> Result<f32, ObjError> {
            match s.parse::<f32>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
                Ok(v) => Err(err(
                    line,
                    format!("{keyword} must be a finite number >= 0, got {v} (expected {what})"),
                )),
                Err(_) => Err(err(
                    line,
                    format!("cannot read {s:?} as a number in {keyword} (expected {what})"),
                )),
            }
        };
        if is_colour {
            let what = format!("{keyword} r g b, each a number >= 0");
            if matches!(rest.first(), Some(&"spectral") | Some(&"xyz")) {
                lib.warnings.push(ObjWarning {
                    path: name.to_owned(),
                    line: Some(line),
                    message: format!(
                        "{keyword} {} is not supported; the default material's term is used",
                        rest[0]
                    ),
                });
                continue;
            }
            let c = match rest.as_slice() {
                [v] => Vec3::splat(number(v, &what)?),
                [r, g, b] => Vec3::new(number(r, &what)?, number(g, &what)?, number(b, &what)?),
                _ => {
                    return Err(err(
                        line,
                        format!(
                            "{keyword} needs 1 or 3 numbers, found {} (expected {what})",
                            rest.len()
                        ),
                    ))
                }
            };
            match keyword {
                "Ka" => st.ka = Some(c),
                "Kd" => st.kd = Some(c),
                _ => st.ks = Some(c),
            }
        } else if keyword == "Ns" {
            let what = "Ns n, a number >= 0";
            match rest.as_slice() {
                [v] => st.ns = Some(number(v, what)?),
                _ => {
                    return Err(err(
                        line,
                        format!("Ns needs 1 number, found {} (expected {what})", rest.len()),
                    ))
                }
            }
        } else {
            match rest.as_slice() {
                [v] => match v.parse::<u32>() {
                    Ok(n) if n <= 10 => st.illum = Some(n),
                    _ => {
                        return Err(err(
                            line,
                            format!("illum must be a whole number from 0 to 10, got {v:?}"),
                        ))
                    }
                },
                _ => {
                    return Err(err(
                        line,
                        format!(
                            "illum needs 1 whole number from 0 to 10, found {} fields",
                            rest.len()
                        ),
                    ))
                }
            }
        }
    }
    finish(&mut lib, current, texture);
    Ok(lib)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse_mtl(text, "lib/m.mtl").unwrap_err().to_string()
    }

    #[test]
    fn colours_map_onto_the_phong_terms() {
        let lib = parse_mtl(
            "# a comment\nnewmtl a\nKa 0.2 0.1 0.1\nKd 0.5 0.25 0\nKs 0.3 0.3 0.6\nNs 96 # trailing\nillum 2\n\
             newmtl b\nKd 0.4\n",
            "m.mtl",
        )
        .unwrap();
        assert!(lib.warnings.is_empty(), "{:?}", lib.warnings);
        let a = lib.get("a").unwrap();
        assert_eq!(a.line, 2);
        let m = a.material;
        assert_eq!(m.color * m.kd, Vec3::new(0.5, 0.25, 0.0));
        assert_eq!(m.specular * m.ks, Vec3::new(0.3, 0.3, 0.6));
        assert_eq!((m.ka, m.shininess), (0.2, 96.0));
        let b = lib.get("b").unwrap().material;
        assert_eq!((b.color, b.kd), (Vec3::ONE, 0.4));
        let d = Material::default();
        assert_eq!(
            (b.ka, b.ks, b.specular, b.shininess),
            (d.ka, d.ks, d.specular, d.shininess)
        );
        assert!(m.validate().is_ok() && b.validate().is_ok());
    }

    #[test]
    fn no_highlights_black_diffuse_and_absent_statements() {
        let lib = parse_mtl("newmtl m\nKd 1 0 0\nKs 1 1 1\nillum 1\nnewmtl e\n", "m.mtl").unwrap();
        assert_eq!(lib.get("m").unwrap().material.ks, 0.0);
        assert_eq!(lib.get("e").unwrap().material, Material::default());
        let black = mtl_to_phong(
            Some(Vec3::new(0.0, 0.5, 0.0)),
            Some(Vec3::ZERO),
            Some(Vec3::ZERO),
            None,
            None,
        );
        assert_eq!(
            (black.color, black.kd, black.ka, black.ks),
            (Vec3::Y, 0.0, 0.5, 0.0)
        );
        let none = mtl_to_phong(None, Some(Vec3::ZERO), None, None, None);
        assert_eq!((none.color, none.kd), (Vec3::ZERO, 0.0));
    }

    #[test]
    fn skipped_and_unknown_statements() {
        let lib = parse_mtl(
            "Kd 1 1 1\nnewmtl m\nmap_Kd tex.png\nd 0.5\nTr 0.5\nNi 1.5\nKe 0 0 0\nfoo 1\nfoo 2\nKa spectral x.rfl\n\
             newmtl m\nKd 0 0 1\n",
            "m.mtl",
        )
        .unwrap();
        let w: Vec<String> = lib.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(
            w,
            [
                "m.mtl:1: Kd before any newmtl is skipped",
                "m.mtl:8: unknown statement \"foo\" skipped (and any later ones)",
                "m.mtl:10: Ka spectral is not supported; the default material's term is used",
                "m.mtl:11: material \"m\" is defined again (first on line 2); the first definition is used",
            ]
        );
        assert_eq!(lib.materials.len(), 1);
        assert_eq!(lib.get("m").unwrap().material, Material::default());
    }

    #[test]
    fn malformed_lines_name_file_and_line() {
        let cases = [
            ("newmtl\n", "lib/m.mtl:1: newmtl needs a material name"),
            (
                "newmtl a\n\nKd 1 1\n",
                "lib/m.mtl:3: Kd needs 1 or 3 numbers, found 2",
            ),
            (
                "newmtl a\nKs 1 1 1 1\n",
                "lib/m.mtl:2: Ks needs 1 or 3 numbers, found 4",
            ),
            (
                "newmtl a\nKa 1 -1 1\n",
                "lib/m.mtl:2: Ka must be a finite number >= 0, got -1",
            ),
            (
                "newmtl a\nKd nan 0 0\n",
                "lib/m.mtl:2: Kd must be a finite number >= 0, got NaN",
            ),
            (
                "newmtl a\nKd inf 0 0\n",
                "lib/m.mtl:2: Kd must be a finite number >= 0, got inf",
            ),
            ("newmtl a\nKd\n", "lib/m.mtl:2: Kd needs 1 or 3 numbers, found 0"),
            ("newmtl a\nNs\n", "lib/m.mtl:2: Ns needs 1 number, found 0"),
            (
                "newmtl a\nNs -3\n",
                "lib/m.mtl:2: Ns must be a finite number >= 0, got -3",
            ),
            (
                "newmtl a\nNs 1e99\n",
                "lib/m.mtl:2: Ns must be a finite number >= 0, got inf",
            ),
            (
                "newmtl a\nillum 2.5\n",
                "lib/m.mtl:2: illum must be a whole number from 0 to 10",
            ),
            (
                "newmtl a\nillum 11\n",
                "lib/m.mtl:2: illum must be a whole number from 0 to 10",
            ),
            ("newmtl a\nillum\n", "lib/m.mtl:2: illum needs 1 whole number"),
            (
                "newmtl a\nKd 0,5 0 0\n",
                "lib/m.mtl:2: cannot read \"0,5\" as a number in Kd",
            ),
        ];
        for (text, want) in cases {
            let e = err(text);
            assert!(e.starts_with(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn mutated_libraries_never_panic() {
        let base = "newmtl a\nKa 0.1 0.1 0.1\nKd 0.5 0.2 0.1\nKs 1 1 1\nNs 50\nillum 2\nnewmtl b\nKd 1\n";
        let bytes = base.as_bytes();
        for i in 0..bytes.len() {
            for b in [b' ', b'\n', b'-', b'x', b'#', b'9', b'.'] {
                let mut m = bytes.to_vec();
                m[i] = b;
                let text = String::from_utf8_lossy(&m);
                if let Ok(lib) = parse_mtl(&text, "m.mtl") {
                    for mat in &lib.materials {
                        assert!(mat.material.validate().is_ok(), "{text:?}");
                    }
                }
            }
        }
    }
}
