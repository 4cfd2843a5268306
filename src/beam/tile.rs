//! One tile's traversal state: the beams still to trace, each sample's
//! screen point, unit direction, best hit and last cell tested, and the
//! counters.
//!
//! [`TileState`] holds every array that grows with the tile; it is one
//! struct per thread, reset at the start of each tile and reused from tile
//! to tile (fresh arrays cost a page fault per page per tile). [`TileTrace`]
//! is the tile's traversal: that state with what the tile borrows (the
//! grid, the camera's view of the objects, the hits and counters to fill).

use super::convex::{ConvexPolygon, Point};
use super::culling::CameraView;
use super::mask::SampleMask;
use super::scan::{samples_inside, TileLattice};
use super::BeamTracer;
use crate::accel::octree::{NodeId, NO_NODE};
use crate::accel::{Accelerator, Hit};
use crate::math::{Ray, Vec3};
use crate::sampling::{SampleGrid, Tile};
use crate::stats::TraceStats;
use crate::visibility::SampleTrace;
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Instant;

/// The samples a beam carries.
pub(super) enum Samples {
    /// Every sample of the tile inside the polygon.
    All,
    /// These samples (all inside the polygon), shared by the pieces of a
    /// beam that did not cut it.
    Mask(Rc<SampleMask>),
}

pub(super) struct Beam {
    pub cell: NodeId,
    pub polygon: ConvexPolygon,
    pub samples: Samples,
    /// Identifier for `--show beams`.
    pub id: u32,
}

/// The last cell a sample was tested in, and the number of that visit.
#[derive(Clone, Copy)]
pub(super) struct Tested {
    pub cell: NodeId,
    pub visit: u32,
}

/// The per-sample arrays and the beam stack of a tile's traversal.
#[derive(Default)]
pub(super) struct TileState {
    /// Each sample's screen point.
    pub points: Vec<Point>,
    /// Each sample's unit ray direction (made once per tile: most samples
    /// need it two or more times, to test objects and to leave cells).
    pub directions: Vec<Vec3>,
    /// The last cell whose objects each sample was tested against, and in
    /// which visit.
    pub tested: Vec<Tested>,
    /// Room for the samples still to test in the current visit.
    pub pending: SampleMask,
    /// Beams still to trace.
    pub stack: Vec<Beam>,
    /// The objects a visit takes from the leaves below its cell, and room
    /// for the walk there ([`TileTrace::objects_below`]).
    pub below: Vec<u32>,
    pub walk: Vec<NodeId>,
    /// Per object, the last walk that took it (the thread's walks are
    /// numbered by `walks`, never reset, so this needs no clearing).
    pub taken: Vec<u32>,
    pub walks: u32,
    /// Visits to occupied cells so far.
    pub visits: u32,
    /// Identifier of the last beam created.
    pub last_id: u32,
}

thread_local! {
    static TILE_STATE: RefCell<TileState> = Default::default();
}

impl TileState {
    /// Runs `f` with this thread's state, reset for `tile` of `grid`.
    pub fn with_reset<R>(grid: &SampleGrid, tile: &Tile, f: impl FnOnce(&mut TileState) -> R) -> R {
        TILE_STATE.with_borrow_mut(|state| {
            grid.screen_points_into(tile, &mut state.points);
            state.directions.clear();
            grid.camera
                .primary_directions_into(&state.points, &mut state.directions);
            state.tested.clear();
            state.tested.resize(
                tile.len(),
                Tested {
                    cell: NO_NODE,
                    visit: 0,
                },
            );
            state.stack.clear();
            state.visits = 0;
            state.last_id = tile.a0.wrapping_mul(7919) ^ tile.b0.wrapping_mul(104_729);
            f(state)
        })
    }
}

/// One tile's traversal.
pub(super) struct TileTrace<'g> {
    pub tracer: &'g BeamTracer<'g>,
    /// The accelerator the samples handed over go through, or `None` for
    /// the octree's walk from their cell.
    pub handoff: Option<&'g dyn Accelerator>,
    pub grid: &'g SampleGrid,
    /// The objects seen from the grid's camera.
    pub view: &'g CameraView,
    pub lattice: TileLattice<'g>,
    /// The membership tolerance, in screen units.
    pub eps: f64,
    /// Area of one sample cell on the screen.
    pub cell_area: f64,
    pub state: &'g mut TileState,
    /// Each sample's best hit so far.
    pub best: &'g mut [Option<Hit>],
    pub stats: &'g mut TraceStats,
    /// Per-sample costs and beams, when asked for.
    pub traces: Option<&'g mut [SampleTrace]>,
}

impl TileTrace<'_> {
    pub fn new_beam(&mut self, cell: NodeId, polygon: ConvexPolygon, samples: Samples) {
        self.stats.beam.beams_created += 1;
        self.state.last_id = self.state.last_id.wrapping_add(1);
        self.state.stack.push(Beam {
            cell,
            polygon,
            samples,
            id: self.state.last_id,
        });
    }

    /// Charges `cost` to sample `s` and marks it as carried by beam `id`.
    pub fn charge(&mut self, s: usize, cost: u64, id: u32) {
        if let Some(traces) = self.traces.as_deref_mut() {
            traces[s].cost = traces[s]
                .cost
                .saturating_add(cost.min(u32::MAX as u64) as u32);
            traces[s].beam = id;
        }
    }

    /// The primary ray of sample `s`.
    #[inline]
    pub fn ray(&self, s: usize) -> Ray {
        self.grid.camera.primary_ray_along(self.state.directions[s])
    }

    /// `polygon` cut to the bounding rectangle of the samples of `mask`.
    pub fn shrink(&self, polygon: ConvexPolygon, mask: &SampleMask) -> ConvexPolygon {
        let Some((columns, rows)) = mask.bounds() else {
            return polygon;
        };
        let (lo, hi) = self.lattice.rectangle_of(columns, rows);
        let eps = self.eps;
        polygon.clip_all(
            ConvexPolygon::rectangle(lo.0 - eps, lo.1 - eps, hi.0 + eps, hi.1 + eps).edges(),
        )
    }

    /// The samples inside `polygon` among those of `samples`.
    pub fn inside(&self, polygon: &ConvexPolygon, samples: &Samples) -> SampleMask {
        let within = match samples {
            Samples::All => None,
            Samples::Mask(mask) => Some(mask.as_ref()),
        };
        samples_inside(&self.lattice, &self.state.points, polygon, self.eps, within)
    }

    /// The same, counting the samples enumerated from the lattice (those of
    /// a beam that carried all its samples implicitly).
    pub fn enumerate(&mut self, polygon: &ConvexPolygon, samples: &Samples) -> SampleMask {
        let mask = self.inside(polygon, samples);
        if matches!(samples, Samples::All) {
            self.stats.beam.samples_enumerated += mask.count() as u64;
        }
        mask
    }

    /// Starts a phase timer when the statistics time phases.
    pub fn timer(&self) -> Option<Instant> {
        self.stats.time_phases.then(Instant::now)
    }
}

/// Adds the time since `start` (if timing) to `total`.
pub(super) fn stop_timer(start: Option<Instant>, total: &mut u64) {
    if let Some(start) = start {
        *total += start.elapsed().as_nanos() as u64;
    }
}
