//! One printable part from several: separate parts of the design are joined to the largest
//! one by a thin strut routed where the views do not see it, or dropped when no strut pays.
//!
//! Why: PAC keeps every face-connected part aligned with the targets, so a glyph of separate
//! strokes (a CJK character, a digit with a detached dot) ends in several parts, and a
//! floating part cannot be printed in place. Dropping all but the largest cost CJK 0.19 SS at
//! the nominal view (PERFORMANCE.md, "Verified quality after the stabiliser fix"). A strut
//! costs only the pixels it adds outside the pictures: a voxel whose projection lies inside
//! the target (or behind pixels the object already covers) in both views adds nothing either
//! view shows. So the strut is the cheapest path, by the false pixels its cross-section adds
//! in the two design views at the nominal angle, from the largest part to another part
//! (Dijkstra over the voxel grid, face-connected steps). A part is joined when its strut
//! costs fewer pixels than the part brings (target pixels only it covers, minus the false
//! pixels only it covers); otherwise it is dropped, as a part that loses more than it gives.
//! The view model is the optimizer's voxel projection (centre and corners of each voxel);
//! what the printed mesh shows is then measured by the iso-level fit as before.

use super::components::label_components_with;
use crate::grid::GridGeometry;
use crate::render::DesignView;
use crate::targets::Target;
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// How struts are made (from [`crate::MeshConfig`]'s `join_*` keys).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JoinSettings {
    /// The design's boundary: voxels above it are solid.
    pub level: f32,
    /// Strut diameter in voxels (its cross-section is the ball of half this radius, at least
    /// the centre and its six face neighbours).
    pub diameter_voxels: f32,
    /// Cost of each strut voxel in pixels on top of the pixels it adds, so that among
    /// hidden paths the shorter wins.
    pub step_cost_px: f32,
}

/// What joining did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct JoinReport {
    /// Face-connected parts above the level before joining.
    pub parts: usize,
    /// Parts joined to the largest by a strut, and the struts' voxels.
    pub joined: usize,
    pub strut_voxels: usize,
    /// The pixels the struts were estimated to add outside the pictures, both views.
    pub strut_cost_px: f32,
    /// Parts dropped (no strut paid for them), and their voxels above the level.
    pub dropped: usize,
    pub dropped_voxels: usize,
    /// Each decision, in the order made.
    pub decisions: Vec<PartDecision>,
}

/// One part's fate: its voxels, what it shows (target pixels only it covers minus
/// background pixels only it covers, both views), its cheapest strut's cost in pixels
/// (none when it was dropped for showing nothing) and whether it was joined.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartDecision {
    pub voxels: usize,
    pub value_px: f32,
    pub strut_cost_px: Option<f32>,
    pub joined: bool,
}

/// What each part shows: per label, target pixels only it covers and background pixels only
/// it covers, both views summed; and per view, whether a pixel may show the object without
/// a cost (in the target, or already covered).
pub(super) struct Coverage {
    pub unique_true: Vec<f32>,
    pub unique_false: Vec<f32>,
    pub free: [Vec<bool>; 2],
}

/// The voxel holding world point `p`, if inside the grid.
#[inline]
fn voxel_at(geom: &GridGeometry, p: Vec3) -> Option<usize> {
    let u = (p - geom.min) / geom.voxel;
    let n = geom.n as f32;
    if u.min_element() < 0.0 || u.max_element() >= n {
        return None;
    }
    Some(geom.index(u.x as usize, u.y as usize, u.z as usize))
}

