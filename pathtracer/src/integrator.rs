//! The integrator (Mitsuba 3's `path`, pbrt-v4's `PathIntegrator`): unidirectional path
//! tracing with next-event estimation at diffuse vertices, multiple importance sampling with
//! the power heuristic between light and BSDF sampling, and Russian roulette.
//!
//! `max_depth` has exactly Mitsuba 3's meaning: the longest path in segments, the camera ray
//! counting as the first. 1 shows only directly visible emitters, 2 adds direct lighting,
//! 8 allows at most 7 scattering events. Russian roulette starts once `rr_depth` segments
//! have been traced (Mitsuba's default 5), continuing with probability
//! `min(max(throughput), 0.95)`.
//!
//! Rays leave a surface from a point pushed off it along the geometric normal by Mitsuba's
//! `RayEpsilon` · (1 + max |p|), and shadow rays stop `ShadowEpsilon` of their length short
//! of the light ([`crate::world::RAY_EPSILON`]): with other offsets, paths leaving the creases
//! of fine meshes differ from Mitsuba's by more than noise.
//!
//! The constant environment is reached only by BSDF sampling (it is not sampled by
//! next-event estimation), so it needs no MIS weight.

use crate::material::{lambert_f, sample_cosine_hemisphere, Bsdf, Frame};
use crate::sampler::PixelSampler;
use crate::shape::DiskPart;
use crate::world::{Surface, World};
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// Path parameters (copied from the render settings).
#[derive(Debug, Clone, Copy)]
pub struct PathParams {
    pub max_depth: u32,
    pub rr_depth: u32,
    /// Upper bound on the continuation probability of Russian roulette.
    pub rr_max_probability: f32,
}

/// One camera sample's radiance and the geometric facts the AOVs need.
#[derive(Debug, Clone, Copy, Default)]
pub struct PathSample {
    pub radiance: Vec3,
    /// The camera ray first hit the object.
    pub tag_direct: bool,
    /// The camera ray first hit the mirror's reflecting side and the reflected ray first hit
    /// the object.
    pub tag_mirror: bool,
    /// Stored sRGB colour of the object where the tagged ray hit it.
    pub albedo: [f32; 3],
    /// Distance to the first hit, if any.
    pub depth: Option<f32>,
    /// Geometric normal at the first hit, facing the camera.
    pub normal: Vec3,
}

/// Counts the rays a path casts, by kind ([`NoCount`] in renders: monomorphised away;
/// [`crate::stats::RayCounts`] for the benchmark's rays per second).
pub trait RayCounter {
    /// A camera ray (the path's first segment).
    fn camera(&mut self);
    /// A ray continuing the path after a scattering event (or the mirror tag's reflected ray).
    fn bounce(&mut self);
    /// A next-event-estimation shadow ray.
    fn shadow(&mut self);
}

/// The counter of ordinary renders: counts nothing.
pub struct NoCount;

impl RayCounter for NoCount {
    #[inline(always)]
    fn camera(&mut self) {}
    #[inline(always)]
    fn bounce(&mut self) {}
    #[inline(always)]
    fn shadow(&mut self) {}
}

#[inline]
fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 == 0.0 {
        0.0
    } else {
        a2 / (a2 + b2)
    }
}

/// Traces one path from the camera ray `origin + t·dir` (unit `dir`).
#[inline(always)]
pub fn trace_path(
    world: &World,
    origin: Vec3,
    dir: Vec3,
    sampler: &mut PixelSampler,
    params: &PathParams,
) -> PathSample {
    trace_path_counted(world, origin, dir, sampler, params, &mut NoCount)
}

