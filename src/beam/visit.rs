//! A beam's visit to an occupied cell: the cell's objects, nearest first,
//! each tested only by the beam's samples that its screen rectangle and
//! silhouette may hold ([`super::culling`]) and whose best hit is not
//! already nearer than its box nor on the object itself, and of those only
//! the samples whose own ray enters the object's (grown) box no later than
//! its best hit (Kay & Kajiya's slab test; a polygon's and a sphere's own
//! tests, cut at the best hit, are as cheap, and take its place).
//!
//! Invariants: every hit recorded is a real hit of the sample's own ray,
//! merged by the min-`t` rule (ties to the lower index); a sample leaves the
//! visit's work list only once no later object of the cell can beat its
//! best hit; a sample is *finished* (leaves the beam) only once its best hit
//! lies inside the cell, so before the ray leaves it. A sample that another
//! visit already tested against this cell is not tested again.

use super::convex::Point;
use super::culling::Coverage;
use super::footprint::can_exit_through;
use super::mask::SampleMask;
use super::tile::{stop_timer, Beam, Samples, Tested, TileTrace};
use crate::accel::octree::{Face, NodeId};
use crate::accel::Hit;
use crate::geometry::Primitive;
use crate::math::Aabb;
use crate::scene::Camera;
use std::rc::Rc;

/// A beam's stay in an occupied cell: the cell, its box, the visit's number
/// in the tile and the beam's identifier.
struct Visit {
    cell: NodeId,
    bounds: Aabb,
    /// Whether the beam can leave the cell into another one (else finished
    /// samples need not be told apart).
    leads_on: bool,
    number: u32,
    id: u32,
}

/// One of the visited cell's objects: its index, shape, the distance of
/// its box from the eye, and the box grown for slab tests of its rays (a
/// cone's only: spheres and polygons take their own tests instead).
struct Candidate<'a> {
    index: u32,
    object: &'a Primitive,
    near: f64,
    slab_box: Aabb,
}

