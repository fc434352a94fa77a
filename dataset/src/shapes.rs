//! The `shape` category: disks, rings, stars and regular polygons, drawn procedurally with
//! supersampling.

use crate::config::DatasetConfig;
use crate::fill::{paint, Fill};
use crate::polygon::{inside_polygon, regular_polygon, star_vertices};
use image::RgbaImage;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A procedural shape in the unit disk (`shape` category).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Shape {
    Disk,
    Ring { inner_ratio: f32 },
    Star { points: u32, inner_ratio: f32 },
    Polygon { sides: u32 },
}

/// Vertices of a shape's outline in the unit disk, before rotation; `None` for round shapes.
fn shape_polygon(shape: &Shape) -> Option<Vec<[f32; 2]>> {
    match *shape {
        Shape::Disk | Shape::Ring { .. } => None,
        Shape::Polygon { sides } => Some(regular_polygon(sides)),
        Shape::Star {
            points,
            inner_ratio,
        } => Some(star_vertices(points, 1.0, inner_ratio)),
    }
}

pub(crate) fn shape_picture(
    shape: &Shape,
    rotation_deg: f32,
    fill: Fill,
    config: &DatasetConfig,
) -> RgbaImage {
    let size = config.image_size;
    let radius = config.fill_fraction * size as f32 / 2.0;
    let centre = size as f32 / 2.0;
    let (sin, cos) = rotation_deg.to_radians().sin_cos();
    let poly = shape_polygon(shape);
    let ss = config.supersample;
    let inside = |q: [f32; 2]| -> bool {
        let r2 = q[0] * q[0] + q[1] * q[1];
        match (shape, &poly) {
            (Shape::Disk, _) => r2 <= 1.0,
            (Shape::Ring { inner_ratio }, _) => r2 <= 1.0 && r2 >= inner_ratio * inner_ratio,
            (_, Some(poly)) => inside_polygon(poly, q),
            (_, None) => false,
        }
    };
    let coverage: Vec<f32> = (0..size * size)
        .into_par_iter()
        .map(|i| {
            let (x, y) = ((i % size) as f32, (i / size) as f32);
            let mut hits = 0u32;
            for sy in 0..ss {
                for sx in 0..ss {
                    let px = x + (sx as f32 + 0.5) / ss as f32 - centre;
                    let py = y + (sy as f32 + 0.5) / ss as f32 - centre;
                    // Into the shape's frame: rotate back and scale to the unit disk.
                    let q = [
                        (cos * px + sin * py) / radius,
                        (-sin * px + cos * py) / radius,
                    ];
                    hits += inside(q) as u32;
                }
            }
            hits as f32 / (ss * ss) as f32
        })
        .collect();
    paint(&coverage, size, &fill, radius)
}

pub(crate) fn random_shape(rng: &mut ChaCha8Rng) -> Shape {
    match rng.random_range(0..4u32) {
        0 => Shape::Disk,
        1 => Shape::Ring {
            inner_ratio: rng.random_range(0.4f32..0.7),
        },
        2 => Shape::Star {
            points: rng.random_range(5..=8u32),
            inner_ratio: rng.random_range(0.4f32..0.6),
        },
        _ => Shape::Polygon {
            sides: rng.random_range(3..=8u32),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::picture::foreground_width;
    use image::Rgba;

    #[test]
    fn shapes_cover_their_analytic_area() {
        let config = DatasetConfig {
            image_size: 128,
            ..DatasetConfig::default()
        };
        let fill = Fill::Solid {
            colour: [200, 10, 10],
        };
        let r = config.fill_fraction * 128.0 / 2.0;
        let area = |img: &RgbaImage| -> f32 { img.pixels().map(|p| p[3] as f32 / 255.0).sum() };
        let disk = shape_picture(&Shape::Disk, 0.0, fill, &config);
        let expect = std::f32::consts::PI * r * r;
        assert!((area(&disk) - expect).abs() / expect < 0.01);
        let ring = shape_picture(&Shape::Ring { inner_ratio: 0.5 }, 0.0, fill, &config);
        assert!((area(&ring) - 0.75 * expect).abs() / expect < 0.01);
        // A square (4-gon) inscribed in the circle has area 2 r².
        let square = shape_picture(&Shape::Polygon { sides: 4 }, 45.0, fill, &config);
        assert!((area(&square) - 2.0 * r * r).abs() / (2.0 * r * r) < 0.01);
        // Axis-aligned after a 45° turn: its width is r√2.
        let w = foreground_width(&square) as f32;
        assert!((w - r * 2f32.sqrt()).abs() <= 2.0, "{w}");
        assert_eq!(*disk.get_pixel(0, 0), Rgba([0, 0, 0, 0]));
    }
}
