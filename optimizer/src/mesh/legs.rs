//! Legs: a design that would tip over gets struts down to its lowest layer, routed where the
//! views do not see them, until its centre of mass stands inside the footprint.
//!
//! Why: a print must not tip (DESIGN.md §9). Some designs touch the bed at one low point,
//! far from their centre of mass (the emoji pair at 128³: 8 mm² of contact, the centre of
//! mass 17 mm outside it). A plinth (`mesh.rest_on_table`) carries them but is seen in the
//! views; a leg is a strut of `mesh/join.rs`, costed by the pixels it adds outside the
//! pictures, ending on the design's lowest layer where it widens the footprint most for
//! its cost.

use super::join::{
    ball, build_strut, coverage, inside_by, reach, strut_pixels, strut_voxels, Routes, StrutCosts,
};
use crate::grid::GridGeometry;
use crate::render::DesignView;
use crate::targets::Target;
use glam::DVec2;
use metrics::support::{convex_hull, inside_distance};
use serde::Serialize;

/// How legs are made (from [`crate::MeshConfig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegSettings {
    /// The design's boundary: voxels above it are solid.
    pub level: f32,
    /// The footprint: the columns solid within this many layers of the lowest one.
    pub band_layers: usize,
    /// How far inside the footprint the centre of mass must lie, voxels.
    pub margin_voxels: f64,
    /// Leg diameter in voxels and cost per leg voxel in pixels (as struts).
    pub diameter_voxels: f32,
    pub step_cost_px: f32,
    /// Legs added at most.
    pub max_legs: usize,
    /// The layer the print stands on: the table's, when the design volume stands on the
    /// scene's table (`[mesh] legs_to_table`). Then only that layer touches it, and a design
    /// that floats above it gets legs down to it, chosen together (see [`add_legs`]). `None`:
    /// the design stands on its own lowest layer.
    pub floor: Option<usize>,
}

/// What the legs did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LegReport {
    /// The centre of mass inside the footprint before and after, voxels (negative: outside).
    pub inside_before: f64,
    pub inside_after: f64,
    pub legs: usize,
    pub leg_voxels: usize,
    /// Pixels the legs add outside the pictures, both views.
    pub cost_px: f32,
    /// True when the centre of mass now lies `margin_voxels` inside.
    pub stands: bool,
}

/// The four corners of the column at (x, z) = `p`, voxels.
fn column_corners(p: DVec2) -> [DVec2; 4] {
    [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)].map(|d| p + DVec2::new(d.0, d.1))
}

/// The footprint's corners (columns solid within the band above the lowest layer) and the
/// centre of mass in (x, z), voxels; none for an empty design.
fn footprint(
    geom: &GridGeometry,
    solid: &[bool],
    band: usize,
    floor: Option<usize>,
) -> Option<(Vec<DVec2>, DVec2, usize)> {
    let design_lowest = (0..geom.len())
        .filter(|&i| solid[i])
        .map(|i| geom.coords(i)[1])
        .min()?;
    // On a floor only the floor's own layer touches it.
    let (lowest, band) = match floor {
        Some(f) => (f, 1),
        None => (design_lowest, band),
    };
    let (mut mass, mut moment) = (0.0f64, DVec2::ZERO);
    let mut corners = Vec::new();
    for (i, _) in solid.iter().enumerate().filter(|(_, &s)| s) {
        let [x, y, z] = geom.coords(i);
        let p = DVec2::new(x as f64, z as f64);
        mass += 1.0;
        moment += p;
        if y < lowest + band.max(1) {
            corners.extend(column_corners(p));
        }
    }
    Some((convex_hull(corners), moment / mass, lowest))
}

/// Adds legs to `occupancy` (occupancy 1) while the design tips and a leg helps (see the
/// module doc). The views are the design views at the nominal angle, each at its target's
/// size.
pub fn add_legs(
    geom: &GridGeometry,
    occupancy: &mut [f32],
    views: &[DesignView; 2],
    targets: [&Target; 2],
    set: &LegSettings,
) -> LegReport {
    add_legs_choosing(geom, occupancy, views, targets, set, choose_feet)
}

/// What one pass of [`add_legs`] chooses its feet from.
struct LegPass<'a> {
    geom: &'a GridGeometry,
    solid: &'a [bool],
    /// The footprint's hull (empty: the design touches its floor nowhere), the centre of
    /// mass and how far inside the hull it lies.
    hull: &'a [DVec2],
    com: DVec2,
    inside: f64,
    /// The layer where a leg's cross-section reaches the floor: routes enter no lower.
    foot_y: usize,
    /// How far the leg's cross-section reaches from its centre line, voxels.
    reach: i64,
    set: &'a LegSettings,
}

