//! Occupancy maps from images, with the ROS map_server's conventions, and the obstacles they become.
//!
//! A pixel's occupancy follows map_server's image loader: the colour channels are averaged (alpha
//! aside), `negate` flips that average, and `occ = (255 - average) / 255`; in `trinary` and `scale`
//! modes a pixel is occupied where `occ > occupied_thresh`, in `raw` mode where the (negated) average,
//! read as an occupancy in percent, is above `100 occupied_thresh` and at most 100 (above 100 is
//! unknown). Free and unknown pixels alike are free space for the robots: only occupied ones are
//! obstacles. Pixel (0, 0) is the image's top-left; the world's y grows up, so the image's last row is the
//! map's lowest, and `origin = [x, y, yaw]` is the world pose of the lower-left pixel's lower-left corner
//! (the map turns by `yaw` about it).
//!
//! Occupied pixels become axis-aligned rectangles (in the map's frame): each row's runs of occupied
//! pixels, a run merged with the identical run of the row below it. A rectangle is an ordinary polygon
//! obstacle to every query, exact (no tracing tolerance), convex and small, so a spatial index over
//! the rectangles' boxes ([`super::shape_index`]) answers the obstacle queries from the few near the
//! query point, and a range sensor's view of a wall is the walls' rectangles near it. Traced outlines
//! would be fewer shapes but non-convex polygons with holes (a maze's walls are one shape around all of
//! its corridors), whose boxes cover the whole map; a grid queried cell by cell would cost a scan of
//! every cell within the detection radius per query (hundreds at 5 cm per pixel).

use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::sync::Arc;

/// Most pixels one map image may hold (4096 x 4096).
pub const MAX_CELLS: u64 = 1 << 24;
/// Most rectangles the occupied pixels of one map may become.
pub const MAX_RECTS: usize = 250_000;

/// The map (`[map]`): the rectangle drawn and, optionally, an occupancy image whose occupied pixels are
/// obstacles, read with the ROS map_server's conventions (this module). The image's keys are
/// written here (`image` with `resolution`, ...) or come from a map_server YAML file (`yaml`); paths are
/// relative to the scenario file. `docs/scenarios.md` lists the keys, defaults and ranges.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapParams {
    /// Lower-left corner [x, y] of the drawn map, m. Default: the image's extent, or the bounding box of
    /// everything plus 1 m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 2]>,
    /// Upper-right corner [x, y], m (given with `min`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 2]>,
    /// Occupancy image (PNG or PGM), relative to the scenario file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    /// A map_server YAML file naming the image and its keys, relative to the scenario file (instead of
    /// `image` and its keys here).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaml: Option<String>,
    /// Side of one pixel, m (required with `image`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<f64>,
    /// World pose [x m, y m, yaw rad] of the image's lower-left corner. Default [0, 0, 0].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 3]>,
    /// White is occupied, black free. Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub negate: Option<bool>,
    /// Occupancy above which a pixel is an obstacle. Default 0.65.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occupied_thresh: Option<f64>,
    /// Occupancy below which a pixel is free (the rest is unknown, free space here too). Default 0.196.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_thresh: Option<f64>,
    /// How pixel values become occupancy: `trinary` (default), `scale` or `raw`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<MapMode>,
    /// The image, read (`Scenario::load` reads it; `None` until then or without one).
    #[serde(skip)]
    pub loaded: Option<Arc<OccupancyMap>>,
}

impl MapParams {
    /// A drawn rectangle and nothing else.
    pub fn rect(min: [f64; 2], max: [f64; 2]) -> Self {
        Self {
            min: Some(min),
            max: Some(max),
            ..Self::default()
        }
    }

