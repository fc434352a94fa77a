//! Helpers the command-line tests share: the binary run from the workspace root, exit checks,
//! a tiny two-pair bench suite and JSON readers. Each test crate uses only some of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root (where `scenes/` and `Cargo.toml` are).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `mia ARGS` run from the workspace root, not yet started.
pub fn mia_cmd(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mia"));
    c.current_dir(root()).args(args);
    c
}

/// `mia ARGS` run to completion; whatever its exit code, it must not have panicked.
pub fn mia(args: &[&str]) -> Output {
    let o = mia_cmd(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    o
}

/// The stdout of a run that must have succeeded (else both streams are shown).
pub fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A path as an argument.
pub fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A two-pair suite (sun/star both ways, Full and hull, 16³) in `dir`, for bench tests.
pub fn tiny_suite(dir: &Path, iters: u32) -> PathBuf {
    let t = dir.join("targets");
    std::fs::create_dir_all(&t).unwrap();
    dataset::demo::sun(64).save(t.join("sun.png")).unwrap();
    dataset::demo::gradient_star(64)
        .save(t.join("star.png"))
        .unwrap();
    let suite = dir.join("tiny.toml");
    std::fs::write(
        &suite,
        format!(
            "scene = \"{}\"\ngrid = 16\niters = {iters}\nangles = 2\nspp = 4\nrender_size = 32\nhero = false\n\
             configs = [\"Full\", \"hull\"]\n\n[[pairs]]\nid = \"sun-star\"\ncategory = \"shape\"\nfront = \"targets/sun.png\"\nmirror = \"targets/star.png\"\n\n\
             [[pairs]]\nid = \"star-sun\"\ncategory = \"shape\"\nfront = \"targets/star.png\"\nmirror = \"targets/sun.png\"\n",
            root().join("scenes/desk_mirror.toml").display()
        ),
    )
    .unwrap();
    suite
}

/// The records of a JSON-lines file.
pub fn json_lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}
