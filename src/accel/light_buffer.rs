//! The light buffer of Haines & Greenberg ("The Light Buffer: A
//! Shadow-Testing Accelerator", IEEE CG&A 6(9), 1986): for one point light,
//! a cube around the light whose six faces are divided into `side x side`
//! cells of direction; each cell lists the objects whose bounding box, seen
//! from the light, covers its directions, nearest first. A shadow segment
//! from a point toward the light looks up the one cell its direction falls
//! in and tests the cell's objects in order, stopping at the first blocker
//! or at the first object whose box lies farther from the light than the
//! point.
//!
//! Exactness (every answer brute force's `occluded` for the same segment):
//! an object hit by the segment at some `t` in `(t_min, t_max)` has the
//! computed point `q = ray.at(t)` strictly inside its padded reference box
//! (the bounding-volume hierarchies' fact, [`super::bvh`]), on the
//! segment's line, which passes the light within a few units in the last
//! place of `7 S` (`S` the largest coordinate magnitude of the boxes and the
//! light); so the direction of `q` from the light differs from the
//! segment's by at most about `7e-15 S / |q - L|`. Boxes within
//! [`NEAR_LIGHT`]` * S` of the light are listed for every direction; for
//! every other box `|q - L| >= 1e-4 S`, the angle is below `1e-10` and the
//! tangent error below `2e-10`, far inside the [`TANGENT_MARGIN`] of `1e-8`
//! its footprint is widened by. The cell of a tangent is computed by one
//! expression for footprints and look-ups, monotone in the tangent, so the
//! segment's cell lists the object. The distance test only skips boxes
//! farther from the light than the point itself (with a relative margin),
//! which no point of the segment can reach. The objects found are tested
//! with [`Primitive::intersect`] on the segment's own ray, like every
//! method. (`docs/design/light-buffer.md` has the argument at length.)
//!
//! Invariants: cells are numbered `face * side^2 + row * side + column`,
//! faces `2 * axis + (direction negative)`, each face's cells covering its
//! window (the tangents its footprints span); within a cell objects are in
//! increasing order of their boxes' (conservative) distance from the light,
//! ties in index order; `side` is a power of two from 1 to [`MAX_SIDE`],
//! the largest for which the cells number at most [`CELLS_PER_OBJECT`] per
//! object (down to 8) and the lists hold at most [`REFS_PER_OBJECT`]
//! references per object (at least [`MIN_REFS`], at most `2^31`).

use super::bvh::reference_boxes;
use crate::geometry::Primitive;
use crate::math::{f32_down, Aabb, Ray, Vec3};
use crate::stats::RayCounters;

/// Boxes nearer the light than this times the scene's scale are listed for
/// every direction.
pub const NEAR_LIGHT: f64 = 1e-4;
/// Cells along a face's side, at most.
pub const MAX_SIDE: u32 = 512;
/// References per object the lists may hold (the resolution halves until
/// they fit).
pub const REFS_PER_OBJECT: usize = 32;
/// Cells per object, at most (down to sides of 8).
pub const CELLS_PER_OBJECT: usize = 64;
/// References the lists may always hold.
pub const MIN_REFS: usize = 1 << 20;
/// References the lists never exceed above a side of 1 (where they hold
/// at most six per object), so that cell offsets fit in `u32`.
pub const MAX_REFS: usize = 1 << 31;

/// An object of a cell's list with its box's distance from the light,
/// rounded down.
#[derive(Clone, Copy, Debug)]
struct Entry {
    object: u32,
    near: f32,
}

/// The part of a face the buffer divides into cells: per tangent axis, the
/// tangents from `low` to `low + side / scale`.
#[derive(Clone, Copy, Debug)]
struct Window {
    low: [f64; 2],
    /// Cells per unit of tangent.
    scale: [f64; 2],
}

/// A box as seen from the light on one face: its tangent ranges.
#[derive(Clone, Copy, Debug)]
struct Footprint {
    entry: Entry,
    face: usize,
    tangents: [[f64; 2]; 2],
}

