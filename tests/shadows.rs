//! The shadow stages answer every shadow segment as brute force's
//! occlusion query does, segment by segment and in sequence (so that the
//! cache is exercised in every state it reaches): for every exact
//! accelerator, on generated scenes, every SPD scene and both paper scenes,
//! with lights outside the scene, inside it (at the centre of the scene's
//! box, on the octrees' first split planes), at the centre of an object
//! (inside a sphere) and on its surface, on a polygon's vertex, on the
//! scene box's faces and at the scene's own lights, from hit points of primary rays (coherent, as a tile's are) and
//! from random points, at grazing angles among them. And a render's image
//! is the same to the bit with either stage, for every thread count, with
//! the same blocked shadow rays. The same answers come in batches (as a
//! tile's wavefront asks them: every stage, the shadow beams among them,
//! which only batches exercise), and the image is the same in both shading
//! orders, for every tile size.

mod common;

use octobeam::accel::light_buffer::LightBuffer;
use octobeam::accel::shadow_beam::ShadowBeams;
use octobeam::accel::{AccelKind, AccelSpec, Accelerator};
use octobeam::geometry::Primitive;
use octobeam::math::{Ray, Vec3};
use octobeam::method::MethodName;
use octobeam::random::SplitMix64;
use octobeam::render::shadows::{ShadowBatch, ShadowKind, ShadowStructures, Shadows};
use octobeam::render::wavefront::ShadingOrder;
use octobeam::render::RenderSettings;
use octobeam::sampling::SampleGrid;
use octobeam::scene::generate::random_scene;
use octobeam::scene::{Camera, Scene};
use octobeam::stats::{RayCounters, TraceStats};

/// Lights for the segments of `scene`.
fn lights(scene: &Scene, rng: &mut SplitMix64) -> Vec<Vec3> {
    let b = scene.bounds;
    let (centre, size) = (b.centre(), b.diagonal());
    let mut lights: Vec<Vec3> = scene.lights.iter().map(|l| l.position).collect();
    lights.extend([
        centre + Vec3::new(2.0, 1.5, 3.0) * size,
        centre,
        Vec3::new(b.min.x, centre.y, centre.z),
        Vec3::new(centre.x, b.max.y, b.min.z),
    ]);
    for _ in 0..3 {
        lights.push(centre + rng.in_cube(size * 0.5));
    }
    if let Some(Primitive::Sphere(s)) = scene
        .objects
        .iter()
        .find(|o| matches!(o, Primitive::Sphere(_)))
    {
        // Inside a sphere, and touching it.
        lights.push(s.centre);
        lights.push(s.centre + Vec3::new(0.0, 0.0, s.radius));
    }
    if let Some(Primitive::Polygon(p)) = scene
        .objects
        .iter()
        .find(|o| matches!(o, Primitive::Polygon(_)))
    {
        // On a polygon's vertex.
        lights.push(p.vertices()[0]);
    }
    lights
}

/// Points shadow segments start from: hit points of a small image's
/// primary rays, row by row, then random points of the scene's box.
fn starts(scene: &Scene, rng: &mut SplitMix64) -> Vec<Vec3> {
    let brute = AccelSpec::Brute.build(&scene.objects);
    let grid = SampleGrid::new(Camera::new(&scene.view, 24, 18).unwrap(), 1, None);
    let mut counters = RayCounters::default();
    let mut points = Vec::new();
    for y in 0..18 {
        for x in 0..24 {
            let ray = grid.ray(x, y);
            if let Some(hit) = brute.intersect(&ray, &mut counters) {
                points.push(ray.at(hit.t));
            }
        }
    }
    let b = scene.bounds;
    for _ in 0..100 {
        points.push(b.centre() + rng.in_cube(b.diagonal() * 0.5));
    }
    points
}

