//! The checkpoint `mia design --resume DIR` continues from: a JSON header (iteration, inputs'
//! hashes, effective configuration, logs) followed by the raw little-endian f32 arrays of the
//! logits, colour fields and Adam moments. Written atomically, so an interruption leaves the
//! previous checkpoint intact.

use crate::adam::Adam;
use crate::config::DesignConfig;
use crate::error::DesignError;
use crate::field::DesignField;
use crate::optimise::{LogEntry, OptimState};
use crate::stabilisers::PacReport;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"MIACKPT1";
pub const FILE_NAME: &str = "checkpoint";

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CheckpointHeader {
    pub next_iter: usize,
    pub config: DesignConfig,
    pub scene: Option<PathBuf>,
    /// The scene itself, so a resume from another working directory designs for the same.
    #[serde(default)]
    pub scene_toml: Option<String>,
    pub front: PathBuf,
    pub mirror: PathBuf,
    pub front_sha256: String,
    pub mirror_sha256: String,
    pub fields: usize,
    pub adam_logit_steps: u64,
    pub adam_colour_steps: Vec<u64>,
    pub log: Vec<LogEntry>,
    pub pac: Vec<PacReport>,
    /// Optimisation seconds spent before this checkpoint.
    pub optimize_seconds: f64,
}

/// Bytes converted at a time when streaming an array (the checkpoint is never held whole in
/// memory: at 256³ its arrays are 805 MB).
const STREAM_CHUNK: usize = 1 << 14;

/// Writes `data` as little-endian f32, `STREAM_CHUNK` values at a time.
fn write_f32s(w: &mut dyn Write, data: &[f32]) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(4 * STREAM_CHUNK);
    for part in data.chunks(STREAM_CHUNK) {
        buf.clear();
        for v in part {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

pub fn save(path: &Path, header: &CheckpointHeader, state: &OptimState) -> Result<(), DesignError> {
    let json = serde_json::to_vec(header).map_err(DesignError::Json)?;
    // The arrays are streamed, not gathered into one buffer first (that buffer was the peak
    // of a 256³ design's memory).
    scenes::atomic::write_with(path, |w: &mut dyn Write| {
        w.write_all(MAGIC)?;
        w.write_all(&(json.len() as u64).to_le_bytes())?;
        w.write_all(&json)?;
        write_f32s(w, &state.field.logits)?;
        for c in &state.field.colours {
            write_f32s(w, c.as_flattened())?;
        }
        write_f32s(w, &state.adam_logits.m)?;
        write_f32s(w, &state.adam_logits.v)?;
        for a in &state.adam_colours {
            write_f32s(w, &a.m)?;
            write_f32s(w, &a.v)?;
        }
        Ok(())
    })
    .map_err(|e| DesignError::io(path, e))
}

fn bad(path: &Path, message: impl Into<String>) -> DesignError {
    DesignError::Resume {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The checkpoint of the design folder `dir` to resume from; a clear error when there is
/// nothing to resume (no such folder, or a run stopped before its first checkpoint).
pub fn in_folder(dir: &Path) -> Result<PathBuf, DesignError> {
    let path = dir.join(FILE_NAME);
    if path.is_file() {
        return Ok(path);
    }
    let message = if !dir.is_dir() {
        "nothing to resume: no such folder".to_string()
    } else {
        format!(
            "nothing to resume: the folder has no checkpoint (a design writes its first one \
             after `output.checkpoint_every` iterations or `output.checkpoint_every_s` seconds, \
             {} and {} s by default, so a run stopped earlier left none); start the design \
             again without --resume",
            crate::OutputConfig::default().checkpoint_every,
            crate::OutputConfig::default().checkpoint_every_s
        )
    };
    Err(DesignError::Resume {
        path: dir.to_path_buf(),
        message,
    })
}

/// Reads the header only (for filling in command-line defaults).
pub fn read_header(path: &Path) -> Result<(CheckpointHeader, Vec<u8>, usize), DesignError> {
    let bytes =
        std::fs::read(path).map_err(|e| bad(path, format!("cannot read the checkpoint: {e}")))?;
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err(bad(path, "not a mia design checkpoint"));
    }
    let hlen = u64::from_le_bytes(bytes[8..16].try_into().unwrap());
    // Compared without adding: a header length near 2⁶⁴ made `16 + hlen` wrap (fuzz input
    // fuzz/artifacts/checkpoint/crash-dbd3f949…).
    if hlen > (bytes.len() - 16) as u64 {
        return Err(bad(path, "the checkpoint is truncated"));
    }
    let hlen = hlen as usize;
    let header: CheckpointHeader = serde_json::from_slice(&bytes[16..16 + hlen])
        .map_err(|e| bad(path, format!("unreadable checkpoint header: {e}")))?;
    Ok((header, bytes, 16 + hlen))
}

/// Restores the optimiser state into `field`'s shape (the design region is rebuilt from the
/// configuration, not stored).
pub fn load(
    path: &Path,
    field: DesignField,
) -> Result<(CheckpointHeader, OptimState), DesignError> {
    load_with(path, |_| field)
}

/// As [`load`], with the field's shape chosen from the header (a coarse-to-fine run's
/// checkpoint holds the coarse grid until the fine stage starts).
pub fn load_with<F: FnOnce(&CheckpointHeader) -> DesignField>(
    path: &Path,
    shape: F,
) -> Result<(CheckpointHeader, OptimState), DesignError> {
    let (header, bytes, start) = read_header(path)?;
    let mut field = shape(&header);
    let len = field.geom.len();
    if header.fields != field.colours.len() {
        return Err(bad(
            path,
            "the checkpoint has a different number of colour fields",
        ));
    }
    let fields = header.fields;
    let expected = 4 * (len + fields * 3 * len + 2 * len + fields * 2 * 3 * len);
    if bytes.len() - start != expected {
        return Err(bad(
            path,
            format!(
                "the checkpoint holds {} bytes of arrays, {expected} expected for a {}³ grid",
                bytes.len() - start,
                field.geom.n
            ),
        ));
    }
    let mut pos = start;
    let mut take = |count: usize| -> Vec<f32> {
        let v = bytes[pos..pos + 4 * count]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        pos += 4 * count;
        v
    };
    field.logits = take(len);
    for c in field.colours.iter_mut() {
        let flat = take(3 * len);
        *c = flat.chunks_exact(3).map(|x| [x[0], x[1], x[2]]).collect();
    }
    let adam_logits = Adam {
        m: take(len),
        v: take(len),
        steps: header.adam_logit_steps,
    };
    let adam_colours = (0..fields)
        .map(|f| Adam {
            m: take(3 * len),
            v: take(3 * len),
            steps: header.adam_colour_steps.get(f).copied().unwrap_or(0),
        })
        .collect();
    let state = OptimState {
        field,
        adam_logits,
        adam_colours,
        next_iter: header.next_iter,
        log: header.log.clone(),
        pac: header.pac.clone(),
    };
    Ok((header, state))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_arrays_are_the_little_endian_values_in_order() {
        // Longer than one chunk and not a multiple of it, with values whose bytes differ.
        let data: Vec<f32> = (0..2 * STREAM_CHUNK + 77)
            .map(|i| (i as f32 * 0.37).sin() * 1e3 + i as f32)
            .collect();
        let mut out = Vec::new();
        write_f32s(&mut out, &data).unwrap();
        assert_eq!(out.len(), 4 * data.len());
        for (i, v) in data.iter().enumerate() {
            assert_eq!(out[4 * i..4 * i + 4], v.to_le_bytes(), "{i}");
        }
    }
}
