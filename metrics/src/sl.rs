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

/// How `√d2 <= limit` comes out, from the squares alone, where they are clearly apart
/// (`limit > 0`): they decide only outside a relative 1e-9 of the boundary, far wider than
/// the rounding of `limit²` (about 1e-16); `None` near it, where the root must decide.
#[inline]
fn squares_decide(d2: f64, limit: f64) -> Option<bool> {
    let l2 = limit * limit;
    if d2 < l2 * (1.0 - 1e-9) {
        Some(true)
    } else if d2 > l2 * (1.0 + 1e-9) {
        Some(false)
    } else {
        None
    }
}

/// `√d2 <= limit`, decided as that expression (a correctly rounded square root) decides it,
/// the root taken only near the boundary ([`squares_decide`]).
#[inline]
fn within(d2: f64, limit: f64) -> bool {
    let clear = if limit > 0.0 {
        squares_decide(d2, limit)
    } else {
        None
    };
    clear.unwrap_or_else(|| d2.sqrt() <= limit)
}

/// `√d2 + reach <= r`, decided as that expression decides it. The squares decide only when
/// `r − reach` is at least 1e-5 of `r`: then the 5e-10 relative margin of the roots is far
/// wider than the roundings of the sum and the difference (about 4e-16 r).
#[inline]
fn sphere_inside(d2: f64, reach: f64, r: f64) -> bool {
    let limit = r - reach;
    let clear = if limit > r * 1e-5 {
        squares_decide(d2, limit)
    } else {
        None
    };
    clear.unwrap_or_else(|| d2.sqrt() + reach <= r)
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
        .par_iter()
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
    // Face adjacency through shared edges, compressed rows: face `f`'s neighbours are
    // `neighbours[first[f]..first[f + 1]]`, in edge order (the order the search visits).
    let mut first = vec![0u32; faces.len() + 1];
    for e in &topo.edges {
        match e.faces.len() {
            1 => out.boundary_edges += 1,
            2 => out.manifold_edges += 1,
            _ => out.non_manifold_edges += 1,
        }
        for &a in &e.faces {
            first[a as usize + 1] += e.faces.iter().filter(|&&b| b != a).count() as u32;
        }
    }
    for f in 0..faces.len() {
        first[f + 1] += first[f];
    }
    let mut neighbours = vec![0u32; first[faces.len()] as usize];
    let mut filled: Vec<u32> = first[..faces.len()].to_vec();
    for e in &topo.edges {
        for &a in &e.faces {
            for &b in &e.faces {
                if a != b {
                    neighbours[filled[a as usize] as usize] = b;
                    filled[a as usize] += 1;
                }
            }
        }
    }
    drop(filled);
    if !(r > 0.0 && r.is_finite()) {
        return out;
    }
    // Samples per face, face after face: face `f`'s are `samples[sample_start[f]..sample_start[f + 1]]`.
    let sample_k: Vec<usize> = faces
        .par_iter()
        .map(|f| match f.normal {
            Some(_) => subdivision(f, SAMPLE_SPACING * r),
            None => 0,
        })
        .collect();
    let mut sample_start = Vec::with_capacity(faces.len() + 1);
    let mut total_samples = 0usize;
    for &k in &sample_k {
        sample_start.push(total_samples);
        total_samples += k * k;
    }
    sample_start.push(total_samples);
    // Face after face, in parallel (collected in face order).
    let samples: Vec<DVec3> = faces
        .par_iter()
        .zip(&sample_k)
        .flat_map_iter(|(f, &k)| lattice(&f.p, k))
        .collect();
    debug_assert_eq!(samples.len(), total_samples);
    let sample_area: Vec<f64> = faces
        .iter()
        .zip(&sample_k)
        .map(|(f, &k)| if k > 0 { f.area / (k * k) as f64 } else { 0.0 })
        .collect();
    // Centres: (face, position, weight), face after face.
    let centres: Vec<(u32, DVec3, f64)> = faces
        .par_iter()
        .enumerate()
        .filter(|(_, f)| f.normal.is_some())
        .flat_map_iter(|(fi, f)| {
            let k = subdivision(f, CENTRE_SPACING * r);
            let w = f.area / (k * k) as f64;
            lattice(&f.p, k)
                .map(move |c| (fi as u32, c, w))
                .collect::<Vec<_>>()
        })
        .collect();
    out.centres = centres.len();
    // What the surface search reads of every face it meets, packed (32 bytes a face
    // instead of the whole `Face`): the bounding sphere.
    let spheres: Vec<[f64; 4]> = faces
        .iter()
        .map(|f| [f.centre.x, f.centre.y, f.centre.z, f.reach])
        .collect();
    let normals: Vec<Option<DVec3>> = faces.iter().map(|f| f.normal).collect();
    drop(faces);
    let r2 = r * r;
    // Per thread: a stamp per face (the centre that reached it last) and the queue of the
    // faces reached with the squared distance of their centres from `c`.
    // Per-centre values in centre order, summed in that order: the same bits whatever the
    // thread count and scheduling (bench records are compared exactly across runs).
    let per_centre: Vec<(f64, f64)> = centres
        .par_iter()
        .enumerate()
        .map_init(
            || (vec![u32::MAX; spheres.len()], Vec::<(u32, f64)>::new()),
            |(stamp, queue), (ci, &(start, c, w))| {
                let id = ci as u32;
                let dist2 = |f: usize| {
                    let s = &spheres[f];
                    (DVec3::new(s[0], s[1], s[2]) - c).length_squared()
                };
                queue.clear();
                queue.push((start, dist2(start as usize)));
                stamp[start as usize] = id;
                let mut head = 0;
                while head < queue.len() {
                    let f = queue[head].0 as usize;
                    head += 1;
                    for &g in &neighbours[first[f] as usize..first[f + 1] as usize] {
                        if stamp[g as usize] != id {
                            let d2 = dist2(g as usize);
                            if within(d2, r + spheres[g as usize][3]) {
                                stamp[g as usize] = id;
                                queue.push((g, d2));
                            }
                        }
                    }
                }
                // The samples within r of c on the reached faces: all of a face whose bounding
                // sphere lies inside the ball, else one by one. Faces are summed in the
                // order the search reached them, so the result does not depend on threads.
                let (mut sum, mut area) = (DVec3::ZERO, 0.0f64);
                for &(f, d2) in queue.iter() {
                    let f = f as usize;
                    let Some(normal) = normals[f] else {
                        continue;
                    };
                    let own = &samples[sample_start[f]..sample_start[f + 1]];
                    let inside = if sphere_inside(d2, spheres[f][3], r) {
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

    /// The squared-distance tests decide as the root expressions they replace, also at the
    /// boundary (squares one ulp apart) and where `r − reach` is tiny or negative.
    #[test]
    fn squared_tests_decide_as_the_roots() {
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let mut unit = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let r = 1.1e-3;
        let mut boundary = 0;
        for _ in 0..200_000 {
            let reach = match (unit() * 4.0) as u32 {
                0 => unit() * r,
                1 => r * (1.0 - unit() * 1e-7),
                2 => r * (1.0 + unit()),
                _ => unit() * 2.0 * r,
            };
            for limit in [r + reach, r - reach] {
                let l2 = limit * limit;
                let d2 = match (unit() * 3.0) as u32 {
                    0 => l2 * (0.5 + unit()),
                    1 => l2,
                    _ => {
                        let mut v = l2;
                        for _ in 0..(unit() * 8.0) as u32 {
                            v = if unit() < 0.5 {
                                v.next_up()
                            } else {
                                v.next_down()
                            };
                        }
                        v.max(0.0)
                    }
                };
                boundary += (d2.sqrt() == limit.abs()) as usize;
                assert_eq!(within(d2, limit), d2.sqrt() <= limit, "{d2:e} {limit:e}");
                assert_eq!(
                    sphere_inside(d2, reach, r),
                    d2.sqrt() + reach <= r,
                    "{d2:e} {reach:e}"
                );
            }
        }
        assert!(boundary > 1000, "{boundary} cases on the boundary itself");
    }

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
