//! Ray sampling, as PyTorch3D splits it from ray marching: which rays (a stratified
//! Monte-Carlo batch of film positions per view, or every pixel centre for full renders) and
//! which points along them (uniformly spaced points inside the grid's box, optionally
//! jittered within one step).
//!
//! The mirror view's rays are the scene's mirror-camera rays reflected by the mirror plane:
//! origin `R(o)`, direction `R(d)`; their pixels are compared with target B as they are (B is
//! given as the viewer sees it in the mirror).

use crate::grid::GridGeometry;
use glam::Vec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenes::{Camera, MirrorPlane, PreparedCamera, Ray, Scene, ViewerAngle};

/// Index of the direct view and the mirror view in per-view arrays.
pub const DIRECT: usize = 0;
pub const MIRROR: usize = 1;

/// A design view: a camera, reflected by the mirror for the mirror view.
#[derive(Debug, Clone, Copy)]
pub struct DesignView {
    /// The camera with its frame worked out once (every ray and projection needs it).
    camera: PreparedCamera,
    pub mirror: Option<MirrorPlane>,
}

impl DesignView {
    pub fn new(camera: Camera, mirror: Option<MirrorPlane>) -> Self {
        DesignView {
            camera: camera.prepared(),
            mirror,
        }
    }

    pub fn camera(&self) -> &Camera {
        self.camera.camera()
    }

    pub fn ray(&self, px: f32, py: f32) -> Ray {
        let r = self.camera.generate_ray(px, py);
        match &self.mirror {
            None => r,
            Some(m) => Ray {
                origin: m.reflect_point(r.origin),
                dir: m.reflect_direction(r.dir),
            },
        }
    }

    /// Film position at which this view sees the real point `p`.
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        match &self.mirror {
            None => self.camera.project(p),
            Some(m) => self.camera.project(m.reflect_point(p)),
        }
    }
}

/// The direct and mirror design views at `angle`, rendered at `width` × `height`.
pub fn design_views(
    scene: &Scene,
    angle: &ViewerAngle,
    width: u32,
    height: u32,
) -> [DesignView; 2] {
    let mut direct = scene.direct_camera(angle);
    let mut mirror = scene.mirror_camera(angle);
    for c in [&mut direct, &mut mirror] {
        c.width = width;
        c.height = height;
    }
    [
        DesignView::new(direct, None),
        DesignView::new(mirror, Some(scene.mirror_plane())),
    ]
}

/// Where a ray's points lie, in grid coordinates: `start + k·step` for `k < count`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RayPoints {
    pub start: [f32; 3],
    pub step: [f32; 3],
    pub count: u32,
}

/// Points along `ray` inside the box of voxel centres, `spacing` metres apart, the first
/// `offset` (in [0, 1) steps) after the entry point.
pub fn ray_points(geom: &GridGeometry, ray: &Ray, spacing: f32, offset: f32) -> RayPoints {
    let lo = geom.min + Vec3::splat(0.5 * geom.voxel);
    let hi = geom.min + Vec3::splat((geom.n as f32 - 0.5) * geom.voxel);
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for a in 0..3 {
        let o = ray.origin[a];
        let d = ray.dir[a];
        if d.abs() < 1e-12 {
            if o < lo[a] || o > hi[a] {
                return RayPoints::default();
            }
            continue;
        }
        let (mut ta, mut tb) = ((lo[a] - o) / d, (hi[a] - o) / d);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
    }
    if t1 <= t0 {
        return RayPoints::default();
    }
    let first = t0 + offset * spacing;
    if first > t1 {
        return RayPoints::default();
    }
    // `first <= t1`, so the quotient is not negative and truncation is its floor (without
    // SSE4.1, `f32::floor` is a libm call per ray).
    let count = ((t1 - first) / spacing) as u32 + 1;
    let start = geom.world_to_grid(ray.at(first));
    let step = ray.dir * (spacing / geom.voxel);
    RayPoints {
        start: start.to_array(),
        step: step.to_array(),
        count,
    }
}

/// One batch of training rays over both views.
#[derive(Debug, Clone, Default)]
pub struct RayBatch {
    /// Pixel index (row-major) of each ray in its view's target.
    pub pixel: Vec<u32>,
    pub view: Vec<u8>,
    pub points: Vec<RayPoints>,
    /// Rays of view v are `ranges[v].0 .. ranges[v].1`.
    pub ranges: [(usize, usize); 2],
    /// Rays of view v at the batch's k-th viewer angle are `groups[v][k].0 .. .1` (one group
    /// per view when the batch has one angle).
    pub groups: [Vec<(usize, usize)>; 2],
}