fn check_scene(scene: &Scene, what: &str) {
    let mut rng = SplitMix64(11);
    let lights = lights(scene, &mut rng);
    let starts = starts(scene, &mut rng);
    let offset = scene.ray_offset();
    let segments: Vec<(usize, Ray)> = lights
        .iter()
        .enumerate()
        .flat_map(|(l, &light)| {
            starts.iter().filter_map(move |&p| {
                let to = light - p;
                let distance = to.length();
                (distance > 0.0).then(|| (l, Ray::new(p, to / distance, offset, distance)))
            })
        })
        .collect();
    let brute = AccelSpec::Brute.build(&scene.objects);
    let mut counters = RayCounters::default();
    let expected: Vec<bool> = segments
        .iter()
        .map(|(_, s)| brute.occluded(s, &mut counters))
        .collect();
    assert!(
        expected.iter().any(|&b| b) && expected.iter().any(|&b| !b),
        "{what}: both answers occur"
    );
    let structures = ShadowStructures {
        light_buffers: lights
            .iter()
            .map(|&light| LightBuffer::new(&scene.objects, light))
            .collect(),
        beams: Some(ShadowBeams::new(&scene.objects)),
    };
    for &kind in AccelKind::all().iter().filter(|k| k.is_exact()) {
        let accel: Box<dyn Accelerator + '_> = AccelSpec::of(kind).build(&scene.objects);
        for stage in ShadowKind::all() {
            let what = format!("{what}, {}, {}", kind.name(), stage.name());
            let mut shadows = Shadows::new(stage, &structures, lights.len(), 2);
            let mut stats = TraceStats::default();
            for (i, ((light, segment), &blocked)) in segments.iter().zip(&expected).enumerate() {
                let depth = 1 + (i % 2) as u32;
                let got =
                    shadows.occluded(&*accel, &scene.objects, segment, *light, depth, &mut stats);
                assert_eq!(
                    got, blocked,
                    "{what}: segment {i} {segment:?} toward light {light}"
                );
            }
            let blocked = expected.iter().filter(|&&b| b).count() as u64;
            assert_eq!(stats.shadow_blocked, blocked);
            assert_eq!(stats.shadow.rays, segments.len() as u64);
            if stage == ShadowKind::Cache {
                assert!(
                    stats.shadow_cache_hits > 0,
                    "{what}: the cache answers some"
                );
            }
            check_batches(
                scene,
                &*accel,
                stage,
                &structures,
                &lights,
                &segments,
                &expected,
                &what,
            );
        }
    }
}

/// The same segments asked in batches per light: all of a light's at once
/// (its primary hits' coherent segments and the random ones), then in
/// batches of 40 and of 7 (some too small for a beam on any face).
#[allow(clippy::too_many_arguments)]
fn check_batches(
    scene: &Scene,
    accel: &dyn Accelerator,
    stage: ShadowKind,
    structures: &ShadowStructures,
    lights: &[Vec3],
    segments: &[(usize, Ray)],
    expected: &[bool],
    what: &str,
) {
    let mut shadows = Shadows::new(stage, structures, lights.len(), 1);
    let mut stats = TraceStats::default();
    let mut batch = ShadowBatch::default();
    let mut asked = 0;
    for size in [usize::MAX, 40, 7] {
        for (l, &position) in lights.iter().enumerate() {
            let of_light: Vec<usize> = (0..segments.len())
                .filter(|&i| segments[i].0 == l)
                .collect();
            for chunk in of_light.chunks(size.min(of_light.len()).max(1)) {
                batch.clear();
                for &i in chunk {
                    batch.push(segments[i].1);
                }
                shadows.answer(
                    accel,
                    &scene.objects,
                    l,
                    position,
                    1,
                    &mut batch,
                    &mut stats,
                );
                for (k, &i) in chunk.iter().enumerate() {
                    assert_eq!(
                        batch.blocked[k], expected[i],
                        "{what}, batches of {size}: segment {i} {:?} toward light {l}",
                        segments[i].1
                    );
                }
                asked += chunk.len() as u64;
            }
        }
    }
    assert_eq!(stats.shadow.rays, asked, "{what}: every segment counted");
    let blocked = 3 * expected.iter().filter(|&&b| b).count() as u64;
    assert_eq!(stats.shadow_blocked, blocked, "{what}");
    if stage == ShadowKind::Beam {
        assert!(stats.shadow_beams > 0, "{what}: beams traced");
        assert!(
            stats.shadow_handed_over > 0,
            "{what}: small parts handed over"
        );
    } else {
        assert_eq!(stats.shadow_beams + stats.shadow_handed_over, 0, "{what}");
    }
}

#[test]
fn generated_scenes() {
    for seed in [1, 2, 3] {
        check_scene(&random_scene(seed, 60), &format!("random scene {seed}"));
    }
}

