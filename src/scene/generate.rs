//! The paper's two test scenes, generated: NFF text from a seed, parsed by
//! [`nff::parse`] like any file, so the scene `octobeam gen` writes and the
//! one built in memory are the same.
//!
//! - `paper-random` (the paper's scene 1: "about 400 objects distributed at
//!   random", an octree of about 1,250 nodes): 400 spheres, polygons
//!   (triangles and parallelograms) and cones of random size, position and
//!   orientation in a cube, seen from outside.
//! - `paper-cluster` (scene 2: "60 small objects strongly concentrated at
//!   the centre", rule "at most two objects per node", about 450 nodes, the
//!   "teapot in a stadium"): 60 small objects in a ball at the centre of a
//!   stadium a hundred times larger, a floor and four walls that stop short
//!   of each other (walls meeting at a corner would force the tree to its
//!   depth limit there), seen from inside.
//!
//! With the paper's rule (at most two objects per leaf, depth limit 10) seed
//! 1 gives 1,241 and 457 nodes (seeds 1 to 6: 1,153 to 1,297 and 425 to
//! 481); with the default rule (8, 10), 257 and 185. The sizes and gaps
//! below were tuned for that; objects are placed with a gap between their
//! boxes, since three mutually overlapping boxes would force the tree to its
//! depth limit wherever they meet.
//!
//! Invariants: the output depends on the seed alone (SplitMix64, Steele,
//! Lea & Flood 2014; no entropy, no floating-point state outside this file);
//! every coordinate is a multiple of 1/256, so it prints exactly in a few
//! digits and a parallelogram `c, c+u, c+u+v, c+v` is exactly planar; no
//! object is degenerate.

use super::{nff, ParseError, ParseOptions, Scene};
use crate::math::{Aabb, Vec3};
use crate::random::SplitMix64;
use std::fmt::Write;

/// A generated scene, by the name the command line uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Generator {
    /// The paper's scene 1: about 400 objects at random.
    PaperRandom,
    /// The paper's scene 2: 60 small objects at the centre of a stadium.
    PaperCluster,
}

/// The seed of a generator named without one.
pub const DEFAULT_SEED: u64 = 1;

impl Generator {
    pub fn name(&self) -> &'static str {
        match self {
            Generator::PaperRandom => "paper-random",
            Generator::PaperCluster => "paper-cluster",
        }
    }

    pub fn all() -> &'static [Generator] {
        &[Generator::PaperRandom, Generator::PaperCluster]
    }

    /// `NAME` or `NAME:SEED` as a generator and seed; `Ok(None)` when `spec`
    /// names no generator, an error when the seed is not a number.
    pub fn parse_spec(spec: &str) -> Result<Option<(Generator, u64)>, String> {
        let (name, seed) = match spec.split_once(':') {
            Some((name, seed)) => (name, Some(seed)),
            None => (spec, None),
        };
        let Some(generator) = Generator::all().iter().find(|g| g.name() == name) else {
            return Ok(None);
        };
        let seed = match seed {
            Some(s) => s
                .parse()
                .map_err(|_| format!("{spec}: expected a whole number as the seed, found '{s}'"))?,
            None => DEFAULT_SEED,
        };
        Ok(Some((*generator, seed)))
    }

    /// The scene's NFF text for `seed`.
    pub fn nff(&self, seed: u64) -> String {
        let mut rng = SplitMix64(seed);
        match self {
            Generator::PaperRandom => paper_random(&mut rng),
            Generator::PaperCluster => paper_cluster(&mut rng),
        }
    }

    /// The scene for `seed`, parsed from [`Generator::nff`].
    pub fn scene(&self, seed: u64) -> Result<Scene, ParseError> {
        let name = format!("{}:{seed}", self.name());
        nff::parse(self.nff(seed).as_bytes(), &name, &ParseOptions::default())
    }
}

