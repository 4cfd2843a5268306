//! The beam tracer itself: each tile's beams from the eye's cell (or the
//! root's front faces), cell to cell through face footprints and neighbour
//! finding, occupied cells visited ([`super::visit`]), the last few samples
//! handed over to the method's accelerator, or to the octree walk from the
//! cell where the beam left them.
//!
//! Invariant: the primary-visibility invariant of [`crate::visibility`], for
//! every sample the first hit of brute force (see the module documentation
//! of [`super`] for the argument).

use super::cells::BeamCells;
use super::convex::ConvexPolygon;
use super::culling::CameraView;
use super::footprint::{can_exit_through, exit_sign, Footprint};
use super::mask::SampleMask;
use super::options::{BeamNeighbours, BeamOptions};
use super::scan::TileLattice;
use super::tile::{stop_timer, Samples, TileState, TileTrace};
use crate::accel::octree::{
    Face, LeafToLeaf, NeighbourLinks, NodeId, Octree, OctreeWalk, RootDescent, SametParent,
};
use crate::accel::{Accelerator, Hit};
use crate::geometry::Primitive;
use crate::sampling::{SampleGrid, Tile};
use crate::scene::Camera;
use crate::stats::TraceStats;
use crate::visibility::{PrimaryVisibility, SampleTrace};
use serde_json::json;
use std::rc::Rc;
use std::sync::OnceLock;

/// Primary visibility by beams through an octree; the primary rays handed
/// over go ray by ray through the accelerator they are handed to
/// ([`BeamTracer::first_hits_handing_to`]), or else through `walk`, on the
/// same octree.
pub struct BeamTracer<'a> {
    pub(super) objects: &'a [Primitive],
    walk: Box<dyn OctreeWalk + 'a>,
    pub(super) cells: BeamCells,
    options: BeamOptions,
    /// The objects seen from the first camera asked for.
    view: OnceLock<CameraView>,
}

impl<'a> BeamTracer<'a> {
    /// A beam tracer over `objects`: the octree of `options.octree`, its
    /// walk by `options.neighbours`, the cells of `options.cell_objects`.
    pub fn new(objects: &'a [Primitive], options: BeamOptions) -> BeamTracer<'a> {
        let tree = Octree::build(objects, options.octree);
        let mailbox = options.octree.mailbox;
        let walk: Box<dyn OctreeWalk + 'a> = match options.neighbours {
            BeamNeighbours::Links => {
                let links = NeighbourLinks::build(&tree);
                Box::new(LeafToLeaf::new(objects, tree, links, mailbox))
            }
            BeamNeighbours::Samet => Box::new(LeafToLeaf::new(objects, tree, SametParent, mailbox)),
            BeamNeighbours::Root => Box::new(LeafToLeaf::new(objects, tree, RootDescent, mailbox)),
        };
        let cells = BeamCells::new(walk.tree(), options.cell_objects);
        BeamTracer {
            objects,
            walk,
            cells,
            options,
            view: OnceLock::new(),
        }
    }

    pub fn options(&self) -> &BeamOptions {
        &self.options
    }

    /// The ray-by-ray walk of the beams' octree (it may serve the method's
    /// other rays too, when they ask for the same walk).
    pub fn walk(&self) -> &dyn OctreeWalk {
        &*self.walk
    }

    pub(super) fn tree(&self) -> &Octree {
        self.walk.tree()
    }

    /// The objects seen from `camera`, made once for the first camera
    /// asked for; `None` for any other camera.
    pub fn view_for(&self, camera: &Camera) -> Option<&CameraView> {
        let view = self
            .view
            .get_or_init(|| CameraView::new(camera, self.objects, self.tree(), &self.cells));
        view.is_for(camera).then_some(view)
    }

    /// The structure report: the octree and its walk, the cells, the
    /// camera view if one was made, and the bytes of all of them.
    pub fn structure(&self) -> serde_json::Value {
        let mut report = self.walk.structure();
        let walk_bytes = report.get("bytes").and_then(|b| b.as_u64()).unwrap_or(0);
        let cell_bytes = self.cells.bytes() as u64;
        let view_bytes = self.view.get().map_or(0, |v| v.bytes() as u64);
        if let Some(map) = report.as_object_mut() {
            map.insert("beam_threshold".into(), self.options.threshold.into());
            map.insert("beam_neighbours".into(), self.walk.finder_name().into());
            map.insert("beam_cell_objects".into(), self.options.cell_objects.into());
            map.insert("beam_cells".into(), self.cells.count().into());
            map.insert("cell_bytes".into(), cell_bytes.into());
            map.insert("camera_view_bytes".into(), view_bytes.into());
            map.insert("bytes".into(), json!(walk_bytes + cell_bytes + view_bytes));
        }
        report
    }
}

