//! The differentiable volume renderer, split as PyTorch3D's: `ray_sampler` decides which
//! rays and which points along them, `raymarcher` accumulates emission–absorption and
//! back-propagates it, `gradients` sums the per-point gradients into the grid
//! deterministically, and [`VolumeRenderer`] joins them into the forward/backward pass of one
//! training batch. [`render_view`] renders whole images (previews, metrics, PAC scores).

mod config;
mod gradients;
mod ray_sampler;
mod raymarcher;
mod render_view;
mod volume_renderer;

pub use config::RenderConfig;
pub use gradients::{GradBuckets, PointGrad};
pub use ray_sampler::{
    design_views, full_image, ray_points, sample_batch, sample_batch_angles, strata_side,
    DesignView, RayBatch, RayPoints, DIRECT, MIRROR,
};
pub use raymarcher::{backward, forward, stencil, MarchSettings, Pixel, Point, Stencil, Volume};
pub use render_view::{mask_metrics, render_alpha_in_box, render_view};
pub use volume_renderer::VolumeRenderer;