/// Coincident objects (the same sphere four times, the same square three
/// times, a cone twice) and objects touching along an edge.
#[test]
fn coincident_and_touching_objects() {
    use octobeam::scene::{nff, ParseOptions};
    let text = format!(
        "v\nfrom 0 -6 2\nat 0 0 0\nup 0 0 1\nangle 40\nhither 0.01\nresolution 24 18\n\
         l 3 -4 5\nl -2 2 0.2\nf 0.8 0.6 0.4 0.7 0.3 20 0 1\n{}{}{}\
         p 4\n1 -1 -1\n3 -1 -1\n3 1 -1\n1 1 -1\n",
        "s 0 0 0 1\n".repeat(4),
        "p 4\n-1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n".repeat(3),
        "c 1.5 0 0 0.3 1.5 0 1.5 0.1\n".repeat(2),
    );
    let scene = nff::parse(text.as_bytes(), "<coincident>", &ParseOptions::default()).unwrap();
    check_scene(&scene, "coincident objects");
}

#[test]
fn spd_and_paper_scenes() {
    for name in common::SPD_SCENES {
        check_scene(&common::load_spd(name), name);
    }
    for name in ["paper-random", "paper-cluster"] {
        let scene = Scene::open(std::path::Path::new(name), &Default::default()).unwrap();
        check_scene(&scene, name);
    }
}

#[test]
fn images_are_the_same_with_every_stage_and_order() {
    let paper = |name: &str| Scene::open(std::path::Path::new(name), &Default::default()).unwrap();
    for (scene, what, spp) in [
        (common::load_spd("balls-4"), "balls-4", 4),
        (common::load_spd("teapot-6"), "teapot-6", 1),
        (common::load_spd("gears-4"), "gears-4", 4),
        (Scene::default_scene(), "default scene", 9),
        (paper("paper-random"), "paper-random", 1),
        (random_scene(4, 60), "random scene 4", 4),
    ] {
        let settings = |shadows, shading, tile_pixels| RenderSettings {
            width: 37,
            height: 29,
            spp,
            jitter_seed: Some(3),
            shadows,
            shading,
            tile_pixels,
            ..RenderSettings::for_scene(&scene)
        };
        let bits = |out: &octobeam::render::RenderOutput| -> Vec<[u64; 3]> {
            out.image
                .pixels
                .iter()
                .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
                .collect()
        };
        let mut beams = 0;
        let reference = settings(ShadowKind::Rays, ShadingOrder::DepthFirst, 16);
        let rays = common::render_in_pool(&scene, &reference, 1, MethodName::DEFAULT);
        for stage in ShadowKind::all() {
            for (shading, threads, tile) in [
                (ShadingOrder::DepthFirst, 1, 16),
                (ShadingOrder::Wavefront, 1, 16),
                (ShadingOrder::Wavefront, 2, 16),
                (ShadingOrder::Wavefront, 3, 7),
                (ShadingOrder::Wavefront, 2, 40),
            ] {
                let asked = settings(stage, shading, tile);
                let out = common::render_in_pool(&scene, &asked, threads, MethodName::DEFAULT);
                let how = format!(
                    "{what}, {}, {shading:?}, {threads} threads, tile {tile}",
                    stage.name()
                );
                assert!(bits(&out) == bits(&rays), "{how}: the image differs");
                assert_eq!(out.stats.shadow_blocked, rays.stats.shadow_blocked, "{how}");
                assert_eq!(out.stats.shadow.rays, rays.stats.shadow.rays, "{how}");
                assert_eq!(out.stats.reflected, rays.stats.reflected, "{how}");
                assert_eq!(out.stats.refracted, rays.stats.refracted, "{how}");
                if stage != ShadowKind::Beam && tile == 16 {
                    // The same cache states in either order: the same work
                    // (for every stage but the beams, whose batches are the
                    // wavefront's).
                    let depth_first = settings(stage, ShadingOrder::DepthFirst, 16);
                    let reference =
                        common::render_in_pool(&scene, &depth_first, 1, MethodName::DEFAULT);
                    assert_eq!(out.stats.shadow, reference.stats.shadow, "{how}");
                    assert_eq!(
                        out.stats.shadow_cache_hits, reference.stats.shadow_cache_hits,
                        "{how}"
                    );
                }
                if stage != ShadowKind::Rays && stage != ShadowKind::Beam {
                    assert!(out.stats.shadow_cache_hits > 0 || rays.stats.shadow_blocked == 0);
                }
                if stage == ShadowKind::Beam && shading == ShadingOrder::Wavefront {
                    beams += out.stats.shadow_beams;
                }
            }
        }
        // Tiles of few hits hand every segment over; larger ones trace beams.
        assert!(beams > 0, "{what}: beams traced");
    }
}

