//! The renderable scene (pbrt-v4 `Primitive` aggregate): the object mesh in its BVH, the
//! mirror disk, the room, table and light rectangles, with their materials and the lights.

use crate::bvh::MeshAccel;
use crate::huge::HugeSlice;
use crate::light::{LightSet, RectLight};
use crate::material::{Bsdf, MirrorCoating};
use crate::rect_pack::PlanePacks;
use crate::shape::{recip, AaBox, DiskPart, MirrorDisk, Rect, WatertightRay};
use glam::{Vec3, Vec3A};
use scenes::srgb_to_linear;
use scenes::{Scene, TriangleMesh};

/// Mitsuba 3's `math::RayEpsilon` (1500 · 2⁻²⁴): rays spawned at a surface point `p` start
/// `RAY_EPSILON · (1 + max |p_i|)` off it along the geometric normal (`offset_p`). Measured in
/// Mitsuba 3.9.1 (`mi.math.RayEpsilon`, `SurfaceInteraction3f.spawn_ray`). The cross-check
/// depends on it: with a 1e-5 offset, rays leaving the creases of a designed mesh saw
/// geometry that Mitsuba's rays skip, 0.25% in red and 30 of 256 tiles off by > 4σ.
pub const RAY_EPSILON: f32 = 1500.0 * (f32::EPSILON * 0.5);

/// Mitsuba 3's `math::ShadowEpsilon` (10 · `RAY_EPSILON`): a shadow ray towards a point stops
/// this fraction of the distance short of it (`spawn_ray_to`).
pub const SHADOW_EPSILON: f32 = 10.0 * RAY_EPSILON;

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// The object: triangle index in the mesh BVH's leaf order and barycentric weights.
    Object {
        triangle: u32,
        b: [f32; 3],
    },
    Mirror(DiskPart),
    /// Face `0..6` (−x, +x, −y, +y, −z, +z) of the room, seen from inside.
    Room(u8),
    /// Face of the table's slab.
    Table(u8),
    /// Light `i`'s rectangle.
    Light(u16),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub p: Vec3,
    /// Unit geometric normal as the shape defines it (not flipped towards the ray).
    pub ng: Vec3,
    pub surface: Surface,
}

/// Everything a path needs to know at a hit.
#[derive(Debug, Clone, Copy)]
pub struct Shading {
    pub bsdf: Bsdf,
    /// The light this surface is, if any.
    pub light: Option<usize>,
}

/// Parameters of the world that are not in the scene file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldOptions {
    pub mirror_coating: MirrorCoating,
    /// sRGB colour of a mesh without vertex colours.
    pub default_object_colour: [f32; 3],
    /// Spawned rays start this far (relative to 1 + the largest coordinate) off the surface
    /// (Mitsuba: [`RAY_EPSILON`]).
    pub ray_offset: f32,
}

/// What a hit needs of a mesh triangle, in the BVH's leaf order (the order of
/// [`crate::bvh::MeshHit::triangle`]): one read per hit instead of the input index, the
/// corners' indices and the face normal from three arrays in input order (cache misses).
#[derive(Debug, Clone, Copy)]
struct HitTriangle {
    /// Unit geometric normal, zero for a degenerate triangle.
    normal: Vec3,
    vertices: [u32; 3],
}

pub struct World {
    accel: MeshAccel,
    /// Indexed by the BVH's leaf order; on huge pages, as the BVH ([`crate::huge`]).
    hit_triangles: HugeSlice<HitTriangle>,
    /// Per-vertex colours, sRGB as stored and linear for shading.
    srgb: Vec<[f32; 3]>,
    linear: Vec<Vec3>,
    /// Bounds of the mesh, to skip its BVH for rays that pass it by.
    mesh_box: AaBox,
    room: Option<(AaBox, [Vec3; 6])>,
    table: Option<(AaBox, Vec3)>,
    light_rects: Vec<Rect>,
    /// The same rectangles and the mirror disk, four per SIMD pass.
    plane_packs: PlanePacks,
    disk: MirrorDisk,
    mirror_reflectance: Vec3,
    mirror_eta_k: Option<(Vec3, Vec3)>,
    mirror_back: Vec3,
    frame_colour: Vec3,
    pub lights: LightSet,
    ray_offset: f32,
    /// The mesh's, the table's and the mirror's bounds lie strictly inside the room, by a
    /// margin far above rounding ([`World::intersect`] skips the room's exit after their hits).
    interior_in_room: bool,
}

fn v3(c: [f32; 3]) -> Vec3 {
    Vec3::from_array(c)
}

