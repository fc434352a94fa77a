//! Replays every committed fuzz input (`fuzz/corpus/TARGET/*`: the seeds; `fuzz/artifacts/
//! TARGET/*`: inputs that once crashed, hung or ran out of memory) through its loader on the
//! stable toolchain, so the regression cases run in `cargo test` even where nightly and
//! cargo-fuzz are missing. Each input must come back (ok or an error) without a panic within
//! [`PER_INPUT`].

#[path = "../fuzz/src/loaders.rs"]
#[allow(dead_code)]
mod loaders;

use loaders::Loader;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

/// Longest a loader may take on one input (the fuzzers' `-timeout` is 10 s on an optimised
/// build; this leaves room for a loaded machine).
const PER_INPUT: Duration = Duration::from_secs(60);

fn inputs(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

#[test]
fn every_corpus_and_crash_input_loads_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut seeds = 0;
    let mut failures = Vec::new();
    for target in Loader::ALL {
        let corpus = inputs(&root.join("corpus").join(target.name()));
        assert!(
            !corpus.is_empty(),
            "fuzz/corpus/{} has no seed input",
            target.name()
        );
        seeds += corpus.len();
        for file in corpus
            .into_iter()
            .chain(inputs(&root.join("artifacts").join(target.name())))
        {
            let data = std::fs::read(&file).unwrap();
            let (tx, rx) = mpsc::channel();
            std::thread::spawn(move || {
                let outcome = std::panic::catch_unwind(|| loaders::run(target, &data));
                let _ = tx.send(outcome.is_ok());
            });
            match rx.recv_timeout(PER_INPUT) {
                Ok(true) => {}
                Ok(false) => failures.push(format!("{}: panicked", file.display())),
                Err(_) => failures.push(format!("{}: no answer in {PER_INPUT:?}", file.display())),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    println!("{seeds} seed inputs replayed");
}