/// A seeded random scene for tests, `n` objects of every kind: spheres,
/// convex and concave quadrilaterals, triangles, patches, cones and
/// axis-aligned squares at half-unit heights (hits exactly on box faces),
/// every fifth centred on one of the planes x, y, z = 0 (where octrees and
/// grids split), every ninth an exact copy of the one before (ties in `t`);
/// the camera of [`RANDOM_SCENE_VIEW`] and one light. Parsed leniently: a
/// random triangle may be degenerate and is then skipped. The same seed
/// gives the same scene.
pub fn random_scene(seed: u64, n: usize) -> Scene {
    random_scene_scaled(seed, n, 1.0)
}

/// [`random_scene`] with every position and size (the camera's, the
/// light's and the objects') multiplied by `scale`, for tests at the
/// extremes of the numbers a scene may hold; the same text at scale 1.
/// Below a scale of about 1e-148 the smallest radii fall below
/// [`nff::MIN_RADIUS`] and those objects are skipped.
pub fn random_scene_scaled(seed: u64, n: usize, scale: f64) -> Scene {
    let mut rng = SplitMix64(seed);
    let p = |v: Vec3| format!("{} {} {}", v.x * scale, v.y * scale, v.z * scale);
    // RANDOM_SCENE_VIEW's camera, scaled (a test checks they agree).
    let mut text = format!(
        "v from {} at {} up 0 0 1 angle 45 hither {scale} resolution 16 16\nl {}\n",
        p(Vec3::new(0.0, -10.0, 3.0)),
        p(Vec3::ZERO),
        p(Vec3::new(5.0, -5.0, 10.0))
    );
    // Patch normals are directions: not scaled.
    let normal = |v: Vec3| format!("{} {} {}", v.x, v.y, v.z);
    let mut previous = String::new();
    for i in 0..n {
        if i % 9 == 8 {
            text += &previous;
            continue;
        }
        let mut c = rng.in_cube(4.0);
        if i % 5 == 0 {
            c = c.with_axis(i % 3, 0.0);
        }
        let size = rng.range(0.05, 1.0);
        let object = match i % 6 {
            0 => format!("s {} {}\n", p(c), size * scale),
            1 => {
                // Concave when the third vertex folds inwards.
                let (a, b) = (rng.direction() * size, rng.direction() * size);
                let fold = rng.range(0.2, 1.0);
                format!(
                    "p 4\n{}\n{}\n{}\n{}\n",
                    p(c),
                    p(c + a),
                    p(c + a * fold + b * 0.3),
                    p(c + b)
                )
            }
            2 => {
                let (a, b) = (rng.in_cube(size), rng.in_cube(size));
                format!("p 3\n{}\n{}\n{}\n", p(c), p(c + a), p(c + b))
            }
            3 => {
                let (a, b) = (rng.direction() * size, rng.direction() * size);
                let n = a.cross(b);
                format!(
                    "pp 3\n{} {}\n{} {}\n{} {}\n",
                    p(c),
                    normal(n),
                    p(c + a),
                    normal(n),
                    p(c + b),
                    normal(n)
                )
            }
            4 => format!(
                "c {} {} {} {}\n",
                p(c),
                size * 0.5 * scale,
                p(c + rng.direction() * size * 2.0),
                size * rng.unit() * 0.5 * scale
            ),
            _ => {
                let (x, y, z) = (c.x, c.y, (c.z * 2.0).round() / 2.0);
                let (x1, y1) = (x + size, y + size);
                let corners = [(x, y), (x1, y), (x1, y1), (x, y1)];
                corners.iter().fold("p 4\n".to_string(), |text, &(u, v)| {
                    text + &p(Vec3::new(u, v, z)) + "\n"
                })
            }
        };
        text += &object;
        previous = object;
    }
    nff::parse(text.as_bytes(), "<random>", &ParseOptions { lenient: true })
        .expect("random scenes parse leniently")
}