/// [`trace_path`], counting its rays in `counter`. Inlined into its callers, so that the
/// whole path, traversal included, is compiled with their target features
/// (`crate::render`'s AVX2 tile functions).
#[inline(always)]
pub fn trace_path_counted<C: RayCounter>(
    world: &World,
    origin: Vec3,
    dir: Vec3,
    sampler: &mut PixelSampler,
    params: &PathParams,
    counter: &mut C,
) -> PathSample {
    let mut out = PathSample::default();
    let mut radiance = Vec3::ZERO;
    let mut throughput = Vec3::ONE;
    let mut ray_o = origin;
    let mut ray_d = dir;
    // Solid-angle pdf of the BSDF sample that produced the current ray, and whether it was a
    // delta lobe (then an emitter it hits gets full weight).
    let mut prev_pdf = 0.0f32;
    let mut prev_delta = true;
    counter.camera();
    let mut hit = world.intersect(ray_o, ray_d, f32::INFINITY);
    let mut first_mirror = false;
    let mut depth = 0u32;
    loop {
        let Some(h) = hit else {
            if let Some(env) = world.lights.environment {
                radiance += throughput * env;
            }
            break;
        };
        if depth == 0 {
            out.depth = Some(h.t);
            out.normal = if h.ng.dot(ray_d) > 0.0 { -h.ng } else { h.ng };
            match h.surface {
                Surface::Object { triangle, b } => {
                    out.tag_direct = true;
                    out.albedo = world.object_srgb(triangle, b);
                }
                Surface::Mirror(DiskPart::Front) => first_mirror = true,
                _ => {}
            }
        }
        let shading = world.shading(&h);
        let cos_out = -ray_d.dot(h.ng);
        // Emission: one-sided, on the light's normal side.
        if let Some(li) = shading.light {
            if cos_out > 0.0 {
                let weight = if prev_delta {
                    1.0
                } else {
                    power_heuristic(prev_pdf, world.lights.pdf(li, h.t, cos_out))
                };
                radiance += throughput * world.lights.lights[li].radiance * weight;
            }
        }
        if depth + 1 >= params.max_depth {
            if depth == 0 && first_mirror {
                // The path ends here but the mirror tag still needs the reflected ray.
                let d = ray_d - 2.0 * ray_d.dot(h.ng) * h.ng;
                counter.bounce();
                if let Some(h2) =
                    world.intersect(world.spawn_origin(h.p, h.ng, d), d, f32::INFINITY)
                {
                    if let Surface::Object { triangle, b } = h2.surface {
                        out.tag_mirror = true;
                        out.albedo = world.object_srgb(triangle, b);
                    }
                }
            }
            break;
        }
        // Shading normal: the geometric normal on the side the ray arrived from.
        let n = if cos_out >= 0.0 { h.ng } else { -h.ng };
        let wo = -ray_d;
        let new_dir;
        match shading.bsdf {
            Bsdf::Diffuse(albedo) => {
                if albedo == Vec3::ZERO {
                    break;
                }
                // Next-event estimation, weighted against BSDF sampling of the same light.
                let u_pick = sampler.next_1d();
                let u_light = sampler.next_2d();
                if let Some((_, ls)) = world.lights.sample(h.p, u_pick, u_light) {
                    let cos_s = n.dot(ls.dir);
                    if cos_s > 0.0 {
                        // Mitsuba's shadow ray: from the offset origin to the light point,
                        // stopping just short of it so its own rectangle does not block.
                        let (o, d, tmax) = world.shadow_ray(h.p, h.ng, ls.point);
                        let visible = tmax > 0.0 && {
                            counter.shadow();
                            !world.occluded(o, d, tmax)
                        };
                        if visible {
                            let bsdf_pdf = cos_s * FRAC_1_PI;
                            let w = power_heuristic(ls.pdf, bsdf_pdf);
                            radiance +=
                                throughput * lambert_f(albedo) * ls.radiance * (cos_s * w / ls.pdf);
                        }
                    }
                }
                let local = sample_cosine_hemisphere(sampler.next_2d());
                // Unit to within a few ulp (an orthonormal frame turning a unit vector,
                // `sample_cosine_hemisphere`), which every ray test takes as unit; a
                // `normalize` here (a square root and a division on the chain to the next
                // traversal) cost 3–4% of a direct view's time.
                new_dir = Frame::new(n).to_world(local);
                prev_pdf = local.z * FRAC_1_PI;
                prev_delta = false;
                if prev_pdf <= 0.0 {
                    break;
                }
                // f·cos/pdf = albedo for cosine sampling.
                throughput *= albedo;
            }
            Bsdf::Conductor { reflectance, eta_k } => {
                let cos_i = wo.dot(n);
                new_dir = (2.0 * cos_i * n - wo).normalize();
                throughput *= Bsdf::conductor_weight(reflectance, eta_k, cos_i);
                prev_delta = true;
            }
        }
        if throughput == Vec3::ZERO {
            break;
        }
        ray_o = world.spawn_origin(h.p, h.ng, new_dir);
        ray_d = new_dir;
        counter.bounce();
        hit = world.intersect(ray_o, ray_d, f32::INFINITY);
        depth += 1;
        if depth == 1 && first_mirror {
            if let Some(Surface::Object { triangle, b }) = hit.map(|h| h.surface) {
                out.tag_mirror = true;
                out.albedo = world.object_srgb(triangle, b);
            }
        }
        if depth >= params.rr_depth {
            let q = throughput.max_element().min(params.rr_max_probability);
            if sampler.next_1d() >= q {
                break;
            }
            throughput /= q;
        }
    }
    out.radiance = radiance;
    out
}