/// Per pixel of a `width` × `height` view, the first two distinct labels its ray meets
/// (0: none), marching half-voxel steps through the grid. `within`: the voxel box (lowest
/// and highest corner, inclusive) outside which every label is 0, so that samples outside
/// it need no lookup; `one_label`: no label but 0 and 1 occurs, so a ray ends at its first
/// hit. Both only save work: every sample the march makes lies where it would without them.
fn labels_seen(
    geom: &GridGeometry,
    labels: &[u32],
    view: &DesignView,
    (width, height): (usize, usize),
    within: Option<([usize; 3], [usize; 3])>,
    one_label: bool,
) -> Vec<[u32; 2]> {
    // The box in world units, a voxel wider on every side, so that rounding in the ray's
    // box test cannot drop a sample that falls in it.
    let world_box = within.map(|(lo, hi)| {
        let corner = |c: [usize; 3], d: f32| {
            geom.min
                + (Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) + Vec3::splat(d)) * geom.voxel
        };
        (corner(lo, -1.0), corner(hi, 2.0))
    });
    (0..width * height)
        .into_par_iter()
        .map(|k| {
            let ray = view.ray((k % width) as f32 + 0.5, (k / width) as f32 + 0.5);
            let mut seen = [0u32; 2];
            let Some((t0, t1)) = geom.ray_span(ray.origin, ray.dir) else {
                return seen;
            };
            // Where the ray may meet a label: inside the box.
            let (from, to) = match world_box {
                None => (t0, t1),
                Some((lo, hi)) => {
                    let inv = ray.dir.recip();
                    let (a, b) = ((lo - ray.origin) * inv, (hi - ray.origin) * inv);
                    let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
                    if far <= near {
                        return seen;
                    }
                    (near, far)
                }
            };
            let step = 0.5 * geom.voxel;
            let mut t = t0 + 0.5 * step;
            // The samples before the box, stepped as the full march steps them.
            while t < t1 && t < from {
                t += step;
            }
            while t < t1 && t <= to {
                if let Some(i) = voxel_at(geom, ray.origin + ray.dir * t) {
                    let l = labels[i];
                    if l > 0 && l != seen[0] {
                        if seen[0] == 0 {
                            seen[0] = l;
                            if one_label {
                                break;
                            }
                        } else {
                            seen[1] = l;
                            break;
                        }
                    }
                }
                t += step;
            }
            seen
        })
        .collect()
}

/// The voxel box (lowest and highest corner) holding every voxel `member` accepts; none
/// when it accepts none.
fn bounding_box(
    geom: &GridGeometry,
    member: impl Fn(usize) -> bool,
) -> Option<([usize; 3], [usize; 3])> {
    let mut lo = [usize::MAX; 3];
    let mut hi = [0usize; 3];
    let mut any = false;
    for i in (0..geom.len()).filter(|&i| member(i)) {
        let c = geom.coords(i);
        for a in 0..3 {
            lo[a] = lo[a].min(c[a]);
            hi[a] = hi[a].max(c[a]);
        }
        any = true;
    }
    any.then_some((lo, hi))
}

/// Marches every pixel's ray of both views through the labelled grid and records which
/// parts it meets.
pub(super) fn coverage(
    geom: &GridGeometry,
    labels: &[u32],
    parts: usize,
    views: &[DesignView; 2],
    targets: [&Target; 2],
) -> Coverage {
    let mut unique_true = vec![0.0f32; parts + 1];
    let mut unique_false = vec![0.0f32; parts + 1];
    let free = [0, 1].map(|v| {
        let (w, h) = (targets[v].width as usize, targets[v].height as usize);
        let hits = labels_seen(geom, labels, &views[v], (w, h), None, parts == 1);
        let mask = &targets[v].mask;
        for (k, s) in hits.iter().enumerate() {
            if s[0] > 0 && s[1] == 0 {
                if mask[k] > 0.5 {
                    unique_true[s[0] as usize] += 1.0;
                } else {
                    unique_false[s[0] as usize] += 1.0;
                }
            }
        }
        hits.iter()
            .zip(mask)
            .map(|(s, &m)| m > 0.5 || s[0] > 0)
            .collect::<Vec<bool>>()
    });
    Coverage {
        unique_true,
        unique_false,
        free,
    }
}

