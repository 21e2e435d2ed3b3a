//! A site's walls as the drift correction sees them: a grid of walkable cells, and whether a
//! step goes through a wall. (Reading them from a site's files is the model's: `survey`.)

use super::track::Position;

/// The cell size of walls drawn as lines on a site with no grid, m.
pub const LINE_CELL_M: f64 = 0.1;

/// A site's walls: which places a person can stand on, on a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Walls {
    /// The grid's lower-left corner, (east, north) m.
    pub origin: (f64, f64),
    /// Cell size, m.
    pub cell_m: f64,
    /// Cells across (east) and up (north).
    pub size: (usize, usize),
    /// Walkable cells, row by row from the south.
    walkable: Vec<bool>,
    /// Per cell, at most the distance from any point of it to any wall, m (from the cells'
    /// distance transform): a move shorter than that from a point of the cell meets no wall,
    /// which is most particles' most moves, told at one look instead of one a half cell.
    clearance: Vec<f32>,
}

impl Walls {
    /// Whether a person can stand at (east, north). Outside the grid nothing is known: yes
    /// (the building's outline is the drift correction's other constraint).
    #[must_use]
    pub fn walkable(&self, p: Position) -> bool {
        let i = (p.east_m - self.origin.0) / self.cell_m;
        let j = (p.north_m - self.origin.1) / self.cell_m;
        if !(i >= 0.0 && j >= 0.0) {
            return true;
        }
        let (i, j) = (i as usize, j as usize);
        i >= self.size.0 || j >= self.size.1 || self.walkable[j * self.size.0 + i]
    }

    /// Whether the straight move from `a` to `b` goes through a wall, looked at every half
    /// cell (at once when no wall is as near `from` as the move is long).
    #[must_use]
    pub fn blocked(&self, from: Position, to: Position) -> bool {
        // Squared, without a square root: this is most of the walls' cost to the filter.
        let (de, dn) = (to.east_m - from.east_m, to.north_m - from.north_m);
        if self.cell_of(from).is_some_and(|c| {
            let r = f64::from(self.clearance[c]);
            r > 0.0 && r * r > de * de + dn * dn
        }) {
            return false;
        }
        self.blocked_looking(from, to)
    }

    /// [`Self::blocked`] by looking every half cell along the move.
    fn blocked_looking(&self, from: Position, to: Position) -> bool {
        let len = from.distance(to);
        let looks = (len / (0.5 * self.cell_m)).ceil().clamp(1.0, 200.0) as usize;
        (1..=looks).any(|k| {
            let f = k as f64 / looks as f64;
            !self.walkable(Position::new(
                from.east_m + f * (to.east_m - from.east_m),
                from.north_m + f * (to.north_m - from.north_m),
            ))
        })
    }

    /// The cell holding `p`, if the grid does.
    fn cell_of(&self, p: Position) -> Option<usize> {
        let i = (p.east_m - self.origin.0) / self.cell_m;
        let j = (p.north_m - self.origin.1) / self.cell_m;
        if !(i >= 0.0 && j >= 0.0) {
            return None;
        }
        let (i, j) = (i as usize, j as usize);
        (i < self.size.0 && j < self.size.1).then(|| j * self.size.0 + i)
    }

    /// Whether each cell is walkable, row by row from the south (`size.0` across).
    #[must_use]
    pub fn cells(&self) -> &[bool] {
        &self.walkable
    }

    /// Share of the grid that is walkable.
    #[must_use]
    pub fn walkable_share(&self) -> f64 {
        self.walkable.iter().filter(|&&w| w).count() as f64 / self.walkable.len().max(1) as f64
    }

    /// Walls from their cells: `walkable`, row by row from the south, `size.0` across.
    ///
    /// # Panics
    /// If `walkable` does not hold `size.0 × size.1` cells.
    #[must_use]
    pub fn from_cells(
        origin: (f64, f64),
        cell_m: f64,
        size: (usize, usize),
        walkable: Vec<bool>,
    ) -> Self {
        assert_eq!(walkable.len(), size.0 * size.1, "a cell for every place");
        let clearance = clearance(size, cell_m, &walkable);
        Self {
            origin,
            cell_m,
            size,
            walkable,
            clearance,
        }
    }

