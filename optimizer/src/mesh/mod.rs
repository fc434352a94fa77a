//! From the final grid to the printed mesh: cavity filling and component labelling
//! ([`components`]), [`marching`] cubes, Taubin [`smoothing`], the colour [`bake`],
//! [`decimate`] and the mesh's printability figures ([`mesh_stats`]); [`MeshConfig`] holds
//! the parameters of every step.

mod bake;
mod components;
mod config;
mod decimate;
mod marching;
mod mesh_stats;
mod smoothing;

pub use bake::bake_colours;
pub use components::{
    fill_cavities, label_components, label_components_with, largest_component, member_neighbours,
};
pub use config::MeshConfig;
pub use decimate::{decimate, DecimateReport, DecimateSettings};
pub use marching::extract_surface;
pub use mesh_stats::{mesh_stats, MeshStats};
pub use smoothing::taubin;
