//! The beam tracer against brute force, sample by sample: same object and
//! the same `t` to the bit for every primary sample, over generated scenes and
//! cameras (eye inside, outside, on a split plane, axis-aligned views, wide
//! and narrow angles), every scene in `scenes/`, several resolutions
//! (non-square included), `spp` 1, 4 and 16, regular and jittered,
//! thresholds 0, 1 and huge, and one or several threads.

use octobeam::accel::octree::{Octree, OctreeOptions};
use octobeam::accel::{AccelKind, AccelSpec, Hit};
use octobeam::beam::{BeamNeighbours, BeamOptions};
use octobeam::hits::pixel_hits;
use octobeam::math::Vec3;
use octobeam::method::{Composed, Method, MethodName};
use octobeam::random::SplitMix64;
use octobeam::sampling::SampleGrid;
use octobeam::scene::generate::{random_scene, random_scene_scaled, Generator};
use octobeam::scene::{Camera, Scene, View};
use octobeam::visibility::RayByRay;
use proptest::prelude::*;

mod common;
use common::{assert_primary_exact, load_spd, SPD_SCENES};

#[derive(Clone)]
struct Case {
    width: u32,
    height: u32,
    spp: u32,
    jitter: Option<u64>,
}

const SMALL: Case = Case {
    width: 24,
    height: 17,
    spp: 1,
    jitter: None,
};

fn grid(view: &View, case: &Case) -> SampleGrid {
    SampleGrid::new(
        Camera::new(view, case.width, case.height).unwrap(),
        case.spp,
        case.jitter,
    )
}

fn bits(hits: &[Option<Hit>]) -> Vec<Option<(u32, u64)>> {
    hits.iter().map(|&h| common::bits(h)).collect()
}

/// Beams with `beam`'s options on an octree of `tree`'s, and `accel` for
/// the other rays.
fn beam_method(
    scene: &Scene,
    tree: OctreeOptions,
    beam: BeamOptions,
    accel: AccelKind,
) -> Composed<'_> {
    let mut method = Method::of(MethodName::beam(accel));
    method.beam = Some(beam);
    method.set_octree(|o| *o = tree);
    method.build(&scene.objects)
}

/// Asserts the beam tracer's first hits equal brute force's for `view`.
fn assert_beam_exact(
    scene: &Scene,
    view: &View,
    case: &Case,
    tree_options: OctreeOptions,
    beam: BeamOptions,
    what: &str,
) {
    let g = grid(view, case);
    let accel = [
        AccelKind::OctreeLinks,
        AccelKind::BvhSah,
        AccelKind::OctreeSamet,
    ][beam.threshold % 3];
    let method = beam_method(scene, tree_options, beam, accel);
    assert_primary_exact(scene, &g, &method, [16, 7][beam.threshold % 2], what);
}

/// A build rule suited to meshes (the default is chosen by measurement elsewhere).
const TREE: OctreeOptions = OctreeOptions {
    max_objects: 8,
    max_depth: 8,
    exact_overlap: false,
    mailbox: true,
};

fn defaults() -> (OctreeOptions, BeamOptions) {
    (TREE, BeamOptions::default())
}