    /// The walls of `base` (if any) with walls drawn as polylines added: a grid over both, at
    /// `base`'s cell size (else [`LINE_CELL_M`]), whose cells within one cell of a line are
    /// walls (two cells thick, so no step slips between the corners of a slanted one).
    #[must_use]
    pub fn with_lines(base: Option<&Self>, lines: &[Vec<(f64, f64)>]) -> Option<Self> {
        let points = lines.iter().flatten();
        if lines.is_empty() {
            return base.cloned();
        }
        let cell = base.map_or(LINE_CELL_M, |b| b.cell_m);
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for &(e, n) in points {
            lo = (lo.0.min(e - 2.0 * cell), lo.1.min(n - 2.0 * cell));
            hi = (hi.0.max(e + 2.0 * cell), hi.1.max(n + 2.0 * cell));
        }
        if let Some(b) = base {
            lo = (lo.0.min(b.origin.0), lo.1.min(b.origin.1));
            hi = (
                hi.0.max(b.origin.0 + b.size.0 as f64 * cell),
                hi.1.max(b.origin.1 + b.size.1 as f64 * cell),
            );
        }
        let size = (
            ((hi.0 - lo.0) / cell).ceil() as usize,
            ((hi.1 - lo.1) / cell).ceil() as usize,
        );
        // A drawing of a town, not a building: refused rather than filling the memory.
        if size.0.saturating_mul(size.1) > 50_000_000 {
            return base.cloned();
        }
        let mut walkable = vec![true; size.0 * size.1];
        for j in 0..size.1 {
            for i in 0..size.0 {
                let p = Position::new(
                    lo.0 + (i as f64 + 0.5) * cell,
                    lo.1 + (j as f64 + 0.5) * cell,
                );
                if base.is_some_and(|b| !b.walkable(p)) {
                    walkable[j * size.0 + i] = false;
                }
            }
        }
        for line in lines {
            for w in line.windows(2) {
                let (start, end) = (w[0], w[1]);
                let len = (end.0 - start.0).hypot(end.1 - start.1);
                let looks = (len / (0.25 * cell)).ceil().max(1.0) as usize;
                for k in 0..=looks {
                    let frac = k as f64 / looks as f64;
                    let (e, n) = (
                        start.0 + frac * (end.0 - start.0),
                        start.1 + frac * (end.1 - start.1),
                    );
                    let ci = ((e - lo.0) / cell).floor() as i64;
                    let cj = ((n - lo.1) / cell).floor() as i64;
                    for dj in -1..=1 {
                        for di in -1..=1 {
                            let (x, y) = (ci + di, cj + dj);
                            if x >= 0 && y >= 0 && (x as usize) < size.0 && (y as usize) < size.1 {
                                walkable[y as usize * size.0 + x as usize] = false;
                            }
                        }
                    }
                }
            }
        }
        Some(Self::from_cells(lo, cell, size, walkable))
    }

    /// Parses an occupancy grid: a header `[[x0, y0], [x1, y1]]::cell_m`, then a line
    /// `[x, y]::0|1` per cell (`walkable_cell` marks a walkable one), `x, y` the cell's
    /// lower-left corner. Cells the file does not list are walls.
    pub fn from_occ(text: &str, name: &str, walkable_cell: u8) -> Result<Self, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| format!("{name}: empty occupancy grid"))?;
        let nums = |s: &str| -> Option<Vec<f64>> {
            s.split(|c: char| c == '[' || c == ']' || c == ',' || c.is_whitespace())
                .filter(|p| !p.is_empty())
                .map(|p| p.parse::<f64>().ok().filter(|v| v.is_finite()))
                .collect()
        };
        let bad_header = || format!("{name}:1: the header is not `[[x0, y0], [x1, y1]]::cell_m`");
        let (lim, cell) = header.split_once("::").ok_or_else(bad_header)?;
        let lim = nums(lim).ok_or_else(bad_header)?;
        let cell: f64 = cell.trim().parse().map_err(|_| bad_header())?;
        let [x0, y0, x1, y1] = lim[..] else {
            return Err(bad_header());
        };
        if !(cell > 0.0 && x1 > x0 && y1 > y0 && (x1 - x0) / cell < 1e5 && (y1 - y0) / cell < 1e5) {
            return Err(bad_header());
        }
        // Cells start at x0 + k·cell; the last may start at or past x1 (a grid rounded up).
        let cols = ((x1 - x0) / cell).ceil() as usize + 1;
        let rows = ((y1 - y0) / cell).ceil() as usize + 1;
        let mut walkable = vec![false; cols * rows];
        for (i, line) in lines {
            let bad = || format!("{name}:{}: not `[x, y]::0|1`", i + 1);
            let (xy, v) = line.split_once("::").ok_or_else(bad)?;
            let xy = nums(xy).ok_or_else(bad)?;
            let [x, y] = xy[..] else {
                return Err(bad());
            };
            let v = match v.trim() {
                "1" => walkable_cell == 1,
                "0" => walkable_cell == 0,
                _ => return Err(bad()),
            };
            let ci = ((x - x0) / cell).round();
            let cj = ((y - y0) / cell).round();
            if ci < 0.0 || cj < 0.0 || ci as usize >= cols || cj as usize >= rows {
                return Err(format!(
                    "{name}:{}: cell [{x}, {y}] is outside the grid",
                    i + 1
                ));
            }
            walkable[cj as usize * cols + ci as usize] = v;
        }
        Ok(Self::from_cells((x0, y0), cell, (cols, rows), walkable))
    }
}

