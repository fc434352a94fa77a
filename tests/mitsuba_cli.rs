//! The Mitsuba 3 cross-check (issue 6), run by the test command: the same scenes rendered by
//! our path tracer and by Mitsuba (`llvm_ad_rgb`, in the venv that scripts/setup creates) must
//! agree up to noise, and a deliberately broken renderer must be caught.

use crate::common;
use common::*;
use glam::Vec3;
use scenes::{Scene, TriangleMesh, ViewKind};
use std::path::{Path, PathBuf};
use std::process::Command;

fn mia() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mia"));
    c.current_dir(root());
    c
}

fn require_mitsuba() {
    assert!(
        root().join(".venv/bin/python").exists() || std::env::var_os("MIA_PYTHON").is_some(),
        "Mitsuba's venv is missing: run scripts/setup (the README test command does)"
    );
}

/// A box whose six faces carry different colour gradients, so that any left/right, up/down or
/// front/back flip between the renderers changes the picture.
fn gradient_box(center: Vec3, half: f32) -> TriangleMesh {
    let mut positions = Vec::new();
    let mut colours = Vec::new();
    let mut triangles = Vec::new();
    // (outward normal, u axis, v axis) with u × v = normal.
    let faces = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (-Vec3::X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (-Vec3::Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (-Vec3::Z, Vec3::Y, Vec3::X),
    ];
    let n = 4; // a 4×4 grid of quads per face, so gradients are resolved
    for (f, (normal, u, v)) in faces.iter().enumerate() {
        let base = positions.len() as u32;
        for j in 0..=n {
            for i in 0..=n {
                let (a, b) = (i as f32 / n as f32, j as f32 / n as f32);
                positions
                    .push(center + half * (*normal + (2.0 * a - 1.0) * *u + (2.0 * b - 1.0) * *v));
                let c = match f {
                    0 => [a, 0.2, 0.9 - 0.7 * b],
                    1 => [0.9, a, b],
                    2 => [b, 0.9 - 0.8 * a, 0.3],
                    3 => [0.2, b, a],
                    4 => [a, b, 0.9],
                    _ => [0.9 - 0.8 * b, 0.8, a],
                };
                colours.push(c);
            }
        }
        for j in 0..n {
            for i in 0..n {
                let k = base + (j * (n + 1) + i) as u32;
                let r = (n + 1) as u32;
                triangles.push([k, k + 1, k + r + 1]);
                triangles.push([k, k + r + 1, k + r]);
            }
        }
    }
    TriangleMesh {
        positions,
        colours: Some(colours),
        triangles,
    }
}

/// Path depth of the cross-check: longer than the scenes' own 8, so more bounces are checked
/// (the scenes' depth itself is checked by `depth_eight_truncation`).
const DEPTH: &str = "16";

/// A small design of the built-in pair, made by the optimizer at 24³, in `dir/design`.
fn small_design(dir: &Path) -> PathBuf {
    let targets = dir.join("t");
    std::fs::create_dir_all(&targets).unwrap();
    dataset::demo::sun(96).save(targets.join("a.png")).unwrap();
    dataset::demo::gradient_star(96)
        .save(targets.join("b.png"))
        .unwrap();
    let design = dir.join("design");
    let o = mia()
        .args([
            "--quiet", "design", "--grid", "24", "--iters", "150", "--front",
        ])
        .arg(targets.join("a.png"))
        .arg("--mirror")
        .arg(targets.join("b.png"))
        .arg("--out")
        .arg(&design)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    design
}

fn compare(scene: &Path, mesh: Option<&Path>, views: &str, out: &Path, spp: u32) -> (bool, String) {
    compare_at(scene, mesh, views, out, spp, DEPTH, 96, 8)
}

#[allow(clippy::too_many_arguments)]
fn compare_at(
    scene: &Path,
    mesh: Option<&Path>,
    views: &str,
    out: &Path,
    spp: u32,
    depth: &str,
    size: u32,
    block: usize,
) -> (bool, String) {
    let mut c = mia();
    c.args(["--quiet", "mitsuba", "compare", "--scene"])
        .arg(scene)
        .args([
            "--views",
            views,
            "--size",
            &size.to_string(),
            "--spp",
            &spp.to_string(),
            "--seeds",
            "4",
        ])
        .args(["--max-depth", depth, "--block", &block.to_string(), "--out"])
        .arg(out);
    if let Some(m) = mesh {
        c.arg("--mesh").arg(m);
    }
    let o = c.output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!text.contains("panicked"), "{text}");
    (o.status.success(), text)
}

