//! The samples a beam carries, as one bit per sample of its tile, row by row
//! (a bitmap scan-line representation in the spirit of the paper's
//! "finding the rays in a beam": a beam's cost follows its rows, not its
//! rays).
//!
//! A mask holds the rows `row0 .. row0 + rows` of a tile (rows outside hold
//! no sample), each as `words` 64-bit words whose bit `c % 64` of word
//! `c / 64` stands for tile column `c`. Splitting and counting
//! cost a few operations per row; only the samples actually tested cost
//! per sample. Invariants: no bit is set at a column at or past the tile's
//! width; a sample's slot is `row * width + column`, the tile's sample
//! order.

/// A set of a tile's samples.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SampleMask {
    /// Tile width in samples.
    width: u32,
    /// Words per row.
    words: u32,
    /// First tile row held.
    row0: u32,
    bits: Vec<u64>,
}

/// The bits of word `word` standing for columns `lo..=hi` (none when `lo > hi`).
#[inline]
pub fn span_bits(word: u32, lo: u32, hi: u32) -> u64 {
    let base = word * 64;
    if lo > hi || hi < base || lo >= base + 64 {
        return 0;
    }
    let (l, h) = (lo.max(base) - base, hi.min(base + 63) - base);
    (u64::MAX >> (63 - h)) & (u64::MAX << l)
}

impl Default for SampleMask {
    fn default() -> SampleMask {
        SampleMask::empty_rows(0, 0, 0)
    }
}

impl SampleMask {
    /// No sample of rows `row0 .. row0 + rows` of a tile `width` samples wide.
    pub fn empty_rows(width: u32, row0: u32, rows: u32) -> SampleMask {
        let words = width.div_ceil(64).max(1);
        SampleMask {
            width,
            words,
            row0,
            bits: vec![0; (rows * words) as usize],
        }
    }

    pub fn words_per_row(&self) -> u32 {
        self.words
    }

    /// The tile rows this mask holds, `first..end`.
    pub fn rows(&self) -> std::ops::Range<u32> {
        self.row0..self.row0 + self.bits.len() as u32 / self.words
    }

    /// Word `w` of tile row `row` (0 outside the rows held).
    #[inline]
    pub fn word(&self, row: u32, w: u32) -> u64 {
        if self.rows().contains(&row) {
            self.bits[((row - self.row0) * self.words + w) as usize]
        } else {
            0
        }
    }

    /// Sets word `w` of tile row `row`, which must be held.
    #[inline]
    pub fn set_word(&mut self, row: u32, w: u32, bits: u64) {
        self.bits[((row - self.row0) * self.words + w) as usize] = bits;
    }

    /// Removes the sample at `slot`, of row `row`, if held.
    #[inline]
    pub fn remove(&mut self, row: u32, slot: usize) {
        let column = slot as u32 - row * self.width;
        if self.rows().contains(&row) {
            self.bits[((row - self.row0) * self.words + column / 64) as usize] &=
                !(1u64 << (column % 64));
        }
    }

