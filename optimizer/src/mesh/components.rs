//! 26-connected components of a voxel set.

use crate::grid::{fill_enclosed, GridGeometry};

/// Labels (0: not in the set, 1..=k: component) and the size of each component (index 0 is
/// unused), 26-connected. Components are numbered in scan order of their first voxel.
pub fn label_components(geom: &GridGeometry, member: &[bool]) -> (Vec<u32>, Vec<usize>) {
    label_components_with(geom, member, true)
}

/// As [`label_components`]; `diagonal` false gives 6-connectivity (face neighbours only),
/// which is how the extracted surface connects voxels.
pub fn label_components_with(
    geom: &GridGeometry,
    member: &[bool],
    diagonal: bool,
) -> (Vec<u32>, Vec<usize>) {
    let n = geom.n as i64;
    let mut labels = vec![0u32; geom.len()];
    let mut sizes = vec![0usize];
    let mut stack = Vec::new();
    for start in 0..geom.len() {
        if !member[start] || labels[start] != 0 {
            continue;
        }
        let label = sizes.len() as u32;
        sizes.push(0);
        labels[start] = label;
        stack.push(start);
        while let Some(i) = stack.pop() {
            sizes[label as usize] += 1;
            let c = geom.coords(i);
            if !diagonal {
                // The 6 face neighbours directly (the mesh step labels 6-connected sets of
                // most of the grid several times; the 27-offset loop below was 2% of a 128³
                // design's CPU time). The labels do not depend on the visiting order.
                let (nu, p) = (geom.n, geom.n * geom.n);
                let nb = [
                    (c[0] > 0, i.wrapping_sub(1)),
                    (c[0] + 1 < nu, i + 1),
                    (c[1] > 0, i.wrapping_sub(nu)),
                    (c[1] + 1 < nu, i + nu),
                    (c[2] > 0, i.wrapping_sub(p)),
                    (c[2] + 1 < nu, i + p),
                ];
                for (inside, j) in nb {
                    if inside && member[j] && labels[j] == 0 {
                        labels[j] = label;
                        stack.push(j);
                    }
                }
                continue;
            }
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        if !diagonal && dx.abs() + dy.abs() + dz.abs() != 1 {
                            continue;
                        }
                        let (x, y, z) = (c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz);
                        if x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= n {
                            continue;
                        }
                        let j = geom.index(x as usize, y as usize, z as usize);
                        if member[j] && labels[j] == 0 {
                            labels[j] = label;
                            stack.push(j);
                        }
                    }
                }
            }
        }
    }
    (labels, sizes)
}

/// Fills sealed cavities: empty voxels (`occupancy <= iso`) not face-connected to the grid's
/// boundary (beyond which everything is empty) are set to 1. A sealed void is invisible from
/// every view but would become a second, inward-facing shell of the mesh and trap resin or
/// powder in a print. Face connectivity is the strictest for the empty space: two
/// face-adjacent empty voxels are never separated by the extracted surface, so every void the
/// surface would seal is found. Returns the number of voxels filled.
pub fn fill_cavities(geom: &GridGeometry, occupancy: &mut [f32], iso: f32) -> usize {
    // The empty voxels not reached from the border are the sealed ones, whatever order a
    // fill visits them in: the flood from the border (`fill_enclosed`) finds the same set as
    // labelling every empty component and keeping those that touch it, without labels.
    let mut solid: Vec<u8> = occupancy
        .iter()
        .map(|&o| if o <= iso { 0 } else { 1 })
        .collect();
    fill_enclosed(geom, &mut solid);
    let mut filled = 0;
    for (o, &s) in occupancy.iter_mut().zip(&solid) {
        if *o <= iso && s == 1 {
            *o = 1.0;
            filled += 1;
        }
    }
    filled
}

/// Number of members among the 26 neighbours of voxel `i`.
pub fn member_neighbours(geom: &GridGeometry, member: &[bool], i: usize) -> usize {
    let n = geom.n as i64;
    let c = geom.coords(i);
    let mut count = 0;
    for dz in -1i64..=1 {
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                if dx == 0 && dy == 0 && dz == 0 {
                    continue;
                }
                let (x, y, z) = (c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz);
                if x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= n {
                    continue;
                }
                if member[geom.index(x as usize, y as usize, z as usize)] {
                    count += 1;
                }
            }
        }
    }
    count
}