fn view(from: Vec3, at: Vec3, up: Vec3, angle: f64) -> View {
    View {
        from,
        at,
        up,
        angle_degrees: angle,
        hither: 1.0,
        width: 16,
        height: 16,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn generated_scenes_and_cameras(seed in any::<u64>(), n in 1usize..80, eye_inside in any::<bool>(),
                                    angle in 5.0f64..150.0, max_objects in 1usize..6, threshold in 0usize..20,
                                    cell_objects in prop::sample::select(vec![0usize, 4, 16, 1000])) {
        let scene = random_scene(seed, n);
        let mut rng = SplitMix64(seed ^ 99);
        let from = if eye_inside { rng.in_cube(3.0) } else { rng.in_cube(3.0).normalize() * 14.0 };
        let v = view(from, rng.in_cube(2.0), rng.in_cube(1.0) + Vec3::new(0.0, 0.0, 0.01), angle);
        prop_assume!(Camera::from_view(&v).is_ok());
        let tree = OctreeOptions { max_objects, max_depth: 8, exact_overlap: seed % 3 == 0, mailbox: seed % 5 != 0 };
        let beam = BeamOptions {
            octree: tree,
            threshold,
            neighbours: BeamNeighbours::all()[(seed % 3) as usize],
            cell_objects,
            mask_below_cells: [0.0, 16.0, 1e9][(seed / 3 % 3) as usize],
        };
        assert_beam_exact(&scene, &v, &SMALL, tree, beam, &format!("seed {seed}"));
    }
}

#[test]
fn eye_on_split_planes_and_axis_aligned_views() {
    let scene = random_scene(7, 120);
    let (tree_options, beam) = defaults();
    let tree = Octree::build(&scene.objects, tree_options);
    let centre = tree.root().centre;
    let children = Octree::octant_box(&tree.root().bounds, centre, 5).centre();
    let axis_views = [
        (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0)),
        (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)),
        (Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)),
        (Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 1.0, 0.0)),
        (Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 0.0)),
    ];
    let eyes = [
        centre,                                             // on all three root split planes
        Vec3::new(centre.x, children.y, children.z),        // on one split plane
        children,                                           // a deeper split point
        centre + Vec3::new(0.0, -30.0, 0.0),                // outside, on two planes
        Vec3::new(tree.root().bounds.max.x, centre.y, 0.3), // on the root's face
    ];
    for (e, &eye) in eyes.iter().enumerate() {
        for (d, &(dir, up)) in axis_views.iter().enumerate() {
            let v = view(eye, eye + dir, up, 60.0);
            assert_beam_exact(
                &scene,
                &v,
                &SMALL,
                tree_options,
                beam,
                &format!("eye {e} view {d}"),
            );
        }
        // Oblique too, so faces on the eye's planes are seen edge-on.
        let v = view(
            eye,
            Vec3::new(0.3, 0.2, -0.1),
            Vec3::new(0.0, 0.0, 1.0),
            70.0,
        );
        assert_beam_exact(
            &scene,
            &v,
            &SMALL,
            tree_options,
            beam,
            &format!("eye {e} oblique"),
        );
    }
}

/// Scenes at the extremes of the numbers a scene may hold: every position
/// and size multiplied by 10^-140 to 10^140 (spheres' silhouettes square
/// their distances, and their row spans multiply squares; polygons' areas
/// square their sides). Beams and bvh-wide's rays stay exact, and every
/// scale hits the same samples as scale 1.
#[test]
fn tiny_and_huge_scales() {
    let (t, b) = defaults();
    let samples_hit = |scene: &Scene| {
        let brute = AccelSpec::Brute.build(&scene.objects);
        let g = grid(&scene.view, &SMALL);
        let mut counters = Default::default();
        (0..SMALL.height)
            .flat_map(|b| (0..SMALL.width).map(move |a| (a, b)))
            .filter(|&(a, b)| brute.intersect(&g.ray(a, b), &mut counters).is_some())
            .count()
    };
    let unscaled = samples_hit(&random_scene_scaled(5, 60, 1.0));
    assert!(unscaled > 50, "{unscaled} samples hit");
    for scale in [1e-140, 1e-100, 1e-85, 1e85, 1e100, 1e140] {
        let scene = random_scene_scaled(5, 60, scale);
        let what = format!("scale {scale:e}");
        assert_beam_exact(&scene, &scene.view, &SMALL, t, b, &what);
        let rays = Method::of(MethodName::rays(AccelKind::BvhWide)).build(&scene.objects);
        assert_primary_exact(&scene, &grid(&scene.view, &SMALL), &rays, 16, &what);
        assert_eq!(samples_hit(&scene), unscaled, "{what}");
    }
}

#[test]
fn wide_and_narrow_angles() {
    let scene = random_scene(11, 100);
    let (t, b) = defaults();
    for angle in [0.5, 10.0, 90.0, 170.0, 179.0] {
        let v = view(
            Vec3::new(2.0, -12.0, 4.0),
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, 1.0),
            angle,
        );
        assert_beam_exact(&scene, &v, &SMALL, t, b, &format!("angle {angle}"));
        let v = view(
            Vec3::new(0.5, -0.5, 0.2),
            Vec3::new(3.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            angle,
        );
        assert_beam_exact(
            &scene,
            &v,
            &SMALL,
            t,
            b,
            &format!("angle {angle}, eye inside"),
        );
    }
}

