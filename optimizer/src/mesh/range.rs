//! The printed mesh's robust range: its IoU in both views over a grid of viewer angles
//! spanning the scene's whole range, measured the way `mia eval` measures path-traced tags
//! (`scenes::mesh_silhouette` at the scene's image size), and the angles where both views
//! keep IoU ≥ `[mesh] range_min_iou`. The nominal view is one number; a viewer moves, and
//! this says how far.

use super::fit::mesh_iou;
use crate::targets::Target;
use rayon::prelude::*;
use scenes::{centre_angle, Scene, TriangleMesh, ViewerAngle};
use serde::Serialize;

/// IoU of both views at one viewer angle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AngleIou {
    pub elevation_deg: f32,
    pub azimuth_deg: f32,
    /// Direct, mirror.
    pub iou: [f32; 2],
}

/// The sweep and what it says.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustRange {
    /// Both views must reach this IoU for an angle to count as robust.
    pub min_iou: f32,
    /// Every angle of the sweep, row by row (elevation ascending, then azimuth ascending).
    pub angles: Vec<AngleIou>,
    /// Share of the swept angles where both views reach `min_iou`.
    pub robust_share: f32,
    /// Mean and worst IoU over the sweep, direct then mirror.
    pub mean_iou: [f32; 2],
    pub worst_iou: [f32; 2],
    /// The contiguous elevation interval around the nominal elevation (at the nominal
    /// azimuth) where both views reach `min_iou`; `None` when the nominal view misses it.
    pub elevation_deg: Option<[f32; 2]>,
    /// The same for azimuth at the nominal elevation.
    pub azimuth_deg: Option<[f32; 2]>,
}

impl RobustRange {
    /// Both views' IoU at `angle` when the sweep measured exactly that angle.
    pub fn iou_at(&self, angle: &ViewerAngle) -> Option<[f32; 2]> {
        self.angles
            .iter()
            .find(|s| s.elevation_deg == angle.elevation_deg && s.azimuth_deg == angle.azimuth_deg)
            .map(|s| s.iou)
    }
}

/// `elevations` × `azimuths` evenly spaced angles spanning the scene's ranges, row by row
/// (each count made odd so the nominal angle is on the grid, at its centre), with the
/// counts used.
pub(crate) fn angle_grid(
    scene: &Scene,
    (elevations, azimuths): (usize, usize),
) -> (usize, usize, Vec<ViewerAngle>) {
    let odd = |k: usize| k.max(1) | 1;
    let (ne, na) = (odd(elevations), odd(azimuths));
    let v = &scene.viewer;
    let nominal = centre_angle(v);
    let steps = |r: [f32; 2], k: usize, centre: f32| -> Vec<f32> {
        if k == 1 {
            return vec![centre];
        }
        (0..k)
            .map(|i| r[0] + (r[1] - r[0]) * i as f32 / (k - 1) as f32)
            .collect()
    };
    let es = steps(v.elevation, ne, nominal.elevation_deg);
    let azs = steps(v.azimuth, na, nominal.azimuth_deg);
    let grid = es
        .iter()
        .flat_map(|&e| azs.iter().map(move |&a| (e, a)))
        .enumerate()
        .map(|(i, (e, a))| ViewerAngle::new(i, e, a))
        .collect();
    (ne, na, grid)
}

/// Measures `mesh` over `elevations` × `azimuths` evenly spaced angles spanning the scene's
/// ranges (each count is made odd so the nominal angle is on the grid).
pub fn robust_range(
    scene: &Scene,
    mesh: &TriangleMesh,
    targets: [&Target; 2],
    (elevations, azimuths): (usize, usize),
    min_iou: f32,
) -> RobustRange {
    let (ne, na, grid) = angle_grid(scene, (elevations, azimuths));
    let angles: Vec<AngleIou> = grid
        .par_iter()
        .map(|angle| AngleIou {
            elevation_deg: angle.elevation_deg,
            azimuth_deg: angle.azimuth_deg,
            iou: mesh_iou(scene, mesh, angle, targets),
        })
        .collect();
    let ok = |s: &AngleIou| s.iou[0] >= min_iou && s.iou[1] >= min_iou;
    let count = angles.len() as f32;
    let mean = |v: usize| angles.iter().map(|s| s.iou[v]).sum::<f32>() / count;
    let worst = |v: usize| {
        angles
            .iter()
            .map(|s| s.iou[v])
            .fold(f32::INFINITY, f32::min)
    };
    // Walk outwards from the grid's centre along one axis while both views stay robust.
    let interval = |line: Vec<&AngleIou>, key: fn(&AngleIou) -> f32| -> Option<[f32; 2]> {
        let c = line.len() / 2;
        if !ok(line[c]) {
            return None;
        }
        let (mut lo, mut hi) = (c, c);
        while lo > 0 && ok(line[lo - 1]) {
            lo -= 1;
        }
        while hi + 1 < line.len() && ok(line[hi + 1]) {
            hi += 1;
        }
        Some([key(line[lo]), key(line[hi])])
    };
    let elevation_line: Vec<&AngleIou> = (0..ne).map(|r| &angles[r * na + na / 2]).collect();
    let azimuth_line: Vec<&AngleIou> = (0..na).map(|c| &angles[(ne / 2) * na + c]).collect();
    RobustRange {
        min_iou,
        robust_share: angles.iter().filter(|s| ok(s)).count() as f32 / count,
        mean_iou: [mean(0), mean(1)],
        worst_iou: [worst(0), worst(1)],
        elevation_deg: interval(elevation_line, |s| s.elevation_deg),
        azimuth_deg: interval(azimuth_line, |s| s.azimuth_deg),
        angles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_sweep_holds_the_nominal_view_exactly_so_its_iou_is_not_measured_twice() {
        let scene = Scene::parse(
            include_str!("../../../scenes/desk_mirror.toml"),
            Path::new("desk_mirror.toml"),
        )
        .unwrap();
        let nominal = centre_angle(&scene.viewer);
        for counts in [(5, 5), (4, 6), (1, 1), (3, 1)] {
            let (ne, na, grid) = angle_grid(&scene, counts);
            let centre = &grid[(ne / 2) * na + na / 2];
            let range = RobustRange {
                min_iou: 0.9,
                angles: grid
                    .iter()
                    .map(|a| AngleIou {
                        elevation_deg: a.elevation_deg,
                        azimuth_deg: a.azimuth_deg,
                        iou: [a.index as f32, 0.0],
                    })
                    .collect(),
                robust_share: 0.0,
                mean_iou: [0.0; 2],
                worst_iou: [0.0; 2],
                elevation_deg: None,
                azimuth_deg: None,
            };
            assert_eq!(
                range.iou_at(&nominal),
                Some([centre.index as f32, 0.0]),
                "{counts:?}"
            );
        }
        assert_eq!(
            RobustRange {
                min_iou: 0.9,
                angles: Vec::new(),
                robust_share: 0.0,
                mean_iou: [0.0; 2],
                worst_iou: [0.0; 2],
                elevation_deg: None,
                azimuth_deg: None,
            }
            .iou_at(&nominal),
            None
        );
    }
}
