//! The exact Euclidean distance transform of a mask of cells: for every cell,
//! the squared distance, in cells, from its centre to the centre of the
//! nearest marked cell.
//!
//! Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions",
//! *Theory of Computing* 8 (2012), §2–3: a pass along each column gives the
//! distance to the nearest marked cell of that column; along each row the
//! squared distance is then the lower envelope of the parabolas
//! `(x − q)² + g(q)` rooted at each column `q`, whose crossings are taken in
//! integers as Meijster, Roerdink & Hesselink do ("A general algorithm for
//! computing distance transforms in linear time", 2000). Both passes are
//! linear, so the whole transform is linear in the cells, and every value is
//! an exact integer. The crates that implement it either copy into grid
//! types of their own (`distance-transform`, unmaintained since 2018) or run
//! in cubic time (`edt`); this one works on the grid's own flat array, rows
//! in parallel.

use rayon::prelude::*;

/// The squared distance of a cell with no marked cell anywhere, and the
/// ceiling of every other: distances of 65,536 cells and more saturate here.
pub const FAR: u32 = u32::MAX;

/// Squared distances, in cells, from each cell of a `width × height`
/// row-major grid to the nearest cell with `marked[y · width + x]` set, 0 on
/// the marked cells themselves; [`FAR`] everywhere when none is marked.
/// `marked` must hold `width · height` flags.
pub fn squared(width: usize, height: usize, marked: &[bool]) -> Vec<u32> {
    assert_eq!(marked.len(), width * height, "one flag per cell");
    let mut out = columns(width, height, marked);
    if width == 0 {
        return out;
    }
    out.par_chunks_mut(width)
        .for_each_init(Envelope::default, |envelope, row| envelope.row(row));
    out
}

/// The distance, in cells, from each cell to the nearest marked cell of its
/// own column ([`FAR`] for none): one sweep up, one down, a row at a time so
/// that memory is read in order and the rows vectorise.
fn columns(width: usize, height: usize, marked: &[bool]) -> Vec<u32> {
    let mut d = vec![FAR; width * height];
    for (c, &m) in d.iter_mut().zip(marked).take(width) {
        *c = if m { 0 } else { FAR };
    }
    for y in 1..height {
        let (done, rest) = d.split_at_mut(y * width);
        let below = &done[(y - 1) * width..];
        let flags = &marked[y * width..(y + 1) * width];
        for ((c, &b), &m) in rest[..width].iter_mut().zip(below).zip(flags) {
            // FAR + 1 saturates at FAR: still no marked cell.
            *c = if m { 0 } else { b.saturating_add(1) };
        }
    }
    for y in (0..height.saturating_sub(1)).rev() {
        let (row, above) = d.split_at_mut((y + 1) * width);
        for (c, &a) in row[y * width..].iter_mut().zip(&above[..width]) {
            *c = (*c).min(a.saturating_add(1));
        }
    }
    d
}

/// The lower envelope of one row's parabolas, its buffer kept between rows.
#[derive(Default)]
struct Envelope {
    /// The parabolas on the envelope, left to right: root column `q`,
    /// squared column distance `g(q)`, and the last integer column before
    /// it becomes the lowest.
    parabolas: Vec<Parabola>,
}

#[derive(Clone, Copy)]
struct Parabola {
    root: i64,
    g: i64,
    start: i64,
}

impl Parabola {
    /// The last column `x` at which `self` (rooted left of `next`) is no
    /// higher than `next` is `⌊n / d⌋`: Meijster, Roerdink & Hesselink
    /// (2000)'s integer separator, `n = q² − p² + g(q) − g(p)`, `d = 2(q −
    /// p) > 0`. Comparing floors instead of the real crossings only drops
    /// parabolas that are lowest at no integer column, so every value stays
    /// exact.
    fn separator(&self, next: &Parabola) -> (i64, i64) {
        let (p, q) = (self.root, next.root);
        (q * q - p * p + next.g - self.g, 2 * (q - p))
    }
}

impl Envelope {
    /// Turns one row of column distances into squared Euclidean distances.
    fn row(&mut self, row: &mut [u32]) {
        self.build(row);
        let Some(first) = self.parabolas.first() else {
            return; // no marked cell in any column: the row stays FAR
        };
        let mut k = 0;
        let mut lowest = *first;
        for (x, out) in row.iter_mut().enumerate() {
            let x = x as i64;
            while k + 1 < self.parabolas.len() && self.parabolas[k + 1].start < x {
                k += 1;
                lowest = self.parabolas[k];
            }
            let d = (x - lowest.root).pow(2) + lowest.g;
            *out = u32::try_from(d).unwrap_or(FAR);
        }
    }

    /// The parabolas of the lower envelope of `row`'s columns.
    fn build(&mut self, row: &[u32]) {
        self.parabolas.clear();
        for (q, &d) in row.iter().enumerate() {
            if d == FAR {
                continue;
            }
            let mut next = Parabola {
                root: q as i64,
                g: i64::from(d).pow(2),
                start: i64::MIN,
            };
            while let Some(top) = self.parabolas.last() {
                let (n, d) = top.separator(&next);
                // ⌊n / d⌋ ≤ start, without dividing: n < (start + 1)·d,
                // in 128 bits since the product may pass 2⁶³ on long rows.
                let dominated = top.start != i64::MIN
                    && i128::from(n) < (i128::from(top.start) + 1) * i128::from(d);
                if dominated {
                    self.parabolas.pop();
                } else {
                    next.start = n.div_euclid(d);
                    break;
                }
            }
            self.parabolas.push(next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(width: usize, height: usize, marked: &[bool]) -> Vec<u32> {
        (0..width * height)
            .map(|i| {
                let (x, y) = (i % width, i / width);
                (0..width * height)
                    .filter(|&j| marked[j])
                    .map(|j| {
                        let (u, v) = (j % width, j / width);
                        (x.abs_diff(u).pow(2) + y.abs_diff(v).pow(2)) as u32
                    })
                    .min()
                    .unwrap_or(FAR)
            })
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn equals_brute_force(
            (width, height, marked) in (1usize..24, 1usize..24).prop_flat_map(|(w, h)| {
                (Just(w), Just(h), proptest::collection::vec(proptest::bool::weighted(0.08), w * h))
            })
        ) {
            prop_assert_eq!(squared(width, height, &marked), brute(width, height, &marked));
        }
    }

    #[test]
    fn nothing_marked_is_far_and_far_saturates() {
        assert_eq!(squared(3, 2, &[false; 6]), vec![FAR; 6]);
        assert_eq!(squared(0, 0, &[]), Vec::<u32>::new());
        // 70,000 cells along one row: the far end is past what u32 holds squared.
        let mut marked = vec![false; 70_000];
        marked[0] = true;
        let d = squared(70_000, 1, &marked);
        assert_eq!((d[0], d[65_535], d[69_999]), (0, 65_535 * 65_535, FAR));
    }
}