impl PrimaryVisibility for BeamTracer<'_> {
    fn first_hits(
        &self,
        grid: &SampleGrid,
        tile: &Tile,
        hits: &mut [Option<Hit>],
        stats: &mut TraceStats,
        traces: Option<&mut [SampleTrace]>,
    ) {
        self.first_hits_handing_to(None, grid, tile, hits, stats, traces);
    }
}

impl BeamTracer<'_> {
    /// [`PrimaryVisibility::first_hits`], the samples the beams hand over
    /// traced from the eye through `handoff` when given, instead of by the
    /// octree's walk from their cell: the same hits, as `handoff` must be
    /// exact (the earliest of its hit and the beams' is kept).
    pub fn first_hits_handing_to(
        &self,
        handoff: Option<&dyn Accelerator>,
        grid: &SampleGrid,
        tile: &Tile,
        hits: &mut [Option<Hit>],
        stats: &mut TraceStats,
        traces: Option<&mut [SampleTrace]>,
    ) {
        let timer = stats.time_phases.then(std::time::Instant::now);
        let (x0, y0) = grid
            .camera
            .lattice_point(tile.a0 as f64, tile.b0 as f64, grid.k);
        let cell = grid.camera.pitch / grid.k as f64;
        hits.fill(None);
        let own_view;
        let view = match self.view_for(&grid.camera) {
            Some(view) => view,
            None => {
                own_view = CameraView::new(&grid.camera, self.objects, self.tree(), &self.cells);
                &own_view
            }
        };
        TileState::with_reset(grid, tile, |state| {
            TileTrace {
                tracer: self,
                handoff,
                grid,
                view,
                lattice: TileLattice::new(grid, tile),
                eps: 1e-9 * x0.abs().max(y0.abs()).max(1.0),
                cell_area: cell * cell,
                state,
                best: hits,
                stats: &mut *stats,
                traces,
            }
            .run()
        });
        stop_timer(timer, &mut stats.beam.total_nanos);
    }
}

