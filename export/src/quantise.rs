//! Quantising a design's vertex colours to the few filaments of a multi-material printer:
//! k-means in CIELAB (k-means++ seeding from a seeded generator, then Lloyd iterations), or
//! the nearest colour of a user's palette (the filaments loaded in the printer). Every vertex
//! counts with its share of the surface (a third of its triangles' area), so the palette
//! follows what is seen, not where the mesh happens to be fine.

use crate::error::ExportError;
use crate::lab::{delta_e, lab_to_srgb, srgb_to_lab};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenes::TriangleMesh;
use serde::{Deserialize, Serialize};

/// Parameters of the k-means palette.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QuantiseConfig {
    /// Most Lloyd iterations (default 100); the loop stops earlier when no label changes.
    pub iterations: usize,
    /// Seed of the k-means++ seeding (default 0).
    pub seed: u64,
}

impl Default for QuantiseConfig {
    fn default() -> Self {
        QuantiseConfig {
            iterations: 100,
            seed: 0,
        }
    }
}

/// Where the filament colours come from.
#[derive(Debug, Clone, PartialEq)]
pub enum PaletteSource {
    /// K colours chosen by k-means in CIELAB.
    KMeans(usize),
    /// The user's filaments, sRGB in [0, 1].
    Fixed(Vec<[f32; 3]>),
}

/// A quantised colour field.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantised {
    /// Filament colours, sRGB in [0, 1].
    pub palette: Vec<[f32; 3]>,
    /// Filament of each vertex.
    pub labels: Vec<u8>,
    /// Area-weighted mean ΔE (CIELAB 1976) between each vertex colour and its filament.
    pub mean_delta_e: f64,
    /// Area-weighted mean over RGB of |colour − filament| (sRGB in [0, 1], as CS measures).
    pub mean_abs_rgb: f64,
    /// Share of the surface on each filament.
    pub surface_share: Vec<f64>,
}

/// Parses `#RRGGBB,#RRGGBB,…` (the `#` optional, spaces allowed).
pub fn parse_palette(text: &str) -> Result<Vec<[f32; 3]>, ExportError> {
    let colours: Vec<[f32; 3]> = text
        .split(',')
        .map(|item| {
            let h = item.trim().trim_start_matches('#');
            let bad = || ExportError::Palette(format!("`{}` is not #RRGGBB", item.trim()));
            if h.len() != 6 || !h.chars().all(|c| c.is_ascii_hexdigit()) {
                return Err(bad());
            }
            let byte = |i: usize| u8::from_str_radix(&h[i..i + 2], 16).map_err(|_| bad());
            Ok([byte(0)?, byte(2)?, byte(4)?].map(|b| b as f32 / 255.0))
        })
        .collect::<Result<_, _>>()?;
    check_count(colours.len())?;
    Ok(colours)
}

fn check_count(k: usize) -> Result<(), ExportError> {
    if !(1..=scenes::Painting::MAX_FILAMENTS).contains(&k) {
        return Err(ExportError::Palette(format!(
            "{k} filaments; 1 to {} are supported",
            scenes::Painting::MAX_FILAMENTS
        )));
    }
    Ok(())
}

/// Each vertex's share of the surface: a third of the area of every triangle using it.
pub fn vertex_areas(mesh: &TriangleMesh) -> Vec<f64> {
    let mut w = vec![0.0; mesh.positions.len()];
    for (i, t) in mesh.triangles.iter().enumerate() {
        let a = 0.5 * mesh.face_normal(i).as_dvec3().length() / 3.0;
        for &v in t {
            w[v as usize] += a;
        }
    }
    w
}

