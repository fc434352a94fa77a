//! Polygons of the pictures: star and regular-polygon outlines and the even–odd inside test,
//! shared by the shape category and the demo stars.

use std::f32::consts::TAU;

/// A star's `2·points` vertices, alternately at radius `outer` and `inner`, the first tip
/// pointing up in image coordinates (y down).
pub(crate) fn star_vertices(points: u32, outer: f32, inner: f32) -> Vec<[f32; 2]> {
    (0..2 * points)
        .map(|k| {
            let t = TAU * k as f32 / (2 * points) as f32;
            let r = if k % 2 == 0 { outer } else { inner };
            [r * t.sin(), -r * t.cos()]
        })
        .collect()
}

/// A regular polygon's vertices on the unit circle, the first pointing up (y down).
pub(crate) fn regular_polygon(sides: u32) -> Vec<[f32; 2]> {
    (0..sides)
        .map(|k| {
            let t = TAU * k as f32 / sides as f32;
            [t.sin(), -t.cos()]
        })
        .collect()
}

/// Even–odd point-in-polygon test.
pub(crate) fn inside_polygon(poly: &[[f32; 2]], p: [f32; 2]) -> bool {
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0]
        {
            inside = !inside;
        }
        j = i;
    }
    inside
}
