//! The AOV EXR layout (DESIGN.md §5): the single owner of the channel names, the in-memory
//! [`Aovs`], their EXR and PNG output, and the readers. The path tracer's film writes it, the
//! metrics, reports and synthetic bench folders read or write it through this module.
//!
//! EXR channels (float32): `R`, `G`, `B` (linear radiance, the default layer every viewer
//! shows), `albedo.R/G/B` (stored sRGB colour of the object at tagged samples, averaged over
//! them; 0 where no sample is tagged), `tag.direct`, `tag.mirror` (fractions of samples),
//! `depth.Z` (mean distance to the first hit over samples that hit, 0 where none did),
//! `normal.X/Y/Z` (mean geometric normal at the first hit, facing the camera) and
//! `variance.R/G/B` (variance of the pixel mean of the radiance: the sample variance / spp).

use exr::prelude::*;
use scenes::linear_to_srgb;
use scenes::ViewKind;
use std::path::{Path, PathBuf};

/// Every per-pixel output of a render, row-major with row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Aovs {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[f32; 3]>,
    pub albedo: Vec<[f32; 3]>,
    pub tag_direct: Vec<f32>,
    pub tag_mirror: Vec<f32>,
    pub depth: Vec<f32>,
    pub normal: Vec<[f32; 3]>,
    pub variance: Vec<[f32; 3]>,
}

/// Errors of reading and writing AOV files; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum AovError {
    #[error("{path}: cannot read EXR: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{path}: EXR lacks channel `{channel}` (is it a mia render?)")]
    MissingChannel { path: PathBuf, channel: String },
    #[error("{path}: cannot write: {message}")]
    Write { path: PathBuf, message: String },
    #[error("{path}: the EXR declares {samples} samples ({pixels} pixels), more than the {MAX_AOV_SAMPLES} (1 GiB as f32) a render's AOVs may have")]
    TooLarge {
        path: PathBuf,
        samples: u64,
        pixels: u64,
    },
    #[error(
        "{path}: the EXR holds several resolution levels (a mip or rip map); render AOVs have one"
    )]
    MultiLevel { path: PathBuf },
}

/// Most samples (pixels × channels over every layer) an EXR may declare before it is read:
/// 2²⁸, 1 GiB as f32 (a 4096² render with all 15 channels fits). The exr crate allocates
/// what the header declares, so a crafted header asked for 86 GB and aborted the process
/// (fuzz input fuzz/artifacts/exr_aovs/crash-58ab5d28…).
pub const MAX_AOV_SAMPLES: u64 = 1 << 28;

/// Refuses, from the header alone, a file that declares more than [`MAX_AOV_SAMPLES`] or
/// several resolution levels. Mip and rip maps are refused because no render has them and
/// because the exr crate (1.74) panics on some malformed level tables instead of returning
/// an error (fuzz input fuzz/artifacts/exr_aovs/crash-b8f6a0fc…: "line should have been
/// filtered").
fn check_declared_size(path: &Path) -> std::result::Result<(), AovError> {
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| AovError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let (mut samples, mut pixels) = (0u64, 0u64);
    for h in &meta.headers {
        if let exr::meta::BlockDescription::Tiles(tiles) = &h.blocks {
            if tiles.level_mode != exr::meta::attribute::LevelMode::Singular {
                return Err(AovError::MultiLevel {
                    path: path.to_path_buf(),
                });
            }
        }
        let px = (h.layer_size.0 as u64).saturating_mul(h.layer_size.1 as u64);
        pixels = pixels.saturating_add(px);
        samples = samples.saturating_add(px.saturating_mul(h.channels.list.len() as u64));
    }
    if samples > MAX_AOV_SAMPLES {
        return Err(AovError::TooLarge {
            path: path.to_path_buf(),
            samples,
            pixels,
        });
    }
    Ok(())
}

/// Every channel of the layout, in the order of [`Aovs`]' fields.
pub const CHANNELS: [&str; 15] = [
    "R",
    "G",
    "B",
    "albedo.R",
    "albedo.G",
    "albedo.B",
    "tag.direct",
    "tag.mirror",
    "depth.Z",
    "normal.X",
    "normal.Y",
    "normal.Z",
    "variance.R",
    "variance.G",
    "variance.B",
];

/// The channels of the stored sRGB surface colour.
pub const ALBEDO: [&str; 3] = ["albedo.R", "albedo.G", "albedo.B"];

/// The name of the tag channel of a view: `tag.direct`, `tag.mirror` (the hero view has no
/// tag; its name `tag.hero` is never written, so reading it reports the missing channel).
pub fn tag_channel(view: ViewKind) -> String {
    format!("tag.{}", view.name())
}

