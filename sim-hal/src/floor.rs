//! The floor as the ground sensors read it: a grid of 2 cm cells over the arena, each cell
//! holding its grey level where the whole cell has one colour, so that a reading is a table
//! lookup. Cells that a region's edge crosses are marked mixed, and a point there is tested
//! against the regions exactly ([`Mission::floor_level`]): the map changes no reading.
//!
//! A mission builds the map of each case on first use and keeps it for all its runs.

use nalgebra::Vector2;

use crate::mission::{Color, Mission, Region};

/// Side of a cell, m.
const CELL_M: f64 = 0.02;
/// Margin by which a cell must clear a region's edge to count as inside or outside it, m: far
/// above rounding (a lookup may land in a neighbouring cell by a few ulps of f32), far below a
/// cell.
const MARGIN_M: f64 = 1e-5;
/// A cell that a region's edge crosses.
const MIXED: u8 = u8::MAX;

/// The floor of one case.
#[derive(Debug, Clone)]
pub struct FloorMap<'m> {
    mission: &'m Mission,
    case: usize,
    grid: &'m Grid,
}

/// The cells of one case: the index into `levels`, or [`MIXED`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Grid {
    /// The lower-left corner of cell (0, 0), m, and cells per metre.
    origin: f32,
    inverse_cell: f32,
    /// Cells per row and per column.
    side: usize,
    cells: Vec<u8>,
    /// Grey levels, indexed by the cells.
    levels: Vec<f32>,
}

/// Whether a region holds a whole cell, none of it, or part of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cover {
    All,
    None,
    Part,
}

/// How `region` covers the rectangle [x0, x1] × [y0, y1].
fn cover(regions: &[Region], region: &Region, [x0, x1]: [f64; 2], [y0, y1]: [f64; 2]) -> Cover {
    let corners = [Vector2::new(x0, y0), Vector2::new(x1, y0), Vector2::new(x0, y1), Vector2::new(x1, y1)];
    // The range of a linear function over the cell: its range over the corners.
    let span = |point: Vector2<f64>, normal: Vector2<f64>| {
        let values = corners.map(|c| (c - point).dot(&normal));
        (values.iter().copied().fold(f64::INFINITY, f64::min), values.iter().copied().fold(f64::NEG_INFINITY, f64::max))
    };
    match *region {
        Region::Disc { center, radius } => {
            let nearest = Vector2::new(center.x.clamp(x0, x1), center.y.clamp(y0, y1));
            let farthest = corners.iter().map(|c| (c - center).norm()).fold(0.0, f64::max);
            if (nearest - center).norm() >= radius + MARGIN_M {
                Cover::None
            } else if farthest < radius - MARGIN_M {
                Cover::All
            } else {
                Cover::Part
            }
        }
        Region::HalfPlane { point, normal, .. } => {
            let (low, high) = span(point, normal);
            if low > MARGIN_M {
                Cover::All
            } else if high < -MARGIN_M {
                Cover::None
            } else {
                Cover::Part
            }
        }
        Region::Band { point, normal, width } => {
            let (low, high) = span(point, normal);
            if low > MARGIN_M && high < width - MARGIN_M {
                Cover::All
            } else if high < -MARGIN_M || low > width + MARGIN_M {
                Cover::None
            } else {
                Cover::Part
            }
        }
        Region::Outside(other) => match cover(regions, &regions[other], [x0, x1], [y0, y1]) {
            Cover::All => Cover::None,
            Cover::None => Cover::All,
            Cover::Part => Cover::Part,
        },
    }
}