impl LegPass<'_> {
    /// The layer whose voxels are the candidate feet.
    fn foot_layer(&self) -> usize {
        self.foot_y.min(self.geom.n - 1)
    }

    /// Routes from the design down towards the floor, each step costed by `costs`, until
    /// `stop` (as [`Routes::search`]).
    fn routes(
        &self,
        costs: &StrutCosts,
        stop: impl FnMut(usize, [usize; 3], f32) -> bool,
    ) -> Routes {
        let (solid, geom) = (self.solid, self.geom);
        Routes::search(
            geom,
            (0..geom.len()).filter(|&i| solid[i]),
            |j, c| !solid[j] && inside_by(geom, c, self.reach) && c[1] >= self.foot_y,
            |j| costs.node(j),
            stop,
        )
        .0
    }
}

/// [`add_legs`] with the feet of each pass chosen by `choose` (the routes and the feet to
/// build legs to, several at once for a floating design; `None`: no foot helps).
fn add_legs_choosing(
    geom: &GridGeometry,
    occupancy: &mut [f32],
    views: &[DesignView; 2],
    targets: [&Target; 2],
    set: &LegSettings,
    choose: impl Fn(&LegPass, &StrutCosts) -> Option<(Routes, Vec<usize>)>,
) -> LegReport {
    let mut report = LegReport::default();
    let cross = ball(set.diameter_voxels);
    let r = reach(&cross);
    loop {
        let solid: Vec<bool> = occupancy.iter().map(|&o| o > set.level).collect();
        let Some((hull, com, lowest)) = footprint(geom, &solid, set.band_layers, set.floor) else {
            return report;
        };
        let inside = inside_distance(&hull, com);
        // Each pass that does not return adds a leg: the first pass is the one without.
        if report.legs == 0 {
            report.inside_before = inside;
        }
        report.inside_after = inside;
        report.stands = inside >= set.margin_voxels;
        if report.stands || report.legs >= set.max_legs {
            return report;
        }
        let labels: Vec<u32> = solid.iter().map(|&s| s as u32).collect();
        let cover = coverage(geom, &labels, 1, views, targets);
        let costs = StrutCosts::new(
            geom,
            &solid,
            views,
            targets,
            &cover.free,
            &cross,
            set.step_cost_px,
        );
        let pass = LegPass {
            geom,
            solid: &solid,
            hull: &hull,
            com,
            inside,
            foot_y: lowest + r as usize,
            reach: r,
            set,
        };
        let Some((routes, feet)) = choose(&pass, &costs) else {
            return report;
        };
        for (k, &foot) in feet.iter().enumerate() {
            // A pass's later legs see the earlier ones as part of the design.
            let grown: Vec<bool>;
            let now = if k == 0 {
                &solid
            } else {
                grown = occupancy.iter().map(|&o| o > set.level).collect();
                &grown
            };
            let leg = strut_voxels(geom, &cross, &routes.path(foot, |_| true), now);
            report.cost_px += strut_pixels(geom, &leg, views, targets, &cover.free);
            report.leg_voxels += build_strut(occupancy, &leg);
            report.legs += 1;
        }
    }
}

