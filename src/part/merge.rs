//! Merging region files into the whole image: the parts must come from one
//! render (the same [`RenderRecord`]) and cover its image exactly once; the
//! merged pixels are the parts' own `f64` values and the counters their sum,
//! so a merge of any exact cover is bitwise the whole render (see
//! [`crate::render::region`] for why).
//!
//! The cover is checked by a sweep over the bands between the parts' top
//! and bottom edges: in each band the parts spanning it, sorted by left
//! edge, must follow one another from column 0 to the image's width with
//! neither a gap nor an overlap. Every error names the files and pixels
//! involved; nothing is written unless the whole merge succeeds.

use super::{PartError, PartHeader, PartReader, PartSeconds, RenderRecord, PIXEL_BYTES};
use crate::limits::{LimitError, MemoryLimit};
use crate::render::image::Image;
use crate::render::region::Region;
use crate::stats::TraceStats;
use std::path::{Path, PathBuf};

/// Why parts cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error(transparent)]
    Part(#[from] PartError),
    #[error(
        "{path}: is a part of another render than {first}: its {field} is {value}, \
         {first}'s is {first_value}"
    )]
    Mismatch {
        path: String,
        first: String,
        field: String,
        value: String,
        first_value: String,
    },
    #[error("{a} (region {a_region}) and {b} (region {b_region}) both hold the pixels {common}")]
    Overlap {
        a: String,
        a_region: Region,
        b: String,
        b_region: Region,
        common: Region,
    },
    #[error(
        "no part holds the pixels {missing} of the {width}x{height} image \
         (render them with --region {missing})"
    )]
    Gap {
        missing: Region,
        width: u32,
        height: u32,
    },
    #[error(transparent)]
    Limit(#[from] LimitError),
    #[error("no region files to merge")]
    NoParts,
}

/// The whole image assembled from its parts.
pub struct Merged {
    /// The parts' render, the whole image as region, the summed counters
    /// and seconds; the first part's scene name.
    pub header: PartHeader,
    pub image: Image,
}

/// Merges the region files `paths` into the whole image, refusing one
/// whose pixels would exceed `memory`.
pub fn merge(paths: &[PathBuf], memory: &MemoryLimit) -> Result<Merged, MergeError> {
    // First the headers (files closed again: thousands of parts may be
    // more than a process may hold open), then the pixels.
    let mut headers: Vec<PartHeader> = Vec::with_capacity(paths.len());
    for path in paths {
        let header = PartReader::open(path)?.header;
        if let Some((first_path, first)) = paths.first().zip(headers.first()) {
            compare(path, &header.render, first_path, &first.render)?;
        }
        headers.push(header);
    }
    let Some(first) = headers.first() else {
        return Err(MergeError::NoParts);
    };
    let (width, height) = (first.render.width, first.render.height);
    let regions: Vec<(Region, &Path)> = headers
        .iter()
        .zip(paths)
        .map(|(h, p)| (h.region, p.as_path()))
        .collect();
    check_cover(&regions, width, height)?;
    memory.check(
        || format!("merging an image of {width}x{height} pixels"),
        width as u64 * height as u64 * PIXEL_BYTES,
    )?;
    let mut image = Image::new(width, height);
    let mut counters = TraceStats::default();
    let mut seconds = PartSeconds::default();
    for (path, header) in paths.iter().zip(&headers) {
        let part = PartReader::open(path)?;
        if part.header != *header {
            return Err(MergeError::Part(PartError::Header {
                path: part.path().to_string(),
                reason: "the file changed during the merge".into(),
            }));
        }
        part.read_into(&mut image)?;
        counters += header.counters;
        seconds.build += header.seconds.build;
        seconds.primary_visibility += header.seconds.primary_visibility;
        seconds.shading += header.seconds.shading;
    }
    Ok(Merged {
        header: PartHeader {
            render: first.render.clone(),
            scene: first.scene.clone(),
            region: Region::whole(width, height),
            counters,
            seconds,
        },
        image,
    })
}