#[test]
fn gradient_box_agrees_with_mitsuba_in_every_view() {
    require_mitsuba();
    let dir = tempfile::tempdir().unwrap();
    let scene_path = root().join("scenes/desk_mirror.toml");
    let scene = Scene::load(&scene_path).unwrap();
    let mesh = gradient_box(scene.object.center, 0.022);
    let mesh_path = dir.path().join("box.ply");
    mesh.write_ply(&mesh_path, scenes::PlyColours::SrgbUchar)
        .unwrap();
    let (ok, text) = compare(
        &scene_path,
        Some(&mesh_path),
        "direct,mirror,hero",
        &dir.path().join("box"),
        64,
    );
    assert!(ok, "{text}");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("box/compare.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["views"].as_array().unwrap().len(), 3);
    assert!(dir.path().join("box/angle00_mirror/compare.png").exists());
}

#[test]
fn designed_mesh_agrees_with_mitsuba_in_every_view() {
    require_mitsuba();
    let dir = tempfile::tempdir().unwrap();
    let design = small_design(dir.path());
    let (ok, text) = compare(
        &root().join("scenes/desk_mirror.toml"),
        Some(&design.join("design.ply")),
        "direct,mirror,hero",
        &dir.path().join("cmp"),
        64,
    );
    assert!(ok, "{text}");
}

/// The scenes' own depth 8 (Russian roulette from 5, so the cut at the 8th segment matters).
/// Once reported as a 0.2–0.3% truncation bias in the direct view: there is none (both
/// renderers agree to 0.02% ± 0.03% at 4096 spp); with 64 spp per Mitsuba seed, our seed-0
/// stream of 256 samples happens to come out 3σ bright against 15 other seeds. 256 spp per
/// seed dilutes that draw, and a real 0.2% difference would fail by about 3.7σ.
#[test]
fn depth_eight_truncation() {
    require_mitsuba();
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::load(&root().join("scenes/desk_mirror.toml")).unwrap();
    let mesh_path = dir.path().join("box.ply");
    gradient_box(scene.object.center, 0.022)
        .write_ply(&mesh_path, scenes::PlyColours::SrgbUchar)
        .unwrap();
    let (ok, text) = compare_at(
        &root().join("scenes/desk_mirror.toml"),
        Some(&mesh_path),
        "direct,mirror",
        &dir.path().join("d8"),
        256,
        "8",
        96,
        8,
    );
    assert!(ok, "{text}");
}

#[test]
fn light_seen_only_through_the_mirror_and_furnace_agree() {
    require_mitsuba();
    let dir = tempfile::tempdir().unwrap();
    let (ok, text) = compare(
        &root().join("tests/fixtures/mitsuba/mirror_only_light.toml"),
        None,
        "direct",
        &dir.path().join("caustic"),
        128,
    );
    assert!(ok, "{text}");
    // The furnace: a white sphere-like box in a white environment.
    let scene_path = root().join("tests/fixtures/mitsuba/furnace.toml");
    let scene = Scene::load(&scene_path).unwrap();
    let mut mesh = gradient_box(scene.object.center, 0.02);
    mesh.colours = Some(vec![[1.0; 3]; mesh.positions.len()]);
    let mesh_path = dir.path().join("white.ply");
    mesh.write_ply(&mesh_path, scenes::PlyColours::SrgbUchar)
        .unwrap();
    let (ok, text) = compare(
        &scene_path,
        Some(&mesh_path),
        "direct,hero",
        &dir.path().join("furnace"),
        32,
    );
    assert!(ok, "{text}");
}

#[test]
fn a_broken_mirror_reflectance_is_caught() {
    require_mitsuba();
    // Ours renders with reflectance 0.8 where Mitsuba has the scene's 0.9: the mirror view
    // must fail the check, and ours must come out darker.
    let dir = tempfile::tempdir().unwrap();
    let scene = Scene::load(&root().join("scenes/desk_mirror.toml")).unwrap();
    let mut broken = scene.clone();
    broken.mirror.reflectance = [0.8; 3];
    let mesh = gradient_box(scene.object.center, 0.022);
    std::env::set_current_dir(root()).unwrap();
    let runner = mitsuba::MitsubaRunner::locate("llvm_ad_rgb").unwrap();
    let settings = mitsuba::CompareSettings {
        spp: 64,
        seeds: 4,
        size: Some(96),
        seed: 0,
        max_depth: 16,
        config: Default::default(),
    };
    let angle = scenes::sample_angles(&scene.viewer, scene.viewer.angles, scene.render.seed)[0];
    let mirror = mitsuba::compare_view(
        &scene,
        &broken,
        Some(&mesh),
        ViewKind::Mirror,
        &angle,
        &settings,
        &runner,
        dir.path(),
    )
    .unwrap();
    assert!(
        !mirror.result.pass,
        "a 0.9 → 0.8 mirror was not caught: {:?}",
        mirror.result
    );
    assert!(
        mirror.result.channels.iter().all(|c| c.difference < 0.0),
        "ours must be darker: {:?}",
        mirror.result.channels
    );
}

/// A designed mesh at 128² in 8×8 tiles: its many small triangles and creases once made the
/// tile z-scores 1.8× wider than N(0, 1) and the direct view 0.25% redder, because our rays
/// left surfaces 1e-5 · (1 + max |p|) off them where Mitsuba uses its `RayEpsilon`, 8.9e-5.
#[test]
fn designed_mirror_view_at_8x8_tiles() {
    require_mitsuba();
    let dir = tempfile::tempdir().unwrap();
    let design = small_design(dir.path());
    let (ok, text) = compare_at(
        &root().join("scenes/desk_mirror.toml"),
        Some(&design.join("design.ply")),
        "direct,mirror",
        &dir.path().join("cmp"),
        64,
        DEPTH,
        128,
        8,
    );
    assert!(ok, "{text}");
}
