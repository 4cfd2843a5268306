//! Every accelerator against brute force, sample by sample: the same closest
//! hit (object and `t`, bitwise) and the same `occluded` answer, on generated
//! scenes and rays, on edge-case rays aligned with the structures' split
//! planes, and on the primary rays of every scene in `scenes/`.
//!
//! One generic driver ([`assert_matches_brute`]) serves every method: each
//! configuration in [`configs`] is checked by the same code.

use octobeam::accel::bvh::wide::Simd;
#[cfg(feature = "embree")]
use octobeam::accel::embree::Quality;
use octobeam::accel::grid::GridOptions;
use octobeam::accel::octree::{Octree, OctreeOptions};
use octobeam::accel::{
    AccelKind, AccelSpec, Accelerator, Grid, Hit, InsertionOrder, SahOptions, WideOptions,
};
use octobeam::beam::{BeamNeighbours, BeamOptions};
use octobeam::geometry::Primitive;
use octobeam::math::{Aabb, Ray, Vec3};
use octobeam::method::{Method, MethodName};
use octobeam::random::SplitMix64;
use octobeam::sampling::SampleGrid;
use octobeam::scene::generate::{random_scene, Generator, RANDOM_SCENE_VIEW};
use octobeam::scene::{nff, Camera, ParseOptions, Scene};
use octobeam::stats::RayCounters;
use proptest::prelude::*;

mod common;
use common::{assert_primary_exact, load_spd, SPD_SCENES};

/// Every exact accelerator configuration under test, brute force excluded
/// (and `embree-native`, Embree's float primitives, checked by
/// `tests/embree.rs` instead): each accelerator with its defaults, and for
/// the octree methods mailboxing toggled, exact overlap, and tiny and deep
/// build rules; the grid at its default, a single cell and a very fine
/// resolution; every bvh-wide width and path; Embree's build qualities.
fn configs() -> Vec<(String, AccelSpec)> {
    let base = OctreeOptions::default();
    let rule = |max_objects, max_depth, exact_overlap| OctreeOptions {
        max_objects,
        max_depth,
        exact_overlap,
        ..base
    };
    let mut out: Vec<(String, AccelSpec)> = AccelKind::all()
        .iter()
        .filter(|&&k| k != AccelKind::Brute && k.is_exact())
        .map(|&k| (k.name().to_string(), AccelSpec::of(k)))
        .collect();
    let octrees: [fn(OctreeOptions) -> AccelSpec; 4] = [
        AccelSpec::OctreeRoot,
        AccelSpec::OctreeSamet,
        AccelSpec::OctreeLinks,
        AccelSpec::OctreeRevelles,
    ];
    for octree in octrees {
        let name = octree(base).kind().name();
        let variants = [
            (
                format!("mailbox {}", if base.mailbox { "off" } else { "on" }),
                OctreeOptions {
                    mailbox: !base.mailbox,
                    ..base
                },
            ),
            (
                "exact overlap".to_string(),
                rule(base.max_objects, base.max_depth, true),
            ),
            ("1 object, depth 3".to_string(), rule(1, 3, false)),
            ("1 object, depth 6, exact".to_string(), rule(1, 6, true)),
        ];
        for (what, options) in variants {
            out.push((format!("{name}, {what}"), octree(options)));
        }
    }
    for (what, res) in [("1 cell", [1, 1, 1]), ("64^3 cells", [64, 64, 64])] {
        let options = GridOptions {
            resolution: Some(res),
            ..GridOptions::default()
        };
        out.push((format!("grid, {what}"), AccelSpec::Grid(options)));
    }
    out.extend([
        (
            "bvh-gs, file order".into(),
            AccelSpec::BvhGs(InsertionOrder::File),
        ),
        (
            "bvh-gs, shuffled with seed 7".into(),
            AccelSpec::BvhGs(InsertionOrder::Shuffled { seed: 7 }),
        ),
        (
            "bvh-sah, 12 bins".into(),
            AccelSpec::BvhSah(SahOptions {
                bins: 12,
                object_cost: 1,
            }),
        ),
        (
            "bvh-sah, 32 bins, object cost 3".into(),
            AccelSpec::BvhSah(SahOptions {
                bins: 32,
                object_cost: 3,
            }),
        ),
    ]);
    // Every width and every box-test path (a path the processor lacks runs
    // as the scalar one).
    for width in [4, 8] {
        for simd in [Simd::Scalar, Simd::Sse2, Simd::Avx] {
            let options = WideOptions {
                width,
                sah: SahOptions {
                    bins: 8,
                    object_cost: 4,
                },
                simd,
            };
            out.push((
                format!("bvh-wide, width {width}, {}", simd.name()),
                AccelSpec::BvhWide(options),
            ));
        }
    }
    // Embree's BVH at its other build qualities (medium is the default).
    #[cfg(feature = "embree")]
    for quality in [Quality::Low, Quality::High] {
        out.push((
            format!("embree, quality {}", quality.name()),
            AccelSpec::Embree(quality),
        ));
    }
    out
}