fn nearest(centres: &[[f64; 3]], c: [f64; 3]) -> (usize, f64) {
    centres
        .iter()
        .enumerate()
        .map(|(k, &m)| (k, delta_e(m, c)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("at least one centre")
}

/// Quantises `mesh`'s vertex colours.
pub fn quantise(
    mesh: &TriangleMesh,
    source: &PaletteSource,
    cfg: &QuantiseConfig,
) -> Result<Quantised, ExportError> {
    let colours = mesh.colours.as_ref().ok_or(ExportError::NoColours)?;
    let labs: Vec<[f64; 3]> = colours.iter().map(|&c| srgb_to_lab(c)).collect();
    let weights = vertex_areas(mesh);
    let centres = match source {
        PaletteSource::Fixed(p) => {
            check_count(p.len())?;
            p.iter().map(|&c| srgb_to_lab(c)).collect()
        }
        PaletteSource::KMeans(k) => {
            check_count(*k)?;
            kmeans(&labs, &weights, *k, cfg)
        }
    };
    let palette: Vec<[f32; 3]> = match source {
        PaletteSource::Fixed(p) => p.clone(),
        PaletteSource::KMeans(_) => centres.iter().map(|&c| lab_to_srgb(c)).collect(),
    };
    let labels: Vec<u8> = labs.iter().map(|&c| nearest(&centres, c).0 as u8).collect();
    let total: f64 = weights.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let mut share = vec![0.0; palette.len()];
    let (mut de, mut rgb) = (0.0, 0.0);
    for (i, &l) in labels.iter().enumerate() {
        let w = weights[i];
        share[l as usize] += w / total;
        de += w * delta_e(labs[i], srgb_to_lab(palette[l as usize]));
        rgb += w
            * (0..3)
                .map(|c| (colours[i][c] - palette[l as usize][c]).abs() as f64)
                .sum::<f64>()
            / 3.0;
    }
    Ok(Quantised {
        palette,
        labels,
        mean_delta_e: de / total,
        mean_abs_rgb: rgb / total,
        surface_share: share,
    })
}

/// Weighted k-means in CIELAB; returns the centres (fewer distinct colours than `k` leave
/// duplicates, which then hold no vertex).
fn kmeans(points: &[[f64; 3]], weights: &[f64], k: usize, cfg: &QuantiseConfig) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x6B6D_6561_6E73);
    let pick = |rng: &mut ChaCha8Rng, score: &[f64]| -> usize {
        let total: f64 = score.iter().sum();
        if total <= 0.0 {
            return 0;
        }
        let mut r = rng.random::<f64>() * total;
        for (i, &s) in score.iter().enumerate() {
            r -= s;
            if r <= 0.0 {
                return i;
            }
        }
        score.len() - 1
    };
    // k-means++: the first centre by weight, each next by weight × squared distance.
    let mut centres = vec![points[pick(&mut rng, weights)]];
    while centres.len() < k {
        let score: Vec<f64> = points
            .iter()
            .zip(weights)
            .map(|(&p, &w)| w * nearest(&centres, p).1.powi(2))
            .collect();
        centres.push(points[pick(&mut rng, &score)]);
    }
    let mut labels = vec![usize::MAX; points.len()];
    for _ in 0..cfg.iterations {
        let mut changed = false;
        for (i, &p) in points.iter().enumerate() {
            let l = nearest(&centres, p).0;
            changed |= l != labels[i];
            labels[i] = l;
        }
        if !changed {
            break;
        }
        let mut sum = vec![[0.0; 3]; k];
        let mut wsum = vec![0.0; k];
        for (i, &l) in labels.iter().enumerate() {
            for c in 0..3 {
                sum[l][c] += weights[i] * points[i][c];
            }
            wsum[l] += weights[i];
        }
        for j in 0..k {
            if wsum[j] > 0.0 {
                centres[j] = sum[j].map(|s| s / wsum[j]);
            }
        }
    }
    centres
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn two_tone() -> TriangleMesh {
        // A box whose low corners are red-ish and high corners blue-ish, with noise.
        let mut m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        m.colours = Some(
            m.positions
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let e = (i as f32) * 0.01;
                    if p.y < 0.5 {
                        [0.9 - e, 0.1 + e, 0.1]
                    } else {
                        [0.1, 0.2 + e, 0.9 - e]
                    }
                })
                .collect(),
        );
        m
    }

    #[test]
    fn kmeans_separates_two_colours_deterministically() {
        let m = two_tone();
        let cfg = QuantiseConfig::default();
        let q = quantise(&m, &PaletteSource::KMeans(2), &cfg).unwrap();
        for (i, p) in m.positions.iter().enumerate() {
            let other = m
                .positions
                .iter()
                .position(|o| (o.y < 0.5) == (p.y < 0.5))
                .unwrap();
            assert_eq!(q.labels[i], q.labels[other]);
        }
        assert_ne!(q.labels[0], q.labels[2], "low and high corners differ");
        assert!(q.mean_delta_e < 5.0, "{}", q.mean_delta_e);
        assert!((q.surface_share.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert_eq!(q, quantise(&m, &PaletteSource::KMeans(2), &cfg).unwrap());
        // One filament: everything on it, with a large error.
        let one = quantise(&m, &PaletteSource::KMeans(1), &cfg).unwrap();
        assert!(one.labels.iter().all(|&l| l == 0) && one.mean_delta_e > 30.0);
    }

    #[test]
    fn fixed_palette_takes_the_nearest_filament() {
        let m = two_tone();
        let palette = parse_palette("#FFFFFF, #0000ff,#ff0000").unwrap();
        let q = quantise(
            &m,
            &PaletteSource::Fixed(palette.clone()),
            &Default::default(),
        )
        .unwrap();
        assert_eq!(q.palette, palette);
        assert_eq!(q.labels[0], 2); // red
        assert_eq!(q.labels[2], 1); // blue
        assert!(parse_palette("#12345")
            .unwrap_err()
            .to_string()
            .contains("#12345"));
        assert!(parse_palette("zz0000").is_err());
        let many = vec!["#000000"; 17].join(",");
        assert!(parse_palette(&many)
            .unwrap_err()
            .to_string()
            .contains("17 filaments"));
    }
}