/// The feet of one pass: for a design that touches the floor nowhere, up to three chosen
/// together ([`tripod`]: one leg at a time cannot be judged, any single foot leaves it
/// tipping); otherwise the one foot that stands the design for the least cost, else the one
/// that brings the centre of mass furthest inside per pixel of cost.
///
/// The search pops voxels by (cost, index) (`Routes::search`), so it stops as soon as it has
/// what the choice needs, which is what a scan of the whole floor layer would choose. For a
/// floating design, the first foot popped in each floor block is that block's cheapest, and
/// the first [`CANDIDATES`] blocks so found are the cheapest blocks. For a touching one, the
/// first foot popped that stands the design is the cheapest standing foot (ties to the lower
/// index, as a scan in index order); when no column could stand it, the best gain per cost
/// so far wins once no costlier foot could beat it, even with the largest gain of any
/// column.
fn choose_feet(pass: &LegPass, costs: &StrutCosts) -> Option<(Routes, Vec<usize>)> {
    let (geom, solid, set) = (pass.geom, pass.solid, pass.set);
    let (inside, n, foot_layer) = (pass.inside, geom.n, pass.foot_layer());
    let floating = pass.hull.is_empty();
    let blocks = FloorBlocks::new(n);
    let mut block_seen = vec![false; blocks.count()];
    let mut candidates: Vec<usize> = Vec::new();
    // Per floor column (x + n z): how far inside the centre of mass would lie with a foot
    // there (NaN where the floor voxel is solid or the design floats).
    let mut with_foot = vec![f64::NAN; if floating { 0 } else { n * n }];
    let (mut can_stand, mut largest_gain) = (false, 0.0f64);
    for z in 0..if floating { 0 } else { n } {
        for x in 0..n {
            if solid[geom.index(x, foot_layer, z)] {
                continue;
            }
            let now = inside_with_column(pass.hull, pass.com, [x, foot_layer, z]);
            with_foot[x + n * z] = now;
            if now > inside + 1e-9 {
                can_stand |= now >= set.margin_voxels;
                largest_gain = largest_gain.max(now - inside);
            }
        }
    }
    // (stands, score, foot): standing by least cost, else by gain per cost.
    let mut best: Option<(bool, f64, usize)> = None;
    let routes = pass.routes(costs, |i, c, d| {
        if c[1] != foot_layer || solid[i] {
            return false;
        }
        if floating {
            let b = blocks.block(c[0], c[2]);
            if !block_seen[b] {
                block_seen[b] = true;
                candidates.push(i);
            }
            return candidates.len() >= CANDIDATES;
        }
        let now = with_foot[c[0] + n * c[2]];
        let cost = f64::from(d).max(1e-6);
        if now > inside + 1e-9 {
            if now >= set.margin_voxels {
                best = Some((true, -cost, i));
                return true;
            }
            let score = (now - inside) / cost;
            if best.is_none_or(|b| score > b.1 || (score == b.1 && i < b.2)) {
                best = Some((false, score, i));
            }
        }
        !can_stand && best.is_some_and(|b| b.1 > largest_gain / cost)
    });
    let feet = if floating {
        let cands = candidates
            .iter()
            .map(|&i| {
                let [x, _, z] = geom.coords(i);
                (routes.dist[i], i, DVec2::new(x as f64, z as f64))
            })
            .collect();
        tripod(cands, pass.com, set)
    } else {
        best.map(|b| vec![b.2]).unwrap_or_default()
    };
    (!feet.is_empty()).then_some((routes, feet))
}

/// How far inside the hull of `hull`'s points and the column at (x, z) of `c` the centre of
/// mass `com` lies, voxels.
fn inside_with_column(hull: &[DVec2], com: DVec2, c: [usize; 3]) -> f64 {
    let mut pts = hull.to_vec();
    pts.extend(column_corners(DVec2::new(c[0] as f64, c[2] as f64)));
    inside_distance(&convex_hull(pts), com)
}

/// Candidate feet of a floating design, at most this many floor blocks.
const CANDIDATES: usize = 40;

/// The floor's square blocks of n/32 voxels (at least 2), so candidate feet spread over it.
struct FloorBlocks {
    side: usize,
    per_row: usize,
}

impl FloorBlocks {
    fn new(n: usize) -> Self {
        let side = (n / 32).max(2);
        FloorBlocks {
            side,
            per_row: n.div_ceil(side),
        }
    }

    fn count(&self) -> usize {
        self.per_row * self.per_row
    }

    fn block(&self, x: usize, z: usize) -> usize {
        (z / self.side) * self.per_row + x / self.side
    }
}