/// `--show shadow-cost` pictures the shadow rays' work: the cache's picture
/// differs from the one of rays one by one (it saves work), and both count
/// every shadow ray.
#[test]
fn shadow_cost_pictures_the_shadow_work() {
    use octobeam::render::show::Show;
    let scene = common::load_spd("gears-4");
    let picture = |shadows| {
        let settings = RenderSettings {
            width: 64,
            height: 48,
            show: Some(Show::ShadowCost),
            shadows,
            ..RenderSettings::for_scene(&scene)
        };
        common::render_in_pool(&scene, &settings, 2, MethodName::DEFAULT)
    };
    let (rays, cache) = (picture(ShadowKind::Rays), picture(ShadowKind::Cache));
    assert!(rays.stats.shadow.rays > 0);
    assert_eq!(rays.stats.shadow.rays, cache.stats.shadow.rays);
    let work = |out: &octobeam::render::RenderOutput| {
        out.stats.shadow.intersection_tests + out.stats.shadow.traversal_steps
    };
    assert!(
        work(&cache) < work(&rays),
        "{} vs {}",
        work(&cache),
        work(&rays)
    );
    // Above the legend: the heat of the pictures.
    let heat = |out: &octobeam::render::RenderOutput| -> f64 {
        out.image.pixels[..64 * 30]
            .iter()
            .map(|p| p.x + p.y + p.z)
            .sum()
    };
    assert!(heat(&rays) > 0.0);
    assert_ne!(heat(&rays), heat(&cache));
}

/// With more lights than the light buffers' memory cap allows, the first
/// lights get buffers and the others' shadow rays go to the accelerator:
/// the image is the same to the bit.
#[test]
fn lights_beyond_the_light_buffers_cap_use_the_accelerator() {
    use octobeam::accel::light_buffer::LightBuffer;
    use octobeam::render::shadows::LIGHT_BUFFER_BYTES;
    use octobeam::scene::{nff, ParseOptions};
    let base = Scene::default_scene();
    let fit = LIGHT_BUFFER_BYTES / LightBuffer::max_bytes(base.objects.len());
    let mut text = String::from(
        "v\nfrom 0 -6 2\nat 0 0 0\nup 0 0 1\nangle 40\nhither 0.01\nresolution 24 18\n\
         b 0.1 0.1 0.2\nf 0.8 0.6 0.4 0.7 0.3 20 0 1\ns 0 0 0 1\ns 1.5 0 0.5 0.4\n\
         p 4\n-4 -4 -1\n4 -4 -1\n4 4 -1\n-4 4 -1\n",
    );
    for i in 0..fit + 3 {
        let a = i as f64 * 0.7;
        text += &format!(
            "l {} {} {} 0.05 0.05 0.05\n",
            5.0 * a.cos(),
            5.0 * a.sin(),
            3.0 + (i % 5) as f64
        );
    }
    let scene = nff::parse(text.as_bytes(), "<lights>", &ParseOptions::default()).unwrap();
    let settings = |shadows| RenderSettings {
        shadows,
        ..RenderSettings::for_scene(&scene)
    };
    let rays = common::render_in_pool(&scene, &settings(ShadowKind::Rays), 1, MethodName::DEFAULT);
    let buffered = common::render_in_pool(
        &scene,
        &settings(ShadowKind::LightBuffer),
        2,
        MethodName::DEFAULT,
    );
    assert_eq!(buffered.light_buffers.len(), fit.min(scene.lights.len()));
    assert!(buffered.light_buffers.len() < scene.lights.len());
    assert!(buffered.image.pixels == rays.image.pixels);
    assert_eq!(buffered.stats.shadow_blocked, rays.stats.shadow_blocked);
    assert!(rays.stats.shadow_blocked > 0);
}
