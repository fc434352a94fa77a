//! Speed benchmark (not a test): the default scene with its design volume filled by a
//! ~200k-triangle vertex-coloured test mesh, rendered at 256×256 and 64 spp, for 1 and 2
//! threads; prints samples per second (median of the repeats), by wall clock and by CPU time,
//! and rays per second beside them: the camera, bounce and shadow rays of the same paths,
//! counted in a separate untimed pass (`pathtracer::count_rays`, the same streams).
//!
//! Instructions per ray: run it under callgrind with one thread and divide the `render_view`
//! instruction count by the rays printed, e.g.
//! `valgrind --tool=callgrind --toggle-collect='*render_view*' target/release/examples/bench_render
//! --spp 2 --repeats 1 --threads 1` (the ray count pass is not collected).
//!
//! `cargo run --release -p pathtracer --example bench_render -- [--repeats N] [--spp N]
//! [--threads 1,2] [--mesh-n 224] [--mesh D/design.ply] [--view direct|mirror|hero]
//! [--max-depth D] [--scene scenes/desk_mirror.toml] [--out DIR]`
//! (`--mesh` renders a design, in scene coordinates as `mia mitsuba bench` takes it,
//! instead of the test sphere; `--view` picks the camera, direct by default; `--out` also writes the
//! view's EXR and PNG).

use glam::Vec3;
use pathtracer::{build_world, count_rays, render_world, RenderSettings};
use scenes::{sample_angles, Scene, TriangleMesh, ViewKind};
use std::path::PathBuf;
use std::time::Instant;

/// A bumpy, colour-striped sphere of `4·n·n` triangles inscribed in the design cube.
fn test_mesh(center: Vec3, radius: f32, n: usize) -> TriangleMesh {
    let (rows, cols) = (n, 2 * n);
    let mut positions = Vec::new();
    let mut colours = Vec::new();
    for i in 0..=rows {
        let theta = std::f32::consts::PI * i as f32 / rows as f32;
        for j in 0..cols {
            let phi = std::f32::consts::TAU * j as f32 / cols as f32;
            let bump = 1.0 + 0.04 * (7.0 * theta).sin() * (5.0 * phi).cos();
            let d = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            positions.push(center + radius * bump * d);
            colours.push([
                0.5 + 0.5 * (3.0 * phi).sin(),
                0.5 + 0.5 * (2.0 * theta).cos(),
                0.6,
            ]);
        }
    }
    let mut triangles = Vec::new();
    let idx = |i: usize, j: usize| (i * cols + j % cols) as u32;
    for i in 0..rows {
        for j in 0..cols {
            let (a, b, c, d) = (idx(i, j), idx(i, j + 1), idx(i + 1, j), idx(i + 1, j + 1));
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    TriangleMesh {
        positions,
        colours: Some(colours),
        triangles,
    }
}

/// CPU seconds (user + system) used by this process so far, from /proc (Linux; clock ticks
/// of 1/100 s), or `None` elsewhere. With a shared CPU, wall time overstates the cost.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn arg<T: std::str::FromStr>(args: &[String], name: &str, default: T) -> T {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|r| format!("{:.3}", r / 1e6))
        .collect::<Vec<_>>()
        .join(", ")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let repeats: usize = arg(&args, "--repeats", 3);
    let spp: u32 = arg(&args, "--spp", 64);
    let n: usize = arg(&args, "--mesh-n", 224);
    let threads: String = arg(&args, "--threads", "1,2".to_string());
    let scene_path: PathBuf = arg(
        &args,
        "--scene",
        PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenes/desk_mirror.toml"
        )),
    );
    let out: Option<PathBuf> = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from);
    let scene = Scene::load(&scene_path).unwrap_or_else(|e| panic!("{e}"));
    let mesh_path: Option<PathBuf> = args
        .iter()
        .position(|a| a == "--mesh")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from);
    let view = match arg(&args, "--view", "direct".to_string()).as_str() {
        "mirror" => ViewKind::Mirror,
        "hero" => ViewKind::Hero,
        _ => ViewKind::Direct,
    };
    let mesh = match &mesh_path {
        Some(p) => scenes::read_mesh(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
        // 4·224² ≈ 200k triangles; the bumps reach 4% beyond the radius, so 0.48·extent
        // stays in.
        None => test_mesh(scene.object.center, 0.48 * scene.object.extent / 1.04, n),
    };
    let settings = RenderSettings {
        spp,
        max_depth: arg(
            &args,
            "--max-depth",
            RenderSettings::from_scene(&scene).max_depth,
        ),
        size: Some([256, 256]),
        ..RenderSettings::from_scene(&scene)
    };
    let angle = sample_angles(&scene.viewer, 1, 0)[0];
    let camera = settings.camera(&scene, view, &angle);
    let t = Instant::now();
    let world = build_world(&scene, &mesh, &settings);
    println!(
        "scene {}, mesh {} triangles, BVH build {:.2} s, {}x{} at {} spp, max_depth {}, {} repeats",
        scene_path.display(),
        mesh.triangle_count(),
        t.elapsed().as_secs_f64(),
        camera.width,
        camera.height,
        spp,
        settings.max_depth,
        repeats
    );
    let samples = camera.width as f64 * camera.height as f64 * spp as f64;
    let rays = count_rays(&world, &camera, &settings, 0);
    let per_sample = |n: u64| n as f64 / samples;
    println!(
        "rays per sample: {:.3} ({} rays: camera {:.3}, bounce {:.3}, shadow {:.3} per sample)",
        per_sample(rays.total()),
        rays.total(),
        per_sample(rays.camera),
        per_sample(rays.bounce),
        per_sample(rays.shadow)
    );
    let rays_per_sample = per_sample(rays.total());
    for n in threads
        .split(',')
        .filter_map(|s| s.trim().parse::<usize>().ok())
    {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap();
        let mut rates = Vec::new();
        let mut cpu_rates = Vec::new();
        for _ in 0..repeats.max(1) {
            let cpu0 = cpu_seconds();
            let film = pool.install(|| render_world(&world, &camera, &settings, 0));
            if let (Some(a), Some(b)) = (cpu0, cpu_seconds()) {
                // Samples per CPU-second times the thread count: the rate the threads would
                // reach with their cores to themselves.
                cpu_rates.push(samples / (b - a).max(1e-2) * n as f64);
            }
            if let Some(dir) = &out {
                film.aovs.write_exr(&dir.join("bench_direct.exr")).unwrap();
                let stops = film.aovs.auto_exposure(settings.auto_exposure_key);
                film.aovs
                    .write_png(&dir.join("bench_direct.png"), stops)
                    .unwrap();
            }
            rates.push(samples / film.seconds);
        }
        let (m, mc) = (median(&mut rates), median(&mut cpu_rates));
        println!(
            "threads {n}: median {:.3} M samples/s = {:.3} M rays/s wall-clock (runs: {}); \
             {:.3} M samples/s = {:.3} M rays/s per CPU-second × threads (runs: {})",
            m / 1e6,
            m * rays_per_sample / 1e6,
            list(&rates),
            mc / 1e6,
            mc * rays_per_sample / 1e6,
            list(&cpu_rates)
        );
    }
}