impl World {
    /// Builds the world. The mesh must be valid ([`TriangleMesh::validate`]).
    pub fn new(scene: &Scene, mesh: &TriangleMesh, options: &WorldOptions) -> World {
        let accel = MeshAccel::new(mesh);
        let hit_triangles: Vec<HitTriangle> = accel
            .leaf_order()
            .iter()
            .map(|&i| HitTriangle {
                normal: mesh.face_normal(i as usize).normalize_or_zero(),
                vertices: mesh.triangles[i as usize],
            })
            .collect();
        let srgb = match &mesh.colours {
            Some(c) => c.iter().map(|c| c.map(|x| x.clamp(0.0, 1.0))).collect(),
            None => vec![options.default_object_colour; mesh.vertex_count()],
        };
        let linear = srgb
            .iter()
            .map(|c: &[f32; 3]| v3(c.map(srgb_to_linear)))
            .collect();

        let room = scene.room.as_ref().map(|r| {
            let albedo = std::array::from_fn(|f| {
                v3(match f {
                    2 => r.floor_colour,
                    3 => r.ceiling_colour,
                    _ => r.wall_colour,
                })
            });
            (
                AaBox {
                    min: r.min,
                    max: r.max,
                },
                albedo,
            )
        });
        let table = scene.table.as_ref().map(|t| {
            let half = Vec3::new(0.5 * t.size[0], 0.0, 0.5 * t.size[1]);
            let min = t.top_center - half - Vec3::new(0.0, t.thickness, 0.0);
            (
                AaBox {
                    min,
                    max: t.top_center + half,
                },
                v3(t.colour),
            )
        });
        let mut lights = Vec::new();
        let mut light_rects = Vec::new();
        for l in &scene.lights {
            let rect = Rect::from_corners(l.corners());
            light_rects.push(rect);
            lights.push(RectLight {
                rect,
                radiance: v3(l.radiance),
            });
        }
        let mesh_box = mesh.bounds().map_or(
            AaBox {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
            },
            |(min, max)| AaBox { min, max },
        );
        let m = &scene.mirror;
        let (frame_width, frame_colour) = m
            .frame
            .as_ref()
            .map_or((0.0, [0.0; 3]), |f| (f.width, f.colour));
        let disk = MirrorDisk {
            center: m.center,
            normal: m.normal.normalize(),
            radius: m.radius,
            outer_radius: m.radius + frame_width,
        };
        let interior_in_room = room.as_ref().is_some_and(|(r, _)| {
            let margin = 1e-4 * (r.max - r.min).max_element();
            let inside = |min: Vec3, max: Vec3| {
                min.cmpgt(r.min + margin).all() && max.cmplt(r.max - margin).all()
            };
            let disk_reach = Vec3::splat(disk.outer_radius);
            inside(mesh_box.min, mesh_box.max)
                && table.as_ref().is_none_or(|(t, _)| inside(t.min, t.max))
                && inside(disk.center - disk_reach, disk.center + disk_reach)
        });
        World {
            accel,
            hit_triangles: hit_triangles.into(),
            srgb,
            linear,
            mesh_box,
            room,
            table,
            plane_packs: PlanePacks::new(&light_rects, Some(&disk)),
            light_rects,
            disk,
            mirror_reflectance: v3(m.reflectance),
            mirror_eta_k: options.mirror_coating.eta_k(),
            mirror_back: v3(m.back_colour),
            frame_colour: v3(frame_colour),
            lights: LightSet::new(lights, scene.environment.as_ref().map(|e| v3(e.radiance))),
            ray_offset: options.ray_offset,
            interior_in_room,
        }
    }