/// The generic driver of the ray-by-ray queries: for every configuration,
/// every ray's closest hit and occlusion answer equal brute force's.
fn assert_matches_brute(scene: &Scene, rays: &[Ray], what: &str) {
    let expected = brute_answers(scene, rays);
    for (name, spec) in configs() {
        let method = spec.build(&scene.objects);
        check_method(
            &*method,
            &scene.objects,
            rays,
            &expected,
            &format!("{what}, {name}"),
        );
    }
}

/// Brute force's closest hit and occlusion answer for each ray.
fn brute_answers(scene: &Scene, rays: &[Ray]) -> Vec<(Option<Hit>, bool)> {
    let brute = AccelSpec::Brute.build(&scene.objects);
    let mut c = RayCounters::default();
    rays.iter()
        .map(|r| (brute.intersect(r, &mut c), brute.occluded(r, &mut c)))
        .collect()
}

fn check_method(
    method: &dyn Accelerator,
    objects: &[Primitive],
    rays: &[Ray],
    expected: &[(Option<Hit>, bool)],
    what: &str,
) {
    let mut c = RayCounters::default();
    for (i, (ray, (hit, occluded))) in rays.iter().zip(expected).enumerate() {
        let got = method.intersect(ray, &mut c);
        assert_eq!(
            got.map(|h| (h.object, h.t.to_bits())),
            hit.map(|h| (h.object, h.t.to_bits())),
            "{what}: ray {i} {ray:?}: closest hit {got:?}, brute force {hit:?}"
        );
        let occluder = method.occluder(ray, &mut c);
        assert_eq!(
            occluder.is_some(),
            *occluded,
            "{what}: ray {i} {ray:?}: occluded"
        );
        // The blocker named is one: hit by the ray within its range.
        if let Some(object) = occluder {
            assert!(
                objects[object as usize].intersect(ray).is_some(),
                "{what}: ray {i} {ray:?}: the occluder {object} is not hit"
            );
        }
    }
}

/// Every registered method ([`MethodName::all`]) and the beam tracer with
/// each neighbour finder, the accelerator then sharing its walk or not.
fn composed_methods() -> Vec<Method> {
    let mut methods: Vec<Method> = MethodName::all()
        .into_iter()
        .filter(|m| m.accel.is_exact())
        .map(Method::of)
        .collect();
    for neighbours in [BeamNeighbours::Samet, BeamNeighbours::Root] {
        for accel in [
            AccelKind::OctreeSamet,
            AccelKind::OctreeRoot,
            AccelKind::OctreeLinks,
        ] {
            let mut method = Method::of(MethodName::beam(accel));
            method.beam = Some(BeamOptions {
                neighbours,
                ..BeamOptions::default()
            });
            methods.push(method);
        }
    }
    methods
}

/// The generic driver of whole methods: for every composed method, every
/// tile's first hits from its primary stage (beams included), and the
/// closest hits and occlusion of `rays` through its accelerator (the beams'
/// walk where it serves), equal brute force's.
fn assert_methods_match_brute(scene: &Scene, grid: &SampleGrid, rays: &[Ray], what: &str) {
    let expected = brute_answers(scene, rays);
    for method in composed_methods() {
        let built = method.build(&scene.objects);
        let what = format!(
            "{what}, {} ({:?})",
            built.name(),
            method.beam.map(|b| b.neighbours)
        );
        for tile in [16, 5] {
            assert_primary_exact(scene, grid, &built, tile, &what);
        }
        check_method(built.accel(), &scene.objects, rays, &expected, &what);
    }
}

fn parse(text: &str) -> Scene {
    nff::parse(text.as_bytes(), "<test>", &ParseOptions::default()).expect("test scene parses")
}