/// Pixels of both views the voxels of `strut` cover that are not free: what the strut adds
/// outside the pictures.
pub(super) fn strut_pixels(
    geom: &GridGeometry,
    strut: &[u32],
    views: &[DesignView; 2],
    targets: [&Target; 2],
    free: &[Vec<bool>; 2],
) -> f32 {
    // A strut is a few hundred voxels: most rays miss its box.
    let Some(within) = bounding_box(geom, |i| strut[i] > 0) else {
        return 0.0;
    };
    (0..2)
        .map(|v| {
            let (w, h) = (targets[v].width as usize, targets[v].height as usize);
            labels_seen(geom, strut, &views[v], (w, h), Some(within), true)
                .iter()
                .zip(&free[v])
                .filter(|(s, &f)| s[0] > 0 && !f)
                .count() as f32
        })
        .sum()
}

/// Pixels a voxel's projection covers, at the grid's centre in the direct view.
pub(super) fn pixels_per_voxel(geom: &GridGeometry, view: &DesignView) -> f32 {
    let c = geom.min + Vec3::splat(0.5 * geom.n as f32 * geom.voxel);
    let (Some(a), Some(b)) = (view.project(c), view.project(c + Vec3::X * geom.voxel)) else {
        return 1.0;
    };
    let side = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    (side * side).max(1e-3)
}

/// What a strut voxel and a strut step cost, for every voxel of the grid, computed in
/// parallel up front. (They used to be computed lazily, for the voxels the serial route
/// search reached: at 128³ it reached about half the grid, and computing the costs there
/// one by one took longer than computing all of them on two cores. Each value is summed in
/// the same order as before, so the routes are the same.)
pub(super) struct StrutCosts<'a> {
    geom: &'a GridGeometry,
    solid: &'a [bool],
    views: &'a [DesignView; 2],
    targets: [&'a Target; 2],
    free: &'a [Vec<bool>; 2],
    area: [f32; 2],
    cross: &'a [[i64; 3]],
    step_cost_px: f32,
    /// Per view, pixels whose whole neighbourhood of `reach` pixels is free (`.0`) or not
    /// free and inside the frame (`.1`): a voxel whose centre projects there costs nothing
    /// in that view, or the full voxel, without projecting its corners.
    settled: [(Vec<bool>, Vec<bool>); 2],
    /// Per voxel, the cost of a strut step into it: the step cost plus its cross-section's
    /// voxel costs (the cross-section clipped to the grid).
    node: Vec<f32>,
}

/// Pixels of a `w` × `h` mask whose square neighbourhood of radius `r` is all `want`;
/// pixels beyond the frame count as `outside`.
fn all_within(mask: &[bool], want: bool, outside: bool, w: usize, h: usize, r: usize) -> Vec<bool> {
    // Separable: a row pass counts the unwanted pixels in each window by prefix sums, then a
    // column pass over the row result.
    let pass = |ok: &dyn Fn(usize, usize) -> bool,
                len: usize,
                lines: usize,
                at: &dyn Fn(usize, usize) -> usize| {
        let mut out = vec![false; w * h];
        let mut bad = vec![0u32; len + 1];
        for line in 0..lines {
            for k in 0..len {
                bad[k + 1] = bad[k] + u32::from(!ok(line, k));
            }
            for k in 0..len {
                let (lo, hi) = (k.saturating_sub(r), (k + r + 1).min(len));
                let beyond = k < r || k + r >= len;
                out[at(line, k)] = bad[hi] == bad[lo] && (!beyond || outside);
            }
        }
        out
    };
    let rows = pass(&|y, x| mask[y * w + x] == want, w, h, &|y, x| y * w + x);
    pass(&|x, y| rows[y * w + x], h, w, &|x, y| y * w + x)
}

