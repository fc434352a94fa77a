//! From the final grid to the printed mesh: cavity filling and component labelling
//! (`components`), `marching` cubes, Taubin `smoothing`, the colour `bake`,
//! colours from the pictures of the views that see each vertex (`view_colours`), made finer
//! where the colour changes (`colour_refine`),
//! the robust range over the viewer's angles (`range`), the plinth that rests the design on
//! the table (`rest`), `decimate` and the mesh's printability figures (`mesh_stats`), joined in one step by
//! [`printed_mesh`]; `fit` chooses the extraction level that keeps the designed silhouettes
//! and measures the printed mesh the way `mia eval` does. [`MeshConfig`] holds the
//! parameters of every step.

mod bake;
mod colour_refine;
mod components;
mod config;
mod decimate;
mod fit;
mod join;
mod legs;
mod marching;
mod mesh_stats;
mod printed;
mod range;
mod rest;
mod smoothing;
mod view_colours;

// What the rest of the crate uses: the mesh step, and the component labelling PAC and the
// visual hull share.
pub use components::{
    label_components, label_components_with, largest_component, member_neighbours,
};
pub use config::MeshConfig;
pub use join::JoinReport;
pub use legs::LegReport;
pub use mesh_stats::MeshStats;
pub use printed::{printed_mesh, MeshTargets, PrintedMesh};
pub use range::{AngleIou, RobustRange};
pub(crate) use rest::table_under;
pub use rest::RestReport;
pub use view_colours::ViewColourReport;