fn random_rays(seed: u64, count: usize, half: f64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed ^ 0xabcdef);
    (0..count)
        .map(|i| {
            let origin = rng.in_cube(half);
            let dir = rng.direction();
            let t_max = if i % 3 == 0 {
                rng.range(0.5, 10.0)
            } else {
                f64::INFINITY
            };
            Ray::new(origin, dir, 1e-9, t_max)
        })
        .collect()
}

/// Rays along axes and diagonals from points on the root's split planes,
/// cell edges and corners of the grid of eighths of `scene`'s box.
fn edge_case_rays(scene: &Scene) -> Vec<Ray> {
    let b = scene.bounds;
    if b.is_empty() {
        return vec![Ray::new(
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            0.0,
            f64::INFINITY,
        )];
    }
    let e = b.extent();
    let at = |fx: f64, fy: f64, fz: f64| b.min + Vec3::new(e.x * fx, e.y * fy, e.z * fz);
    let origins = [
        at(0.5, 0.5, 0.5),
        at(0.25, 0.5, 0.75),
        at(0.5, 0.25, 0.5),
        at(0.0, 0.0, 0.0),
        at(1.0, 1.0, 1.0),
        at(-0.5, 0.5, 0.5),
        at(0.5, -0.5, 0.5),
        at(0.5, 0.5, 1.5),
        at(-0.5, -0.5, -0.5),
        at(0.125, 0.375, -1.0),
    ];
    let mut dirs = vec![];
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            dirs.push(Vec3::ZERO.with_axis(axis, sign));
        }
    }
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            dirs.push(Vec3::new(sx, sy, 0.0));
            dirs.push(Vec3::new(sx, 0.0, sy));
            dirs.push(Vec3::new(0.0, sx, sy));
            for sz in [-1.0, 1.0] {
                dirs.push(Vec3::new(sx * e.x, sy * e.y, sz * e.z));
            }
        }
    }
    let mut rays = vec![];
    for &o in &origins {
        for &d in &dirs {
            rays.push(Ray::new(o, d, 0.0, f64::INFINITY));
        }
        // Towards every corner of the eighths grid: through cell corners.
        for i in 0..=4 {
            for j in 0..=4 {
                let target = at(i as f64 / 4.0, j as f64 / 4.0, 0.5);
                if (target - o).length() > 0.0 {
                    rays.push(Ray::new(o, target - o, 0.0, f64::INFINITY));
                }
            }
        }
    }
    rays
}

/// The sample grid of `scene`'s camera at `width` x `height`, `spp`
/// samples per pixel (jittered with `jitter`).
fn sample_grid(
    scene: &Scene,
    width: u32,
    height: u32,
    spp: u32,
    jitter: Option<u64>,
) -> SampleGrid {
    SampleGrid::new(
        Camera::new(&scene.view, width, height).unwrap(),
        spp,
        jitter,
    )
}

/// The primary rays of every sample of `grid`.
fn primary_rays(grid: &SampleGrid) -> Vec<Ray> {
    let (w, h) = (grid.lattice_width(), grid.lattice_height());
    (0..h)
        .flat_map(|b| (0..w).map(move |a| (a, b)))
        .map(|(a, b)| grid.ray(a, b))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn generated_scenes_and_rays(seed in any::<u64>(), n in 1usize..60) {
        let scene = random_scene(seed, n);
        let mut rays = random_rays(seed, 300, 6.0);
        rays.extend(edge_case_rays(&scene));
        let what = format!("random scene seed {seed}, {n} objects");
        assert_matches_brute(&scene, &rays, &what);
        let grid = sample_grid(&scene, 13, 11, [1, 4][(seed % 2) as usize], (seed % 3 == 0).then_some(seed));
        assert_methods_match_brute(&scene, &grid, &rays[..60], &what);
    }
}

#[test]
fn edge_cases_on_a_dense_scene() {
    let scene = random_scene(42, 200);
    assert_matches_brute(
        &scene,
        &edge_case_rays(&scene),
        "dense scene, edge-case rays",
    );
}

#[test]
fn one_object_and_empty_scenes() {
    let one = parse(&format!("{RANDOM_SCENE_VIEW}\ns 0 0 0 1\n"));
    let mut rays = edge_case_rays(&one);
    rays.extend(random_rays(1, 200, 3.0));
    assert_matches_brute(&one, &rays, "one sphere");
    let grid = sample_grid(&one, 9, 7, 1, None);
    assert_methods_match_brute(&one, &grid, &rays, "one sphere");
    let empty = parse(RANDOM_SCENE_VIEW);
    assert_matches_brute(&empty, &random_rays(2, 50, 3.0), "empty scene");
    let grid = sample_grid(&empty, 9, 7, 1, None);
    assert_methods_match_brute(&empty, &grid, &random_rays(2, 50, 3.0), "empty scene");
}