#[test]
fn thresholds_zero_one_and_huge_and_neighbour_finders() {
    let scene = load_spd("teapot-6");
    for threshold in [0, 1, 8, 1_000_000] {
        for &neighbours in BeamNeighbours::all() {
            let beam = BeamOptions {
                threshold,
                neighbours,
                cell_objects: [0, 64][threshold % 2],
                ..BeamOptions::default()
            };
            assert_beam_exact(
                &scene,
                &scene.view,
                &SMALL,
                TREE,
                beam,
                &format!("threshold {threshold} {neighbours:?}"),
            );
        }
    }
}

/// Resolutions (square and not) and sampling patterns (1, 4 and 16 spp,
/// regular and jittered) every scene is checked at.
fn sampling_cases() -> [Case; 6] {
    [
        Case {
            width: 33,
            height: 33,
            spp: 1,
            jitter: None,
        },
        Case {
            width: 40,
            height: 23,
            spp: 1,
            jitter: None,
        },
        Case {
            width: 12,
            height: 16,
            spp: 4,
            jitter: None,
        },
        Case {
            width: 10,
            height: 10,
            spp: 16,
            jitter: None,
        },
        Case {
            width: 12,
            height: 9,
            spp: 4,
            jitter: Some(5),
        },
        Case {
            width: 8,
            height: 8,
            spp: 16,
            jitter: Some(9),
        },
    ]
}

#[test]
fn every_spd_scene_at_several_resolutions_and_sampling_patterns() {
    let (t, b) = defaults();
    let cases = sampling_cases();
    // Cells: the default cut, and the octree's leaves (the paper's beams).
    let cuts = [
        b,
        BeamOptions {
            cell_objects: 0,
            ..b
        },
    ];
    for name in SPD_SCENES {
        let scene = load_spd(name);
        for (i, case) in cases.iter().enumerate() {
            for b in cuts {
                let what = format!("{name} case {i} cells of {}", b.cell_objects);
                assert_beam_exact(&scene, &scene.view, case, t, b, &what);
            }
        }
    }
}

#[test]
fn same_hits_for_any_thread_count() {
    let scene = load_spd("balls-4");
    let brute = AccelSpec::Brute.build(&scene.objects);
    let tracer = beam_method(&scene, TREE, BeamOptions::default(), AccelKind::BvhSah);
    let case = Case {
        width: 48,
        height: 40,
        spp: 4,
        jitter: Some(1),
    };
    let g = grid(&scene.view, &case);
    let runs: Vec<_> = [1, 2, 3]
        .iter()
        .map(|&n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap();
            bits(&pool.install(|| pixel_hits(&g, &tracer)))
        })
        .collect();
    assert!(
        runs[0] == runs[1] && runs[0] == runs[2],
        "beam hits differ between thread counts"
    );
    assert!(
        runs[0] == bits(&pixel_hits(&g, &RayByRay { accel: &*brute })),
        "beam hits differ from brute force"
    );
}

#[test]
fn both_paper_scenes_at_several_resolutions_and_build_rules() {
    let paper_rule = OctreeOptions {
        max_objects: 2,
        ..OctreeOptions::default()
    };
    for generator in Generator::all() {
        for seed in [1, 2] {
            let scene = generator.scene(seed).unwrap();
            let mut cases = sampling_cases().to_vec();
            cases.push(Case {
                width: 64,
                height: 48,
                spp: 1,
                jitter: None,
            });
            for (i, case) in cases.iter().enumerate() {
                for tree in [OctreeOptions::default(), paper_rule] {
                    for cell_objects in [0, BeamOptions::default().cell_objects] {
                        let what = format!(
                            "{} seed {seed} case {i} {tree:?} cells of {cell_objects}",
                            generator.name()
                        );
                        let beam = BeamOptions {
                            cell_objects,
                            ..BeamOptions::default()
                        };
                        assert_beam_exact(&scene, &scene.view, case, tree, beam, &what);
                    }
                }
            }
        }
    }
}