/// Refuses a part whose render differs from the first part's, naming the
/// first field that differs.
fn compare(
    path: &Path,
    render: &RenderRecord,
    first_path: &Path,
    first: &RenderRecord,
) -> Result<(), MergeError> {
    match render.difference(first) {
        None => Ok(()),
        Some((field, value, first_value)) => Err(MergeError::Mismatch {
            path: path.display().to_string(),
            first: first_path.display().to_string(),
            field,
            value,
            first_value,
        }),
    }
}

/// Checks that `parts` cover the `width` x `height` image exactly once.
fn check_cover(parts: &[(Region, &Path)], width: u32, height: u32) -> Result<(), MergeError> {
    let mut edges: Vec<u32> = parts.iter().flat_map(|(r, _)| [r.y0, r.y1]).collect();
    edges.extend([0, height]);
    edges.sort_unstable();
    edges.dedup();
    let mut by_top: Vec<usize> = (0..parts.len()).collect();
    by_top.sort_by_key(|&i| parts[i].0.y0);
    let mut next = 0;
    let mut active: Vec<usize> = Vec::new();
    for band in edges.windows(2) {
        let (top, bottom) = (band[0], band[1]);
        // Parts are whole between edges: each spans the band or misses it.
        active.retain(|&i| parts[i].0.y1 > top);
        while next < by_top.len() && parts[by_top[next]].0.y0 <= top {
            active.push(by_top[next]);
            next += 1;
        }
        active.sort_by_key(|&i| (parts[i].0.x0, i));
        let gap = |x0: u32, x1: u32| MergeError::Gap {
            missing: Region {
                x0,
                y0: top,
                x1,
                y1: bottom,
            },
            width,
            height,
        };
        // The column reached so far, and the part reaching it.
        let mut reached: Option<(u32, usize)> = None;
        for &i in &active {
            let (region, path) = parts[i];
            match reached {
                None if region.x0 > 0 => return Err(gap(0, region.x0)),
                Some((x, _)) if region.x0 > x => return Err(gap(x, region.x0)),
                Some((x, j)) if region.x0 < x => {
                    let (other, other_path) = parts[j];
                    return Err(MergeError::Overlap {
                        a: other_path.display().to_string(),
                        a_region: other,
                        b: path.display().to_string(),
                        b_region: region,
                        common: other.intersection(&region).unwrap_or(region),
                    });
                }
                _ => {}
            }
            reached = Some((region.x1, i));
        }
        let x = reached.map_or(0, |(x, _)| x);
        if x < width {
            return Err(gap(x, width));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cover(regions: &[[u32; 4]]) -> Result<(), MergeError> {
        let parts: Vec<(Region, &Path)> = regions
            .iter()
            .map(|&[x0, y0, x1, y1]| (Region { x0, y0, x1, y1 }, Path::new("p")))
            .collect();
        check_cover(&parts, 10, 6)
    }

    #[test]
    fn a_cover_is_exact_or_its_flaw_is_named() {
        assert!(cover(&[[0, 0, 10, 6]]).is_ok());
        assert!(cover(&[[0, 0, 10, 3], [0, 3, 4, 6], [4, 3, 10, 6]]).is_ok());
        assert!(cover(&[[4, 3, 10, 6], [0, 3, 4, 6], [0, 0, 10, 3]]).is_ok());
        let missing = |e| match e {
            Err(MergeError::Gap { missing, .. }) => missing.to_string(),
            other => panic!("expected a gap, found {other:?}"),
        };
        assert_eq!(missing(cover(&[[0, 0, 10, 3]])), "0,3,10,6");
        assert_eq!(missing(cover(&[[0, 0, 10, 3], [0, 3, 9, 6]])), "9,3,10,6");
        assert_eq!(missing(cover(&[[0, 0, 10, 3], [1, 3, 10, 6]])), "0,3,1,6");
        assert_eq!(missing(cover(&[[0, 0, 3, 6], [5, 0, 10, 6]])), "3,0,5,6");
        match cover(&[[0, 0, 10, 4], [2, 3, 10, 6], [0, 3, 2, 6]]) {
            Err(MergeError::Overlap { common, .. }) => assert_eq!(common.to_string(), "0,3,2,4"),
            other => panic!("expected an overlap, found {other:?}"),
        }
        assert!(matches!(
            cover(&[[0, 0, 10, 6], [0, 0, 10, 6]]),
            Err(MergeError::Overlap { .. })
        ));
    }
}
