//! Taubin λ|μ smoothing (Taubin 1995): alternating a shrinking Laplacian step (λ > 0) and an
//! inflating one (μ < −λ), which smooths without the shrinkage of plain Laplacian smoothing.
//! Uniform weights over each vertex's edge neighbours; a gather per vertex, so the result
//! does not depend on thread count.

use glam::Vec3A;
use rayon::prelude::*;
use scenes::TriangleMesh;

/// Vertex neighbours in compressed rows: neighbours of `v` are `adj[start[v]..start[v+1]]`,
/// ascending. Built in place (each vertex's edge ends counted, filed, sorted and
/// deduplicated in one flat array) rather than in a list per vertex: a 250k-vertex mesh's
/// quarter million small allocations were a quarter of the smoothing's time.
pub fn vertex_neighbours(n: usize, triangles: &[[u32; 3]]) -> (Vec<usize>, Vec<u32>) {
    // Every triangle edge files each end at the other: two entries per corner.
    let mut first = vec![0usize; n + 1];
    for t in triangles {
        for &v in t {
            first[v as usize + 1] += 2;
        }
    }
    for v in 0..n {
        first[v + 1] += first[v];
    }
    let mut filled = first[..n].to_vec();
    let mut flat = vec![0u32; first[n]];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            flat[filled[a as usize]] = b;
            filled[a as usize] += 1;
            flat[filled[b as usize]] = a;
            filled[b as usize] += 1;
        }
    }
    drop(filled);
    let mut start = Vec::with_capacity(n + 1);
    let mut len = 0;
    start.push(0);
    for v in 0..n {
        let (lo, hi) = (first[v], first[v + 1]);
        flat[lo..hi].sort_unstable();
        // Compacted towards the front: the kept entries never overtake the ones still read.
        let mut last = None;
        for k in lo..hi {
            let x = flat[k];
            if last != Some(x) {
                flat[len] = x;
                len += 1;
                last = Some(x);
            }
        }
        start.push(len);
    }
    flat.truncate(len);
    (start, flat)
}

pub fn taubin(m: &mut TriangleMesh, iterations: usize, lambda: f32, mu: f32) {
    if iterations == 0 || m.positions.is_empty() {
        return;
    }
    let (start, adj) = vertex_neighbours(m.positions.len(), &m.triangles);
    // In SIMD lanes (`Vec3A`, 16 bytes): the same IEEE operation per component as `Vec3`'s,
    // so the same values, with one aligned load per neighbour.
    let mut cur: Vec<Vec3A> = m.positions.iter().map(|&p| p.into()).collect();
    let mut next = cur.clone();
    for _ in 0..iterations {
        for factor in [lambda, mu] {
            let now = &cur;
            next.par_iter_mut().enumerate().for_each(|(v, out)| {
                let nb = &adj[start[v]..start[v + 1]];
                if nb.is_empty() {
                    *out = now[v];
                    return;
                }
                let mean = nb.iter().map(|&j| now[j as usize]).sum::<Vec3A>() / nb.len() as f32;
                *out = now[v] + factor * (mean - now[v]);
            });
            std::mem::swap(&mut cur, &mut next);
        }
    }
    for (p, c) in m.positions.iter_mut().zip(&cur) {
        *p = (*c).into();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;
    use crate::mesh::marching::extract_surface;
    use glam::Vec3;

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

    #[test]
    fn neighbour_rows_are_each_vertexs_distinct_edge_ends_ascending() {
        let geom = GridGeometry {
            n: 12,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        // Two blobs of different shapes, so vertex degrees vary.
        let value: Vec<f32> = (0..geom.len())
            .map(|i| {
                let c = geom.coords(i);
                let p = Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32);
                let a = (p - Vec3::new(3.0, 4.0, 5.0)).length() < 2.6;
                let b = (p - Vec3::new(8.0, 7.0, 6.0)).abs().max_element() < 2.2;
                ((a || b) as u8) as f32 * (0.6 + 0.03 * (i % 7) as f32)
            })
            .collect();
        let m = extract_surface(&geom, &value, 0.5);
        assert!(m.triangles.len() > 100);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); m.positions.len()];
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                lists[a as usize].push(b);
                lists[b as usize].push(a);
            }
        }
        let (start, adj) = vertex_neighbours(m.positions.len(), &m.triangles);
        assert_eq!(start.len(), m.positions.len() + 1);
        for (v, l) in lists.iter_mut().enumerate() {
            l.sort_unstable();
            l.dedup();
            assert_eq!(&adj[start[v]..start[v + 1]], &l[..], "vertex {v}");
        }
        assert_eq!(adj.len(), *start.last().unwrap());
    }

    /// Mean distance of vertices from their neighbours' mean.
    fn roughness(m: &TriangleMesh) -> f32 {
        let (start, adj) = vertex_neighbours(m.positions.len(), &m.triangles);
        let mut s = 0.0;
        for v in 0..m.positions.len() {
            let nb = &adj[start[v]..start[v + 1]];
            let mean = nb.iter().map(|&j| m.positions[j as usize]).sum::<Vec3>() / nb.len() as f32;
            s += (mean - m.positions[v]).length();
        }
        s / m.positions.len() as f32
    }
}
