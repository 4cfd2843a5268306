//! The banded and celled inside test of many-vertex polygons gives the crossing test's
//! answer on SPD's gears: every gear face of `gears-4` (144 vertices,
//! concave), at its vertices, just above and below each vertex's `v` (the
//! lines where bands meet), on its edges' midpoints and at random points of
//! its box. (Random concave polygons of 3 to 10,000 vertices and
//! degenerate outlines are the unit tests of `geometry::edge_bands`; the
//! equivalence driver checks every method against brute force on gears-4.)

mod common;

use octobeam::geometry::edge_bands::{crosses_all, EdgeBands, MIN_VERTICES};
use octobeam::geometry::Primitive;
use octobeam::random::SplitMix64;

#[test]
fn gear_faces_answer_as_the_crossing_test() {
    let scene = common::load_spd("gears-4");
    let mut rng = SplitMix64(3);
    let mut faces = 0;
    for object in &scene.objects {
        let Primitive::Polygon(polygon) = object else {
            continue;
        };
        let points = polygon.projected();
        if points.len() < MIN_VERTICES {
            continue;
        }
        faces += 1;
        let bands = EdgeBands::new(points).expect("a gear face has bands");
        assert!(
            bands.classified_share() > 0.5,
            "most of a gear face's box is in cells known inside or outside"
        );
        let (u0, u1) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let (v0, v1) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let mut queries = Vec::new();
        for (i, &a) in points.iter().enumerate() {
            let b = points[(i + 1) % points.len()];
            queries.push(a);
            queries.push(((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0));
            for v in [
                a.1,
                f64::from_bits(a.1.to_bits() + 1),
                f64::from_bits(a.1.to_bits() - 1),
            ] {
                queries.push((rng.range(u0, u1), v));
            }
        }
        for _ in 0..5000 {
            queries.push((rng.range(u0, u1), rng.range(v0, v1)));
        }
        let mut inside = 0;
        for (u, v) in queries {
            let expected = crosses_all(points, u, v);
            assert_eq!(bands.contains(points, u, v), expected, "point {u},{v}");
            inside += expected as usize;
        }
        assert!(inside > 0, "some queries fall inside");
    }
    assert_eq!(faces, 128, "gears-4 has 128 gear faces");
}