/// The light buffer of one point light.
pub struct LightBuffer {
    light: Vec3,
    side: u32,
    windows: [Window; 6],
    /// Cell `c`'s objects are `entries[starts[c]..starts[c + 1]]`.
    starts: Vec<u32>,
    entries: Vec<Entry>,
    /// Objects whose boxes come within [`NEAR_LIGHT`] of the light: tested
    /// for every direction, before the cell's (all nearer the light than
    /// any object of the cells).
    everywhere: Vec<Entry>,
}

/// How far a footprint's tangent ranges are widened: far above the
/// directions' rounding (see the module's doc).
pub const TANGENT_MARGIN: f64 = 1e-8;
/// The narrowest window, in tangent units.
const MIN_WINDOW: f64 = 1e-6;

impl LightBuffer {
    /// The light buffer of the light at `light` over `objects`.
    pub fn new(objects: &[Primitive], light: Vec3) -> LightBuffer {
        let boxes = reference_boxes(objects);
        let scale = scale(box_scale(&boxes), light);
        // Objects by their boxes' distance from the light, then index.
        let mut order: Vec<(f32, u32)> = boxes
            .iter()
            .enumerate()
            .map(|(i, b)| (distance_below(b, light), i as u32))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut everywhere = Vec::new();
        let mut footprints = Vec::new();
        for (near, object) in order {
            let entry = Entry { object, near };
            if f64::from(near) < NEAR_LIGHT * scale {
                everywhere.push(entry);
            } else {
                faces_seen(&boxes[object as usize], light, entry, &mut footprints);
            }
        }
        // Each face's window: the tangents its footprints span.
        let mut spans = [[[f64::INFINITY, f64::NEG_INFINITY]; 2]; 6];
        for f in &footprints {
            for (span, t) in spans[f.face].iter_mut().zip(&f.tangents) {
                *span = [span[0].min(t[0]), span[1].max(t[1])];
            }
        }
        let budget = (REFS_PER_OBJECT * objects.len()).clamp(MIN_REFS, MAX_REFS);
        let mut side = MAX_SIDE;
        while side > 8 && 6 * (side * side) as usize > CELLS_PER_OBJECT * objects.len() {
            side /= 2;
        }
        let (windows, ranges) = loop {
            let windows = spans.map(|span| Window::over(span, side));
            let ranges: Vec<[[u32; 2]; 2]> = footprints
                .iter()
                .map(|f| windows[f.face].cells(&f.tangents, side))
                .collect();
            let refs: usize = ranges
                .iter()
                .map(|[c, r]| (c[1] - c[0] + 1) as usize * (r[1] - r[0] + 1) as usize)
                .sum();
            if refs <= budget || side == 1 {
                break (windows, ranges);
            }
            side /= 2;
        };
        // Counting sort of the references by cell, keeping the objects'
        // order of distance within each cell.
        let cells = 6 * (side * side) as usize;
        let mut starts = vec![0u32; cells + 1];
        let cells_of = |face: usize, [c, r]: [[u32; 2]; 2]| {
            let side = side as usize;
            (r[0]..=r[1]).flat_map(move |row| {
                (c[0]..=c[1]).map(move |col| (face * side + row as usize) * side + col as usize)
            })
        };
        for (f, &range) in footprints.iter().zip(&ranges) {
            for cell in cells_of(f.face, range) {
                starts[cell + 1] += 1;
            }
        }
        for c in 0..cells {
            starts[c + 1] += starts[c];
        }
        let mut next = starts.clone();
        let mut entries = vec![
            Entry {
                object: 0,
                near: 0.0
            };
            starts[cells] as usize
        ];
        for (f, &range) in footprints.iter().zip(&ranges) {
            for cell in cells_of(f.face, range) {
                entries[next[cell] as usize] = f.entry;
                next[cell] += 1;
            }
        }
        LightBuffer {
            light,
            side,
            windows,
            starts,
            entries,
            everywhere,
        }
    }