/// The camera of [`random_scene`]: from outside, the objects fill the view.
pub const RANDOM_SCENE_VIEW: &str =
    "v from 0 -10 3 at 0 0 0 up 0 0 1 angle 45 hither 1 resolution 16 16";

/// `x` rounded to a multiple of 1/256.
fn q(x: f64) -> f64 {
    (x * 256.0).round() / 256.0
}

fn qv(v: Vec3) -> Vec3 {
    Vec3::new(q(v.x), q(v.y), q(v.z))
}

/// Appends NFF entities to a string.
struct Nff(String);

impl Nff {
    fn line(&mut self, text: std::fmt::Arguments) {
        let _ = self.0.write_fmt(text);
        self.0.push('\n');
    }

    fn point(&mut self, p: Vec3) {
        self.line(format_args!("{} {} {}", p.x, p.y, p.z));
    }

    fn material(&mut self, colour: Vec3, kd: f64, ks: f64, shine: f64) {
        self.line(format_args!(
            "f {} {} {} {kd} {ks} {shine} 0 1",
            colour.x, colour.y, colour.z
        ));
    }

    fn sphere(&mut self, c: Vec3, r: f64) {
        self.line(format_args!("s {} {} {} {r}", c.x, c.y, c.z));
    }

    fn polygon(&mut self, vertices: &[Vec3]) {
        self.line(format_args!("p {}", vertices.len()));
        for &v in vertices {
            self.point(v);
        }
    }

    fn cone(&mut self, base: Vec3, base_radius: f64, apex: Vec3, apex_radius: f64) {
        self.line(format_args!(
            "c\n{} {} {} {base_radius}\n{} {} {} {apex_radius}",
            base.x, base.y, base.z, apex.x, apex.y, apex.z
        ));
    }
}

/// Two quantised vectors of length `size` spanning a plane of random orientation.
fn random_frame(rng: &mut SplitMix64, size: f64) -> (Vec3, Vec3) {
    loop {
        let (u, v) = (qv(rng.direction() * size), qv(rng.direction() * size));
        if u.cross(v).length() > 0.3 * size * size {
            return (u, v);
        }
    }
}

/// One object of a generated scene, with a box that holds it.
enum Shape {
    Sphere(Vec3, f64),
    Polygon(Vec<Vec3>),
    Cone(Vec3, f64, Vec3, f64),
}

impl Shape {
    /// One random object of about `size` at `centre`: a sphere, a triangle,
    /// a parallelogram or a cone (or cylinder), with fixed odds.
    fn random(rng: &mut SplitMix64, centre: Vec3, size: f64) -> Shape {
        let c = qv(centre);
        let kind = rng.unit();
        if kind < 0.4 {
            Shape::Sphere(c, q(size * rng.range(0.5, 1.0)).max(1.0 / 256.0))
        } else if kind < 0.55 {
            let (u, v) = random_frame(rng, size * 1.5);
            Shape::Polygon(vec![c, c + u, c + v])
        } else if kind < 0.75 {
            let (u, v) = random_frame(rng, size);
            Shape::Polygon(vec![c, c + u, c + u + v, c + v])
        } else {
            let apex = c + qv(rng.direction() * (size * rng.range(1.0, 2.0)));
            let base_radius = q(size * rng.range(0.3, 0.6)).max(1.0 / 256.0);
            let apex_radius = if rng.unit() < 0.5 { 0.0 } else { base_radius };
            Shape::Cone(c, base_radius, apex, apex_radius)
        }
    }

    /// A box that holds the object (for a cone, its end points grown by the
    /// larger radius).
    fn bounds(&self) -> Aabb {
        match self {
            Shape::Sphere(c, r) => Aabb::new(*c - Vec3::splat(*r), *c + Vec3::splat(*r)),
            Shape::Polygon(vertices) => Aabb::from_points(vertices.iter().copied()),
            Shape::Cone(base, rb, apex, ra) => {
                Aabb::from_points([*base, *apex]).expanded(rb.max(*ra))
            }
        }
    }

