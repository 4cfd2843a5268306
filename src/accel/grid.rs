//! The uniform grid with 3D-DDA traversal (Amanatides & Woo 1987, "A fast
//! voxel traversal algorithm for ray tracing").
//!
//! The grid covers the octree's root box (the scene's box grown by the
//! margin, [`GrownBounds`]) with `nx * ny * nz` cells; an object is stored in
//! every cell its grown box overlaps (closed intervals). By default the
//! resolution gives about `lambda * N` cells for `N` objects: the cells are
//! as close to cubes as the box allows (per-axis counts proportional to the
//! box's extents, an axis too thin for one cell getting one), and
//! `lambda` = [`DEFAULT_LAMBDA`], chosen by measurement (`docs/design/defaults.md`,
//! sweep `grid-lambda` of `docs/bench/sweeps.sh`): balls-4, teapot-6, gears-4, paper-random
//! and paper-cluster at 512x512 with primary and shadow rays, lambda in
//! {1, 2, 4, 8, 16, 32}, the least process CPU time of seven interleaved
//! runs over the scene's best, summed: 6.21, 5.56, 5.53, 5.72, 6.36, 7.40.
//! The optimum is flat from 2 to 8; coarse grids lose on balls-4 (a small
//! cluster on a large floor, which needs fine cells), fine ones on cell
//! steps everywhere else.
//!
//! Traversal walks cell to cell, always across the plane of smallest
//! parameter, as in 3D-DDA. One difference from the paper, for exactness:
//! the next plane's parameter is computed from the plane's coordinate,
//! `(plane - o) / d`, rather than accumulated by adding `tDelta`, so the cell
//! boundaries the traversal sees are the very `f64` planes the build used.
//!
//! Invariants (checked by [`Grid::validate`]): each cell holds exactly the
//! objects whose grown boxes overlap it, ascending; plane coordinates are
//! non-decreasing, the first and last being the box's faces. Closest hits
//! follow the same exact rule as the octree traversals: the best hit over
//! the cells visited, stopping after the first cell whose exit parameter is
//! at or past the best `t`; an axis the ray does not move along
//! (`inv_dir` infinite) is never stepped, so no NaN arises.

use super::candidates::{self, CellWalk};
use super::octree::GrownBounds;
use super::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::math::{Aabb, Ray, Vec3};
use crate::stats::RayCounters;

/// Default cells per object.
pub const DEFAULT_LAMBDA: f64 = 4.0;

/// The most cells a grid may have; finer resolutions are scaled down.
pub const MAX_CELLS: u64 = 1 << 24;

/// The most object references per object (plus a floor of 2^20): where
/// large objects would fill more, the resolution is halved until they fit,
/// so no scene can make the grid outgrow memory.
pub const MAX_REFS_PER_OBJECT: u64 = 64;

/// The grid's build options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridOptions {
    /// Cells per axis; `None` for about `lambda` cells per object.
    pub resolution: Option<[u32; 3]>,
    /// Cells per object when the resolution is not given.
    pub lambda: f64,
    /// Test each object at most once per ray even when it sits in several
    /// cells.
    pub mailbox: bool,
}

impl Default for GridOptions {
    fn default() -> GridOptions {
        GridOptions {
            resolution: None,
            lambda: DEFAULT_LAMBDA,
            mailbox: true,
        }
    }
}

/// A uniform grid over a scene's objects.
pub struct Grid<'s> {
    objects: &'s [Primitive],
    bounds: Aabb,
    resolution: [usize; 3],
    /// The `n + 1` plane coordinates of every axis.
    planes: [Vec<f64>; 3],
    /// Cell `c`'s objects are `refs[cell_start[c]..cell_start[c + 1]]`.
    cell_start: Vec<u32>,
    refs: Vec<u32>,
    object_bounds: Vec<Aabb>,
    lambda: Option<f64>,
    mailbox: bool,
    /// Times the resolution was halved to keep the references within budget.
    coarsened: u32,
}

/// The cells per axis for about `lambda * objects` cells over a box of
/// extents `extent`.
pub fn auto_resolution(extent: Vec3, objects: usize, lambda: f64) -> [u32; 3] {
    let target = (lambda * objects.max(1) as f64).max(1.0);
    let mut res = [1u32; 3];
    let mut active = [true; 3];
    loop {
        let volume: f64 = (0..3).filter(|&a| active[a]).map(|a| extent[a]).product();
        let k = active.iter().filter(|&&a| a).count();
        if k == 0 {
            break;
        }
        let per_unit = (target / volume).powf(1.0 / k as f64);
        let thin: Vec<usize> = (0..3)
            .filter(|&a| active[a] && extent[a] * per_unit < 1.0)
            .collect();
        if thin.is_empty() {
            for a in (0..3).filter(|&a| active[a]) {
                res[a] = (extent[a] * per_unit).round().clamp(1.0, u32::MAX as f64) as u32;
            }
            break;
        }
        for a in thin {
            active[a] = false;
        }
    }
    clamp_resolution(res)
}

