//! Disk full during `mia design`, `mia render` and `mia bench` (issue 16): each writes into a
//! small tmpfs that runs out of space part-way, and must exit 1 with the file and the reason
//! named, leave no torn file (every file under its final name is complete; no temporary file
//! is left behind) and lose no finished result (after the space is freed, `--resume`
//! continues from what was finished). The tests mount the tmpfs themselves (root only) and
//! skip with a printed reason when the mount is not possible.

use crate::common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A tmpfs of a given size, unmounted on drop.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    /// `None` (with the reason printed) when it cannot be mounted here.
    fn mount(kib: u64) -> Option<Tmpfs> {
        let dir = tempfile::tempdir().unwrap();
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"])
            .arg(dir.path())
            .output();
        match o {
            Ok(o) if o.status.success() => Some(Tmpfs { dir }),
            Ok(o) => {
                println!(
                    "skipped: cannot mount a tmpfs (needs root): {}",
                    String::from_utf8_lossy(&o.stderr).trim()
                );
                None
            }
            Err(e) => {
                println!("skipped: cannot run mount: {e}");
                None
            }
        }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Frees space: remounts with a larger size, keeping the files.
    fn grow(&self, kib: u64) {
        let o = Command::new("mount")
            .args(["-o", &format!("remount,size={kib}k"), "tmpfs"])
            .arg(self.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).output();
    }
}

/// Every file under `dir`, recursively.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let path = e.path();
        if path.is_dir() {
            out.extend(files(&path));
        } else {
            out.push(path);
        }
    }
    out.sort();
    out
}

/// Whether a `.npy` file holds as many bytes as its header's shape and dtype say.
fn npy_complete(bytes: &[u8]) -> bool {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return false;
    }
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let Some(header) = bytes
        .get(10..10 + hlen)
        .and_then(|h| std::str::from_utf8(h).ok())
    else {
        return false;
    };
    let item = if header.contains("f4") { 4 } else { 1 };
    let shape = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .unwrap_or("");
    let count: usize = shape
        .split(',')
        .filter_map(|d| d.trim().parse::<usize>().ok())
        .product();
    bytes.len() == 10 + hlen + count * item
}

/// Panics naming every torn file under `dir`: a temporary file left behind, or a file under
/// its final name that does not read back whole.
fn assert_no_torn_file(dir: &Path) {
    let mut torn = Vec::new();
    for f in files(dir) {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let ext = f.extension().map(|e| e.to_string_lossy().into_owned());
        let whole = if name.contains(".tmp") {
            false
        } else {
            match ext.as_deref() {
                Some("json") => {
                    serde_json::from_slice::<serde_json::Value>(&std::fs::read(&f).unwrap()).is_ok()
                }
                Some("jsonl") => std::fs::read_to_string(&f).is_ok_and(|t| {
                    t.ends_with('\n')
                        && t.lines()
                            .all(|l| serde_json::from_str::<serde_json::Value>(l).is_ok())
                }),
                Some("ply") | Some("obj") => scenes::read_mesh(&f).is_ok(),
                Some("exr") => pathtracer::read_aovs(&f).is_ok(),
                Some("png") => image::open(&f).is_ok(),
                Some("npy") => npy_complete(&std::fs::read(&f).unwrap()),
                Some("md") => std::fs::read_to_string(&f).is_ok(),
                _ if name == "checkpoint" => optimizer::checkpoint::read_header(&f).is_ok(),
                _ => true,
            }
        };
        if !whole {
            torn.push(f.display().to_string());
        }
    }
    assert!(torn.is_empty(), "torn files: {torn:#?}");
}

fn assert_disk_full_error(o: &Output) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("No space left on device") && err.contains("error: "),
        "{err}"
    );
    // The OS reason is said once, not repeated by the error chain.
    assert_eq!(err.matches("No space left on device").count(), 1, "{err}");
}

fn targets(dir: &Path) -> (PathBuf, PathBuf) {
    let (front, mirror) = (dir.join("sun.png"), dir.join("star.png"));
    dataset::demo::sun(64).save(&front).unwrap();
    dataset::demo::gradient_star(64).save(&mirror).unwrap();
    (front, mirror)
}

