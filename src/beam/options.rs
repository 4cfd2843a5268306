//! The beam tracer's options, with the defaults and the measurements
//! behind them (`docs/design/defaults.md`).

use crate::accel::octree::OctreeOptions;

/// How beams (and the rays they hand over, when these walk the beams'
/// octree) find the neighbour across a face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BeamNeighbours {
    /// Precomputed neighbour links (Endl & Sommer 1994).
    Links,
    /// Samet's common-ancestor method (Samet 1989), as in the paper.
    Samet,
    /// A descent from the root (Glassner 1984).
    Root,
}

impl BeamNeighbours {
    pub fn name(&self) -> &'static str {
        match self {
            BeamNeighbours::Links => "links",
            BeamNeighbours::Samet => "samet",
            BeamNeighbours::Root => "root",
        }
    }

    pub fn all() -> &'static [BeamNeighbours] {
        &[
            BeamNeighbours::Links,
            BeamNeighbours::Samet,
            BeamNeighbours::Root,
        ]
    }
}

/// Beam tracer options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamOptions {
    /// The octree the beams cross (and the handed-over rays walk, when the
    /// method's accelerator is this walk).
    pub octree: OctreeOptions,
    /// How beams (and handed-over rays walking their octree) find
    /// neighbours.
    pub neighbours: BeamNeighbours,
    /// Below this many unfinished samples after an occupied cell, trace them
    /// one by one. Default 32, chosen by instruction counts (callgrind) of
    /// primary visibility over balls-4 and the paper's two scenes: with the
    /// default cells, 1, 8 and 32 are within 1 % of each other everywhere
    /// measured, 128 up to 22 % worse (balls-4).
    pub threshold: usize,
    /// Beams travel through the largest octree nodes holding at most this
    /// many distinct objects (or leaves); see [`super::cells`]. Default
    /// 8192, chosen by instruction counts of primary visibility at 640x512
    /// over every SPD scene, balls-5, teapot-24 and paper-cluster for 512,
    /// 2048, 8192 and 32768 (`docs/design/defaults.md`).
    pub cell_objects: usize,
    /// A beam whose section is smaller than this many sample cells masks its samples.
    pub mask_below_cells: f64,
}

impl Default for BeamOptions {
    fn default() -> BeamOptions {
        BeamOptions {
            octree: OctreeOptions::default(),
            neighbours: BeamNeighbours::Links,
            threshold: 32,
            cell_objects: 8192,
            mask_below_cells: 16.0,
        }
    }
}