/// The largest component of `member` alone (empty set: empty result).
pub fn largest_component(geom: &GridGeometry, member: &[bool]) -> Vec<bool> {
    let (labels, sizes) = label_components(geom, member);
    let best = (1..sizes.len()).max_by_key(|&k| (sizes[k], std::cmp::Reverse(k)));
    match best {
        None => vec![false; member.len()],
        Some(b) => labels.iter().map(|&l| l == b as u32).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn sealed_voids_are_filled_and_open_ones_kept() {
        let geom = GridGeometry {
            n: 8,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        // A solid 6³ cube at 1..7 with a sealed 2³ void at 3..5, and a 2-voxel tunnel at
        // x = y = 2, z = 1..3 that opens onto the empty layer z = 0 (so it stays).
        let mut occ = vec![0.0f32; geom.len()];
        for z in 1..7 {
            for y in 1..7 {
                for x in 1..7 {
                    occ[geom.index(x, y, z)] = 1.0;
                }
            }
        }
        for z in 3..5 {
            for y in 3..5 {
                for x in 3..5 {
                    occ[geom.index(x, y, z)] = 0.0;
                }
            }
        }
        for z in 1..3 {
            occ[geom.index(2, 2, z)] = 0.2;
        }
        let filled = fill_cavities(&geom, &mut occ, 0.5);
        assert_eq!(filled, 8);
        assert_eq!(occ[geom.index(3, 3, 3)], 1.0);
        assert_eq!(occ[geom.index(2, 2, 1)], 0.2);
        assert_eq!(occ[geom.index(0, 0, 0)], 0.0);
    }

    #[test]
    fn diagonal_voxels_connect_and_separate_blobs_do_not() {
        let geom = GridGeometry {
            n: 8,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let mut m = vec![false; geom.len()];
        m[geom.index(1, 1, 1)] = true;
        m[geom.index(2, 2, 2)] = true; // corner-adjacent: same component
        m[geom.index(6, 6, 6)] = true;
        m[geom.index(6, 6, 5)] = true;
        m[geom.index(6, 5, 5)] = true;
        let (labels, sizes) = label_components(&geom, &m);
        assert_eq!(sizes.len(), 3);
        assert_eq!(labels[geom.index(1, 1, 1)], labels[geom.index(2, 2, 2)]);
        assert_ne!(labels[geom.index(1, 1, 1)], labels[geom.index(6, 6, 6)]);
        let big = largest_component(&geom, &m);
        assert_eq!(big.iter().filter(|&&b| b).count(), 3);
        assert_eq!(member_neighbours(&geom, &m, geom.index(6, 6, 5)), 2);
    }

    #[test]
    fn face_connected_labels_equal_a_direct_flood_fill() {
        let geom = GridGeometry {
            n: 13,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let n = geom.n;
        let m: Vec<bool> = (0..geom.len()).map(|i| (i * 7919) % 5 < 2).collect();
        let (labels, sizes) = label_components_with(&geom, &m, false);
        // Reference: breadth-first over the 6 face neighbours by coordinates.
        let mut want = vec![0u32; geom.len()];
        let mut count = 0u32;
        let mut want_sizes = vec![0usize];
        for start in 0..geom.len() {
            if !m[start] || want[start] != 0 {
                continue;
            }
            count += 1;
            want_sizes.push(0);
            want[start] = count;
            let mut queue = std::collections::VecDeque::from([start]);
            while let Some(i) = queue.pop_front() {
                want_sizes[count as usize] += 1;
                let c = geom.coords(i).map(|v| v as i64);
                for d in [
                    [-1, 0, 0],
                    [1, 0, 0],
                    [0, -1, 0],
                    [0, 1, 0],
                    [0, 0, -1],
                    [0, 0, 1],
                ] {
                    let q = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
                    if q.iter().any(|&v| v < 0 || v >= n as i64) {
                        continue;
                    }
                    let j = geom.index(q[0] as usize, q[1] as usize, q[2] as usize);
                    if m[j] && want[j] == 0 {
                        want[j] = count;
                        queue.push_back(j);
                    }
                }
            }
        }
        assert!(count > 5, "{count} components");
        assert_eq!(labels, want);
        assert_eq!(sizes, want_sizes);
    }
}