#[test]
fn design_on_a_full_disk_fails_cleanly_and_resumes_from_its_checkpoint() {
    // A 16³ design writes a 0.2 MB checkpoint, then 0.2 MB of PLY and 0.4 MB of OBJ: the
    // checkpoint fits, the meshes do not.
    let Some(fs) = Tmpfs::mount(420) else { return };
    let inputs = tempfile::tempdir().unwrap();
    let (front, mirror) = targets(inputs.path());
    let out = fs.path().join("design");
    let args = [
        "--quiet",
        "design",
        "--front",
        p(&front),
        "--mirror",
        p(&mirror),
        "--grid",
        "16",
        "--iters",
        "40",
        "--out",
        p(&out),
    ];
    let o = mia(&args);
    assert_disk_full_error(&o);
    assert_no_torn_file(fs.path());
    assert!(
        out.join("checkpoint").is_file(),
        "the finished optimisation's checkpoint is kept"
    );
    assert!(!out.join("design.json").exists());
    // Space freed: the resume finishes the design from the checkpoint.
    fs.grow(8192);
    let o = mia(&["--quiet", "design", "--resume", p(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_no_torn_file(fs.path());
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("design.json")).unwrap()).unwrap();
    assert_eq!(
        json["iters"].as_u64().or(json["config"]["iters"].as_u64()),
        Some(40)
    );
}

#[test]
fn render_on_a_full_disk_fails_cleanly() {
    // 3 angles × 3 views of about 90 kB (EXR) + 8 kB (PNG) each at 48²: a few fit.
    let Some(fs) = Tmpfs::mount(400) else { return };
    let inputs = tempfile::tempdir().unwrap();
    let mesh = inputs.path().join("cube.ply");
    std::fs::copy(root().join("fuzz/corpus/ply/cube_binary.ply"), &mesh).unwrap();
    let out = fs.path().join("renders");
    let o = mia(&[
        "--quiet",
        "render",
        p(&mesh),
        "--out",
        p(&out),
        "--angles",
        "3",
        "--spp",
        "2",
        "--size",
        "48",
    ]);
    assert_disk_full_error(&o);
    assert_no_torn_file(fs.path());
    // render.json lists finished renders only: with the renders unfinished it is not written.
    assert!(!out.join("render.json").exists());
    assert!(
        files(&out)
            .iter()
            .any(|f| f.extension().is_some_and(|e| e == "exr")),
        "the disk filled after the first render (make the tmpfs larger if not)"
    );
}

#[test]
fn bench_on_a_full_disk_keeps_finished_records_and_resumes() {
    let Some(fs) = Tmpfs::mount(1400) else { return };
    let inputs = tempfile::tempdir().unwrap();
    let (front, mirror) = targets(inputs.path());
    let suite = inputs.path().join("tiny.toml");
    std::fs::write(
        &suite,
        format!(
            "scene = \"{}\"\ngrid = 16\niters = 40\nangles = 1\nspp = 2\nrender_size = 32\nhero = false\n\
             configs = [\"Full\"]\n\n[[pairs]]\nid = \"a\"\ncategory = \"shape\"\nfront = \"{f}\"\nmirror = \"{m}\"\n\n\
             [[pairs]]\nid = \"b\"\ncategory = \"shape\"\nfront = \"{m}\"\nmirror = \"{f}\"\n\n\
             [[pairs]]\nid = \"c\"\ncategory = \"shape\"\nfront = \"{f}\"\nmirror = \"{f}\"\n",
            root().join("scenes/desk_mirror.toml").display(),
            f = front.display(),
            m = mirror.display(),
        ),
    )
    .unwrap();
    let out = fs.path().join("bench");
    let o = mia(&["--quiet", "bench", "--suite", p(&suite), "--out", p(&out)]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_no_torn_file(fs.path());
    let read = || -> Vec<serde_json::Value> {
        std::fs::read_to_string(out.join("results.jsonl"))
            .unwrap_or_default()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let first = read();
    let finished: Vec<&serde_json::Value> = first.iter().filter(|r| r["error"].is_null()).collect();
    let failed = first.len() - finished.len();
    assert!(
        !finished.is_empty() && (failed > 0 || o.status.code() == Some(1)),
        "the disk must fill after the first job (exit {:?}): {err}",
        o.status.code()
    );
    for r in first.iter().filter(|r| !r["error"].is_null()) {
        assert!(
            r["error"]
                .as_str()
                .unwrap()
                .contains("No space left on device"),
            "{r}"
        );
    }
    // A failed job makes the bench fail (exit 1, issue 16 point 5); never a silent success.
    assert_eq!(o.status.code(), Some(1), "{err}");
    // Space freed: the resume finishes the rest and keeps the finished records as they were.
    fs.grow(16384);
    let o = mia(&[
        "--quiet",
        "bench",
        "--suite",
        p(&suite),
        "--out",
        p(&out),
        "--resume",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_no_torn_file(fs.path());
    let after = read();
    for r in &finished {
        assert!(after.contains(r), "finished record lost or changed: {r}");
    }
    let done: std::collections::BTreeSet<String> = after
        .iter()
        .filter(|r| r["error"].is_null())
        .map(|r| r["pair_id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(done.len(), 3, "{after:#?}");
}
