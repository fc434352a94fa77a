//! **SL**, smooth level ↑ (DESIGN.md §6), measured at a fixed physical scale `r`:
//!
//! `SL = Σ_c w_c · ‖n̄_r(c)‖ / Σ_c w_c`,  `n̄_r(c) = Σ_{s ∈ B_r(c)} a_s n_s / Σ_{s ∈ B_r(c)} a_s`
//!
//! where the centres `c` (area weights `w_c`) and the samples `s` (areas `a_s`, the unit
//! normal `n_s` of their face) cover the surface on lattices finer than `r` (spacing `r/2`
//! and `r/4`), and `B_r(c)` is the *surface-connected* ball: the samples within Euclidean
//! distance `r` of `c` on faces reached from `c`'s face through shared edges without leaving
//! the ball (so the other side of a wall thinner than `r` is not in it). `‖n̄_r‖` is the
//! length of the mean unit normal of the surface patch of radius `r` around `c`, that is the
//! patch's projected area over its area: 1 where the surface is flat at scale `r`,
//! `(1 + cos α)/2` over a spherical cap of opening half-angle `α`, `1/√2` across a right-angle
//! crease or a voxel staircase, 0 for a sheet folded back on itself.
//!
//! Why: the former per-edge form (length-weighted `(1 + n_a·n_b)/2` over adjacent faces)
//! compared normals one edge apart, so it tended to 1 as any surface was refined and moved
//! with the grid, smoothing and decimation. Here the comparison distance is `r` whatever the
//! tessellation: a sphere scores the same at every subdivision level whose edges are shorter
//! than about `r`, and noise at any scale below `r` lowers the score. Sampling each face on a
//! lattice (rather than using whole faces) keeps faces coarser than `r` from reading as flat.
//! The mean normal of a patch is fixed by its boundary (Σ a n = ½∮ x × dx), so the score does
//! not depend on how the patch is triangulated.
//!
//! The scale: [`SlConfig::for_extent`] sets `r` to [`SL_RADIUS_FRACTION`] of the design cube's
//! side, a physical length (1.1 mm for the 7 cm desk design: 2 voxels at 128³, 1 at 64³).
//! Meshes whose edges are much longer than `r` (grids below 64³ on that cube) are coarser
//! than the scale, and their SL is not comparable with finer ones.
//!
//! Degenerate (zero-area) faces have no normal: they carry no sample but still connect their
//! neighbours, and are counted. Boundary and non-manifold edges are counted (they are
//! printability defects); balls cross non-manifold edges into every face on them. SL is 0 for
//! a mesh with no face of positive area.

use crate::topology::Topology;
use glam::DVec3;
use rayon::prelude::*;
use scenes::TriangleMesh;
use serde::{Deserialize, Serialize};

/// The scale of SL as a fraction of the design cube's side (`object.extent`).
pub const SL_RADIUS_FRACTION: f64 = 1.0 / 64.0;
/// Lattice spacing of the samples and of the centres, in units of `r`.
const SAMPLE_SPACING: f64 = 0.25;
const CENTRE_SPACING: f64 = 0.5;
/// Largest lattice subdivision of one face (a face 128 × the spacing long is sampled coarser).
const MAX_SUBDIVISION: usize = 128;

/// The scale SL is measured at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlConfig {
    /// Ball radius `r`, in the mesh's units (metres for scene meshes).
    pub radius: f64,
}

