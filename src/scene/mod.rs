//! Scenes: objects in file order, their materials, point lights, the
//! background and the view, as NFF describes them (`docs/design/nff-and-camera.md`).
//!
//! Invariants: `objects`, `object_material` have the same length and an
//! object's ordinal is its index (file order over `s`, `p`, `pp`, `c`); every
//! material index is valid; every light has a colour (NFF's uncoloured lights
//! get `1/sqrt(lights)` white); `bounds` is the union of the objects' boxes
//! (empty for an empty scene).

mod camera;
pub mod generate;
pub mod nff;

pub use camera::{Camera, CameraError};
pub use nff::{ParseError, ParseErrorKind, ParseOptions, SceneError};

use crate::geometry::Primitive;
use crate::math::{Aabb, Vec3};
use std::path::{Path, PathBuf};

/// An NFF `f` material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub colour: Vec3,
    pub diffuse: f64,
    pub specular: f64,
    pub shine: f64,
    pub transmittance: f64,
    pub ior: f64,
}

impl Default for Material {
    /// The material of objects that come before any `f`: white, diffuse.
    fn default() -> Material {
        Material {
            colour: Vec3::ONE,
            diffuse: 1.0,
            specular: 0.0,
            shine: 1.0,
            transmittance: 0.0,
            ior: 1.0,
        }
    }
}

/// A point light.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub position: Vec3,
    pub colour: Vec3,
}

/// The `v` entity as written in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pub from: Vec3,
    pub at: Vec3,
    pub up: Vec3,
    pub angle_degrees: f64,
    pub hither: f64,
    pub width: u32,
    pub height: u32,
}

/// A parsed scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub objects: Vec<Primitive>,
    pub object_material: Vec<u32>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub background: Vec3,
    pub view: View,
    pub bounds: Aabb,
    /// Messages about objects skipped in lenient mode, each naming its line.
    pub warnings: Vec<String>,
}

/// The built-in default scene, rendered when no scene file is given.
pub const DEFAULT_SCENE_NFF: &str = include_str!("default.nff");

/// Where [`Scene::open`] looks for a scene given by bare name (`teapot-6`
/// for `scenes/teapot-6.nff`), relative to the working directory.
pub const SCENE_DIR: &str = "scenes";

impl Scene {
    /// Parses the built-in default scene.
    pub fn default_scene() -> Scene {
        nff::parse(
            DEFAULT_SCENE_NFF.as_bytes(),
            "<default scene>",
            &ParseOptions::default(),
        )
        .unwrap_or_else(|e| unreachable!("the built-in scene is valid NFF: {e}"))
    }

    /// Reads and parses an NFF file: a regular file of at most
    /// [`crate::limits::MAX_SCENE_BYTES`] (a FIFO or a device is refused
    /// before it is read, so it can neither block nor fill memory).
    pub fn load(path: &Path, options: &ParseOptions) -> Result<Scene, SceneError> {
        let name = path.display().to_string();
        let io = |source| SceneError::Io {
            path: name.clone(),
            source,
        };
        let kind = std::fs::metadata(path).map_err(io)?.file_type();
        if !kind.is_file() {
            use std::os::unix::fs::FileTypeExt;
            let what = if kind.is_dir() {
                "a directory"
            } else if kind.is_fifo() {
                "a FIFO"
            } else if kind.is_block_device() || kind.is_char_device() {
                "a device"
            } else if kind.is_socket() {
                "a socket"
            } else {
                "something else"
            };
            return Err(SceneError::NotAFile { path: name, what });
        }
        let file = std::fs::File::open(path).map_err(io)?;
        let limit = crate::limits::MAX_SCENE_BYTES;
        let mut bytes = Vec::new();
        use std::io::Read;
        file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
        if bytes.len() as u64 > limit {
            let size = std::fs::metadata(path).map_or(bytes.len() as u64, |m| m.len());
            return Err(SceneError::TooLarge {
                path: name,
                bytes: size,
                limit,
            });
        }
        Ok(nff::parse(&bytes, &name, options)?)
    }