    /// An upper bound of the bytes a light buffer over `objects` objects
    /// holds, by the resolution rule.
    pub fn max_bytes(objects: usize) -> usize {
        let most_cells = 6 * (MAX_SIDE * MAX_SIDE) as usize;
        let cells = (CELLS_PER_OBJECT * objects).max(6 * 8 * 8).min(most_cells);
        let refs = (REFS_PER_OBJECT * objects).max(MIN_REFS).max(6 * objects);
        let entry = std::mem::size_of::<Entry>();
        4 * (cells + 1) + entry * (refs + objects)
    }

    /// An object hit by `segment`, a ray from a point toward this light
    /// whose `t_max` is the light's distance, if any: the first found.
    pub fn occluder(
        &self,
        objects: &[Primitive],
        segment: &Ray,
        counters: &mut RayCounters,
    ) -> Option<u32> {
        let w = segment.origin - self.light;
        // Beyond the point's own distance (with a relative margin) no box
        // can hold a point of the segment.
        let reach = segment.t_max * (1.0 + 1e-9);
        let cell = self.cell(w);
        counters.traversal_steps += 1;
        counters.leaves_visited += 1;
        let list = &self.entries[self.starts[cell] as usize..self.starts[cell + 1] as usize];
        for entry in self.everywhere.iter().chain(list) {
            if f64::from(entry.near) > reach {
                break;
            }
            counters.intersection_tests += 1;
            if objects[entry.object as usize].intersect(segment).is_some() {
                return Some(entry.object);
            }
        }
        None
    }

    /// The cell of the direction `w` from the light (not zero): that of its
    /// face and tangents ([`face_and_tangents`]; outside the face's window,
    /// the nearest cell).
    #[inline]
    fn cell(&self, w: Vec3) -> usize {
        let (face, [u, v]) = face_and_tangents(w);
        let window = &self.windows[face];
        let col = window.cell(0, u, self.side) as usize;
        let row = window.cell(1, v, self.side) as usize;
        (face * self.side as usize + row) * self.side as usize + col
    }

    /// The structure report: cells, references, bytes.
    pub fn structure(&self) -> serde_json::Value {
        serde_json::json!({
            "side": self.side,
            "cells": self.starts.len() - 1,
            "references": self.entries.len(),
            "everywhere": self.everywhere.len(),
            "bytes": std::mem::size_of_val(self.starts.as_slice())
                + std::mem::size_of_val(self.entries.as_slice())
                + std::mem::size_of_val(self.everywhere.as_slice()),
        })
    }
}

/// The face of the cube around the light that the direction `w` (not
/// zero) passes through, the one of its largest component (ties to the
/// lower axis), numbered `2 * axis + (component negative)`, and its
/// tangents there: the next two components (cyclically) over the largest.
/// One expression for footprints' cells and look-ups alike.
#[inline]
pub fn face_and_tangents(w: Vec3) -> (usize, [f64; 2]) {
    let a = [w.x.abs(), w.y.abs(), w.z.abs()];
    let axis = if a[0] >= a[1] && a[0] >= a[2] {
        0
    } else if a[1] >= a[2] {
        1
    } else {
        2
    };
    let face = 2 * axis + usize::from(w[axis] < 0.0);
    (
        face,
        [w[(axis + 1) % 3] / a[axis], w[(axis + 2) % 3] / a[axis]],
    )
}

/// The largest coordinate magnitude of `boxes`.
pub fn box_scale(boxes: &[Aabb]) -> f64 {
    boxes.iter().fold(0.0_f64, |s, b| s.max(b.magnitude()))
}

/// The scale `S` of the module's argument: the largest coordinate
/// magnitude of the boxes (`box_scale`) and the light.
pub fn scale(box_scale: f64, light: Vec3) -> f64 {
    box_scale.max(light.abs().max_component())
}

/// The distance from `light` to the box `b` (zero inside it), rounded down
/// with a relative margin for its own rounding.
pub fn distance_below(b: &Aabb, light: Vec3) -> f32 {
    f32_down(b.distance_to(light) * (1.0 - 1e-9))
}