impl TileTrace<'_> {
    /// Tests the beam's samples against its occupied cell; returns the
    /// samples still unfinished.
    pub(super) fn visit_cell(&mut self, beam: Beam) -> SampleMask {
        let timer = self.timer();
        let mut mask = match beam.samples {
            Samples::All => self.enumerate(&beam.polygon, &Samples::All),
            Samples::Mask(mask) => Rc::try_unwrap(mask).unwrap_or_else(|shared| (*shared).clone()),
        };
        stop_timer(timer, &mut self.stats.beam.enumeration_nanos);
        // Objects are culled against the screen rectangle of the samples
        // themselves: a sample within `eps` of every edge of a sharp corner
        // may lie further than `eps` outside the polygon's bounding box.
        let Some((columns, rows)) = mask.bounds() else {
            return mask;
        };
        let (lo, hi) = self.lattice.rectangle_of(columns, rows);
        let timer = self.timer();
        if self.traces.is_some() {
            mask.for_each(|s| self.charge(s, 1, beam.id));
        }
        let cell = beam.cell;
        let (tracer, view) = (self.tracer, self.view);
        // The samples still to test in this visit: a sample leaves once its
        // best hit is nearer than the next object's box (then than all the
        // rest, nearer first), or once found tested here in another visit.
        let mut pending = std::mem::take(&mut self.state.pending);
        pending.clone_from(&mask);
        let mut pending_count = pending.count();
        self.state.visits += 1;
        let tree = tracer.tree();
        let bounds = tree.node(cell).bounds;
        let root = tree.root().bounds;
        let leads_on = Face::ALL.into_iter().any(|face| {
            let a = face.axis();
            can_exit_through(&self.grid.camera, &bounds, face)
                && if face.positive() {
                    bounds.max[a] < root.max[a]
                } else {
                    bounds.min[a] > root.min[a]
                }
        });
        let visit = Visit {
            cell,
            number: self.state.visits,
            bounds,
            leads_on,
            id: beam.id,
        };
        let regular = self.grid.jitter_seed.is_none();
        let eye = self.grid.camera.eye;
        let width = self.lattice.tile.width();
        let eps = self.eps;
        let mut below = std::mem::take(&mut self.state.below);
        let objects = if tracer.cells.objects(cell).len() > WALK_ABOVE {
            self.objects_below(cell, lo, hi, &mut below);
            &below[..]
        } else {
            tracer.cells.objects_in(&view.by_distance, cell)
        };
        for &o in objects {
            if pending_count == 0 {
                break;
            }
            let rect = view.rectangles[o as usize];
            if rect.max.0 < lo.0 - eps
                || rect.min.0 > hi.0 + eps
                || rect.max.1 < lo.1 - eps
                || rect.min.1 > hi.1 + eps
            {
                continue;
            }
            let (Some(columns), Some(rows)) = (
                self.lattice.columns_meeting(rect.min.0, rect.max.0),
                self.lattice.rows_meeting(rect.min.1, rect.max.1),
            ) else {
                continue;
            };
            let object = &tracer.objects[o as usize];
            let candidate = Candidate {
                index: o,
                object,
                near: view.near[o as usize],
                slab_box: match object {
                    Primitive::Cone(_) => {
                        slab_box(&tree.object_bounds[o as usize], eye, tree.margin)
                    }
                    _ => Aabb::EMPTY,
                },
            };
            let Some((first, last)) = pending.held_rows_in(rows) else {
                continue;
            };
            for row in first..=last {
                if !regular {
                    // Jittered: each sample's own point against the silhouette.
                    pending_count -= pending.retain_in((row, row), columns, |s| {
                        self.test_sample(&mut mask, &visit, &candidate, row, s, |trace| {
                            let p = trace.state.points[s];
                            if rect.contains(p) {
                                view.coverage(o as usize, p)
                            } else {
                                Coverage::Outside
                            }
                        })
                    });
                    continue;
                }
                // Regular: a row's samples share one y, so the silhouette
                // cuts the row once.
                let y = self.state.points[(row * width) as usize].1;
                let (maybe, inside) = view.row_spans(o as usize, y);
                let Some(columns) = self.lattice.columns_meeting(maybe.0, maybe.1) else {
                    continue;
                };
                let inside = self.lattice.columns_within(inside.0, inside.1);
                pending_count -= pending.retain_in((row, row), columns, |s| {
                    let column = s as u32 - row * width;
                    self.test_sample(&mut mask, &visit, &candidate, row, s, |_| {
                        if inside.is_some_and(|(a, b)| a <= column && column <= b) {
                            Coverage::Inside
                        } else {
                            Coverage::Unsure
                        }
                    })
                });
            }
        }
        self.state.pending = pending;
        self.state.below = below;
        stop_timer(timer, &mut self.stats.beam.intersection_nanos);
        mask
    }

    /// Into `objects`, nearest first (the order of the cell's own list),
    /// once each: the objects of the leaves below `cell` whose screen
    /// rectangles meet the samples' rectangle from `lo` to `hi`. Every hit
    /// of a sample's ray inside the cell lies in a leaf the ray passes
    /// through, which holds the object (the octree's margins), and whose
    /// rectangle holds the sample; a hit outside the cell is found in the
    /// cell that holds it, which the ray reaches first.
    fn objects_below(&mut self, cell: NodeId, lo: Point, hi: Point, objects: &mut Vec<u32>) {
        let (tree, view, eps) = (self.tracer.tree(), self.view, self.eps);
        let state = &mut *self.state;
        let count = tree.object_bounds.len();
        if state.taken.len() < count {
            state.taken.resize(count, 0);
        }
        state.walks = state.walks.wrapping_add(1);
        if state.walks == 0 {
            state.taken.fill(0);
            state.walks = 1;
        }
        let walk = state.walks;
        objects.clear();
        state.walk.clear();
        state.walk.push(cell);
        while let Some(id) = state.walk.pop() {
            self.stats.primary.node_visits += 1;
            if !view.node_rectangles[id as usize].meets(lo, hi, eps) {
                continue;
            }
            let node = tree.node(id);
            if node.is_leaf() {
                for &o in tree.objects(id) {
                    let taken = &mut state.taken[o as usize];
                    if *taken != walk {
                        *taken = walk;
                        objects.push(o);
                    }
                }
            } else {
                state.walk.extend((0..8).map(|octant| node.child(octant)));
            }
        }
        objects.sort_unstable_by_key(|&o| view.rank[o as usize]);
    }

    /// Counts sample `s`'s test by an object's own intersection test (for
    /// beam `id`) and returns its range: the primary range cut one float
    /// above the sample's best hit, so that a tie is still found.
    #[inline]
    fn own_test_range(&mut self, s: usize, id: u32) -> (f64, f64) {
        self.stats.primary.intersection_tests += 1;
        self.charge(s, 1, id);
        let best = self.best[s].map_or(f64::INFINITY, |hit| hit.t.next_up());
        (Camera::PRIMARY_RANGE.0, best)
    }

    /// Sample `s`, of tile row `row`, against the visited cell's object
    /// `candidate`: whether `s` stays pending for the cell's later objects
    /// (not once its best hit is nearer than the object's box). `coverage`
    /// says where its ray passes, asked only when the object can still
    /// matter. A sample is finished, and leaves `mask`, once its best hit
    /// lies in the cell, so before the ray leaves it (the point rounded
    /// within far less than the octree's margin, and every object within
    /// the margin of the cell is one of its own); such a hit is on one of
    /// the cell's objects, so this is seen when that object is tested, or
    /// skipped as the best one.
    #[inline]
    fn test_sample(
        &mut self,
        mask: &mut SampleMask,
        visit: &Visit,
        candidate: &Candidate,
        row: u32,
        s: usize,
        coverage: impl FnOnce(&Self) -> Coverage,
    ) -> bool {
        let o = candidate.index;
        if self.best[s].is_some_and(|hit| hit.t < candidate.near) {
            return false;
        }
        // Another visit to this cell already tested the sample against all
        // of its objects (leaving the visit's pending samples only by this
        // distance test, which stays true).
        let tested = &mut self.state.tested[s];
        if tested.cell != visit.cell {
            *tested = Tested {
                cell: visit.cell,
                visit: visit.number,
            };
        } else if tested.visit != visit.number {
            self.stats.beam.samples_tested_again += 1;
            return false;
        }
        if self.best[s].is_none_or(|hit| hit.object != o) {
            let coverage = coverage(self);
            if coverage == Coverage::Outside {
                return true;
            }
            let hit_t = if coverage == Coverage::Inside {
                self.stats.primary.intersection_tests += 1;
                self.charge(s, 1, visit.id);
                candidate.object.intersect_inside_outline(
                    self.grid.camera.eye,
                    self.state.directions[s],
                    Camera::PRIMARY_RANGE,
                )
            } else if let Primitive::Polygon(polygon) = candidate.object {
                // A polygon's own test, cut at the best hit, costs no more
                // than a slab test would: the plane's `t` decides first.
                let range = self.own_test_range(s, visit.id);
                polygon.intersect_along(self.grid.camera.eye, self.state.directions[s], range)
            } else if let Primitive::Sphere(sphere) = candidate.object {
                // Likewise a sphere's (a cone's costs more, and its long box
                // is the per-ray depth test its distance cannot be).
                let range = self.own_test_range(s, visit.id);
                sphere.intersect_along(self.grid.camera.eye, self.state.directions[s], range)
            } else {
                // The ray's own interval in the object's box, up to its
                // best hit (ties included).
                let ray = self.ray(s);
                self.stats.primary.box_tests += 1;
                let (enter, exit) = candidate.slab_box.slab_unclipped(&ray);
                let best = self.best[s].map_or(f64::INFINITY, |hit| hit.t);
                if !(enter <= exit && exit >= 0.0 && enter <= best) {
                    return true;
                }
                self.stats.primary.intersection_tests += 1;
                self.charge(s, 1, visit.id);
                candidate.object.intersect(&ray)
            };
            let Some(t) = hit_t else {
                return true;
            };
            self.best[s] = Hit::earliest(self.best[s], Some(Hit { t, object: o }));
        }
        let eye = self.grid.camera.eye;
        if visit.leads_on
            && self.best[s].is_some_and(|hit| {
                visit
                    .bounds
                    .contains(eye + self.state.directions[s] * hit.t)
            })
        {
            mask.remove(row, s);
        }
        true
    }
}

/// Cells of more objects than this take them from the leaves the samples
/// can reach ([`TileTrace::objects_below`]); smaller ones go through their
/// whole list.
const WALK_ABOVE: usize = 64;

/// An object's box (already grown by the octree's `margin`) grown further
/// by `margin` and 10^-9 of the largest coordinate of it and the `eye`: far
/// above the rounding of a slab test and of a hit point, so that the slab
/// interval of a ray holds the `t` of each of its hits on the object.
fn slab_box(bounds: &Aabb, eye: crate::math::Vec3, margin: f64) -> Aabb {
    bounds.expanded(margin + 1e-9 * bounds.magnitude().max(eye.abs().max_component()))
}