    /// The first of the image's keys written here (`resolution`, `origin`, ...), if any: a YAML file
    /// gives them instead, and without an image they mean nothing.
    pub fn image_key_written(&self) -> Option<&'static str> {
        [
            ("resolution", self.resolution.is_some()),
            ("origin", self.origin.is_some()),
            ("negate", self.negate.is_some()),
            ("occupied_thresh", self.occupied_thresh.is_some()),
            ("free_thresh", self.free_thresh.is_some()),
            ("mode", self.mode.is_some()),
        ]
        .into_iter()
        .find_map(|(k, set)| set.then_some(k))
    }

    /// Whether `other` reads the same image the same way (every key but the drawn rectangle).
    pub fn same_image(&self, other: &Self) -> bool {
        (&self.image, &self.yaml, self.resolution, self.origin, self.negate)
            == (&other.image, &other.yaml, other.resolution, other.origin, other.negate)
            && (self.occupied_thresh, self.free_thresh, self.mode)
                == (other.occupied_thresh, other.free_thresh, other.mode)
    }

    /// Whether the map names an image (directly or through a YAML file).
    pub fn has_image(&self) -> bool {
        self.image.is_some() || self.yaml.is_some()
    }

    /// The drawn rectangle (min, max): as given, else the loaded image's extent.
    pub fn bounds(&self) -> Option<([f64; 2], [f64; 2])> {
        if let (Some(min), Some(max)) = (self.min, self.max) {
            return Some((min, max));
        }
        let m = self.loaded.as_ref()?;
        let c = m.corners();
        let lo = c.iter().copied().fold(DVec2::splat(f64::INFINITY), DVec2::min);
        let hi = c.iter().copied().fold(DVec2::splat(f64::NEG_INFINITY), DVec2::max);
        Some(([lo.x, lo.y], [hi.x, hi.y]))
    }
}

/// How pixel values become occupancy (map_server's `mode`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapMode {
    /// Occupied above `occupied_thresh`, free below `free_thresh`, unknown between.
    #[default]
    Trinary,
    /// As trinary, with the values between the thresholds scaled (all free space here).
    Scale,
    /// The pixel value is the occupancy in percent; above 100 is unknown.
    Raw,
}

impl MapMode {
    /// The mode named `text` as map_server's YAML writes it.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "trinary" => Some(Self::Trinary),
            "scale" => Some(Self::Scale),
            "raw" => Some(Self::Raw),
            _ => None,
        }
    }
}

/// How an image is read as a map: map_server's YAML keys.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageParams {
    /// Side of one pixel, m.
    pub resolution: f64,
    /// World pose [x m, y m, yaw rad] of the lower-left pixel's lower-left corner.
    pub origin: [f64; 3],
    /// Whether white is occupied and black free (the reverse of the default).
    pub negate: bool,
    /// Occupancy above which a pixel is occupied, in [0, 1].
    pub occupied_thresh: f64,
    /// Occupancy below which a pixel is free, in [0, 1].
    pub free_thresh: f64,
    pub mode: MapMode,
}

/// Why an image is no map.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("empty file (0 bytes): give a PNG or PGM image")]
    Empty,
    #[error("not an image vrcsim reads ({0}): give a PNG or a PGM/PPM/PBM file")]
    Format(String),
    #[error(
        "{width} x {height} pixels; a map holds at most {MAX_CELLS} pixels (4096 x 4096): scale the image down and raise `resolution`"
    )]
    TooLarge { width: u32, height: u32 },
    #[error("the image has no pixels")]
    NoPixels,
    #[error(
        "its occupied pixels make {0} rectangles, more than the {MAX_RECTS} a map may hold: clean up isolated pixels or use a coarser image"
    )]
    TooManyRects(usize),
}

/// An occupancy map: which cells are occupied, where the map lies, and its obstacles.
#[derive(Clone, PartialEq)]
pub struct OccupancyMap {
    /// Columns and rows of cells.
    pub width: usize,
    pub height: usize,
    pub params: ImageParams,
    /// Row-major, row 0 the map's lowest (the image's last): `occupied[row * width + col]`.
    pub occupied: Vec<bool>,
    /// The occupied cells as rectangles [col0, row0, col1, row1) (half-open, in cells).
    pub rects: Vec<[u32; 4]>,
}

impl fmt::Debug for OccupancyMap {
    /// The map's size and placement, not its million cells.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("OccupancyMap")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("params", &self.params)
            .field("rects", &self.rects.len())
            .finish_non_exhaustive()
    }
}