#[test]
fn objects_straddling_and_on_split_planes() {
    // Polygons lying exactly in the planes x = 0, y = 0, z = 0 of a symmetric box,
    // and spheres centred on them.
    let text = format!(
        "{RANDOM_SCENE_VIEW}\ns -2 -2 -2 0.5\ns 2 2 2 0.5\np 4\n0 -1 -1\n0 1 -1\n0 1 1\n0 -1 1\np 4\n-1 0 -1\n1 0 -1\n1 0 1\n-1 0 1\n\
         p 4\n-1 -1 0\n1 -1 0\n1 1 0\n-1 1 0\ns 0 0 0 0.3\ns 1 0 0 0.2\nc 0 0 -2 0.1 0 0 2 0.1\n"
    );
    let scene = parse(&text);
    let mut rays = edge_case_rays(&scene);
    rays.extend(random_rays(3, 500, 3.0));
    assert_matches_brute(&scene, &rays, "split-plane scene");
}

/// Polygons whose vertices leave their plane (NFF does not require them to
/// be coplanar): the region the inside test accepts, the plane's over the
/// projected outline, then reaches outside the vertices' box, and every
/// method must still find the hits there. Quadrilaterals and gear-like
/// outlines of 40 vertices, vertices moved off the plane by up to a fifth
/// of the size, at scales 1 and 1e-100.
#[test]
fn non_planar_polygons_are_hit_wherever_their_inside_test_accepts() {
    for (seed, scale) in [(1u64, 1.0), (2, 1.0), (3, 1e-100)] {
        let mut rng = SplitMix64(seed);
        let mut text = String::new();
        for i in 0..12 {
            let c = rng.in_cube(2.0);
            let (a, b) = (rng.direction(), rng.direction());
            let normal = a.cross(b).normalize();
            let u = a.cross(normal).normalize();
            let v = normal.cross(u);
            let size = rng.range(0.3, 1.5);
            let n = if i % 2 == 0 { 4 } else { 40 };
            text += &format!("p {n}\n");
            for k in 0..n {
                let angle = std::f64::consts::TAU * k as f64 / n as f64;
                let r = size * if n > 4 && k % 4 < 2 { 1.3 } else { 1.0 };
                let off = normal * (size * rng.range(-0.2, 0.2));
                let p = (c + u * (r * angle.cos()) + v * (r * angle.sin()) + off) * scale;
                text += &format!("{:e} {:e} {:e}\n", p.x, p.y, p.z);
            }
        }
        let (y, z, hither) = (-10.0 * scale, 3.0 * scale, scale);
        let view = format!(
            "v from 0 {y:e} {z:e} at 0 0 0 up 0 0 1 angle 45 hither {hither:e} resolution 16 16"
        );
        let scene = parse(&format!("{view}\n{text}"));
        let what = format!("non-planar polygons, seed {seed}, scale {scale:e}");
        let mut rays: Vec<Ray> = random_rays(seed, 400, 3.0)
            .into_iter()
            .map(|r| Ray::new(r.origin * scale, r.dir, r.t_min * scale, r.t_max * scale))
            .collect();
        let grid = sample_grid(&scene, 24, 20, 1, None);
        rays.extend(primary_rays(&grid));
        assert_matches_brute(&scene, &rays, &what);
        assert_methods_match_brute(&scene, &grid, &rays[..100], &what);
    }
}

#[test]
fn primary_rays_of_every_spd_scene() {
    for name in SPD_SCENES {
        let scene = load_spd(name);
        let grid = sample_grid(&scene, 24, 24, 1, None);
        let rays = primary_rays(&grid);
        assert_matches_brute(&scene, &rays, name);
        let grid = sample_grid(&scene, 12, 10, 4, Some(3));
        assert_methods_match_brute(&scene, &grid, &rays, name);
    }
}