    fn write(&self, out: &mut Nff) {
        match self {
            Shape::Sphere(c, r) => out.sphere(*c, *r),
            Shape::Polygon(vertices) => out.polygon(vertices),
            Shape::Cone(base, rb, apex, ra) => out.cone(*base, *rb, *apex, *ra),
        }
    }
}

/// Tries of [`place`] before it takes an overlapping candidate anyway, so
/// that generation always ends (never reached with the scenes' densities).
const PLACEMENT_TRIES: usize = 10_000;

/// A shape from `candidate` whose box, grown by `gap`, overlaps no box in
/// `placed`; records its box.
fn place(
    rng: &mut SplitMix64,
    placed: &mut Vec<Aabb>,
    gap: f64,
    mut candidate: impl FnMut(&mut SplitMix64) -> Shape,
) -> Shape {
    let mut shape = candidate(rng);
    for _ in 0..PLACEMENT_TRIES {
        let b = shape.bounds().expanded(gap);
        if !placed.iter().any(|p| p.overlaps(&b)) {
            break;
        }
        shape = candidate(rng);
    }
    placed.push(shape.bounds().expanded(gap));
    shape
}

/// A palette of matte and shiny materials, picked at random.
fn random_material(out: &mut Nff, rng: &mut SplitMix64) {
    let colour = qv(Vec3::new(
        rng.range(0.2, 1.0),
        rng.range(0.2, 1.0),
        rng.range(0.2, 1.0),
    ));
    if rng.unit() < 0.2 {
        out.material(colour, 0.5, 0.5, 40.0);
    } else {
        out.material(colour, 0.85, 0.1, 10.0);
    }
}

/// Half side of the paper-random cube; object size; least gap between
/// object boxes.
const RANDOM_HALF: f64 = 10.0;
const RANDOM_SIZE: f64 = 0.6;
const RANDOM_GAP: f64 = 0.1;

fn paper_random(rng: &mut SplitMix64) -> String {
    let mut out = Nff(String::new());
    out.line(format_args!(
        "# paper-random: the paper's scene 1, 400 objects at random"
    ));
    out.line(format_args!("b 0.12 0.16 0.24"));
    out.line(format_args!(
        "v\nfrom 19 -25 16\nat 0 0 0\nup 0 0 1\nangle 40\nhither 0.01\nresolution 512 512"
    ));
    out.line(format_args!("l 30 -20 40 0.8 0.8 0.75"));
    out.line(format_args!("l -25 -30 10 0.5 0.55 0.6"));
    let mut placed = Vec::new();
    for _ in 0..400 {
        if rng.unit() < 0.1 {
            random_material(&mut out, rng);
        }
        let shape = place(rng, &mut placed, RANDOM_GAP, |rng| {
            let centre = rng.in_cube(RANDOM_HALF);
            let size = RANDOM_SIZE * rng.range(0.4, 1.0);
            Shape::random(rng, centre, size)
        });
        shape.write(&mut out);
    }
    out.0
}

/// Half side of the stadium; radius of the cluster; size of its objects;
/// least gap between their boxes.
const STADIUM_HALF: f64 = 50.0;
const CLUSTER_RADIUS: f64 = 3.0;
const CLUSTER_SIZE: f64 = 0.35;
const CLUSTER_GAP: f64 = 0.05;

