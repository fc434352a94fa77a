//! The `mia scene check` command end to end: the default scenes pass without warnings and
//! every bad scene fixture exits 1 with a message that names the file and the field.

use crate::common;
use common::*;
use std::path::Path;
use std::process::Command;

fn mia() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mia"))
}

#[test]
fn default_scene_prints_cameras_as_json_without_warnings() {
    let out = mia()
        .args(["scene", "check", "--json"])
        .arg(root().join("scenes/desk_mirror.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let angles = json["angles"].as_array().unwrap();
    assert_eq!(angles.len(), 5, "the scene's default K");
    for a in angles {
        for view in ["direct", "mirror", "hero"] {
            assert_eq!(a[view]["position"].as_array().unwrap().len(), 3);
            assert!(a[view]["fov_x_deg"].as_f64().unwrap() > 0.0);
        }
    }
    assert!(json["warnings"].as_array().unwrap().is_empty());
}

#[test]
fn paper_scene_is_valid_and_angles_flag_is_honoured() {
    let out = mia()
        .args(["scene", "check", "--json", "--angles", "3"])
        .arg(root().join("scenes/paper_ortho.toml"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["angles"].as_array().unwrap().len(), 3);
    assert_eq!(json["angles"][0]["direct"]["projection"], "orthographic");
}

#[test]
fn low_viewer_warns_with_numbers_but_succeeds() {
    let text = std::fs::read_to_string(root().join("scenes/desk_mirror.toml")).unwrap();
    let text = text.replace("elevation = [35.0, 50.0]", "elevation = [15.0, 20.0]");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("low.toml");
    std::fs::write(&path, text).unwrap();
    let out = mia().args(["scene", "check"]).arg(&path).output().unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("hides") && err.contains('%'), "{err}");
}

fn check_bad(name: &str, expected: &[&str]) {
    let path = root().join("tests/fixtures/bad_scenes").join(name);
    assert!(Path::new(&path).exists(), "{name}");
    let out = mia().args(["scene", "check"]).arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{name}");
    assert!(out.stdout.is_empty(), "no half output for {name}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(name), "message names the file: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for e in expected {
        assert!(err.contains(e), "{name}: expected `{e}` in: {err}");
    }
}

#[test]
fn bad_scenes_are_refused_naming_the_field() {
    check_bad(
        "unknown_key.toml",
        &["line 12", "unknown field `curvature`"],
    );
    check_bad("missing_field.toml", &["missing field `extent`"]);
    check_bad(
        "non_finite.toml",
        &["viewer.distance", "not a finite number"],
    );
    check_bad("zero_normal.toml", &["mirror.normal", "zero vector"]);
    check_bad(
        "negative_radius.toml",
        &["mirror.radius", "greater than zero"],
    );
    check_bad(
        "negative_size.toml",
        &["lights[0].size", "greater than zero"],
    );
    check_bad("empty_range.toml", &["line 33", "invalid length 0"]);
    check_bad("inverted_range.toml", &["viewer.azimuth", "inverted"]);
    check_bad(
        "object_through_mirror.toml",
        &["object.center", "mirror plane"],
    );
}

#[test]
fn missing_file_and_usage_errors_have_distinct_exit_codes() {
    let out = mia()
        .args(["scene", "check", "no/such/scene.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/scene.toml"));
    let out = mia()
        .args(["scene", "check", "--angles", "x"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = mia().args(["frobnicate"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}