    pub fn count(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// The rows (inclusive) of `rows` that this mask holds, `None` if none.
    pub fn held_rows_in(&self, rows: (u32, u32)) -> Option<(u32, u32)> {
        let held = self.rows();
        let (first, last) = (rows.0.max(held.start), rows.1.min(held.end.wrapping_sub(1)));
        (!held.is_empty() && first <= last).then_some((first, last))
    }

    /// The held rows of `rows` and the words of `columns` (inclusive
    /// ranges), `None` when either is empty.
    fn span(&self, rows: (u32, u32), columns: (u32, u32)) -> Option<((u32, u32), (u32, u32))> {
        let rows = self.held_rows_in(rows)?;
        (columns.0 <= columns.1)
            .then(|| (rows, (columns.0 / 64, (columns.1 / 64).min(self.words - 1))))
    }

    /// Calls `visit(slot)` for every sample of rows `rows` and columns
    /// `columns` (inclusive ranges), row by row, left to right.
    #[inline]
    pub fn for_each_in(&self, rows: (u32, u32), columns: (u32, u32), mut visit: impl FnMut(usize)) {
        let Some(((first, last), (w0, w1))) = self.span(rows, columns) else {
            return;
        };
        for row in first..=last {
            for w in w0..=w1 {
                let mut bits = self.word(row, w) & span_bits(w, columns.0, columns.1);
                while bits != 0 {
                    let column = w * 64 + bits.trailing_zeros();
                    visit((row * self.width + column) as usize);
                    bits &= bits - 1;
                }
            }
        }
    }

    /// Calls `keep(slot)` for every sample of rows `rows` and columns
    /// `columns` (inclusive ranges) and removes those it answers `false`
    /// for; returns how many it removed.
    #[inline]
    pub fn retain_in(
        &mut self,
        rows: (u32, u32),
        columns: (u32, u32),
        mut keep: impl FnMut(usize) -> bool,
    ) -> usize {
        let Some(((first, last), (w0, w1))) = self.span(rows, columns) else {
            return 0;
        };
        let mut removed = 0;
        for row in first..=last {
            for w in w0..=w1 {
                let index = ((row - self.row0) * self.words + w) as usize;
                let mut bits = self.bits[index] & span_bits(w, columns.0, columns.1);
                while bits != 0 {
                    let bit = bits.trailing_zeros();
                    if !keep((row * self.width + w * 64 + bit) as usize) {
                        self.bits[index] &= !(1u64 << bit);
                        removed += 1;
                    }
                    bits &= bits - 1;
                }
            }
        }
        removed
    }

    /// Calls `visit(slot)` for every sample, in the tile's sample order.
    pub fn for_each(&self, visit: impl FnMut(usize)) {
        self.for_each_in((0, u32::MAX), (0, u32::MAX), visit);
    }

    /// `((first column, last column), (first row, last row))` of the samples
    /// held, or `None` when there is none.
    pub fn bounds(&self) -> Option<((u32, u32), (u32, u32))> {
        let occupied = |r: &u32| (0..self.words).any(|w| self.word(*r, w) != 0);
        let first_row = self.rows().find(occupied)?;
        let last_row = self.rows().rev().find(occupied)?;
        let mut first_column = u32::MAX;
        let mut last_column = 0;
        for w in 0..self.words {
            let any = (first_row..=last_row).fold(0, |acc, r| acc | self.word(r, w));
            if any != 0 {
                first_column = first_column.min(w * 64 + any.trailing_zeros());
                last_column = last_column.max(w * 64 + 63 - any.leading_zeros());
            }
        }
        Some(((first_column, last_column), (first_row, last_row)))
    }

    /// The same samples, holding only the rows from the first to the last
    /// that has one.
    pub fn trimmed(self) -> SampleMask {
        let Some((_, (first, last))) = self.bounds() else {
            return SampleMask::empty_rows(self.width, 0, 0);
        };
        let (from, to) = (
            ((first - self.row0) * self.words) as usize,
            ((last + 1 - self.row0) * self.words) as usize,
        );
        SampleMask {
            bits: self.bits[from..to].to_vec(),
            row0: first,
            ..self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_bits_cover_exactly_the_columns() {
        assert_eq!(span_bits(0, 0, 63), u64::MAX);
        assert_eq!(span_bits(0, 3, 5), 0b111000);
        assert_eq!(span_bits(1, 60, 66), 0b111);
        assert_eq!(span_bits(0, 64, 70), 0);
        assert_eq!(span_bits(0, 5, 4), 0);
    }

    #[test]
    fn set_remove_count_visit_bounds_trim() {
        let mut m = SampleMask::empty_rows(70, 2, 5);
        assert_eq!(m.count(), 0);
        m.set_word(3, 0, 0b1010);
        m.set_word(5, 1, 0b1);
        assert_eq!(m.count(), 3);
        let mut seen = Vec::new();
        m.for_each(|s| seen.push(s));
        assert_eq!(seen, vec![3 * 70 + 1, 3 * 70 + 3, 5 * 70 + 64]);
        assert_eq!(m.bounds(), Some(((1, 64), (3, 5))));
        let mut seen = Vec::new();
        m.for_each_in((0, 4), (2, 100), |s| seen.push(s));
        assert_eq!(seen, vec![3 * 70 + 3]);
        let mut other = m.clone();
        assert_eq!(other.retain_in((0, 9), (0, 69), |s| s != 3 * 70 + 1), 1);
        assert_eq!(other.count(), 2);
        assert_eq!(other.retain_in((4, 4), (0, 69), |_| false), 0);
        m.remove(3, 3 * 70 + 3);
        m.remove(0, 0); // not held: no effect
        let t = m.clone().trimmed();
        assert_eq!(t.rows(), 3..6);
        assert_eq!(t.count(), 2);
        assert_eq!(t.word(5, 1), 1);
        assert_eq!(t.word(1, 0), 0);
        m.remove(3, 3 * 70 + 1);
        m.remove(5, 5 * 70 + 64);
        assert!(m.count() == 0 && m.bounds().is_none());
        assert_eq!(m.trimmed().count(), 0);
    }
}
