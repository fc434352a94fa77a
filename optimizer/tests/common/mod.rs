//! Shared test fixtures: the default scene, a solid whose renders are the targets, problems.
#![allow(dead_code)]

use optimizer::render::render_view;
use optimizer::render::DesignView;
use optimizer::render::{MarchSettings, Volume};
use optimizer::stabilisers::ViewTargets;
use optimizer::BlockGrid;
use optimizer::DesignConfig;
use optimizer::GridGeometry;
use optimizer::Problem;
use optimizer::Target;
use scenes::{Projection, Scene};
use std::path::{Path, PathBuf};

pub fn scene(projection: Projection) -> Scene {
    let mut s = Scene::parse(
        include_str!("../../../scenes/desk_mirror.toml"),
        Path::new("scenes/desk_mirror.toml"),
    )
    .unwrap();
    s.viewer.projection = projection;
    s
}

pub fn scene_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/desk_mirror.toml")
}

/// A target from a rendered alpha image (alpha > 0.5 is foreground), in one colour.
pub fn target_from_alpha(alpha: &[f32], w: u32, h: u32, colour: [f32; 3], name: &str) -> Target {
    let mask: Vec<f32> = alpha.iter().map(|&a| (a > 0.5) as u8 as f32).collect();
    let count = mask.iter().filter(|&&m| m > 0.5).count();
    Target {
        width: w,
        height: h,
        colour: vec![colour; mask.len()],
        foreground_fraction: count as f32 / mask.len() as f32,
        mask,
        source_size: (w, h),
        foreground_from: "alpha",
        background: [1.0; 3],
        path: PathBuf::from(name),
    }
}

/// Renders `density` in both views; returns the alpha images.
pub fn render_alpha(
    geom: &GridGeometry,
    density: &[f32],
    views: &[DesignView; 2],
    spacing: f32,
) -> [Vec<f32>; 2] {
    let mut blocks = BlockGrid::default();
    blocks.build(geom, density, 4);
    let vol = Volume {
        geom,
        density,
        colour: None,
        blocks: &blocks,
    };
    let s = MarchSettings {
        termination: 1e-3,
        skip: 1e-4,
    };
    [0, 1].map(|v| {
        render_view(&vol, &views[v], spacing, &s)
            .iter()
            .map(|p| p.alpha)
            .collect()
    })
}

/// Solid occupancy 1 on voxels with every coordinate in `lo..hi`.
pub fn cube(geom: &GridGeometry, lo: usize, hi: usize) -> Vec<f32> {
    (0..geom.len())
        .map(|i| geom.coords(i).iter().all(|&c| (lo..hi).contains(&c)) as u8 as f32)
        .collect()
}

pub struct Owned {
    pub scene: Scene,
    pub cfg: DesignConfig,
    pub geom: GridGeometry,
    pub w: u32,
    pub h: u32,
    pub targets: [ViewTargets; 2],
    pub score: [ViewTargets; 2],
    pub spacing: f32,
}

impl Owned {
    pub fn problem(&self) -> Problem<'_> {
        Problem {
            scene: &self.scene,
            cfg: &self.cfg,
            geom: self.geom,
            width: self.w,
            height: self.h,
            targets: self.targets.clone(),
            score_targets: self.score.clone(),
            spacing: self.spacing,
        }
    }
}

/// A problem whose targets are the renders of `solid` (direct red, mirror blue).
pub fn problem_for(
    scene: Scene,
    cfg: DesignConfig,
    solid: &dyn Fn(&GridGeometry) -> Vec<f32>,
) -> Owned {
    let geom = GridGeometry::new(&scene, cfg.grid);
    let (w, h) = cfg.render_size(scene.viewer.image_size);
    let spacing = scene.object.extent / cfg.points_per_side() as f32;
    let density = solid(&geom);
    let angle = scenes::centre_angle(&scene.viewer);
    let make = |w: u32, h: u32| {
        let views = optimizer::render::design_views(&scene, &angle, w, h);
        let a = render_alpha(&geom, &density, &views, spacing);
        let ta = target_from_alpha(&a[0], w, h, [0.9, 0.1, 0.1], "direct");
        let tb = target_from_alpha(&a[1], w, h, [0.1, 0.2, 0.9], "mirror");
        [
            ViewTargets::new(&ta, &tb, &cfg.pwa, &cfg.shape_loss),
            ViewTargets::new(&tb, &ta, &cfg.pwa, &cfg.shape_loss),
        ]
    };
    let targets = make(w, h);
    let ds = cfg.pac.score_downsample;
    let score = make((w / ds).max(8), (h / ds).max(8));
    Owned {
        scene,
        cfg,
        geom,
        w,
        h,
        targets,
        score,
        spacing,
    }
}
