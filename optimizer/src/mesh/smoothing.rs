//! Taubin λ|μ smoothing (Taubin 1995): alternating a shrinking Laplacian step (λ > 0) and an
//! inflating one (μ < −λ), which smooths without the shrinkage of plain Laplacian smoothing.
//! Uniform weights over each vertex's edge neighbours; a gather per vertex, so the result
//! does not depend on thread count.

use glam::Vec3;
use rayon::prelude::*;
use scenes::TriangleMesh;

/// Vertex neighbours in compressed rows: neighbours of `v` are `adj[start[v]..start[v+1]]`.
pub fn vertex_neighbours(m: &TriangleMesh) -> (Vec<usize>, Vec<u32>) {
    let n = m.positions.len();
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            lists[a as usize].push(b);
            lists[b as usize].push(a);
        }
    }
    let mut start = Vec::with_capacity(n + 1);
    let mut adj = Vec::new();
    start.push(0);
    for l in &mut lists {
        l.sort_unstable();
        l.dedup();
        adj.extend_from_slice(l);
        start.push(adj.len());
    }
    (start, adj)
}

pub fn taubin(m: &mut TriangleMesh, iterations: usize, lambda: f32, mu: f32) {
    if iterations == 0 || m.positions.is_empty() {
        return;
    }
    let (start, adj) = vertex_neighbours(m);
    let mut next = m.positions.clone();
    for _ in 0..iterations {
        for factor in [lambda, mu] {
            let cur = &m.positions;
            next.par_iter_mut().enumerate().for_each(|(v, out)| {
                let nb = &adj[start[v]..start[v + 1]];
                if nb.is_empty() {
                    *out = cur[v];
                    return;
                }
                let mean = nb.iter().map(|&j| cur[j as usize]).sum::<Vec3>() / nb.len() as f32;
                *out = cur[v] + factor * (mean - cur[v]);
            });
            std::mem::swap(&mut m.positions, &mut next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;
    use crate::mesh::marching::extract_surface;

    #[test]
    fn taubin_smooths_a_voxel_cube_without_shrinking_it_much() {
        let geom = GridGeometry {
            n: 16,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        // A binary ball: staircase surface.
        let value: Vec<f32> = (0..geom.len())
            .map(|i| {
                let c = geom.coords(i);
                let d = Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) - Vec3::splat(7.5);
                (d.length() < 5.5) as u8 as f32
            })
            .collect();
        let mut m = extract_surface(&geom, &value, 0.5);
        let v0 = m.signed_volume();
        let rough = roughness(&m);
        taubin(&mut m, 15, 0.5, -0.53);
        assert!(roughness(&m) < 0.7 * rough, "{} vs {rough}", roughness(&m));
        let v1 = m.signed_volume();
        assert!((v1 - v0).abs() < 0.1 * v0, "{v1} vs {v0}");
    }

    /// Mean distance of vertices from their neighbours' mean.
    fn roughness(m: &TriangleMesh) -> f32 {
        let (start, adj) = vertex_neighbours(m);
        let mut s = 0.0;
        for v in 0..m.positions.len() {
            let nb = &adj[start[v]..start[v + 1]];
            let mean = nb.iter().map(|&j| m.positions[j as usize]).sum::<Vec3>() / nb.len() as f32;
            s += (mean - m.positions[v]).length();
        }
        s / m.positions.len() as f32
    }
}