impl Grid {
    /// The map of case `case` of `mission`.
    pub(crate) fn new(mission: &Mission, case: usize) -> Grid {
        let half = crate::mission::corner_distance(mission.apothem_m) + CELL_M;
        let side = (2.0 * half / CELL_M).ceil() as usize;
        let mut levels: Vec<f32> = Vec::new();
        let mut cells = Vec::with_capacity(side * side);
        let painted: Vec<(usize, Color)> = mission.cases[case].floor.iter().chain(&mission.floor).copied().collect();
        for row in 0..side {
            let y0 = -half + row as f64 * CELL_M;
            for column in 0..side {
                let x0 = -half + column as f64 * CELL_M;
                let (xs, ys) = ([x0, x0 + CELL_M], [y0, y0 + CELL_M]);
                // First match wins, as in `Mission::floor_level`; a part cover decides nothing.
                let mut colour = Some(Color::Gray);
                for &(region, c) in &painted {
                    match cover(&mission.regions, &mission.regions[region], xs, ys) {
                        Cover::All => {
                            colour = Some(c);
                            break;
                        }
                        Cover::None => {}
                        Cover::Part => {
                            colour = None;
                            break;
                        }
                    }
                }
                cells.push(match colour {
                    None => MIXED,
                    Some(c) => {
                        let level = c.level() as f32;
                        match levels.iter().position(|&l| l == level) {
                            Some(k) => k as u8,
                            None => {
                                levels.push(level);
                                (levels.len() - 1) as u8
                            }
                        }
                    }
                });
            }
        }
        Grid { origin: -half as f32, inverse_cell: (1.0 / CELL_M) as f32, side, cells, levels }
    }
}

impl<'m> FloorMap<'m> {
    pub(crate) fn new(mission: &'m Mission, case: usize, grid: &'m Grid) -> FloorMap<'m> {
        FloorMap { mission, case, grid }
    }

    /// The grey level at (x, y), before sensor noise.
    #[inline]
    pub fn level(&self, x: f32, y: f32) -> f32 {
        let g = self.grid;
        // In f32 the cell can be off by a rounding error of the order of 1e-7 m, which the
        // cells' margin covers. Truncation is the floor inside the grid (both are ≥ 0); outside,
        // the casts saturate or wrap past `side`.
        let column = ((x - g.origin) * g.inverse_cell) as i32 as u32 as usize;
        let row = ((y - g.origin) * g.inverse_cell) as i32 as u32 as usize;
        if column < g.side && row < g.side {
            let cell = g.cells[row * g.side + column];
            if cell != MIXED {
                return g.levels[usize::from(cell)];
            }
        }
        self.mission.floor_level(self.case, Vector2::new(f64::from(x), f64::from(y))) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mission with every kind of region, overlapping, in two cases.
    fn mission() -> Mission {
        let text = r#"
name = "floors"
robots = 1
duration_s = 1
[arena]
kind = "dodecagon"
[start]
x_m = [-0.1, 0.1]
y_m = [-0.1, 0.1]
[[regions]]
name = "disc"
disc = { center_m = [0.3, -0.2], radius_m = 0.31 }
[[regions]]
name = "half"
half_plane = { point_m = [0.0, 0.5], normal = [0.3, 1.0] }
[[regions]]
name = "band"
band = { point_m = [-0.7, 0.0], normal = [1.0, 0.2], width_m = 0.25 }
[[regions]]
name = "out"
outside = "disc"
[[floor]]
region = "band"
color = "white"
[[cases]]
name = "a"
floor = [{ region = "disc", color = "black" }, { region = "half", color = "white" }]
[[cases]]
name = "b"
floor = [{ region = "out", color = "black" }]
[objective]
kind = "in-region"
constant = 0
target = "disc"
"#;
        Mission::parse(text, "test", crate::mission::Variant::Paper).unwrap()
    }

    #[test]
    fn the_map_reads_what_the_regions_say_everywhere() {
        let m = mission();
        for case in 0..2 {
            let grid = Grid::new(&m, case);
            let map = FloorMap::new(&m, case, &grid);
            let mixed = grid.cells.iter().filter(|&&c| c == MIXED).count();
            assert!(mixed > 0 && mixed < grid.cells.len() / 5, "case {case}: {mixed} of {} mixed", grid.cells.len());
            for i in 0..400 {
                for j in 0..400 {
                    let (x, y) = (-1.3 + i as f32 * 0.0065, -1.3 + j as f32 * 0.0065);
                    let exact = m.floor_level(case, Vector2::new(f64::from(x), f64::from(y))) as f32;
                    assert_eq!(map.level(x, y), exact, "case {case} at ({x}, {y})");
                }
            }
        }
    }
}