impl<'a> StrutCosts<'a> {
    pub(super) fn new(
        geom: &'a GridGeometry,
        solid: &'a [bool],
        views: &'a [DesignView; 2],
        targets: [&'a Target; 2],
        free: &'a [Vec<bool>; 2],
        cross: &'a [[i64; 3]],
        step_cost_px: f32,
    ) -> Self {
        let area = [0, 1].map(|v| pixels_per_voxel(geom, &views[v]));
        let mut costs = StrutCosts {
            geom,
            solid,
            views,
            targets,
            free,
            area,
            cross,
            step_cost_px,
            settled: [0, 1].map(|v| {
                let (w, h) = (targets[v].width as usize, targets[v].height as usize);
                // A corner projects within about 0.9 of a voxel's side from the centre (the
                // side measured at the grid's centre); one pixel more covers the perspective
                // across the cube and the pixel the centre falls in.
                let reach = area[v].sqrt().ceil() as usize + 1;
                (
                    all_within(&free[v], true, true, w, h, reach),
                    all_within(&free[v], false, false, w, h, reach),
                )
            }),
            node: Vec::new(),
        };
        let voxel: Vec<f32> = (0..geom.len())
            .into_par_iter()
            .map(|i| costs.voxel_cost(i))
            .collect();
        costs.node = (0..geom.len())
            .into_par_iter()
            .map(|i| costs.node_cost(&voxel, i, geom.coords(i)))
            .collect();
        costs
    }

    /// The pixels empty voxel `i` would add outside the free pixels of both views: the share
    /// of its centre and eight corners that project onto a pixel that is not free, times the
    /// pixels a voxel covers. Points outside a view's frame are not seen there.
    fn voxel_cost(&self, i: usize) -> f32 {
        let mut cost = 0.0;
        if !self.solid[i] {
            let [x, y, z] = self.geom.coords(i);
            let c = self
                .geom
                .grid_to_world(Vec3::new(x as f32, y as f32, z as f32));
            let half = 0.5 * self.geom.voxel;
            for v in 0..2 {
                let t = self.targets[v];
                if let Some((px, py)) = self.views[v].project(c) {
                    if px >= 0.0 && py >= 0.0 && px < t.width as f32 && py < t.height as f32 {
                        let k = py as usize * t.width as usize + px as usize;
                        if self.settled[v].0[k] {
                            continue;
                        }
                        if self.settled[v].1[k] {
                            cost += self.area[v];
                            continue;
                        }
                    }
                }
                let mut outside = 0u32;
                for k in 0..9u32 {
                    let p = if k == 8 {
                        c
                    } else {
                        c + Vec3::new(
                            if k & 1 == 0 { -half } else { half },
                            if k & 2 == 0 { -half } else { half },
                            if k & 4 == 0 { -half } else { half },
                        )
                    };
                    let Some((px, py)) = self.views[v].project(p) else {
                        continue;
                    };
                    if px < 0.0 || py < 0.0 || px >= t.width as f32 || py >= t.height as f32 {
                        continue;
                    }
                    if !self.free[v][py as usize * t.width as usize + px as usize] {
                        outside += 1;
                    }
                }
                cost += self.area[v] * outside as f32 / 9.0;
            }
        }
        cost
    }

    /// The cost of a strut step into voxel `i`: the step cost plus its cross-section's.
    #[inline]
    pub(super) fn node(&self, i: usize) -> f32 {
        self.node[i]
    }

    /// [`StrutCosts::node`]'s value, from every voxel's [`StrutCosts::voxel_cost`]; `c` is
    /// `i`'s grid coordinates.
    fn node_cost(&self, voxel: &[f32], i: usize, c: [usize; 3]) -> f32 {
        let mut sum = self.step_cost_px;
        for k in 0..self.cross.len() {
            if let Some(j) = offset_at(self.geom, i, c, self.cross[k], 0) {
                sum += voxel[j];
            }
        }
        sum
    }
}

/// Grid offsets of the strut's cross-section: the ball of radius `diameter / 2` voxels, at
/// least the centre and its six face neighbours.
pub(super) fn ball(diameter_voxels: f32) -> Vec<[i64; 3]> {
    let r = (0.5 * diameter_voxels).max(1.0);
    let k = r.floor() as i64;
    let mut out = Vec::new();
    for dz in -k..=k {
        for dy in -k..=k {
            for dx in -k..=k {
                if ((dx * dx + dy * dy + dz * dz) as f32) <= r * r + 1e-4 {
                    out.push([dx, dy, dz]);
                }
            }
        }
    }
    out
}

/// How far the cross-section reaches from its centre line, voxels.
pub(super) fn reach(cross: &[[i64; 3]]) -> i64 {
    cross.iter().map(|o| o[0].abs()).max().unwrap_or(0)
}

/// The empty voxels of a strut of cross-section `cross` along `path` (1; all others 0).
pub(super) fn strut_voxels(
    geom: &GridGeometry,
    cross: &[[i64; 3]],
    path: &[usize],
    solid: &[bool],
) -> Vec<u32> {
    let mut strut = vec![0u32; geom.len()];
    for &i in path {
        for &o in cross {
            if let Some(j) = offset(geom, i, o, 0) {
                strut[j] = u32::from(!solid[j]);
            }
        }
    }
    strut
}

/// Builds a strut of [`strut_voxels`] (occupancy 1); returns its voxels.
pub(super) fn build_strut(occupancy: &mut [f32], strut: &[u32]) -> usize {
    let mut built = 0;
    for (o, &m) in occupancy.iter_mut().zip(strut) {
        if m > 0 {
            *o = 1.0;
            built += 1;
        }
    }
    built
}

/// Voxel `i` moved by `o`, if it stays `margin` voxels inside the grid.
#[inline]
pub(super) fn offset(geom: &GridGeometry, i: usize, o: [i64; 3], margin: i64) -> Option<usize> {
    offset_at(geom, i, geom.coords(i), o, margin)
}

/// [`offset`] for a voxel whose coordinates `c` are known: the route search's inner loops
/// call it millions of times, and recovering the coordinates from the index takes three
/// divisions.
#[inline]
fn offset_at(
    geom: &GridGeometry,
    i: usize,
    c: [usize; 3],
    o: [i64; 3],
    margin: i64,
) -> Option<usize> {
    let n = geom.n as i64;
    let q = [0, 1, 2].map(|a| c[a] as i64 + o[a]);
    if q.iter().any(|&v| v < margin || v >= n - margin) {
        return None;
    }
    Some((i as i64 + o[0] + n * (o[1] + n * o[2])) as usize)
}

/// Shortest strut routes (Dijkstra over face-connected steps) from the `sources` (cost 0)
/// through voxels `enter` admits, each step into voxel `j` costing `step(j)`; stops at the
/// first voxel popped that `stop` accepts and returns it. `dist` and `parent` are left as
/// the search reached them. `enter` and `stop` get each voxel's index and grid coordinates,
/// and `stop` its distance.
///
/// Voxels are popped in the order of (distance, index): so, with every step costing more
/// than zero, a voxel is popped only after every voxel nearer than it, and among voxels at
/// the same distance the lower index first. `stop` may rely on that to end the search as
/// soon as it has seen what it needs (the legs' search does).
pub(super) struct Routes {
    pub dist: Vec<f32>,
    pub parent: Vec<u32>,
}

impl Routes {
    pub(super) fn search(
        geom: &GridGeometry,
        sources: impl Iterator<Item = usize>,
        enter: impl Fn(usize, [usize; 3]) -> bool,
        mut step: impl FnMut(usize) -> f32,
        mut stop: impl FnMut(usize, [usize; 3], f32) -> bool,
    ) -> (Routes, Option<usize>) {
        let mut r = Routes {
            dist: vec![f32::INFINITY; geom.len()],
            parent: vec![u32::MAX; geom.len()],
        };
        let mut heap = BinaryHeap::new();
        for i in sources {
            r.dist[i] = 0.0;
            heap.push(Reverse((0u32, i as u32)));
        }
        const STEPS: [[i64; 3]; 6] = [
            [1, 0, 0],
            [-1, 0, 0],
            [0, 1, 0],
            [0, -1, 0],
            [0, 0, 1],
            [0, 0, -1],
        ];
        // Costs are non-negative, so their bit patterns order as the values do.
        while let Some(Reverse((bits, i))) = heap.pop() {
            let (i, d) = (i as usize, f32::from_bits(bits));
            if d > r.dist[i] {
                continue;
            }
            let c = geom.coords(i);
            if stop(i, c, d) {
                return (r, Some(i));
            }
            for s in STEPS {
                let Some(j) = offset_at(geom, i, c, s, 0) else {
                    continue;
                };
                let cj = [0, 1, 2].map(|a| (c[a] as i64 + s[a]) as usize);
                if !enter(j, cj) {
                    continue;
                }
                let nd = d + step(j);
                if nd < r.dist[j] {
                    r.dist[j] = nd;
                    r.parent[j] = i as u32;
                    heap.push(Reverse((nd.to_bits(), j as u32)));
                }
            }
        }
        (r, None)
    }