    /// Opens a scene by the name the command line and the benchmarks take,
    /// trying in turn: a generated scene (`paper-random`, `paper-cluster`,
    /// optionally `NAME:SEED`; it takes precedence over a file of that name,
    /// write `./NAME` for the file), an NFF file at `spec`, and
    /// `scenes/SPEC.nff` ([`SCENE_DIR`]; `teapot-6` for the SPD teapot).
    pub fn open(spec: &Path, options: &ParseOptions) -> Result<Scene, SceneError> {
        if let Some(name) = spec.to_str() {
            if let Some((generator, seed)) =
                generate::Generator::parse_spec(name).map_err(SceneError::Seed)?
            {
                return Ok(generator.scene(seed)?);
            }
        }
        if let Some(file) = Scene::file_of(spec) {
            return Scene::load(&file, options);
        }
        let generators: Vec<&str> = generate::Generator::all()
            .iter()
            .map(|g| g.name())
            .collect();
        Err(SceneError::NotFound {
            spec: spec.display().to_string(),
            generators: generators.join(", "),
            dir: SCENE_DIR,
        })
    }

    /// The file [`Scene::open`] reads for `spec` when it names no
    /// generated scene: `spec` itself when it exists, else
    /// `scenes/SPEC.nff` when that is a file.
    pub fn file_of(spec: &Path) -> Option<PathBuf> {
        if spec.exists() {
            return Some(spec.to_path_buf());
        }
        let mut named = Path::new(SCENE_DIR).join(spec);
        named.as_mut_os_string().push(".nff");
        named.is_file().then_some(named)
    }

    /// A 64-bit fingerprint of everything that decides the image (objects,
    /// materials, lights, background and view): FNV-1a over their `Debug`
    /// text, whose numbers print exactly (shortest round-trip), so that two
    /// machines can tell whether they render the same scene, whatever
    /// the file's name or layout.
    pub fn fingerprint(&self) -> u64 {
        use std::fmt::Write;
        struct Fnv(u64);
        impl Write for Fnv {
            fn write_str(&mut self, s: &str) -> std::fmt::Result {
                for byte in s.bytes() {
                    self.0 = (self.0 ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
                }
                Ok(())
            }
        }
        let mut hash = Fnv(0xcbf2_9ce4_8422_2325);
        let _ = write!(
            hash,
            "{:?}{:?}{:?}{:?}{:?}{:?}",
            self.objects,
            self.object_material,
            self.materials,
            self.lights,
            self.background,
            self.view
        );
        hash.0
    }

    pub fn material_of(&self, object: u32) -> &Material {
        &self.materials[self.object_material[object as usize] as usize]
    }

    /// The distance by which secondary rays start past their origin surface:
    /// relative to the scene's size, never a fixed epsilon.
    pub fn ray_offset(&self) -> f64 {
        let scale = self
            .bounds
            .diagonal()
            .max((self.view.from - self.bounds.centre()).length());
        if scale.is_finite() && scale > 0.0 {
            scale * 1e-9
        } else {
            1e-9
        }
    }

    /// Object counts by primitive kind, in a stable order.
    pub fn counts_by_kind(&self) -> Vec<(&'static str, usize)> {
        let mut counts = vec![
            ("spheres", 0),
            ("polygons", 0),
            ("patches", 0),
            ("cones", 0),
        ];
        for o in &self.objects {
            if let Some(entry) = counts.iter_mut().find(|(k, _)| *k == o.kind_name()) {
                entry.1 += 1;
            }
        }
        counts
    }
}

/// An SPD scene shipped in `scenes/`, opened as the command line opens
/// it: the unit tests' one loader of those scenes.
#[cfg(test)]
pub(crate) fn spd_scene(name: &str) -> Scene {
    Scene::open(Path::new(name), &ParseOptions::default()).expect("the SPD scenes in scenes/ parse")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open(spec: &str) -> Result<Scene, SceneError> {
        Scene::open(Path::new(spec), &ParseOptions::default())
    }

    #[test]
    fn open_resolves_generators_files_and_spd_names() {
        let random = open("paper-random").unwrap();
        assert_eq!(random.objects.len(), 400);
        let seeded = open("paper-random:7").unwrap();
        assert_eq!(seeded.objects.len(), 400);
        assert_ne!(seeded.bounds, random.bounds, "another seed, another scene");
        // Tests run in the package root, where scenes/ is.
        let by_name = open("teapot-6").unwrap();
        let by_path = open("scenes/teapot-6.nff").unwrap();
        assert_eq!(by_name.objects.len(), 2292);
        assert_eq!(by_path.objects.len(), by_name.objects.len());
    }

    #[test]
    fn open_names_what_it_could_not_find() {
        let err = open("paper-random:x").err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("seed") && e.contains("'x'")));
        let err = open("no-such-scene").err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("no-such-scene")
            && e.contains("paper-cluster")
            && e.contains("scenes/")));
    }
}