/// The tangent ranges of the box `b` seen from `light` on face `face`
/// (clipped to the face; not widened), if it is seen there: they hold the
/// tangents of every point of the box in front of the face's plane.
pub fn footprint_on(b: &Aabb, light: Vec3, face: usize) -> Option<[[f64; 2]; 2]> {
    let (axis, negative) = (face / 2, face % 2 == 1);
    let lo = b.min - light;
    let hi = b.max - light;
    let (z0, z1) = if negative {
        (-hi[axis], -lo[axis])
    } else {
        (lo[axis], hi[axis])
    };
    if z1 <= 0.0 {
        return None;
    }
    // Points of the box on the light's side of the face's plane reach
    // tangents without bound: the smallest positive depth.
    let z0 = z0.max(f64::MIN_POSITIVE);
    let range = |t: usize| {
        let (x0, x1) = (lo[t], hi[t]);
        let low = (x0 / z0).min(x0 / z1);
        let high = (x1 / z0).max(x1 / z1);
        // A NaN bound (infinite coordinates) takes the whole face.
        [
            if low.is_nan() { -1.0 } else { low.max(-1.0) },
            if high.is_nan() { 1.0 } else { high.min(1.0) },
        ]
    };
    let tangents = [range((axis + 1) % 3), range((axis + 2) % 3)];
    tangents.iter().all(|t| t[0] <= t[1]).then_some(tangents)
}

/// Pushes onto `faces` the faces on which the box `b` is seen from
/// `light`, with its tangent ranges there (clipped to the face).
fn faces_seen(b: &Aabb, light: Vec3, entry: Entry, faces: &mut Vec<Footprint>) {
    for face in 0..6 {
        if let Some(tangents) = footprint_on(b, light, face) {
            faces.push(Footprint {
                entry,
                face,
                tangents,
            });
        }
    }
}

impl Window {
    /// The window of `side` cells over the tangent spans `span` of a face's
    /// footprints, at least [`MIN_WINDOW`] wide (widened about its centre);
    /// the whole face when it has none.
    fn over(span: [[f64; 2]; 2], side: u32) -> Window {
        let mut window = Window {
            low: [-1.0; 2],
            scale: [side as f64 / 2.0; 2],
        };
        for (t, &[low, high]) in span.iter().enumerate() {
            if low > high {
                continue;
            }
            let width = (high - low).max(MIN_WINDOW);
            window.low[t] = (low + high) / 2.0 - width / 2.0;
            window.scale[t] = side as f64 / width;
        }
        window
    }

    /// The cells of the tangent ranges `tangents`, widened by
    /// [`TANGENT_MARGIN`] and clipped to the window. The cell of a tangent
    /// is computed as the look-up computes it, and monotone in it.
    fn cells(&self, tangents: &[[f64; 2]; 2], side: u32) -> [[u32; 2]; 2] {
        std::array::from_fn(|t| {
            [
                self.cell(t, tangents[t][0] - TANGENT_MARGIN, side),
                self.cell(t, tangents[t][1] + TANGENT_MARGIN, side),
            ]
        })
    }