impl Aovs {
    pub fn new(width: usize, height: usize) -> Self {
        let n = width * height;
        Aovs {
            width,
            height,
            rgb: vec![[0.0; 3]; n],
            albedo: vec![[0.0; 3]; n],
            tag_direct: vec![0.0; n],
            tag_mirror: vec![0.0; n],
            depth: vec![0.0; n],
            normal: vec![[0.0; 3]; n],
            variance: vec![[0.0; 3]; n],
        }
    }

    fn channel(&self, c: usize) -> Vec<f32> {
        let pick3 = |v: &Vec<[f32; 3]>, k: usize| v.iter().map(|x| x[k]).collect();
        match c {
            0..=2 => pick3(&self.rgb, c),
            3..=5 => pick3(&self.albedo, c - 3),
            6 => self.tag_direct.clone(),
            7 => self.tag_mirror.clone(),
            8 => self.depth.clone(),
            9..=11 => pick3(&self.normal, c - 9),
            _ => pick3(&self.variance, c - 12),
        }
    }

    fn set_channel(&mut self, c: usize, values: &[f32]) {
        let put3 = |v: &mut Vec<[f32; 3]>, k: usize| {
            for (x, &y) in v.iter_mut().zip(values) {
                x[k] = y;
            }
        };
        match c {
            0..=2 => put3(&mut self.rgb, c),
            3..=5 => put3(&mut self.albedo, c - 3),
            6 => self.tag_direct.copy_from_slice(values),
            7 => self.tag_mirror.copy_from_slice(values),
            8 => self.depth.copy_from_slice(values),
            9..=11 => put3(&mut self.normal, c - 9),
            _ => put3(&mut self.variance, c - 12),
        }
    }

    /// Luminance (Rec. 709) of the radiance of pixel `i`.
    pub fn luminance(&self, i: usize) -> f32 {
        let [r, g, b] = self.rgb[i];
        0.2126 * r + 0.7152 * g + 0.0722 * b
    }

    /// Exposure in stops that maps the log-average luminance to `key` (Reinhard et al. 2002).
    pub fn auto_exposure(&self, key: f32) -> f32 {
        let n = self.rgb.len().max(1) as f64;
        // The small offset keeps black pixels from sending the log average to zero.
        let log_sum: f64 = (0..self.rgb.len())
            .map(|i| ((self.luminance(i) as f64) + 1e-4).ln())
            .sum();
        let log_avg = (log_sum / n).exp();
        (key as f64 / log_avg).log2() as f32
    }

