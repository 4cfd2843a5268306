//! The beam tracer: primary rays traced in beams through the octree (the
//! paper's "T.Haces", its "Cuadro 1", after Heckbert & Hanrahan 1984),
//! generalised to any camera (`docs/design/beam-tracer.md`).
//!
//! A beam is a convex polygon in screen space plus the samples it carries:
//! implicitly all samples inside the polygon, or a bit mask of them
//! ([`mask`]: after an occupied cell, the samples still unfinished; or, once
//! the polygon has become small, the few samples it holds). When a masked
//! beam splits, each piece keeps the samples inside it (a scan-line fill of
//! the piece gated by the mask, [`scan`]) and shrinks to their bounding box;
//! a piece left with no sample ends. Each screen tile starts as one beam: in
//! the cell holding the eye when the eye is inside the root box, otherwise
//! through each front face of the root, split by the cells on that face.
//! Beams travel through [`cells`], a cut of the octree: its leaves (the
//! paper), or the largest nodes holding at most `cell_objects` objects. In a
//! cell:
//!
//! - *occupied*: the cell's objects are taken nearest first, and each is
//!   tested by the beam's samples inside its screen rectangle and silhouette
//!   whose best hit is not already nearer than its box nor on that object
//!   ([`culling`], [`visit`]); a sample is finished once its best hit lies
//!   in the cell; if fewer than `threshold` samples remain they are traced
//!   one by one, through the method's accelerator or the octree's walk
//!   from that cell, otherwise the beam goes on carrying just them;
//! - *then, or if empty*: the beam is clipped by the footprint of every face
//!   it can leave through ([`footprint`]); each piece goes to the
//!   equal-or-larger neighbour across that face (links, Samet's method or a
//!   root descent), or
//!   is split again by the faces of the smaller cells behind it
//!   (Sutherland–Hodgman, [`convex`]).
//!
//! Exactness (the invariant: for every sample the first hit of brute force,
//! object and `t` to the bit). Sample membership is conservative (polygons
//! grown by a tiny `eps`), so near a shared edge a sample may ride in two
//! beams but never in none; every hit recorded is a real intersection of the
//! sample's own ray, and a sample's result is the earliest over every beam
//! that carried it (min-`t` merge, ties to the lower index). The copy that
//! follows the ray's true path visits every cell the ray crosses up to its
//! first hit; a cell holds every object of the leaves inside it, object
//! boxes are grown by the octree's margin and every culling test is
//! conservative, so that copy tests the brute-force hit's object; no copy
//! can find an earlier one. A sample that another visit already tested
//! against a cell is not tested there again.
//!
//! The jobs, by module: [`tracer`] (the tracer and the beams' travel from
//! cell to cell), [`visit`] (a beam in an occupied cell), [`tile`] (one
//! tile's traversal state, reused per thread), [`options`], and the
//! geometry of [`convex`] polygons, [`footprint`]s, [`scan`] lines, sample
//! [`mask`]s, [`cells`] and [`culling`].

pub mod cells;
pub mod convex;
pub mod culling;
pub mod footprint;
mod inner_piece;
pub mod mask;
pub mod options;
pub mod scan;
mod tile;
pub mod tracer;
mod visit;

pub use options::{BeamNeighbours, BeamOptions};
pub use tracer::BeamTracer;