impl OccupancyMap {
    /// Decodes an image file's bytes (PNG or PGM/PPM/PBM, by content) and reads it as a map.
    pub fn from_image_bytes(bytes: &[u8], params: ImageParams) -> Result<Self, ImageError> {
        if bytes.is_empty() {
            return Err(ImageError::Empty);
        }
        let format_error = |e: image::ImageError| ImageError::Format(e.to_string());
        let reader = || {
            image::ImageReader::new(std::io::Cursor::new(bytes))
                .with_guessed_format()
                .expect("reading from memory cannot fail")
        };
        if reader().format().is_none() {
            return Err(ImageError::Format("unknown format".to_owned()));
        }
        // The header's size is checked before anything is decoded, so a small file that claims a huge
        // image costs nothing.
        let (width, height) = reader().into_dimensions().map_err(format_error)?;
        if width == 0 || height == 0 {
            return Err(ImageError::NoPixels);
        }
        if u64::from(width) * u64::from(height) > MAX_CELLS {
            return Err(ImageError::TooLarge { width, height });
        }
        let image = reader().decode().map_err(format_error)?;
        let has_alpha = image.color().has_alpha();
        let channels = usize::from(image.color().channel_count()) - usize::from(has_alpha);
        let rgba = image.into_rgba8();
        let (w, h) = (width as usize, height as usize);
        let mut occupied = vec![false; w * h];
        for (y, row) in rgba.rows().enumerate() {
            // Image row y is map row h - 1 - y: the image's top is the map's highest row.
            let out = &mut occupied[(h - 1 - y) * w..(h - y) * w];
            for (cell, px) in out.iter_mut().zip(row) {
                // Grey images arrive with the grey value in all three colour channels.
                let sum: u32 = if channels >= 3 {
                    px.0[..3].iter().map(|&c| u32::from(c)).sum()
                } else {
                    u32::from(px.0[0])
                };
                let average = f64::from(sum) / if channels >= 3 { 3.0 } else { 1.0 };
                *cell = is_occupied(average, &params);
            }
        }
        Self::from_cells(w, h, occupied, params)
    }

    /// A map of `width` x `height` cells (`occupied` row-major from the lowest row).
    pub fn from_cells(
        width: usize,
        height: usize,
        occupied: Vec<bool>,
        params: ImageParams,
    ) -> Result<Self, ImageError> {
        assert_eq!(occupied.len(), width * height, "one flag per cell");
        let rects = rectangles(width, height, &occupied)?;
        Ok(Self {
            width,
            height,
            params,
            occupied,
            rects,
        })
    }

    /// Whether the cell at column `col`, row `row` (from the lowest) is occupied.
    pub fn is_occupied(&self, col: usize, row: usize) -> bool {
        self.occupied[row * self.width + col]
    }

    /// The world position of a point given in cells of the map's frame (x along the columns, y up the
    /// rows from the lower-left corner): scaled by `resolution`, turned by the origin's yaw, moved to it.
    pub fn to_world(&self, cells: DVec2) -> DVec2 {
        let [ox, oy, yaw] = self.params.origin;
        DVec2::new(ox, oy) + DVec2::from_angle(yaw).rotate(cells * self.params.resolution)
    }

    /// The centre of cell (`col`, `row`) in the world, m.
    pub fn cell_center(&self, col: usize, row: usize) -> DVec2 {
        self.to_world(DVec2::new(col as f64 + 0.5, row as f64 + 0.5))
    }

    /// The map's four corners in the world (lower-left, lower-right, upper-right, upper-left), m.
    pub fn corners(&self) -> [DVec2; 4] {
        let (w, h) = (self.width as f64, self.height as f64);
        [DVec2::ZERO, DVec2::new(w, 0.0), DVec2::new(w, h), DVec2::new(0.0, h)].map(|c| self.to_world(c))
    }

    /// Each rectangle's corners in the world, counter-clockwise from its lower-left.
    pub fn rect_corners(&self) -> impl Iterator<Item = [DVec2; 4]> + '_ {
        self.rects.iter().map(|&[c0, r0, c1, r1]| {
            let (x0, y0, x1, y1) = (f64::from(c0), f64::from(r0), f64::from(c1), f64::from(r1));
            [
                DVec2::new(x0, y0),
                DVec2::new(x1, y0),
                DVec2::new(x1, y1),
                DVec2::new(x0, y1),
            ]
            .map(|c| self.to_world(c))
        })
    }

    /// Whether the map's frame is the world's (no yaw): its rectangles are then axis-aligned boxes.
    pub fn axis_aligned(&self) -> bool {
        self.params.origin[2] == 0.0
    }
}

/// map_server's decision for a pixel whose colour channels average `average` (0-255).
fn is_occupied(average: f64, p: &ImageParams) -> bool {
    let value = if p.negate { 255.0 - average } else { average };
    match p.mode {
        MapMode::Raw => value > 100.0 * p.occupied_thresh && value <= 100.0,
        MapMode::Trinary | MapMode::Scale => (255.0 - value) / 255.0 > p.occupied_thresh,
    }
}