#[test]
fn primary_rays_of_the_paper_scenes() {
    for generator in Generator::all() {
        let scene = generator.scene(1).expect("generated scenes parse");
        let grid = sample_grid(&scene, 32, 32, 1, None);
        let rays = primary_rays(&grid);
        assert_matches_brute(&scene, &rays, generator.name());
        assert_methods_match_brute(&scene, &grid, &rays, generator.name());
    }
}

/// A few of `values`, spread over them, ends included.
fn spread(values: &[f64], count: usize) -> Vec<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup();
    if v.len() <= count {
        return v;
    }
    (0..count)
        .map(|i| v[i * (v.len() - 1) / (count - 1)])
        .collect()
}

/// Rays along the lines where the planes `coords[0] x coords[1] x
/// coords[2]` meet: from outside the box along every axis, and from the
/// lattice points along the axes and the diagonals.
fn rays_along_lattice(b: &Aabb, coords: [Vec<f64>; 3]) -> Vec<Ray> {
    let mut rays = vec![];
    let pad = b.diagonal() + 1.0;
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for &cu in &coords[u] {
            for &cv in &coords[v] {
                let line = Vec3::ZERO.with_axis(u, cu).with_axis(v, cv);
                for sign in [-1.0, 1.0] {
                    let start = if sign > 0.0 { b.min[axis] } else { b.max[axis] };
                    let origin = line.with_axis(axis, start - sign * pad);
                    let dir = Vec3::ZERO.with_axis(axis, sign);
                    rays.push(Ray::new(origin, dir, 0.0, f64::INFINITY));
                }
            }
        }
    }
    let diagonals = [
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-1.0, 0.0, 1.0),
        Vec3::new(0.0, -1.0, -1.0),
        Vec3::new(1.0, -1.0, 1.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, -1.0, 0.0),
    ];
    for &x in &coords[0] {
        for &y in &coords[1] {
            for &z in &coords[2] {
                for d in diagonals {
                    rays.push(Ray::new(Vec3::new(x, y, z), d, 0.0, f64::INFINITY));
                }
            }
        }
    }
    rays
}

/// Rays along the edges and through the corners of the cells of the actual
/// octree and grid built over each scene.
#[test]
fn rays_along_the_cell_edges_of_the_actual_structures() {
    let scenes = [
        ("random scene", random_scene(11, 120)),
        ("paper-cluster", Generator::PaperCluster.scene(1).unwrap()),
    ];
    for (name, scene) in scenes {
        let tree = Octree::build(&scene.objects, OctreeOptions::default());
        let root = tree.root().bounds;
        let coords: [Vec<f64>; 3] = std::array::from_fn(|axis| {
            let planes: Vec<f64> = tree
                .nodes
                .iter()
                .flat_map(|n| [n.bounds.min[axis], n.bounds.max[axis]])
                .collect();
            spread(&planes, 9)
        });
        let mut rays = rays_along_lattice(&root, coords);
        let grid = Grid::build(&scene.objects, GridOptions::default());
        let coords: [Vec<f64>; 3] = std::array::from_fn(|axis| spread(grid.planes(axis), 7));
        rays.extend(rays_along_lattice(&root, coords));
        assert_matches_brute(&scene, &rays, &format!("{name}, rays along cell edges"));
    }
}

/// Exact ties in `t` go to the lower index even when the higher-index object
/// is found first, in an earlier leaf or cell: a small square (object 0)
/// inside a large coplanar square (object 1), both in the plane z = 0 with
/// the exact normal, among spheres that make the structures split.
#[test]
fn ties_go_to_the_lower_index_across_cells() {
    let mut text = format!(
        "{RANDOM_SCENE_VIEW}\np 4\n0.25 0.25 0\n1.5 0.25 0\n1.5 1.5 0\n0.25 1.5 0\np 4\n-4 -4 0\n4 -4 0\n4 4 0\n-4 4 0\n"
    );
    let mut rng = SplitMix64(5);
    for _ in 0..40 {
        let c = rng.in_cube(4.0);
        text += &format!("s {} {} {} 0.2\n", c.x, c.y, c.z);
    }
    let scene = parse(&text);
    let mut rays = vec![];
    for i in 0..400 {
        let target = Vec3::new(rng.range(0.25, 1.5), rng.range(0.25, 1.5), 0.0);
        let origin = Vec3::new(rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), 4.0);
        let origin = if i % 2 == 0 { origin } else { -origin };
        rays.push(Ray::new(origin, target - origin, 0.0, f64::INFINITY));
    }
    assert_matches_brute(&scene, &rays, "coplanar squares");
}