impl RayBatch {
    pub fn len(&self) -> usize {
        self.pixel.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pixel.is_empty()
    }

    fn clear(&mut self) {
        self.pixel.clear();
        self.view.clear();
        self.points.clear();
        for g in &mut self.groups {
            g.clear();
        }
    }
}

/// Side of the stratification grid for `rays` rays: `rays` rounded up to a square.
pub fn strata_side(rays: usize) -> usize {
    (rays as f64).sqrt().ceil() as usize
}

/// A stratified batch: the image is cut into `side × side` cells and one jittered film
/// position is drawn in each, for each view, from a generator seeded with (`seed`, `iter`).
#[allow(clippy::too_many_arguments)]
pub fn sample_batch(
    views: &[DesignView; 2],
    geom: &GridGeometry,
    spacing: f32,
    rays_per_view: usize,
    jitter: bool,
    seed: u64,
    iter: usize,
    out: &mut RayBatch,
) {
    sample_batch_angles(
        std::slice::from_ref(views),
        geom,
        spacing,
        rays_per_view,
        jitter,
        seed,
        iter,
        out,
    );
}

/// [`sample_batch`] over several viewer angles (`views[k]` are the direct and mirror views
/// at the k-th): each angle gets `rays_per_view / views.len()` rays per view, stratified on
/// its own, so the batch costs the same whatever the number of angles. With one angle it
/// draws exactly what [`sample_batch`] draws.
#[allow(clippy::too_many_arguments)]
pub fn sample_batch_angles(
    views: &[[DesignView; 2]],
    geom: &GridGeometry,
    spacing: f32,
    rays_per_view: usize,
    jitter: bool,
    seed: u64,
    iter: usize,
    out: &mut RayBatch,
) {
    out.clear();
    let side = strata_side(rays_per_view.div_ceil(views.len().max(1)));
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed ^ (iter as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    for v in 0..2 {
        let start = out.len();
        for at_angle in views {
            let view = &at_angle[v];
            let group_start = out.len();
            let (w, h) = (view.camera().width as f32, view.camera().height as f32);
            for j in 0..side {
                for i in 0..side {
                    let px = (i as f32 + rng.random::<f32>()) / side as f32 * w;
                    let py = (j as f32 + rng.random::<f32>()) / side as f32 * h;
                    let offset = if jitter { rng.random::<f32>() } else { 0.5 };
                    let pxi = (px as u32).min(view.camera().width - 1);
                    let pyi = (py as u32).min(view.camera().height - 1);
                    let ray = view.ray(px, py);
                    out.pixel.push(pyi * view.camera().width + pxi);
                    out.view.push(v as u8);
                    out.points.push(ray_points(geom, &ray, spacing, offset));
                }
            }
            out.groups[v].push((group_start, out.len()));
        }
        out.ranges[v] = (start, out.len());
    }
}

/// Every pixel centre of one view, row-major, no jitter.
pub fn full_image(view: &DesignView, geom: &GridGeometry, spacing: f32, y: u32) -> Vec<RayPoints> {
    (0..view.camera().width)
        .map(|x| {
            let ray = view.ray(x as f32 + 0.5, y as f32 + 0.5);
            ray_points(geom, &ray, spacing, 0.5)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_stay_inside_the_grid_and_are_evenly_spaced() {
        let geom = GridGeometry {
            n: 10,
            min: Vec3::ZERO,
            voxel: 0.1,
        };
        let ray = Ray {
            origin: Vec3::new(-1.0, 0.5, 0.45),
            dir: Vec3::new(1.0, 0.1, 0.0).normalize(),
        };
        let p = ray_points(&geom, &ray, 0.05, 0.5);
        assert!(p.count > 10);
        for k in 0..p.count {
            for a in 0..3 {
                let u = p.start[a] + k as f32 * p.step[a];
                assert!((-1e-3..=9.001).contains(&u), "{u}");
            }
        }
        let len = Vec3::from(p.step).length() * geom.voxel;
        assert!((len - 0.05).abs() < 1e-6);
        let miss = Ray {
            origin: Vec3::new(-1.0, 2.0, 0.5),
            dir: Vec3::X,
        };
        assert_eq!(ray_points(&geom, &miss, 0.05, 0.5).count, 0);
    }
}