    /// Writes every AOV into one float32 EXR file, atomically.
    pub fn write_exr(&self, path: &Path) -> std::result::Result<(), AovError> {
        let size = (self.width, self.height);
        let channels: Vec<AnyChannel<FlatSamples>> = (0..CHANNELS.len())
            .map(|c| AnyChannel::new(CHANNELS[c], FlatSamples::F32(self.channel(c))))
            .collect();
        let layer = Layer::new(
            size,
            LayerAttributes::default(),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(channels)),
        );
        let image = Image::from_layer(layer);
        scenes::atomic::write_via_path(path, |tmp: &Path| -> std::io::Result<()> {
            image.write().to_file(tmp).map_err(std::io::Error::other)
        })
        .map_err(|e| AovError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// The radiance scaled by 2^`exposure_stops`, sRGB-encoded to 8 bits (clamped).
    pub fn srgb8(&self, exposure_stops: f32) -> Vec<u8> {
        let scale = exposure_stops.exp2();
        self.rgb
            .iter()
            .flat_map(|c| c.map(|x| (linear_to_srgb(x * scale) * 255.0).round() as u8))
            .collect()
    }

    /// Writes the sRGB preview PNG, atomically.
    pub fn write_png(&self, path: &Path, exposure_stops: f32) -> std::result::Result<(), AovError> {
        let img = image::RgbImage::from_raw(
            self.width as u32,
            self.height as u32,
            self.srgb8(exposure_stops),
        )
        .expect("buffer size matches the image size");
        scenes::atomic::write_via_path(path, |tmp: &Path| -> std::io::Result<()> {
            img.save_with_format(tmp, image::ImageFormat::Png)
                .map_err(std::io::Error::other)
        })
        .map_err(|e| AovError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }
}

/// Reads the AOVs of an EXR written by [`Aovs::write_exr`] (or by any tool that writes the
/// same channel names); a missing channel is an error naming it.
pub fn read_aovs(path: &Path) -> std::result::Result<Aovs, AovError> {
    check_declared_size(path)?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| AovError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    let layer = &image.layer_data;
    let (width, height) = (layer.size.width(), layer.size.height());
    let mut aovs = Aovs::new(width, height);
    for (c, &name) in CHANNELS.iter().enumerate() {
        let channel = layer
            .channel_data
            .list
            .iter()
            .find(|ch| ch.name.to_string() == name)
            .ok_or_else(|| AovError::MissingChannel {
                path: path.to_path_buf(),
                channel: name.to_string(),
            })?;
        let values: Vec<f32> = channel.sample_data.values_as_f32().collect();
        aovs.set_channel(c, &values);
    }
    Ok(aovs)
}

/// The tag and albedo of one view, as read by [`read_tag_albedo`].
#[derive(Debug, Clone, PartialEq)]
pub struct TagAlbedo {
    pub width: usize,
    pub height: usize,
    /// Fraction of the pixel's samples that see the object in this view.
    pub tag: Vec<f32>,
    /// The stored sRGB colour, or `None` when the file lacks (complete) albedo channels.
    pub albedo: Option<Vec<[f32; 3]>>,
}

/// Reads only the tag of `view` and the albedo from an EXR of this layout, in any layer;
/// channel names are matched with and without the layer name as prefix. Tolerant of files
/// that hold only these channels (the reports read EXRs written by other tools too). A
/// missing tag is an error naming the channel; missing albedo is `None`.
pub fn read_tag_albedo(path: &Path, view: ViewKind) -> std::result::Result<TagAlbedo, AovError> {
    check_declared_size(path)?;
    let image = read_all_flat_layers_from_file(path).map_err(|e| AovError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let tag_name = tag_channel(view);
    let mut tag = None;
    let mut albedo: [Option<Vec<f32>>; 3] = [None, None, None];
    let mut size = (0usize, 0usize);
    for layer in &image.layer_data {
        let prefix = layer
            .attributes
            .layer_name
            .as_ref()
            .map(|n| format!("{n}."))
            .unwrap_or_default();
        for ch in &layer.channel_data.list {
            let short = ch.name.to_string();
            let full = format!("{prefix}{short}");
            let is = |want: &str| short == want || full == want;
            let values = || ch.sample_data.values_as_f32().collect::<Vec<f32>>();
            if is(&tag_name) {
                tag = Some(values());
                size = (layer.size.0, layer.size.1);
            }
            for (c, name) in ALBEDO.iter().enumerate() {
                if is(name) {
                    albedo[c] = Some(values());
                }
            }
        }
    }
    let tag = tag.ok_or_else(|| AovError::MissingChannel {
        path: path.to_path_buf(),
        channel: tag_name,
    })?;
    let n = size.0 * size.1;
    let albedo = match albedo {
        [Some(r), Some(g), Some(b)] if r.len() == n && g.len() == n && b.len() == n => {
            Some((0..n).map(|i| [r[i], g[i], b[i]]).collect())
        }
        _ => None,
    };
    Ok(TagAlbedo {
        width: size.0,
        height: size.1,
        tag,
        albedo,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trip_keeps_every_layer() {
        let (w, h) = (5, 3);
        let mut a = Aovs::new(w, h);
        for i in 0..w * h {
            let f = i as f32;
            a.rgb[i] = [f, f + 0.5, 2.0 * f];
            a.albedo[i] = [0.1 * f, 0.2, 0.3];
            a.tag_direct[i] = (i % 2) as f32;
            a.tag_mirror[i] = 0.25;
            a.depth[i] = 1.5 + f;
            a.normal[i] = [0.0, 1.0, -f];
            a.variance[i] = [f * 1e-3, 2e-3, 3e-3];
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.exr");
        a.write_exr(&p).unwrap();
        let b = read_aovs(&p).unwrap();
        assert_eq!(a, b);
        let png = dir.path().join("x.png");
        a.write_png(&png, 0.0).unwrap();
        assert_eq!(image::open(&png).unwrap().width(), 5);
        // Nothing but the two outputs is left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn missing_file_and_channel_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("none.exr");
        assert!(read_aovs(&p).unwrap_err().to_string().contains("none.exr"));
        // An RGB-only EXR lacks the AOV layers.
        let layer = Layer::new(
            (2, 2),
            LayerAttributes::default(),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(vec![AnyChannel::new(
                "R",
                FlatSamples::F32(vec![0.0; 4]),
            )])),
        );
        let p = dir.path().join("rgb.exr");
        Image::from_layer(layer).write().to_file(&p).unwrap();
        let e = read_aovs(&p).unwrap_err().to_string();
        assert!(e.contains("rgb.exr") && e.contains("`G`"), "{e}");
    }

    #[test]
    fn partial_read_takes_the_view_tag_and_albedo() {
        let mut a = Aovs::new(2, 1);
        a.tag_mirror = vec![0.75, 0.0];
        a.albedo[0] = [0.25, 0.5, 1.0];
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.exr");
        a.write_exr(&p).unwrap();
        let v = read_tag_albedo(&p, ViewKind::Mirror).unwrap();
        assert_eq!((v.width, v.height), (2, 1));
        assert_eq!(v.tag, vec![0.75, 0.0]);
        assert_eq!(v.albedo.unwrap()[0], [0.25, 0.5, 1.0]);
        let e = read_tag_albedo(&p, ViewKind::Hero).unwrap_err().to_string();
        assert!(e.contains("`tag.hero`"), "{e}");
    }
}