/// The occupied cells as rectangles: each row's maximal runs, a run extending the rectangle of the
/// identical run in the row below (same first and last column), else starting one.
fn rectangles(width: usize, height: usize, occupied: &[bool]) -> Result<Vec<[u32; 4]>, ImageError> {
    let mut rects: Vec<[u32; 4]> = Vec::new();
    // The runs of the row below, (first column, end column, rectangle), in column order.
    let mut below: Vec<(u32, u32, usize)> = Vec::new();
    let mut here: Vec<(u32, u32, usize)> = Vec::new();
    for row in 0..height {
        let cells = &occupied[row * width..(row + 1) * width];
        here.clear();
        let mut k = 0;
        let mut col = 0;
        while col < width {
            if !cells[col] {
                col += 1;
                continue;
            }
            let start = col;
            while col < width && cells[col] {
                col += 1;
            }
            let (c0, c1) = (start as u32, col as u32);
            // Runs of the row below that start before this one cannot match any later run either.
            while k < below.len() && below[k].0 < c0 {
                k += 1;
            }
            let rect = match below.get(k) {
                Some(&(b0, b1, r)) if b0 == c0 && b1 == c1 => {
                    rects[r][3] = row as u32 + 1;
                    k += 1;
                    r
                }
                _ => {
                    if rects.len() == MAX_RECTS {
                        return Err(ImageError::TooManyRects(count_runs(width, height, occupied)));
                    }
                    rects.push([c0, row as u32, c1, row as u32 + 1]);
                    rects.len() - 1
                }
            };
            here.push((c0, c1, rect));
        }
        std::mem::swap(&mut below, &mut here);
    }
    Ok(rects)
}

/// How many rectangles the row runs would make at most (each run its own): the figure an error states.
fn count_runs(width: usize, height: usize, occupied: &[bool]) -> usize {
    (0..height)
        .map(|row| {
            let cells = &occupied[row * width..(row + 1) * width];
            (0..width).filter(|&c| cells[c] && (c == 0 || !cells[c - 1])).count()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    const PARAMS: ImageParams = ImageParams {
        resolution: 0.5,
        origin: [0.0, 0.0, 0.0],
        negate: false,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode: MapMode::Trinary,
    };

    fn map(rows_top_down: &[&str]) -> OccupancyMap {
        let (w, h) = (rows_top_down[0].len(), rows_top_down.len());
        let mut occupied = vec![false; w * h];
        for (y, line) in rows_top_down.iter().enumerate() {
            for (x, c) in line.chars().enumerate() {
                occupied[(h - 1 - y) * w + x] = c == '#';
            }
        }
        OccupancyMap::from_cells(w, h, occupied, PARAMS).unwrap()
    }

    #[test]
    fn rectangles_cover_exactly_the_occupied_cells() {
        let m = map(&["##..##", "##..##", "######", "#....#", "#.##.#"]);
        let mut covered = vec![0; m.width * m.height];
        for &[c0, r0, c1, r1] in &m.rects {
            for r in r0..r1 {
                for c in c0..c1 {
                    covered[r as usize * m.width + c as usize] += 1;
                }
            }
        }
        for (i, &n) in covered.iter().enumerate() {
            assert_eq!(n, usize::from(m.occupied[i]), "cell {i}");
        }
        // The bottom row's three runs (the outer two grown up through the row above), the full row, and
        // the top two rows' blocks, one rectangle each.
        assert_eq!(m.rects.len(), 6, "{:?}", m.rects);
    }

    #[test]
    fn thresholds_follow_map_server() {
        let p = PARAMS;
        assert!(is_occupied(0.0, &p), "black is occupied");
        assert!(!is_occupied(254.0, &p), "white is free");
        // occ = (255 - v) / 255 > 0.65 <=> v < 89.25.
        assert!(is_occupied(89.0, &p) && !is_occupied(90.0, &p));
        let neg = ImageParams { negate: true, ..p };
        assert!(is_occupied(255.0, &neg) && !is_occupied(0.0, &neg));
        let raw = ImageParams {
            mode: MapMode::Raw,
            ..p
        };
        assert!(is_occupied(100.0, &raw) && is_occupied(66.0, &raw));
        assert!(
            !is_occupied(65.0, &raw) && !is_occupied(255.0, &raw),
            "above 100 is unknown"
        );
    }
}