/// Per cell of a grid `size.0` across, at most the distance from any point of it to any point
/// of a wall cell, m: the chamfer distance between cell centres (steps of 1 and √2 cells, two
/// passes), which is at most 8.3 % over the straight one (1/cos 22.5°), less √2 cells for the
/// points' places in their cells (half a diagonal each).
fn clearance(size: (usize, usize), cell_m: f64, walkable: &[bool]) -> Vec<f32> {
    let (across, up) = size;
    let mut dist: Vec<f32> = walkable
        .iter()
        .map(|&free| if free { f32::INFINITY } else { 0.0 })
        .collect();
    let diag = std::f32::consts::SQRT_2;
    // The distance at (i, j) through its neighbour (i + di, j + dj), `step` cells on.
    let relax = |dist: &mut Vec<f32>, (i, j): (usize, usize), (di, dj): (isize, isize), step| {
        let (ni, nj) = (i as isize + di, j as isize + dj);
        if ni >= 0 && nj >= 0 && (ni as usize) < across && (nj as usize) < up {
            let via = dist[nj as usize * across + ni as usize] + step;
            let here = &mut dist[j * across + i];
            if via < *here {
                *here = via;
            }
        }
    };
    for j in 0..up {
        for i in 0..across {
            relax(&mut dist, (i, j), (-1, 0), 1.0);
            relax(&mut dist, (i, j), (0, -1), 1.0);
            relax(&mut dist, (i, j), (-1, -1), diag);
            relax(&mut dist, (i, j), (1, -1), diag);
        }
    }
    for j in (0..up).rev() {
        for i in (0..across).rev() {
            relax(&mut dist, (i, j), (1, 0), 1.0);
            relax(&mut dist, (i, j), (0, 1), 1.0);
            relax(&mut dist, (i, j), (1, 1), diag);
            relax(&mut dist, (i, j), (-1, 1), diag);
        }
    }
    let cell = cell_m as f32;
    dist.into_iter()
        .map(|c| (c / 1.083 - diag) * cell)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drawn_wall_blocks_a_step_through_it_and_not_one_beside_it() {
        let lines = vec![vec![(0.0, 0.0), (10.0, 0.0)], vec![(0.0, 2.0), (6.0, 8.0)]];
        let w = Walls::with_lines(None, &lines).expect("walls");
        let p = Position::new;
        assert!(w.blocked(p(5.0, -0.4), p(5.0, 0.4)));
        assert!(!w.blocked(p(5.0, 0.5), p(6.0, 0.5)));
        // The slanted one, crossed at every place along it.
        for k in 0..50 {
            let x = 0.5 + 0.1 * f64::from(k);
            let on = (x, 2.0 + x);
            assert!(
                w.blocked(p(on.0 + 0.3, on.1 - 0.3), p(on.0 - 0.3, on.1 + 0.3)),
                "through at {on:?}"
            );
        }
        // Past its end, nothing.
        assert!(!w.blocked(p(11.0, -0.4), p(11.0, 0.4)));
    }

    #[test]
    fn a_move_is_blocked_as_looking_along_it_says_however_near_the_walls() {
        // A grid 6 m × 4 m with scattered walls and a room's walls; moves from everywhere,
        // of every length a step or a diffusion makes, in every direction.
        let (w, h) = (60, 40);
        let mut cells = vec![true; w * h];
        let mut seed = 7u64;
        let mut next = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 33) as f64 / f64::from(1u32 << 31)
        };
        for (k, cell) in cells.iter_mut().enumerate() {
            if next() < 0.01 || k % w == 30 {
                *cell = false;
            }
        }
        let walls = Walls::from_cells((-1.0, -1.0), 0.1, (w, h), cells);
        let (mut free, mut blocked) = (0, 0);
        for _ in 0..20_000 {
            let from = Position::new(-1.5 + 7.0 * next(), -1.5 + 5.0 * next());
            let len = 1.2 * next();
            let a = std::f64::consts::TAU * next();
            let to = Position::new(from.east_m + len * a.cos(), from.north_m + len * a.sin());
            let said = walls.blocked(from, to);
            assert_eq!(said, walls.blocked_looking(from, to), "{from:?} → {to:?}");
            if said { blocked += 1 } else { free += 1 }
        }
        assert!(
            free > 1000 && blocked > 1000,
            "{free} free, {blocked} blocked"
        );
    }

    #[test]
    fn drawn_walls_keep_the_grid_walls_they_join() {
        // A grid 2 m × 2 m, a wall cell at (0.5, 0.5); a line far off.
        let mut cells = vec![true; 400];
        cells[5 * 20 + 5] = false;
        let grid = Walls::from_cells((0.0, 0.0), 0.1, (20, 20), cells);
        let w = Walls::with_lines(Some(&grid), &[vec![(5.0, 5.0), (6.0, 5.0)]]).expect("walls");
        assert!(!w.walkable(Position::new(0.55, 0.55)));
        assert!(w.walkable(Position::new(1.0, 1.0)));
        assert!(!w.walkable(Position::new(5.5, 5.0)));
    }
}