/// `res` with every axis at least 1 and at most [`MAX_CELLS`] cells in all,
/// the axes of more than one cell scaled down evenly when there are more.
pub fn clamp_resolution(res: [u32; 3]) -> [u32; 3] {
    let mut res = res.map(|n| n.max(1));
    loop {
        let cells = res.iter().map(|&n| n as f64).product::<f64>();
        if cells <= MAX_CELLS as f64 {
            return res;
        }
        let split = res.iter().filter(|&&n| n > 1).count();
        let scale = (MAX_CELLS as f64 / cells).powf(1.0 / split as f64);
        res = res.map(|n| {
            if n > 1 {
                ((n as f64 * scale).floor() as u32).max(1)
            } else {
                n
            }
        });
    }
}

impl<'s> Grid<'s> {
    /// A grid of `options.resolution` cells per axis, or of about
    /// `options.lambda` cells per object when `None`; with
    /// `options.mailbox` each ray tests an object once.
    pub fn build(objects: &'s [Primitive], options: GridOptions) -> Grid<'s> {
        let GridOptions {
            resolution,
            lambda,
            mailbox,
        } = options;
        let grown = GrownBounds::new(objects);
        let bounds = grown.root;
        let mut res = match resolution {
            Some(r) => clamp_resolution(r),
            None => auto_resolution(bounds.extent(), objects.len(), lambda),
        }
        .map(|n| n as usize);
        let max_refs = (objects.len() as u64)
            .saturating_mul(MAX_REFS_PER_OBJECT)
            .saturating_add(1 << 20)
            .min(u32::MAX as u64);
        let mut coarsened = 0;
        loop {
            let mut grid = Grid::empty(objects, &grown, res, mailbox);
            grid.lambda = resolution.is_none().then_some(lambda);
            grid.coarsened = coarsened;
            // One cell holds each object once: always within the budget.
            if grid.assign(max_refs) || res == [1, 1, 1] {
                return grid;
            }
            res = res.map(|n| (n / 2).max(1));
            coarsened += 1;
        }
    }

    /// A grid of `res` cells per axis over `grown.root`, no object assigned.
    fn empty(
        objects: &'s [Primitive],
        grown: &GrownBounds,
        res: [usize; 3],
        mailbox: bool,
    ) -> Grid<'s> {
        let bounds = grown.root;
        let planes: [Vec<f64>; 3] = std::array::from_fn(|a| {
            let (lo, hi, n) = (bounds.min[a], bounds.max[a], res[a]);
            (0..=n)
                .map(|i| match i {
                    0 => lo,
                    _ if i == n => hi,
                    _ => lo + (hi - lo) * (i as f64 / n as f64),
                })
                .collect()
        });
        Grid {
            objects,
            bounds,
            resolution: res,
            planes,
            cell_start: vec![0; res[0] * res[1] * res[2] + 1],
            refs: Vec::new(),
            object_bounds: grown.objects.clone(),
            lambda: None,
            mailbox,
            coarsened: 0,
        }
    }

    /// The cells of every object (a counting sort: counts, prefix sums,
    /// fill); `false`, with nothing assigned, when that would take more than
    /// `max_refs` references.
    fn assign(&mut self, max_refs: u64) -> bool {
        let ranges: Vec<[(usize, usize); 3]> = self
            .object_bounds
            .iter()
            .map(|b| std::array::from_fn(|a| self.cell_range(a, b.min[a], b.max[a])))
            .collect();
        let total: u64 = ranges
            .iter()
            .map(|r| r.iter().map(|&(a, b)| (b - a + 1) as u64).product::<u64>())
            .sum();
        if total > max_refs {
            return false;
        }
        let mut counts = vec![0u32; self.cell_start.len()];
        for r in &ranges {
            self.for_cells(r, |cell| counts[cell + 1] += 1);
        }
        for c in 1..counts.len() {
            counts[c] += counts[c - 1];
        }
        self.cell_start = counts.clone();
        self.refs = vec![0; counts[counts.len() - 1] as usize];
        let mut fill = counts;
        let mut refs = std::mem::take(&mut self.refs);
        for (o, r) in ranges.iter().enumerate() {
            self.for_cells(r, |cell| {
                refs[fill[cell] as usize] = o as u32;
                fill[cell] += 1;
            });
        }
        self.refs = refs;
        true
    }

