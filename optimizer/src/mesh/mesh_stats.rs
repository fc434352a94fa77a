//! Mesh counts for the design report: connected components, watertightness (every edge in
//! exactly two faces) and consistent orientation (every directed edge used once).

use scenes::TriangleMesh;
use serde::Serialize;
use std::collections::HashMap;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeshStats {
    pub vertices: usize,
    pub triangles: usize,
    pub components: usize,
    pub watertight: bool,
    pub oriented: bool,
    /// Enclosed volume in cm³ (positive for outward normals).
    pub volume_cm3: f64,
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        parent[i as usize] = parent[parent[i as usize] as usize];
        i = parent[i as usize];
    }
    i
}

pub fn mesh_stats(m: &TriangleMesh) -> MeshStats {
    let mut parent: Vec<u32> = (0..m.positions.len() as u32).collect();
    let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0));
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    let mut used = vec![false; m.positions.len()];
    for t in &m.triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut roots = std::collections::HashSet::new();
    for v in 0..m.positions.len() as u32 {
        if used[v as usize] {
            roots.insert(find(&mut parent, v));
        }
    }
    let watertight = !m.triangles.is_empty() && edges.values().all(|&(f, b)| f + b == 2);
    let oriented = watertight && edges.values().all(|&(f, b)| f == 1 && b == 1);
    MeshStats {
        vertices: m.positions.len(),
        triangles: m.triangles.len(),
        components: roots.len(),
        watertight,
        oriented,
        volume_cm3: m.signed_volume() * 1e6,
    }
}