fn paper_cluster(rng: &mut SplitMix64) -> String {
    let mut out = Nff(String::new());
    let h = STADIUM_HALF;
    out.line(format_args!(
        "# paper-cluster: the paper's scene 2, 60 small objects at the centre of a stadium"
    ));
    out.line(format_args!("b 0.1 0.12 0.2"));
    out.line(format_args!(
        "v\nfrom 3 -9 3.5\nat 0 0 0\nup 0 0 1\nangle 45\nhither 0.01\nresolution 512 512"
    ));
    out.line(format_args!("l 10 -15 30 0.75 0.72 0.66"));
    out.line(format_args!("l -20 10 20 0.4 0.45 0.55"));
    // The stadium: a floor and four walls, each short of its neighbours.
    out.material(Vec3::new(0.55, 0.6, 0.5), 0.9, 0.0, 1.0);
    let floor = |x: f64, y: f64| Vec3::new(x, y, -h * 0.2);
    out.polygon(&[floor(-h, -h), floor(h, -h), floor(h, h), floor(-h, h)]);
    out.material(Vec3::new(0.7, 0.55, 0.45), 0.9, 0.0, 1.0);
    let (w, bottom, top) = (h * 0.7, -h * 0.2 + h * 0.1, h);
    for (axis, side) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)] {
        let corner = |along: f64, z: f64| {
            if axis == 0 {
                Vec3::new(side * h, along, z)
            } else {
                Vec3::new(along, side * h, z)
            }
        };
        out.polygon(&[
            corner(-w, bottom),
            corner(w, bottom),
            corner(w, top),
            corner(-w, top),
        ]);
    }
    // The cluster.
    let mut placed = Vec::new();
    for _ in 0..60 {
        if rng.unit() < 0.2 {
            random_material(&mut out, rng);
        }
        let shape = place(rng, &mut placed, CLUSTER_GAP, |rng| {
            let centre = rng.in_ball(CLUSTER_RADIUS);
            let size = CLUSTER_SIZE * rng.range(0.5, 1.0);
            Shape::random(rng, centre, size)
        });
        shape.write(&mut out);
    }
    out.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The random scenes' camera is [`RANDOM_SCENE_VIEW`]'s, at scale 1.
    #[test]
    fn random_scenes_have_the_random_scene_view() {
        let view = format!("{RANDOM_SCENE_VIEW}\nl 5 -5 10\n");
        let expected = nff::parse(view.as_bytes(), "<view>", &ParseOptions::default()).unwrap();
        let scene = random_scene(3, 0);
        assert_eq!((scene.view, scene.lights), (expected.view, expected.lights));
    }

    #[test]
    fn same_seed_same_bytes_other_seed_other_bytes() {
        for g in Generator::all() {
            assert_eq!(g.nff(7), g.nff(7), "{}", g.name());
            assert_ne!(g.nff(7), g.nff(8), "{}", g.name());
            let scene = g.scene(7).unwrap();
            assert!(scene.warnings.is_empty());
        }
    }

    #[test]
    fn object_counts() {
        assert_eq!(Generator::PaperRandom.scene(1).unwrap().objects.len(), 400);
        assert_eq!(Generator::PaperCluster.scene(1).unwrap().objects.len(), 65);
    }

    /// With the paper's rule (at most two objects per leaf, default depth),
    /// the octrees are about the paper's sizes: 1,250 and 450 nodes.
    #[test]
    fn octree_sizes_near_the_papers() {
        use crate::accel::octree::{Octree, OctreeOptions};
        let rule = OctreeOptions {
            max_objects: 2,
            ..OctreeOptions::default()
        };
        let nodes = |g: Generator| {
            Octree::build(&g.scene(1).unwrap().objects, rule)
                .nodes
                .len()
        };
        let (random, cluster) = (
            nodes(Generator::PaperRandom),
            nodes(Generator::PaperCluster),
        );
        assert!((1100..=1400).contains(&random), "{random}");
        assert!((380..=520).contains(&cluster), "{cluster}");
    }

    #[test]
    fn specs() {
        assert_eq!(
            Generator::parse_spec("paper-random"),
            Ok(Some((Generator::PaperRandom, DEFAULT_SEED)))
        );
        assert_eq!(
            Generator::parse_spec("paper-cluster:42"),
            Ok(Some((Generator::PaperCluster, 42)))
        );
        assert_eq!(Generator::parse_spec("scenes/balls-4.nff"), Ok(None));
        assert!(Generator::parse_spec("paper-random:x").is_err());
    }
}