    /// The cell along tangent axis `t` of the tangent `u` (beyond the
    /// window, the nearest end).
    #[inline]
    fn cell(&self, t: usize, u: f64, side: u32) -> u32 {
        let at = ((u - self.low[t]) * self.scale[t]).floor();
        at.clamp(0.0, (side - 1) as f64) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::{Accelerator, BruteForce};
    use crate::random::SplitMix64;
    use crate::scene::generate::random_scene;
    use crate::scene::Scene;

    /// Lights that stress the buffer: far away (a narrow window), at an
    /// object's centre and on its surface (boxes listed everywhere), at a
    /// polygon's vertex, on the scene box's corner, edge and faces (boxes
    /// straddling faces of the cube), and at random inside the scene.
    fn lights(scene: &Scene, rng: &mut SplitMix64) -> Vec<Vec3> {
        let b = scene.bounds;
        let (centre, size) = (b.centre(), b.diagonal());
        let mut lights = vec![
            centre + Vec3::new(3.0, 2.0, 1e5) * size,
            centre + Vec3::new(1e7, -1e7, 1e7) * size,
            b.min,
            Vec3::new(b.min.x, b.max.y, centre.z),
            Vec3::new(centre.x, centre.y, b.max.z),
            centre,
        ];
        for object in &scene.objects {
            match object {
                Primitive::Sphere(s) if lights.len() < 10 => {
                    lights.push(s.centre);
                    lights.push(s.centre + Vec3::new(s.radius, 0.0, 0.0));
                }
                Primitive::Polygon(p) if lights.len() < 12 => lights.push(p.vertices()[0]),
                _ => {}
            }
        }
        lights.extend((0..4).map(|_| centre + rng.in_cube(size * 0.5)));
        lights
    }

    /// Every segment's answer is brute force's, from hit points of rays
    /// through the scene and from random points.
    fn check(scene: &Scene) -> (usize, usize) {
        let mut rng = SplitMix64(5);
        let brute = BruteForce::new(&scene.objects);
        let mut counters = RayCounters::default();
        let b = scene.bounds;
        let mut points = Vec::new();
        for _ in 0..300 {
            let (from, to) = (
                rng.in_cube(b.diagonal()),
                b.centre() + rng.in_cube(b.diagonal() * 0.5),
            );
            let ray = Ray::new(from, to - from, 0.0, f64::INFINITY);
            if let Some(hit) = brute.intersect(&ray, &mut counters) {
                points.push(ray.at(hit.t));
            }
            points.push(to);
        }
        let (mut blocked, mut everywhere) = (0, 0);
        for light in lights(scene, &mut rng) {
            let buffer = LightBuffer::new(&scene.objects, light);
            everywhere += buffer.everywhere.len();
            assert!(buffer.side.is_power_of_two() && buffer.side <= MAX_SIDE);
            let budget = (REFS_PER_OBJECT * scene.objects.len()).clamp(MIN_REFS, MAX_REFS);
            assert!(buffer.entries.len() <= budget || buffer.side == 1);
            let bytes = buffer.structure()["bytes"].as_u64().unwrap() as usize;
            assert!(bytes <= LightBuffer::max_bytes(scene.objects.len()));
            for &p in &points {
                let to = light - p;
                let distance = to.length();
                if distance == 0.0 {
                    continue;
                }
                let segment = Ray::new(p, to / distance, scene.ray_offset(), distance);
                let expected = brute.occluded(&segment, &mut counters);
                let got = buffer.occluder(&scene.objects, &segment, &mut counters);
                assert_eq!(got.is_some(), expected, "light {light:?}, point {p:?}");
                if let Some(object) = got {
                    assert!(scene.objects[object as usize].intersect(&segment).is_some());
                }
                blocked += usize::from(expected);
            }
        }
        (blocked, everywhere)
    }

    #[test]
    fn answers_as_brute_force_on_generated_scenes() {
        for seed in [1, 2, 3, 4] {
            let (blocked, everywhere) = check(&random_scene(seed, 80));
            assert!(blocked > 100, "seed {seed}: {blocked} blocked");
            assert!(everywhere > 0, "seed {seed}: a light inside a box");
        }
    }

    #[test]
    fn answers_as_brute_force_on_spd_scenes() {
        for name in ["gears-4", "tetra-6", "mount-6", "rings-7"] {
            let (blocked, _) = check(&crate::scene::spd_scene(name));
            assert!(blocked > 100, "{name}: {blocked} blocked");
        }
    }

    #[test]
    fn a_distant_light_gets_a_narrow_window() {
        let scene = random_scene(1, 80);
        let far = scene.bounds.centre() + Vec3::new(0.0, 0.0, 1e6 * scene.bounds.diagonal());
        let buffer = LightBuffer::new(&scene.objects, far);
        // The scene, seen on one face, fills its window: a quarter of a
        // face's cells hold objects at least.
        let face = &buffer.starts[..=(buffer.side * buffer.side) as usize * 6];
        let occupied = face.windows(2).filter(|w| w[1] > w[0]).count();
        assert!(
            occupied * 4 > (buffer.side * buffer.side) as usize,
            "{occupied} cells"
        );
    }
}
