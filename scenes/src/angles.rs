//! The viewer angles at which a design is checked: a deterministic, stratified (Latin
//! hypercube) set over the scene's elevation and azimuth ranges.

use crate::scene::Viewer;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// One viewer angle, in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ViewerAngle {
    /// Position in the sampled set (0-based).
    pub index: usize,
    /// Elevation Θ above the horizontal, degrees.
    pub elevation_deg: f32,
    /// Azimuth φ about +y, degrees (0: straight in front of the mirror).
    pub azimuth_deg: f32,
}

impl ViewerAngle {
    pub fn new(index: usize, elevation_deg: f32, azimuth_deg: f32) -> Self {
        ViewerAngle {
            index,
            elevation_deg,
            azimuth_deg,
        }
    }
}

/// The centre of the viewer's ranges: the nominal viewpoint.
pub fn centre_angle(viewer: &Viewer) -> ViewerAngle {
    ViewerAngle::new(
        0,
        0.5 * (viewer.elevation[0] + viewer.elevation[1]),
        0.5 * (viewer.azimuth[0] + viewer.azimuth[1]),
    )
}

/// `k` angles over the viewer's ranges, stratified in both elevation and azimuth (each of the
/// `k` equal strata of either range holds exactly one angle), jittered and paired by a
/// generator seeded with `seed`. Sorted by elevation, so index 0 is the lowest. `k == 1`
/// gives the centre of the ranges.
pub fn sample_angles(viewer: &Viewer, k: usize, seed: u64) -> Vec<ViewerAngle> {
    if k == 0 {
        return Vec::new();
    }
    if k == 1 {
        return vec![centre_angle(viewer)];
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_A11E);
    let [e0, e1] = viewer.elevation;
    let [a0, a1] = viewer.azimuth;
    let mut azimuth_strata: Vec<usize> = (0..k).collect();
    // Fisher–Yates with the seeded generator, so the pairing is reproducible.
    for i in (1..k).rev() {
        let j = rng.random_range(0..=i);
        azimuth_strata.swap(i, j);
    }
    (0..k)
        .map(|i| {
            let ue = (i as f32 + rng.random::<f32>()) / k as f32;
            let ua = (azimuth_strata[i] as f32 + rng.random::<f32>()) / k as f32;
            ViewerAngle::new(i, e0 + (e1 - e0) * ue, a0 + (a1 - a0) * ua)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;

    fn viewer() -> Viewer {
        Viewer {
            distance: 0.5,
            elevation: [10.0, 40.0],
            azimuth: [-20.0, 20.0],
            frame: 0.1,
            projection: Projection::Perspective,
            image_size: [64, 64],
            front: None,
            angles: 5,
        }
    }

    #[test]
    fn stratified_in_both_axes_and_reproducible() {
        let v = viewer();
        let k = 7;
        let a = sample_angles(&v, k, 42);
        assert_eq!(a, sample_angles(&v, k, 42));
        assert_ne!(a, sample_angles(&v, k, 43));
        let mut e_hits = vec![0; k];
        let mut a_hits = vec![0; k];
        for s in &a {
            assert!((10.0..=40.0).contains(&s.elevation_deg));
            assert!((-20.0..=20.0).contains(&s.azimuth_deg));
            e_hits[(((s.elevation_deg - 10.0) / 30.0 * k as f32) as usize).min(k - 1)] += 1;
            a_hits[(((s.azimuth_deg + 20.0) / 40.0 * k as f32) as usize).min(k - 1)] += 1;
        }
        assert!(e_hits.iter().all(|&c| c == 1), "{e_hits:?}");
        assert!(a_hits.iter().all(|&c| c == 1), "{a_hits:?}");
        assert!(a
            .windows(2)
            .all(|w| w[0].elevation_deg <= w[1].elevation_deg));
    }

    #[test]
    fn one_angle_is_the_centre_and_point_ranges_are_fixed() {
        let mut v = viewer();
        assert_eq!(sample_angles(&v, 1, 9)[0].elevation_deg, 25.0);
        v.elevation = [30.0, 30.0];
        v.azimuth = [0.0, 0.0];
        assert!(sample_angles(&v, 4, 1)
            .iter()
            .all(|a| a.elevation_deg == 30.0 && a.azimuth_deg == 0.0));
    }
}