    /// The closest hit along `origin + t·dir`, t in (0, tmax); `dir` must be unit length.
    #[inline(always)]
    pub fn intersect(&self, origin: Vec3, dir: Vec3, tmax: f32) -> Option<Hit> {
        let inv_dir = recip(dir);
        // The box tests run in SIMD lanes: convert once per ray.
        let (origin_a, inv_a) = (Vec3A::from(origin), Vec3A::from(inv_dir));
        let mut best_t = tmax;
        let mut surface = None;
        let mut mesh_p = Vec3::ZERO;
        if self.mesh_box.overlaps(origin_a, inv_a, 0.0, best_t) {
            let wray = WatertightRay::with_inv_dir(origin, dir, inv_dir);
            if let Some(h) =
                self.accel
                    .intersect_prefetching(&wray, 0.0, best_t, &self.hit_triangles)
            {
                best_t = h.t;
                mesh_p = h.p.into();
                surface = Some(Surface::Object {
                    triangle: h.triangle,
                    b: h.b,
                });
            }
        }
        // The mirror disk and the lights in one SIMD pass; each is applied where its scalar
        // test stood (the disk first, the lights last), so ties resolve as they did.
        let planes = self.plane_packs.closest(origin, dir, 0.0, best_t);
        if let Some(c) = planes.disk {
            best_t = c.t;
            surface = Some(Surface::Mirror(self.disk.part(c.r2, c.denom)));
        }
        if let Some((b, _)) = &self.table {
            if let Some((t, f)) = b.intersect(origin_a, inv_a, 0.0, best_t) {
                best_t = t;
                surface = Some(Surface::Table(f));
            }
        }
        if let Some((b, _)) = &self.room {
            // Nearly every ray starts inside the room: then only its exit is computed, and
            // not even that once the mesh, mirror or table is hit, when they all lie inside
            // the room (the exit of a convex room lies beyond every point inside it).
            let crossing = if b.contains_strictly(origin_a) {
                if surface.is_some() && self.interior_in_room {
                    None
                } else {
                    b.exit(origin_a, inv_a, 0.0, best_t)
                }
            } else {
                b.intersect(origin_a, inv_a, 0.0, best_t)
            };
            if let Some((t, f)) = crossing {
                best_t = t;
                surface = Some(Surface::Room(f));
            }
        }
        // The nearest light (the first of equal ones), if nearer than the hits so far: as
        // one `Rect::intersect` after another with a shrinking tmax.
        if let Some((i, t)) = planes.rect {
            if t < best_t {
                best_t = t;
                surface = Some(Surface::Light(i as u16));
            }
        }
        let surface = surface?;
        let t = best_t;
        let q = origin + t * dir;
        let (p, ng) = match surface {
            Surface::Object { triangle, .. } => {
                let n = self.hit_triangles[triangle as usize].normal;
                // A degenerate triangle has no normal: face the ray.
                (mesh_p, if n == Vec3::ZERO { -dir } else { n })
            }
            Surface::Mirror(_) => {
                let n = self.disk.normal;
                (q - (q - self.disk.center).dot(n) * n, n)
            }
            Surface::Room(f) | Surface::Table(f) => {
                let b = match surface {
                    Surface::Room(_) => &self.room.as_ref().expect("room hit").0,
                    _ => &self.table.as_ref().expect("table hit").0,
                };
                let mut p = q;
                p[(f / 2) as usize] = b.face_coordinate(f);
                (p, AaBox::face_normal(f))
            }
            Surface::Light(i) => {
                let r = &self.light_rects[i as usize];
                (q - (q - r.corner).dot(r.normal) * r.normal, r.normal)
            }
        };
        Some(Hit { t, p, ng, surface })
    }

    /// Whether anything blocks `origin + t·dir` for t in (0, tmax).
    #[inline(always)]
    pub fn occluded(&self, origin: Vec3, dir: Vec3, tmax: f32) -> bool {
        let inv_dir = recip(dir);
        // The box tests run in SIMD lanes: convert once per ray.
        let (origin_a, inv_a) = (Vec3A::from(origin), Vec3A::from(inv_dir));
        // The mirror disk and the lights, in one SIMD pass.
        if self.plane_packs.any_hit(origin, dir, 0.0, tmax) {
            return true;
        }
        if let Some((b, _)) = &self.table {
            if b.intersect(origin_a, inv_a, 0.0, tmax).is_some() {
                return true;
            }
        }
        if let Some((b, _)) = &self.room {
            // A segment between two points inside the room (a box, convex) cannot cross its
            // walls: shadow rays from a surface in the room to a light in it skip the test.
            let inside = b.contains_strictly(origin_a)
                && b.contains_strictly(origin_a + tmax * Vec3A::from(dir));
            if !inside && b.intersect(origin_a, inv_a, 0.0, tmax).is_some() {
                return true;
            }
        }
        self.mesh_box.overlaps(origin_a, inv_a, 0.0, tmax)
            && self.accel.occluded(
                &WatertightRay::with_inv_dir(origin, dir, inv_dir),
                0.0,
                tmax,
            )
    }

    /// The material at a hit. Inlined into the tile functions with the rest of the path (it
    /// was their one out-of-line call per hit: 1.2% of the direct view's instructions).
    #[inline(always)]
    pub fn shading(&self, hit: &Hit) -> Shading {
        match hit.surface {
            Surface::Object { triangle, b } => {
                let [i0, i1, i2] = self.hit_triangles[triangle as usize].vertices;
                let c = b[0] * self.linear[i0 as usize]
                    + b[1] * self.linear[i1 as usize]
                    + b[2] * self.linear[i2 as usize];
                Shading {
                    bsdf: Bsdf::Diffuse(c),
                    light: None,
                }
            }
            Surface::Mirror(DiskPart::Front) => Shading {
                bsdf: Bsdf::Conductor {
                    reflectance: self.mirror_reflectance,
                    eta_k: self.mirror_eta_k,
                },
                light: None,
            },
            Surface::Mirror(DiskPart::Back) => Shading {
                bsdf: Bsdf::Diffuse(self.mirror_back),
                light: None,
            },
            Surface::Mirror(DiskPart::Frame) => Shading {
                bsdf: Bsdf::Diffuse(self.frame_colour),
                light: None,
            },
            Surface::Room(f) => Shading {
                bsdf: Bsdf::Diffuse(self.room.as_ref().map_or(Vec3::ZERO, |r| r.1[f as usize])),
                light: None,
            },
            Surface::Table(_) => Shading {
                bsdf: Bsdf::Diffuse(self.table.as_ref().map_or(Vec3::ZERO, |t| t.1)),
                light: None,
            },
            // Emitters reflect nothing: their surface is black.
            Surface::Light(i) => Shading {
                bsdf: Bsdf::Diffuse(Vec3::ZERO),
                light: Some(i as usize),
            },
        }
    }