    fn for_cells(&self, r: &[(usize, usize); 3], mut f: impl FnMut(usize)) {
        for z in r[2].0..=r[2].1 {
            for y in r[1].0..=r[1].1 {
                for x in r[0].0..=r[0].1 {
                    f(self.cell_index([x, y, z]));
                }
            }
        }
    }

    /// The cells `i` of `axis` whose closed slab `[plane i, plane i+1]` meets
    /// `[lo, hi]`, as an inclusive range (clamped to the grid).
    fn cell_range(&self, axis: usize, lo: f64, hi: f64) -> (usize, usize) {
        let p = &self.planes[axis];
        let n = self.resolution[axis];
        let first = p[1..].partition_point(|&x| x < lo).min(n - 1);
        let last = p[..n].partition_point(|&x| x <= hi).saturating_sub(1);
        (first, last.max(first))
    }

    #[inline]
    fn cell_index(&self, c: [usize; 3]) -> usize {
        c[0] + self.resolution[0] * (c[1] + self.resolution[1] * c[2])
    }

    fn cell_objects(&self, cell: usize) -> &[u32] {
        &self.refs[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
    }

    fn cell_box(&self, c: [usize; 3]) -> Aabb {
        Aabb::new(
            Vec3::new(
                self.planes[0][c[0]],
                self.planes[1][c[1]],
                self.planes[2][c[2]],
            ),
            Vec3::new(
                self.planes[0][c[0] + 1],
                self.planes[1][c[1] + 1],
                self.planes[2][c[2] + 1],
            ),
        )
    }

    pub fn resolution(&self) -> [usize; 3] {
        self.resolution
    }

    /// The plane coordinates of `axis`, `resolution[axis] + 1` of them.
    pub fn planes(&self, axis: usize) -> &[f64] {
        &self.planes[axis]
    }

    /// Memory held by the cell table and the object lists.
    pub fn bytes(&self) -> usize {
        (self.cell_start.len() + self.refs.len()) * 4
            + self.planes.iter().map(|p| p.len() * 8).sum::<usize>()
    }

    /// Checks the invariants; returns a description of the first violation.
    pub fn validate(&self) -> Result<(), String> {
        for (a, p) in self.planes.iter().enumerate() {
            if p.len() != self.resolution[a] + 1
                || p[0] != self.bounds.min[a]
                || p[p.len() - 1] != self.bounds.max[a]
                || p.windows(2).any(|w| w[0] > w[1])
            {
                return Err(format!("axis {a}: planes are not the box's, ascending"));
            }
        }
        for z in 0..self.resolution[2] {
            for y in 0..self.resolution[1] {
                for x in 0..self.resolution[0] {
                    let cell_box = self.cell_box([x, y, z]);
                    let expected: Vec<u32> = (0..self.object_bounds.len() as u32)
                        .filter(|&o| self.object_bounds[o as usize].overlaps(&cell_box))
                        .collect();
                    let stored = self.cell_objects(self.cell_index([x, y, z]));
                    if stored != expected.as_slice() {
                        return Err(format!(
                            "cell {x},{y},{z}: stores {stored:?}, its overlapping objects are {expected:?}"
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The cell on `axis` holding the ray just past `t` (a plane crossed at
    /// or before `t` counts as crossed; an axis the ray does not move along
    /// is decided by the origin, the high side on a plane).
    fn start_cell(&self, axis: usize, ray: &Ray, t: f64) -> usize {
        let p = &self.planes[axis];
        let (o, inv) = (ray.origin[axis], ray.inv_dir[axis]);
        let crossed = |x: f64| (x - o) * inv <= t;
        let k = if !inv.is_finite() {
            p.partition_point(|&x| x <= o)
        } else if inv > 0.0 {
            p.partition_point(|&x| crossed(x))
        } else {
            p.partition_point(|&x| !crossed(x))
        };
        k.saturating_sub(1).min(self.resolution[axis] - 1)
    }

    /// The 3D-DDA loop, `visit` returning the bound past which nothing more
    /// is needed (the best `t` so far).
    fn traverse(
        &self,
        ray: &Ray,
        counters: &mut RayCounters,
        visit: &mut impl FnMut(&[u32], &mut RayCounters) -> f64,
    ) {
        let Some((start, end)) = self.bounds.slab(ray) else {
            return;
        };
        let mut cell: [usize; 3] = std::array::from_fn(|a| self.start_cell(a, ray, start));
        loop {
            counters.traversal_steps += 1;
            counters.leaves_visited += 1;
            let ids = self.cell_objects(self.cell_index(cell));
            if ids.is_empty() {
                counters.empty_leaves_visited += 1;
            }
            let bound = visit(ids, counters);
            let mut exit: Option<(f64, usize)> = None;
            for (axis, &index) in cell.iter().enumerate() {
                let inv = ray.inv_dir[axis];
                if !inv.is_finite() {
                    continue;
                }
                let plane = self.planes[axis][index + (inv > 0.0) as usize];
                let t = (plane - ray.origin[axis]) * inv;
                if exit.is_none_or(|(best, _)| t < best) {
                    exit = Some((t, axis));
                }
            }
            let Some((t_exit, axis)) = exit else {
                return;
            };
            if bound <= t_exit || t_exit >= end {
                return;
            }
            if ray.inv_dir[axis] > 0.0 {
                if cell[axis] + 1 == self.resolution[axis] {
                    return;
                }
                cell[axis] += 1;
            } else {
                if cell[axis] == 0 {
                    return;
                }
                cell[axis] -= 1;
            }
        }
    }
}

impl CellWalk for Grid<'_> {
    fn objects(&self) -> &[Primitive] {
        self.objects
    }

    fn mailbox(&self) -> bool {
        self.mailbox
    }

    fn walk<V: FnMut(&[u32], &mut RayCounters) -> f64>(
        &self,
        ray: &Ray,
        counters: &mut RayCounters,
        visit: &mut V,
    ) {
        self.traverse(ray, counters, visit)
    }
}

impl Accelerator for Grid<'_> {
    fn intersect(&self, ray: &Ray, counters: &mut RayCounters) -> Option<Hit> {
        candidates::walk_closest(self, ray, counters)
    }

    fn occluder(&self, ray: &Ray, counters: &mut RayCounters) -> Option<u32> {
        candidates::walk_occluded(self, ray, counters)
    }

    fn structure(&self) -> serde_json::Value {
        let cells = self.cell_start.len() - 1;
        let empty = (0..cells)
            .filter(|&c| self.cell_start[c] == self.cell_start[c + 1])
            .count();
        serde_json::json!({
            "resolution": self.resolution,
            "cells": cells,
            "empty_cells": empty,
            "lambda": self.lambda,
            "object_refs": self.refs.len(),
            "resolution_halved_for_refs": self.coarsened,
            "mailbox": self.mailbox,
            "bytes": self.bytes(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Sphere;

    fn spheres(n: usize) -> Vec<Primitive> {
        (0..n)
            .map(|i| {
                let f = i as f64;
                Primitive::Sphere(Sphere::new(
                    Vec3::new(
                        (f * 0.37).sin() * 4.0,
                        (f * 0.71).cos() * 2.0,
                        (f * 1.3).sin(),
                    ),
                    0.1 + 0.3 * (f * 0.9).sin().abs(),
                ))
            })
            .collect()
    }

    #[test]
    fn cells_hold_exactly_the_overlapping_objects() {
        let objects = spheres(120);
        for res in [None, Some([1, 1, 1]), Some([7, 3, 19]), Some([40, 40, 40])] {
            let options = GridOptions {
                resolution: res,
                ..GridOptions::default()
            };
            let grid = Grid::build(&objects, options);
            grid.validate().unwrap();
        }
        let empty = Grid::build(&[], GridOptions::default());
        empty.validate().unwrap();
    }

    #[test]
    fn resolution_follows_the_box_and_lambda() {
        let r = auto_resolution(Vec3::new(4.0, 2.0, 1.0), 1000, 8.0);
        let cells = r.iter().map(|&n| n as f64).product::<f64>();
        assert!((cells / 8000.0 - 1.0).abs() < 0.35, "{r:?}");
        assert!(r[0] > r[1] && r[1] > r[2]);
        // A flat box gets one cell across its thin axis.
        let flat = auto_resolution(Vec3::new(10.0, 10.0, 1e-8), 100, 4.0);
        assert_eq!(flat[2], 1);
        assert!(flat[0] == 20 && flat[1] == 20, "{flat:?}");
        assert!(
            clamp_resolution([100_000, 100_000, 1])
                .iter()
                .map(|&n| n as u64)
                .product::<u64>()
                <= MAX_CELLS
        );
    }
}