impl SlConfig {
    /// `r` = [`SL_RADIUS_FRACTION`] × the design cube's side.
    pub fn for_extent(extent: f64) -> Self {
        SlConfig {
            radius: extent * SL_RADIUS_FRACTION,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmoothLevel {
    pub sl: f64,
    /// The scale `r` it was measured at (mesh units).
    #[serde(default)]
    pub radius: f64,
    /// Centres the mean is over.
    #[serde(default)]
    pub centres: usize,
    pub manifold_edges: usize,
    pub boundary_edges: usize,
    pub non_manifold_edges: usize,
    /// Faces of zero area (no normal; left out of the samples).
    pub degenerate_faces: usize,
}

/// SL of a mesh whose indices are in range (check user meshes with `TriangleMesh::validate`
/// first, as [`crate::printability()`] does).
pub fn smooth_level(mesh: &TriangleMesh, cfg: &SlConfig) -> SmoothLevel {
    smooth_level_of(mesh, &Topology::new(mesh), cfg)
}

/// One face: corners, unit normal (None when degenerate), area, bounding sphere.
struct Face {
    p: [DVec3; 3],
    normal: Option<DVec3>,
    area: f64,
    centre: DVec3,
    reach: f64,
}

/// Sub-triangle centroids of a face on a `k × k` lattice (k² of them, equal areas).
fn lattice(p: &[DVec3; 3], k: usize) -> impl Iterator<Item = DVec3> + '_ {
    let kf = k as f64;
    let at = move |i: f64, j: f64| p[0] + (p[1] - p[0]) * (i / kf) + (p[2] - p[0]) * (j / kf);
    (0..k).flat_map(move |i| {
        (0..k - i).flat_map(move |j| {
            let (i, j) = (i as f64, j as f64);
            let up = (at(i, j) + at(i + 1.0, j) + at(i, j + 1.0)) / 3.0;
            let down = (j + i + 1.0 < kf)
                .then(|| (at(i + 1.0, j) + at(i, j + 1.0) + at(i + 1.0, j + 1.0)) / 3.0);
            std::iter::once(up).chain(down)
        })
    })
}

fn subdivision(f: &Face, spacing: f64) -> usize {
    let longest = (0..3)
        .map(|i| (f.p[(i + 1) % 3] - f.p[i]).length())
        .fold(0.0f64, f64::max);
    ((longest / spacing).ceil() as usize).clamp(1, MAX_SUBDIVISION)
}

/// SL with a topology the caller already built (printability builds one too).
pub fn smooth_level_of(mesh: &TriangleMesh, topo: &Topology, cfg: &SlConfig) -> SmoothLevel {
    let r = cfg.radius;
    let mut out = SmoothLevel {
        sl: 0.0,
        radius: r,
        centres: 0,
        manifold_edges: 0,
        boundary_edges: 0,
        non_manifold_edges: 0,
        degenerate_faces: 0,
    };
    let faces: Vec<Face> = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|v| mesh.positions[v as usize].as_dvec3());
            let cross = (p[1] - p[0]).cross(p[2] - p[0]);
            let centre = (p[0] + p[1] + p[2]) / 3.0;
            let reach = p.iter().map(|q| (*q - centre).length()).fold(0.0, f64::max);
            Face {
                p,
                normal: cross.try_normalize(),
                area: 0.5 * cross.length(),
                centre,
                reach,
            }
        })
        .collect();
    out.degenerate_faces = faces.iter().filter(|f| f.normal.is_none()).count();
    // Face adjacency through shared edges (compressed rows).
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); faces.len()];
    for e in &topo.edges {
        match e.faces.len() {
            1 => out.boundary_edges += 1,
            2 => out.manifold_edges += 1,
            _ => out.non_manifold_edges += 1,
        }
        for &a in &e.faces {
            for &b in &e.faces {
                if a != b {
                    neighbours[a as usize].push(b);
                }
            }
        }
    }
    if !(r > 0.0 && r.is_finite()) {
        return out;
    }
    // Samples per face, face after face: face `f`'s are `samples[sample_start[f]..sample_start[f + 1]]`.
    let mut sample_start = Vec::with_capacity(faces.len() + 1);
    let mut samples: Vec<DVec3> = Vec::new();
    let mut sample_area = vec![0.0f64; faces.len()];
    for (fi, f) in faces.iter().enumerate() {
        sample_start.push(samples.len());
        if f.normal.is_none() {
            continue;
        }
        let k = subdivision(f, SAMPLE_SPACING * r);
        sample_area[fi] = f.area / (k * k) as f64;
        samples.extend(lattice(&f.p, k));
    }
    sample_start.push(samples.len());
    // Centres: (face, position, weight).
    let centres: Vec<(u32, DVec3, f64)> = faces
        .iter()
        .enumerate()
        .filter(|(_, f)| f.normal.is_some())
        .flat_map(|(fi, f)| {
            let k = subdivision(f, CENTRE_SPACING * r);
            let w = f.area / (k * k) as f64;
            lattice(&f.p, k)
                .map(move |c| (fi as u32, c, w))
                .collect::<Vec<_>>()
        })
        .collect();
    out.centres = centres.len();
    let r2 = r * r;
    // Per thread: a stamp per face (the centre that reached it last) and the queue.
    // Per-centre values in centre order, summed in that order: the same bits whatever the
    // thread count and scheduling (bench records are compared exactly across runs).
    let per_centre: Vec<(f64, f64)> = centres
        .par_iter()
        .enumerate()
        .map_init(
            || (vec![u32::MAX; faces.len()], Vec::<u32>::new()),
            |(stamp, queue), (ci, &(start, c, w))| {
                let id = ci as u32;
                queue.clear();
                queue.push(start);
                stamp[start as usize] = id;
                let mut head = 0;
                while head < queue.len() {
                    let f = queue[head] as usize;
                    head += 1;
                    for &g in &neighbours[f] {
                        let fg = &faces[g as usize];
                        if stamp[g as usize] != id && (fg.centre - c).length() <= r + fg.reach {
                            stamp[g as usize] = id;
                            queue.push(g);
                        }
                    }
                }
                // The samples within r of c on the reached faces: all of a face whose bounding
                // sphere lies inside the ball, else one by one. Faces are summed in the
                // order the search reached them, so the result does not depend on threads.
                let (mut sum, mut area) = (DVec3::ZERO, 0.0f64);
                for &f in queue.iter() {
                    let f = f as usize;
                    let Some(normal) = faces[f].normal else {
                        continue;
                    };
                    let own = &samples[sample_start[f]..sample_start[f + 1]];
                    let inside = if (faces[f].centre - c).length() + faces[f].reach <= r {
                        own.len()
                    } else {
                        own.iter()
                            .filter(|s| (**s - c).length_squared() <= r2)
                            .count()
                    };
                    if inside > 0 {
                        let a = inside as f64 * sample_area[f];
                        sum += a * normal;
                        area += a;
                    }
                }
                if area > 0.0 {
                    (w * (sum.length() / area).min(1.0), w)
                } else {
                    (0.0, 0.0)
                }
            },
        )
        .collect();
    let (weighted, total) = per_centre
        .iter()
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    if total > 0.0 {
        out.sl = weighted / total;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn lattice_covers_the_face_evenly() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        for k in [1, 2, 5] {
            let pts: Vec<DVec3> = lattice(&p, k).collect();
            assert_eq!(pts.len(), k * k);
            let mean = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
            assert!((mean - DVec3::new(1.0, 1.0, 0.0) / 3.0).length() < 1e-12);
        }
    }

    #[test]
    fn open_and_non_manifold_edges_are_counted() {
        let cfg = SlConfig { radius: 0.1 };
        let mut m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        m.triangles.truncate(10); // drop the +z face: 4 boundary edges
        let s = smooth_level(&m, &cfg);
        assert_eq!(s.boundary_edges, 4);
        // A fin: a third face on an existing edge.
        let mut fin = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        fin.positions.push(Vec3::new(0.5, 2.0, 0.5));
        let [a, b, _] = fin.triangles[0];
        fin.triangles.push([a, b, 8]);
        let s = smooth_level(&fin, &cfg);
        assert_eq!(s.non_manifold_edges, 1);
        assert_eq!(s.boundary_edges, 2);
    }

    #[test]
    fn a_flat_sheet_is_one_and_a_mesh_without_area_is_zero() {
        let sheet = TriangleMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            colours: None,
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        };
        let s = smooth_level(&sheet, &SlConfig { radius: 0.1 });
        assert!((s.sl - 1.0).abs() < 1e-12, "{}", s.sl);
        let flat = TriangleMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
            colours: None,
            triangles: vec![[0, 1, 2]],
        };
        let s = smooth_level(&flat, &SlConfig { radius: 0.1 });
        assert_eq!((s.sl, s.degenerate_faces), (0.0, 1));
    }
}