impl TileTrace<'_> {
    /// Traces the tile's beams until none is left.
    fn run(&mut self) {
        self.start();
        let tracer = self.tracer;
        while let Some(beam) = self.state.stack.pop() {
            self.stats.beam.leaves_visited += 1;
            self.stats.primary.leaves_visited += 1;
            self.stats.primary.traversal_steps += 1;
            let (cell, mut polygon, id) = (beam.cell, beam.polygon, beam.id);
            let bounds = tracer.tree().node(cell).bounds;
            let samples = if !tracer.cells.objects(cell).is_empty() {
                let unfinished = self.visit_cell(beam);
                if unfinished.count() < tracer.options.threshold.max(1) {
                    self.hand_off(&unfinished, cell, true, id);
                    continue;
                }
                polygon = self.shrink(polygon, &unfinished);
                Samples::Mask(Rc::new(unfinished.trimmed()))
            } else {
                self.stats.primary.empty_leaves_visited += 1;
                beam.samples
            };
            let camera = &self.grid.camera;
            for face in Face::ALL {
                if !can_exit_through(camera, &bounds, face) {
                    continue;
                }
                let sign = exit_sign(face);
                let piece = Footprint::new(camera, &bounds, face, sign).clip(&polygon);
                if piece.is_empty() {
                    continue;
                }
                let uncut = piece == polygon;
                match self.neighbour(cell, face) {
                    Some(next) => self.enter(next, face.opposite(), piece, &samples, uncut),
                    None if self.traces.is_some() => self.mark_leaving(&piece, &samples, id),
                    None => {}
                }
            }
        }
    }

    /// The equal-or-larger neighbour of cell `cell` across `face`: the cell
    /// holding it, or a node above the cut to enter.
    fn neighbour(&mut self, cell: NodeId, face: Face) -> Option<NodeId> {
        self.stats.beam.neighbour_lookups += 1;
        self.stats.primary.neighbour_lookups += 1;
        let tracer = self.tracer;
        let node = tracer.walk.neighbour(cell, face, &mut self.stats.primary)?;
        Some(tracer.cells.cell_of(node).unwrap_or(node))
    }

    /// Pushes a beam into `cell` with the part of `samples` inside `polygon`
    /// (all of them when `uncut`: the polygon is the one they were masked
    /// in); a small section masks its samples, a masked beam shrinks to
    /// their bounding box, and a beam with fewer than `threshold` samples
    /// hands them over (none: it ends).
    fn push(&mut self, cell: NodeId, polygon: ConvexPolygon, samples: &Samples, uncut: bool) {
        let options = &self.tracer.options;
        match samples {
            Samples::Mask(parent) if uncut => {
                self.new_beam(cell, polygon, Samples::Mask(Rc::clone(parent)));
                return;
            }
            Samples::All if polygon.area() >= options.mask_below_cells * self.cell_area => {
                self.new_beam(cell, polygon, Samples::All);
                return;
            }
            _ => {}
        }
        let mask = self.enumerate(&polygon, samples);
        if mask.count() < options.threshold.max(1) {
            self.hand_off(&mask, cell, false, self.state.last_id);
            return;
        }
        let polygon = self.shrink(polygon, &mask);
        self.new_beam(cell, polygon, Samples::Mask(Rc::new(mask.trimmed())));
    }

    /// Sends `polygon` into `node` through its face `face`: to the node
    /// itself if it is a cell, else, level by level, into the children on
    /// that face whose face rectangle the beam meets (a split when it meets
    /// several).
    fn enter(
        &mut self,
        node: NodeId,
        face: Face,
        polygon: ConvexPolygon,
        samples: &Samples,
        uncut: bool,
    ) {
        let tracer = self.tracer;
        if tracer.cells.is_cell(node) {
            self.push(node, polygon, samples, uncut);
            return;
        }
        // Entering through `face`, the rays move away from it.
        let sign = -exit_sign(face);
        let n = tracer.tree().node(node);
        let axis_bit = 1usize << face.axis();
        let mut pieces = 0;
        for octant in (0..8).filter(|&o| (o & axis_bit != 0) == face.positive()) {
            let child = n.child(octant);
            let bounds = tracer.tree().node(child).bounds;
            let piece =
                Footprint::new(&self.grid.camera, &bounds, face, sign).clip_to_rectangle(&polygon);
            if !piece.is_empty() {
                pieces += 1;
                let uncut = uncut && piece == polygon;
                self.enter(child, face, piece, samples, uncut);
            }
        }
        self.stats.beam.splits += (pieces as u64).saturating_sub(1);
    }

    /// The initial beams of the tile.
    fn start(&mut self) {
        let (camera, tile, k) = (&self.grid.camera, self.lattice.tile, self.grid.k);
        let (x0, y0) = camera.lattice_point(tile.a0 as f64, tile.b0 as f64, k);
        let (x1, y1) = camera.lattice_point(tile.a1 as f64, tile.b1 as f64, k);
        let screen = ConvexPolygon::rectangle(x0, y1, x1, y0);
        let tree = self.tracer.tree();
        let root = tree.root();
        if root.bounds.contains(camera.eye) {
            let leaf = tree.leaf_at_point(camera.eye);
            let cell = self
                .tracer
                .cells
                .cell_of(leaf)
                .expect("every leaf lies in a cell");
            self.push(cell, screen, &Samples::All, false);
            return;
        }
        for face in Face::ALL {
            let a = face.axis();
            let outside = if face.positive() {
                camera.eye[a] > root.bounds.max[a]
            } else {
                camera.eye[a] < root.bounds.min[a]
            };
            if !outside {
                continue;
            }
            let sign = -exit_sign(face);
            let piece = Footprint::new(camera, &root.bounds, face, sign).clip(&screen);
            if !piece.is_empty() {
                self.enter(0, face, piece, &Samples::All, false);
            }
        }
    }

    /// Marks the samples of a beam piece that leaves the scene as carried by
    /// beam `id` (for `--show beams`).
    fn mark_leaving(&mut self, piece: &ConvexPolygon, samples: &Samples, id: u32) {
        self.inside(piece, samples)
            .for_each(|s| self.charge(s, 0, id));
    }

    /// Finishes these samples one by one: through the accelerator handed
    /// to, or else by the walk from `cell` (or from the leaf after it, when
    /// the samples were already tested against it).
    fn hand_off(&mut self, samples: &SampleMask, cell: NodeId, tested: bool, id: u32) {
        let timer = self.timer();
        let walk = &*self.tracer.walk;
        let handoff = self.handoff;
        samples.for_each(|s| {
            self.stats.beam.rays_handed_off += 1;
            let ray = self.ray(s);
            let counters = &mut self.stats.primary;
            let before = counters.work();
            self.best[s] = match handoff {
                Some(accel) => Hit::earliest(self.best[s], accel.intersect(&ray, counters)),
                None if tested => walk.trace_after(cell, &ray, self.best[s], counters),
                None => walk.trace_from(cell, &ray, self.best[s], counters),
            };
            let cost = counters.work() - before;
            self.charge(s, cost, id);
        });
        stop_timer(timer, &mut self.stats.beam.handoff_nanos);
    }
}