    /// The object's stored (sRGB) colour at a hit on it.
    #[inline]
    pub fn object_srgb(&self, triangle: u32, b: [f32; 3]) -> [f32; 3] {
        let [i0, i1, i2] = self.hit_triangles[triangle as usize].vertices;
        let (c0, c1, c2) = (
            self.srgb[i0 as usize],
            self.srgb[i1 as usize],
            self.srgb[i2 as usize],
        );
        std::array::from_fn(|k| b[0] * c0[k] + b[1] * c1[k] + b[2] * c2[k])
    }

    /// Origin for a ray leaving `p` towards `dir`: pushed off the surface on `dir`'s side, by
    /// an amount that grows with the coordinates' magnitude (their floating-point error).
    #[inline]
    pub fn spawn_origin(&self, p: Vec3, ng: Vec3, dir: Vec3) -> Vec3 {
        let eps = self.ray_offset * (1.0 + p.abs().max_element());
        if dir.dot(ng) >= 0.0 {
            p + eps * ng
        } else {
            p - eps * ng
        }
    }

    /// The shadow ray from `p` (geometric normal `ng`) to `target`, as Mitsuba 3's
    /// `spawn_ray_to`: origin pushed off the surface towards the target, unit direction from
    /// that origin, and the distance to stop at, [`SHADOW_EPSILON`] of it short of the target
    /// (so the target's own surface does not block).
    #[inline]
    pub fn shadow_ray(&self, p: Vec3, ng: Vec3, target: Vec3) -> (Vec3, Vec3, f32) {
        let o = self.spawn_origin(p, ng, target - p);
        let d = target - o;
        let dist = d.length();
        (o, d / dist, dist * (1.0 - SHADOW_EPSILON))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::PixelSampler;
    use crate::settings::RenderSettings;

    /// A closed octahedron of 8 triangles with its corners `half` from `center` along the
    /// axes (winding does not matter to the tests here).
    fn octahedron(center: Vec3, half: f32) -> TriangleMesh {
        let positions = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]
            .map(|a| center + half * a)
            .to_vec();
        let triangles = (0..8u32)
            .map(|octant| [octant & 1, 2 + ((octant >> 1) & 1), 4 + (octant >> 2)])
            .collect();
        TriangleMesh {
            positions,
            colours: None,
            triangles,
        }
    }

    /// Skipping the room's exit after a hit on the mesh, mirror or table (the default scene's
    /// shapes all lie inside its room) gives the same hits as computing it, for rays from all
    /// over the room and rays aimed at those shapes.
    #[test]
    fn skipping_the_room_exit_changes_no_hit() {
        let text = include_str!("../../scenes/desk_mirror.toml");
        let scene = Scene::parse(text, std::path::Path::new("desk_mirror.toml")).unwrap();
        let mesh = octahedron(scene.object.center, 0.4 * scene.object.extent);
        let settings = RenderSettings::from_scene(&scene);
        let mut world = World::new(&scene, &mesh, &settings.world_options());
        assert!(world.interior_in_room);
        let room = world.room.expect("the default scene has a room").0;
        let targets = [
            scene.object.center,
            scene.mirror.center,
            Vec3::new(0.3, 0.75, 0.2),
        ];
        let mut rng = PixelSampler::new(11, 0, 0);
        let mut u3 = || Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d());
        let mut interior = 0;
        for k in 0..20_000 {
            let o = room.min + u3() * (room.max - room.min);
            let d = if k % 2 == 0 {
                (targets[k % 3] + 0.2 * (u3() - 0.5) - o).normalize()
            } else {
                (u3() - 0.5).normalize()
            };
            world.interior_in_room = true;
            let skipped = world.intersect(o, d, f32::INFINITY);
            world.interior_in_room = false;
            let full = world.intersect(o, d, f32::INFINITY);
            assert_eq!(skipped, full, "ray {k} from {o} along {d}");
            interior += matches!(
                full.map(|h| h.surface),
                Some(Surface::Object { .. } | Surface::Mirror(_) | Surface::Table(_))
            ) as usize;
        }
        assert!(interior > 4000, "too few interior hits to test: {interior}");
    }
}