    /// The route's voxels from `end` back to (not including) the source it started from
    /// (a voxel without a parent), those `keep` accepts.
    pub(super) fn path(&self, end: usize, keep: impl Fn(usize) -> bool) -> Vec<usize> {
        let mut path = Vec::new();
        let mut j = end as u32;
        while self.parent[j as usize] != u32::MAX {
            if keep(j as usize) {
                path.push(j as usize);
            }
            j = self.parent[j as usize];
        }
        path
    }
}

/// Whether the voxel at grid coordinates `c` lies at least `margin` voxels inside the grid.
pub(super) fn inside_by(geom: &GridGeometry, c: [usize; 3], margin: i64) -> bool {
    let n = geom.n as i64;
    c.iter()
        .all(|&v| (v as i64) >= margin && (v as i64) < n - margin)
}

/// The cheapest strut from part `from` to any other part, through voxels at least the
/// ball's radius inside the grid, each step into an empty voxel costing its
/// [`StrutCosts::node`]. Returns the part reached, the strut's path (its centre line, the
/// parts' voxels excluded) and its cost.
fn cheapest_strut(
    geom: &GridGeometry,
    labels: &[u32],
    from: u32,
    costs: &StrutCosts,
    margin: i64,
) -> Option<(u32, Vec<usize>, f32)> {
    let (routes, reached) = Routes::search(
        geom,
        (0..geom.len()).filter(|&i| labels[i] == from),
        |j, c| labels[j] != from && inside_by(geom, c, margin),
        |j| {
            if labels[j] == 0 {
                costs.node(j)
            } else {
                0.0
            }
        },
        |i, _, _| labels[i] != 0 && labels[i] != from,
    );
    let end = reached?;
    let path = routes.path(end, |j| labels[j] == 0);
    Some((labels[end], path, routes.dist[end]))
}

/// Joins the parts of `occupancy` above `set.level` into one (see the module doc): struts
/// are set to occupancy 1, dropped parts to 0. The views are the design views at the
/// nominal angle, each at its target's size.
pub fn join_parts(
    geom: &GridGeometry,
    occupancy: &mut [f32],
    views: &[DesignView; 2],
    targets: [&Target; 2],
    set: &JoinSettings,
) -> JoinReport {
    let mut report = JoinReport::default();
    let cross = ball(set.diameter_voxels);
    let margin = reach(&cross);
    loop {
        let solid: Vec<bool> = occupancy.iter().map(|&o| o > set.level).collect();
        let (labels, sizes) = label_components_with(geom, &solid, false);
        let parts = sizes.len() - 1;
        if report.parts == 0 {
            report.parts = parts;
        }
        if parts <= 1 {
            return report;
        }
        let main = (1..sizes.len()).max_by_key(|&l| sizes[l]).unwrap_or(1) as u32;
        let cover = coverage(geom, &labels, parts, views, targets);
        let value = |l: u32| cover.unique_true[l as usize] - cover.unique_false[l as usize];
        // Parts that show less than they spoil go first, all at once: no strut can pay.
        let worthless: Vec<bool> = (0..=parts as u32)
            .map(|l| l != 0 && l != main && value(l) <= 0.0)
            .collect();
        if worthless.iter().any(|&w| w) {
            for (i, &l) in labels.iter().enumerate() {
                if worthless[l as usize] {
                    occupancy[i] = 0.0;
                    report.dropped_voxels += 1;
                }
            }
            for l in (1..=parts as u32).filter(|&l| worthless[l as usize]) {
                report.decisions.push(PartDecision {
                    voxels: sizes[l as usize],
                    value_px: value(l),
                    strut_cost_px: None,
                    joined: false,
                });
                report.dropped += 1;
            }
            continue;
        }
        let costs = StrutCosts::new(
            geom,
            &solid,
            views,
            targets,
            &cover.free,
            &cross,
            set.step_cost_px,
        );
        let Some((reached, path, _)) = cheapest_strut(geom, &labels, main, &costs, margin) else {
            return report;
        };
        // The route's cost counts overlapping cross-sections more than once; the decision
        // takes the pixels the strut's voxels actually add, plus its steps.
        let strut = strut_voxels(geom, &cross, &path, &solid);
        let strut_cost = strut_pixels(geom, &strut, views, targets, &cover.free)
            + set.step_cost_px * path.len() as f32;
        let joined = strut_cost < value(reached);
        report.decisions.push(PartDecision {
            voxels: sizes[reached as usize],
            value_px: value(reached),
            strut_cost_px: Some(strut_cost),
            joined,
        });
        if joined {
            report.strut_voxels += build_strut(occupancy, &strut);
            report.joined += 1;
            report.strut_cost_px += strut_cost;
        } else {
            for (i, &l) in labels.iter().enumerate() {
                if l == reached {
                    occupancy[i] = 0.0;
                    report.dropped_voxels += 1;
                }
            }
            report.dropped += 1;
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::render::design_views;
    use scenes::Scene;
    use std::path::{Path, PathBuf};

    const N: usize = 24;
    const SIZE: u32 = 96;

    pub(in crate::mesh) fn setup() -> (GridGeometry, [DesignView; 2]) {
        let scene = Scene::parse(
            include_str!("../../../scenes/desk_mirror.toml"),
            Path::new("desk_mirror.toml"),
        )
        .unwrap();
        let geom = GridGeometry::new(&scene, N);
        let views = design_views(&scene, &scenes::centre_angle(&scene.viewer), SIZE, SIZE);
        (geom, views)
    }

    /// The silhouette of a voxel set in a view, as a target.
    pub(in crate::mesh) fn target_of(
        geom: &GridGeometry,
        set: &[bool],
        views: &[DesignView; 2],
        v: usize,
    ) -> Target {
        let labels: Vec<u32> = set.iter().map(|&s| s as u32).collect();
        let empty = Target {
            width: SIZE,
            height: SIZE,
            mask: vec![0.0; (SIZE * SIZE) as usize],
            colour: vec![[1.0; 3]; (SIZE * SIZE) as usize],
            foreground_fraction: 0.0,
            source_size: (SIZE, SIZE),
            foreground_from: "alpha",
            background: [1.0; 3],
            path: PathBuf::from("test.png"),
        };
        let cover = coverage(geom, &labels, 1, views, [&empty, &empty]);
        Target {
            mask: cover.free[v].iter().map(|&f| f as u8 as f32).collect(),
            ..empty
        }
    }

    pub(in crate::mesh) fn boxes(
        geom: &GridGeometry,
        boxes: &[([usize; 3], [usize; 3])],
    ) -> Vec<bool> {
        (0..geom.len())
            .map(|i| {
                let c = geom.coords(i);
                boxes
                    .iter()
                    .any(|(lo, hi)| (0..3).all(|a| c[a] >= lo[a] && c[a] <= hi[a]))
            })
            .collect()
    }

    pub(in crate::mesh) fn occupancy(set: &[bool]) -> Vec<f32> {
        set.iter().map(|&s| if s { 0.9 } else { 0.0 }).collect()
    }

    fn parts(geom: &GridGeometry, occ: &[f32]) -> usize {
        let solid: Vec<bool> = occ.iter().map(|&o| o > 0.5).collect();
        label_components_with(geom, &solid, false).1.len() - 1
    }

    const SET: JoinSettings = JoinSettings {
        level: 0.5,
        diameter_voxels: 2.0,
        step_cost_px: 0.05,
    };

    #[test]
    fn a_part_the_pictures_show_a_bridge_to_is_joined_along_it_for_free() {
        let (g, views) = setup();
        // Two blocks side by side and the bridge between them that both pictures show.
        let a = ([4, 8, 8], [9, 15, 15]);
        let b = ([14, 8, 8], [19, 15, 15]);
        let bridge = ([10, 10, 10], [13, 13, 13]);
        let designed = boxes(&g, &[a, b, bridge]);
        let t = [0, 1].map(|v| target_of(&g, &designed, &views, v));
        let mut occ = occupancy(&boxes(&g, &[a, b]));
        let r = join_parts(&g, &mut occ, &views, [&t[0], &t[1]], &SET);
        assert_eq!((r.parts, r.joined, r.dropped), (2, 1, 0), "{r:?}");
        assert_eq!(parts(&g, &occ), 1);
        assert!(r.strut_voxels >= 4, "{r:?}");
        // The strut runs where the pictures show the bridge or the blocks hide it: between
        // the blocks, and it costs only its steps.
        assert!(r.strut_cost_px < 1.0, "{r:?}");
        for (i, &o) in occ.iter().enumerate() {
            if o == 1.0 {
                let c = g.coords(i);
                assert!(
                    (10..=13).contains(&c[0])
                        && (8..=15).contains(&c[1])
                        && (8..=15).contains(&c[2]),
                    "strut voxel {c:?} not between the blocks"
                );
            }
        }
    }

    #[test]
    fn a_part_no_picture_shows_is_dropped_and_one_worth_less_than_its_strut_too() {
        let (g, views) = setup();
        let a = ([4, 8, 8], [12, 15, 15]);
        // A speck both pictures leave out: it spoils more than it shows.
        let speck = ([18, 18, 18], [18, 18, 18]);
        let t = [0, 1].map(|v| target_of(&g, &boxes(&g, &[a]), &views, v));
        let mut occ = occupancy(&boxes(&g, &[a, speck]));
        let r = join_parts(&g, &mut occ, &views, [&t[0], &t[1]], &SET);
        assert_eq!(
            (r.parts, r.joined, r.dropped, r.dropped_voxels),
            (2, 0, 1, 1)
        );
        assert_eq!(parts(&g, &occ), 1);
        // A small part the pictures show, far from the body with no bridge in them: its strut
        // would add more pixels than it brings.
        let small = ([19, 3, 19], [19, 4, 19]);
        let shown = boxes(&g, &[a, small]);
        let t = [0, 1].map(|v| target_of(&g, &shown, &views, v));
        let mut occ = occupancy(&shown);
        let r = join_parts(&g, &mut occ, &views, [&t[0], &t[1]], &SET);
        assert_eq!((r.joined, r.dropped), (0, 1), "{r:?}");
        assert!(occ.iter().all(|&o| o != 1.0), "no strut was built");
        // One part: nothing to do.
        let r = join_parts(&g, &mut occ, &views, [&t[0], &t[1]], &SET);
        assert_eq!(
            r,
            JoinReport {
                parts: 1,
                ..JoinReport::default()
            }
        );
    }

    #[test]
    fn all_within_equals_a_direct_neighbourhood_test() {
        let (w, h) = (13usize, 9usize);
        let mask: Vec<bool> = (0..w * h).map(|k| (k * 7919 % 11) < 8).collect();
        for r in 0..4usize {
            for (want, outside) in [(true, true), (false, false), (true, false)] {
                let fast = all_within(&mask, want, outside, w, h, r);
                for y in 0..h as i64 {
                    for x in 0..w as i64 {
                        let r = r as i64;
                        let direct = (y - r..=y + r).all(|yy| {
                            (x - r..=x + r).all(|xx| {
                                if xx < 0 || yy < 0 || xx >= w as i64 || yy >= h as i64 {
                                    outside
                                } else {
                                    mask[yy as usize * w + xx as usize] == want
                                }
                            })
                        });
                        assert_eq!(
                            fast[y as usize * w + x as usize],
                            direct,
                            "r {r} at {x},{y}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_strut_cross_section_is_at_least_the_face_cross() {
        assert_eq!(ball(0.5).len(), 7);
        assert_eq!(ball(2.0).len(), 7);
        assert_eq!(ball(3.0).len(), 19);
        assert_eq!(ball(4.0).len(), 33);
    }
}
