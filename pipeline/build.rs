//! Records the git commit of the source tree as `MIA_BUILD_COMMIT` (see `BUILD_COMMIT` in
//! lib.rs). Reruns when HEAD or the branch refs move (not on the index: `git status` itself
//! may rewrite it), or when a workspace crate this one is built from changes (which rebuilds
//! this crate anyway); an edit in the binary's own `src/` alone does not refresh `-dirty`.
use std::path::Path;
use std::process::Command;

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = here.parent().unwrap_or(here);
    for crate_dir in [
        "scenes",
        "formats",
        "optimizer",
        "pathtracer",
        "metrics",
        "reports",
        "dataset",
        "pipeline",
    ] {
        println!(
            "cargo:rerun-if-changed={}",
            root.join(crate_dir).join("src").display()
        );
    }
    let mut commit = String::new();
    if let Some(head) = git(root, &["rev-parse", "HEAD"]) {
        for what in ["--git-dir", "--git-common-dir"] {
            if let Some(d) = git(root, &["rev-parse", "--path-format=absolute", what]) {
                let d = Path::new(&d);
                for f in ["HEAD", "refs/heads", "packed-refs"] {
                    if d.join(f).exists() {
                        println!("cargo:rerun-if-changed={}", d.join(f).display());
                    }
                }
            }
        }
        let dirty = git(root, &["status", "--porcelain", "--untracked-files=no"])
            .is_some_and(|s| !s.is_empty());
        commit = if dirty { format!("{head}-dirty") } else { head };
    }
    println!("cargo:rustc-env=MIA_BUILD_COMMIT={commit}");
}
