//! One function per loader of user input, each called the way `mia` calls it, for the fuzz
//! targets (`fuzz/fuzz_targets/*.rs`, cargo-fuzz on nightly) and for the stable replay of
//! `fuzz/corpus/*` and `fuzz/artifacts/*` (`tests/fuzz_corpus.rs` in the main workspace,
//! which includes this file by path). A loader may fail on any input (an error is a correct
//! answer); it must never panic, hang or run out of memory.
//!
//! Loaders that read a path get the bytes through a file in a per-process scratch folder
//! (`/dev/shm` when it exists): that is the code path users hit, including the extension
//! dispatch.

use std::path::{Path, PathBuf};

/// The loaders under test; the name is the fuzz target's and the corpus folder's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loader {
    Ply,
    Obj,
    TargetImage,
    SceneToml,
    SuiteToml,
    ResultsJsonl,
    ExrAovs,
    Checkpoint,
    DesignJson,
}

impl Loader {
    pub const ALL: [Loader; 9] = [
        Loader::Ply,
        Loader::Obj,
        Loader::TargetImage,
        Loader::SceneToml,
        Loader::SuiteToml,
        Loader::ResultsJsonl,
        Loader::ExrAovs,
        Loader::Checkpoint,
        Loader::DesignJson,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Loader::Ply => "ply",
            Loader::Obj => "obj",
            Loader::TargetImage => "target_image",
            Loader::SceneToml => "scene_toml",
            Loader::SuiteToml => "suite_toml",
            Loader::ResultsJsonl => "results_jsonl",
            Loader::ExrAovs => "exr_aovs",
            Loader::Checkpoint => "checkpoint",
            Loader::DesignJson => "design_json",
        }
    }

    pub fn from_name(name: &str) -> Option<Loader> {
        Loader::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// The per-process scratch folder the path-based loaders read from.
fn scratch() -> PathBuf {
    let base = if Path::new("/dev/shm").is_dir() {
        PathBuf::from("/dev/shm")
    } else {
        std::env::temp_dir()
    };
    let dir = base.join(format!("mia-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("the fuzz scratch folder can be created");
    dir
}

/// Writes `data` to `scratch/name` and returns the path.
fn file(name: &str, data: &[u8]) -> PathBuf {
    let path = scratch().join(name);
    std::fs::write(&path, data).expect("the fuzz scratch file can be written");
    path
}

/// The built-in scene (the checkpoint loader needs a grid geometry).
fn desk_scene() -> scenes::Scene {
    scenes::Scene::parse(
        include_str!("../../scenes/desk_mirror.toml"),
        Path::new("desk_mirror.toml"),
    )
    .expect("the shipped scene parses")
}

/// Runs `target`'s loader on `data`, ignoring its verdict (an `Err` is a fine answer).
pub fn run(target: Loader, data: &[u8]) {
    match target {
        Loader::Ply => {
            if let Ok(mesh) = scenes::read_ply_from(data, Path::new("fuzz.ply")) {
                let _ = mesh.validate();
            }
            // And through the file path, as `mia render x.ply` reads it.
            let _ = scenes::read_mesh(&file("in.ply", data));
        }
        Loader::Obj => {
            let _ = scenes::read_mesh(&file("in.obj", data)).map(|m| m.validate());
        }
        Loader::TargetImage => {
            let _ = optimizer::load_target(&file("in.png", data), 64, 48);
        }
        Loader::SceneToml => {
            if let Ok(text) = std::str::from_utf8(data) {
                if let Ok(scene) = scenes::Scene::parse(text, Path::new("fuzz.toml")) {
                    let angles = scenes::sample_angles(&scene.viewer, 3, 0);
                    let _ = scenes::check_scene(&scene, &angles);
                }
            }
        }
        Loader::SuiteToml => {
            let _ = pipeline::suite::Suite::load(&file("suite.toml", data));
        }
        Loader::ResultsJsonl => {
            if let Ok(records) = metrics::read_results_jsonl(&file("results.jsonl", data)) {
                let tables = metrics::build_tables(&records);
                let _ = tables.to_markdown();
                let _ = reports::record_figures(&records, &reports::ReportConfig::default());
            }
        }
        Loader::ExrAovs => {
            let path = file("in.exr", data);
            let _ = pathtracer::read_aovs(&path);
            let _ = formats_tag(&path);
        }
        Loader::Checkpoint => {
            let path = file("checkpoint", data);
            if optimizer::checkpoint::read_header(&path).is_ok() {
                let geom = optimizer::GridGeometry::new(&desk_scene(), 4);
                for fields in 1..=2 {
                    let field = optimizer::DesignField::new(geom, &Default::default(), fields);
                    let _ = optimizer::checkpoint::load(&path, field);
                }
            }
        }
        Loader::DesignJson => {
            let dir = scratch().join("design");
            std::fs::create_dir_all(&dir).expect("the fuzz scratch folder can be created");
            std::fs::write(dir.join("design.json"), data).expect("scratch file");
            if let Ok(json) = pipeline::eval::read_design_json(&dir) {
                let _ = pipeline::eval::design_facts(&json);
            }
        }
    }
}

/// The eval's reader of one view's tag and albedo layers.
fn formats_tag(path: &Path) -> Result<(), formats::AovError> {
    for view in [scenes::ViewKind::Direct, scenes::ViewKind::Mirror] {
        formats::read_tag_albedo(path, view)?;
    }
    Ok(())
}