/// Feet for a design that touches its floor nowhere: the cheapest set of up to
/// `set.max_legs` (at most three) of the candidate feet (cost, voxel, column), whose
/// columns' hull holds the centre of mass `com` `set.margin_voxels` inside; else the set
/// that holds it furthest inside. The candidates are the cheapest foot of each block of the
/// floor (so they spread over it), the [`CANDIDATES`] cheapest blocks; every set of them is
/// tried (9,880 triples).
fn tripod(mut cands: Vec<(f32, usize, DVec2)>, com: DVec2, set: &LegSettings) -> Vec<usize> {
    cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    cands.truncate(CANDIDATES);
    let hold = |feet: &[&(f32, usize, DVec2)]| {
        let pts: Vec<DVec2> = feet.iter().flat_map(|f| column_corners(f.2)).collect();
        inside_distance(&convex_hull(pts), com)
    };
    // (stands, score, feet): standing sets by least cost, else by how far inside.
    let mut best: Option<(bool, f64, Vec<usize>)> = None;
    let mut consider = |feet: &[&(f32, usize, DVec2)]| {
        let inside = hold(feet);
        let stands = inside >= set.margin_voxels;
        let cost: f64 = feet.iter().map(|f| f64::from(f.0)).sum();
        let score = if stands { -cost } else { inside };
        let better = match &best {
            None => true,
            Some((s, b, _)) => (stands && !s) || (stands == *s && score > *b),
        };
        if better {
            best = Some((stands, score, feet.iter().map(|f| f.1).collect()));
        }
    };
    let k = cands.len();
    let legs = set.max_legs.min(3);
    for a in 0..k {
        if legs >= 1 {
            consider(&[&cands[a]]);
        }
        for b in a + 1..k {
            if legs >= 2 {
                consider(&[&cands[a], &cands[b]]);
            }
            if legs >= 3 {
                for c in b + 1..k {
                    consider(&[&cands[a], &cands[b], &cands[c]]);
                }
            }
        }
    }
    best.map(|b| b.2).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::super::join::tests::{boxes, occupancy, setup, target_of};
    use super::*;

    const SET: LegSettings = LegSettings {
        level: 0.5,
        band_layers: 1,
        margin_voxels: 1.0,
        diameter_voxels: 2.0,
        step_cost_px: 0.05,
        max_legs: 3,
        floor: None,
    };

    #[test]
    fn a_design_on_one_low_corner_gets_a_leg_and_stands() {
        let (g, views) = setup();
        // A block held up by a thin post at one end: it touches the lowest layer only there.
        let body = ([4, 12, 8], [19, 17, 15]);
        let post = ([4, 4, 8], [5, 11, 9]);
        let design = boxes(&g, &[body, post]);
        let t = [0, 1].map(|v| target_of(&g, &design, &views, v));
        let mut occ = occupancy(&design);
        let before = occ.clone();
        let r = add_legs(&g, &mut occ, &views, [&t[0], &t[1]], &SET);
        assert!(r.inside_before < 0.0, "{r:?}");
        assert!(r.legs >= 1 && r.stands && r.inside_after >= 1.0, "{r:?}");
        // Only empty voxels were filled, down to the lowest layer and no lower.
        let mut lowest_leg = usize::MAX;
        for (i, (&a, &b)) in occ.iter().zip(&before).enumerate() {
            if a != b {
                assert_eq!((b, a), (0.0, 1.0));
                lowest_leg = lowest_leg.min(g.coords(i)[1]);
            }
        }
        assert_eq!(lowest_leg, 4);
        // Standing now, nothing more is added.
        let again = add_legs(&g, &mut occ, &views, [&t[0], &t[1]], &SET);
        assert_eq!((again.legs, again.stands), (0, true));
    }

    #[test]
    fn a_design_floating_above_the_table_gets_legs_down_to_it_and_stands() {
        let (g, views) = setup();
        // A slab whose lowest layer is 6 above the floor (layer 0).
        let design = boxes(&g, &[([5, 6, 5], [18, 10, 18])]);
        let t = [0, 1].map(|v| target_of(&g, &design, &views, v));
        let mut occ = occupancy(&design);
        let before = occ.clone();
        let set = LegSettings {
            floor: Some(0),
            ..SET
        };
        let r = add_legs(&g, &mut occ, &views, [&t[0], &t[1]], &set);
        assert!(r.inside_before == f64::NEG_INFINITY, "{r:?}");
        assert!(r.legs >= 2 && r.legs <= 3, "{r:?}");
        assert!(r.stands && r.inside_after >= 1.0, "{r:?}");
        // Legs only fill empty voxels, reach the floor, and stay under the slab.
        let mut lowest_leg = usize::MAX;
        for (i, (&a, &b)) in occ.iter().zip(&before).enumerate() {
            if a != b {
                assert_eq!((b, a), (0.0, 1.0));
                let [x, y, z] = g.coords(i);
                lowest_leg = lowest_leg.min(y);
                assert!(
                    (3..=20).contains(&x) && (3..=20).contains(&z),
                    "{x} {y} {z}"
                );
            }
        }
        assert_eq!(lowest_leg, 0);
        // Standing on its legs now: nothing more is added.
        let again = add_legs(&g, &mut occ, &views, [&t[0], &t[1]], &set);
        assert_eq!((again.legs, again.stands), (0, true), "{again:?}");
    }

    #[test]
    fn a_design_that_stands_gets_no_leg() {
        let (g, views) = setup();
        let design = boxes(&g, &[([6, 4, 6], [17, 12, 17])]);
        let t = [0, 1].map(|v| target_of(&g, &design, &views, v));
        let mut occ = occupancy(&design);
        let r = add_legs(&g, &mut occ, &views, [&t[0], &t[1]], &SET);
        assert_eq!((r.legs, r.leg_voxels, r.stands), (0, 0, true), "{r:?}");
        assert!(r.inside_before > 4.0);
    }

    /// The feet as they were chosen before the search stopped early: the whole search, then
    /// a scan of the floor layer (and, floating, of its blocks), in index order.
    fn choose_by_full_scan(pass: &LegPass, costs: &StrutCosts) -> Option<(Routes, Vec<usize>)> {
        let (geom, solid, set) = (pass.geom, pass.solid, pass.set);
        let (n, y, inside) = (geom.n, pass.foot_layer(), pass.inside);
        let routes = pass.routes(costs, |_, _, _| false);
        let reached = |i: usize| routes.dist[i].is_finite() && !solid[i];
        let feet = if pass.hull.is_empty() {
            let blocks = FloorBlocks::new(n);
            let mut cheapest: Vec<Option<(f32, usize, DVec2)>> = vec![None; blocks.count()];
            for z in 0..n {
                for x in 0..n {
                    let i = geom.index(x, y, z);
                    let b = blocks.block(x, z);
                    if reached(i) && cheapest[b].is_none_or(|c| routes.dist[i] < c.0) {
                        cheapest[b] = Some((routes.dist[i], i, DVec2::new(x as f64, z as f64)));
                    }
                }
            }
            tripod(cheapest.into_iter().flatten().collect(), pass.com, set)
        } else {
            let mut best: Option<(bool, f64, usize)> = None;
            for z in 0..n {
                for x in 0..n {
                    let i = geom.index(x, y, z);
                    if !reached(i) {
                        continue;
                    }
                    let now = inside_with_column(pass.hull, pass.com, [x, y, z]);
                    if now <= inside + 1e-9 {
                        continue;
                    }
                    let stands = now >= set.margin_voxels;
                    let cost = f64::from(routes.dist[i]).max(1e-6);
                    let score = if stands { -cost } else { (now - inside) / cost };
                    let better = match best {
                        None => true,
                        Some((s, b, _)) => (stands && !s) || (stands == s && score > b),
                    };
                    if better {
                        best = Some((stands, score, i));
                    }
                }
            }
            best.map(|b| vec![b.2]).unwrap_or_default()
        };
        (!feet.is_empty()).then_some((routes, feet))
    }

    #[test]
    fn the_search_that_stops_early_chooses_the_legs_a_full_scan_chooses() {
        let (g, views) = setup();
        // Designs on one post (touching), a floating slab, an L of two arms on one post and
        // a slab with a notch hanging over one side; the margins from easy to unreachable,
        // so that standing feet, gain-per-cost feet and tripods are all chosen.
        let designs = [
            vec![([4, 12, 8], [19, 17, 15]), ([4, 4, 8], [5, 11, 9])],
            vec![([5, 6, 5], [18, 10, 18])],
            vec![
                ([3, 10, 3], [20, 13, 6]),
                ([3, 10, 3], [6, 13, 20]),
                ([18, 4, 4], [19, 9, 5]),
            ],
            vec![([2, 8, 6], [21, 12, 12]), ([10, 5, 9], [11, 7, 10])],
        ];
        let mut chosen = 0;
        for (d, parts) in designs.iter().enumerate() {
            let design = boxes(&g, parts);
            let t = [0, 1].map(|v| target_of(&g, &design, &views, v));
            for floor in [None, Some(0)] {
                for margin in [1.0, 3.0, 6.0, 40.0] {
                    for max_legs in [1, 3] {
                        let set = LegSettings {
                            floor,
                            margin_voxels: margin,
                            max_legs,
                            ..SET
                        };
                        let mut fast = occupancy(&design);
                        let mut full = fast.clone();
                        let a = add_legs(&g, &mut fast, &views, [&t[0], &t[1]], &set);
                        let b = add_legs_choosing(
                            &g,
                            &mut full,
                            &views,
                            [&t[0], &t[1]],
                            &set,
                            choose_by_full_scan,
                        );
                        assert_eq!(a, b, "design {d}, floor {floor:?}, margin {margin}");
                        assert!(fast == full, "design {d}, floor {floor:?}, margin {margin}");
                        chosen += a.legs;
                    }
                }
            }
        }
        assert!(chosen > 20, "{chosen} legs in all: the cases must add legs");
    }
}
