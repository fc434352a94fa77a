//! `mia eval`: the path-traced renders of a design measured against its targets, as
//! DESIGN.md §6 defines the metrics (the formulas live in the metrics crate), with the
//! design-time scores, time and memory from `design.json` beside them.

use anyhow::{Context, Result};
use metrics::{Printability, ViewMetrics};
use metrics::{SlConfig, SmoothLevel};
use optimizer::TargetConfig;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Everything `mia eval` measures; written as `metrics.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Evaluation {
    pub renders_dir: PathBuf,
    pub mesh: PathBuf,
    pub front: PathBuf,
    pub mirror: PathBuf,
    /// Means over views and angles.
    pub ss: f64,
    /// `None` when the mesh has no colours (a shape-only method) or no pixel was scored.
    pub cs: Option<f64>,
    pub nl: f64,
    pub sl: f64,
    /// Means per view: `direct` and `mirror`.
    pub per_view: HashMap<String, ViewMeans>,
    pub views: Vec<ViewMetrics>,
    pub smooth_level: SmoothLevel,
    pub printability: Printability,
    /// From design.json when the mesh came from `mia design`.
    pub design: Option<DesignFacts>,
    /// Whether the design's method designs colour. `false` for `sa`, `sar` and `hull`, whose
    /// meshes are coloured by projecting the targets only so that the renders look like
    /// them: their `cs` measures that projection, not the method, and the table shows "–".
    #[serde(default = "designed")]
    pub colour_designed: bool,
}

fn designed() -> bool {
    true
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ViewMeans {
    pub ss: f64,
    pub cs: Option<f64>,
    pub nl: f64,
    /// Lowest SS over the sampled angles, and where.
    pub worst_ss: f64,
    pub worst_elevation_deg: f64,
}

/// What the optimizer recorded about the design.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DesignFacts {
    pub method: String,
    pub grid: u64,
    pub iters: u64,
    pub seed: u64,
    /// Design-time SS (IoU) per view from the optimizer's own renderer, and means; CS the
    /// same, or of the printed mesh's colours when those come from the pictures (see
    /// [`design_facts`]).
    pub design_ss: Option<f64>,
    pub design_cs: Option<f64>,
    pub design_iou_direct: Option<f64>,
    pub design_iou_mirror: Option<f64>,
    pub time_s: f64,
    pub peak_rss_bytes: u64,
}

/// Reads the facts `eval` needs from a design.json.
pub fn design_facts(json: &serde_json::Value) -> DesignFacts {
    let f = |v: &serde_json::Value| v.as_f64();
    let dm = &json["design_metrics"];
    let iou_d = f(&dm["direct"]["iou"]);
    let iou_m = f(&dm["mirror"]["iou"]);
    // When the printed colours come from the pictures (`[mesh] colour_from_views`), the
    // field's colours are not what is printed: the design step's own figure for the printed
    // colours is the mesh's (its albedo rasterised at the nominal view, as `mia eval` sees
    // it); older designs, and designs printing the field's colours, report the field's.
    let from_views = !json["mesh"]["colour_from_views"].is_null();
    let mesh_ce = |v: &str| f(&dm["mesh"][v]["colour_error"]).filter(|_| from_views);
    let ce_d = mesh_ce("direct").or_else(|| f(&dm["direct"]["color_error"]));
    let ce_m = mesh_ce("mirror").or_else(|| f(&dm["mirror"]["color_error"]));
    let mean = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some(0.5 * (a + b)),
        _ => None,
    };
    DesignFacts {
        method: json["method"].as_str().unwrap_or("unknown").to_string(),
        grid: json["grid"].as_u64().unwrap_or(0),
        iters: json["iters"].as_u64().unwrap_or(0),
        seed: json["seed"].as_u64().unwrap_or(0),
        design_ss: mean(iou_d, iou_m),
        design_cs: mean(ce_d, ce_m),
        design_iou_direct: iou_d,
        design_iou_mirror: iou_m,
        time_s: f(&json["timings_s"]["total"]).unwrap_or(0.0),
        peak_rss_bytes: json["peak_rss_bytes"].as_u64().unwrap_or(0),
    }
}

/// Loads a design folder's design.json.
pub fn read_design_json(design_dir: &Path) -> Result<serde_json::Value> {
    let path = design_dir.join("design.json");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "{}: cannot read (is this a `mia design` output folder?)",
            path.display()
        )
    })?;
    serde_json::from_str(&text).with_context(|| format!("{}: not valid JSON", path.display()))
}

/// One rendered view as render.json lists it.
struct RenderedView {
    angle: usize,
    view: String,
    exr: PathBuf,
    elevation_deg: f64,
    azimuth_deg: f64,
}

fn rendered_views(renders_dir: &Path) -> Result<Vec<RenderedView>> {
    let path = renders_dir.join("render.json");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "{}: cannot read (is this a `mia render` output folder?)",
            path.display()
        )
    })?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not valid JSON", path.display()))?;
    let angles: Vec<scenes::ViewerAngle> = serde_json::from_value(json["angles"].clone())
        .with_context(|| format!("{}: `angles` is missing or malformed", path.display()))?;
    let outputs = json["outputs"]
        .as_array()
        .with_context(|| format!("{}: `outputs` is missing", path.display()))?;
    let mut out = Vec::new();
    for o in outputs {
        let view = o["view"].as_str().unwrap_or("").to_string();
        if view != "direct" && view != "mirror" {
            continue;
        }
        let angle = o["angle"]
            .as_u64()
            .context("render.json: output without `angle`")? as usize;
        let a = angles.iter().find(|a| a.index == angle).with_context(|| {
            format!(
                "{}: output for angle {angle}, which `angles` lacks",
                path.display()
            )
        })?;
        let exr = o["exr"]
            .as_str()
            .context("render.json: output without `exr`")?;
        out.push(RenderedView {
            angle,
            view,
            exr: renders_dir.join(exr),
            elevation_deg: a.elevation_deg as f64,
            azimuth_deg: a.azimuth_deg as f64,
        });
    }
    anyhow::ensure!(
        !out.is_empty(),
        "{}: lists no direct or mirror view to evaluate",
        path.display()
    );
    Ok(out)
}

fn mean(xs: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Measures the renders in `renders_dir` (a `mia render` folder) of `mesh_path` against the
/// two targets. `targets` should be the design's target config so the masks are the same.
pub fn evaluate(
    renders_dir: &Path,
    mesh_path: &Path,
    front: &Path,
    mirror: &Path,
    targets: &TargetConfig,
    design: Option<DesignFacts>,
    sl: &SlConfig,
) -> Result<Evaluation> {
    // The mesh's own metrics and the views' scores need nothing of each other.
    let (mesh_metrics, scored) = rayon::join(
        || mesh_metrics(mesh_path, sl),
        || score_rendered_views(renders_dir, true, (front, mirror), targets),
    );
    let mesh_metrics = mesh_metrics?;
    evaluate_with(renders_dir, mesh_metrics, scored?, front, mirror, design)
}

/// [`evaluate`] with the mesh's metrics already measured (by [`mesh_metrics`] of the mesh the
/// renders show).
pub fn evaluate_rendered(
    renders_dir: &Path,
    mesh: MeshMetrics,
    front: &Path,
    mirror: &Path,
    targets: &TargetConfig,
    design: Option<DesignFacts>,
) -> Result<Evaluation> {
    let scored = score_rendered_views(renders_dir, true, (front, mirror), targets)?;
    evaluate_with(renders_dir, mesh, scored, front, mirror, design)
}

/// What [`evaluate`] measures of the mesh alone.
#[derive(Debug, Clone)]
pub struct MeshMetrics {
    /// The mesh path the metrics are of.
    pub mesh: PathBuf,
    /// Whether the mesh has vertex colours (else no CS is reported).
    pub coloured: bool,
    pub smooth: SmoothLevel,
    pub printability: Printability,
}

/// Reads a mesh and measures SL and printability side by side ([`metrics_of_mesh`]).
pub fn mesh_metrics(mesh_path: &Path, sl: &SlConfig) -> Result<MeshMetrics> {
    let mesh = scenes::read_mesh(mesh_path)?;
    metrics_of_mesh(&mesh, mesh_path, sl)
}

/// [`mesh_metrics`] of a mesh already read from `mesh_path`: one topology for both, then SL
/// and printability side by side (the printability checks are serial, so they run beside the
/// parallel SL instead of after it).
pub fn metrics_of_mesh(
    mesh: &scenes::TriangleMesh,
    mesh_path: &Path,
    sl: &SlConfig,
) -> Result<MeshMetrics> {
    // Both need indices in range.
    mesh.validate().map_err(|defect| {
        anyhow::anyhow!(
            "{}: {}",
            mesh_path.display(),
            metrics::MetricsError::InvalidMesh(defect.to_string())
        )
    })?;
    let topo = metrics::Topology::new(mesh);
    let (smooth, printability) = rayon::join(
        || metrics::smooth_level_of(mesh, &topo, sl),
        || metrics::printability_of(mesh, &topo, &Default::default()),
    );
    Ok(MeshMetrics {
        mesh: mesh_path.to_path_buf(),
        coloured: mesh.colours.is_some(),
        smooth,
        printability,
    })
}

/// [`evaluate`] from the mesh metrics (computed earlier, perhaps while the renders ran) and
/// the views' scores (`score_rendered_views` with CS kept; dropped here for a mesh without
/// colours).
fn evaluate_with(
    renders_dir: &Path,
    mesh: MeshMetrics,
    mut scored: Vec<ViewMetrics>,
    front: &Path,
    mirror: &Path,
    design: Option<DesignFacts>,
) -> Result<Evaluation> {
    if !mesh.coloured {
        for m in &mut scored {
            m.cs = None;
        }
    }
    let MeshMetrics {
        mesh: mesh_path,
        smooth,
        printability,
        ..
    } = mesh;
    let mut per_view = HashMap::new();
    for name in ["direct", "mirror"] {
        let vs: Vec<&ViewMetrics> = scored.iter().filter(|m| m.view == name).collect();
        if vs.is_empty() {
            continue;
        }
        let worst = vs
            .iter()
            .min_by(|a, b| a.ss.total_cmp(&b.ss))
            .expect("non-empty");
        per_view.insert(
            name.to_string(),
            ViewMeans {
                ss: mean(vs.iter().map(|m| m.ss)).unwrap_or(0.0),
                cs: mean(vs.iter().filter_map(|m| m.cs)),
                nl: mean(vs.iter().map(|m| m.nl)).unwrap_or(0.0),
                worst_ss: worst.ss,
                worst_elevation_deg: worst.elevation_deg,
            },
        );
    }
    let colour_designed = design
        .as_ref()
        .and_then(|d| optimizer::Method::parse(&d.method))
        .is_none_or(|m| m.designs_colour());
    Ok(Evaluation {
        colour_designed,
        renders_dir: renders_dir.to_path_buf(),
        mesh: mesh_path,
        front: front.to_path_buf(),
        mirror: mirror.to_path_buf(),
        ss: mean(scored.iter().map(|m| m.ss)).unwrap_or(0.0),
        cs: mean(scored.iter().filter_map(|m| m.cs)),
        nl: mean(scored.iter().map(|m| m.nl)).unwrap_or(0.0),
        sl: smooth.sl,
        per_view,
        views: scored,
        smooth_level: smooth,
        printability,
        design,
    })
}

/// SS, CS and NL of every rendered view against its target, sorted by angle then view; CS
/// is `None` for a mesh without colours.
fn score_rendered_views(
    renders_dir: &Path,
    coloured: bool,
    (front, mirror): (&Path, &Path),
    targets: &TargetConfig,
) -> Result<Vec<ViewMetrics>> {
    let views = rendered_views(renders_dir)?;
    let mut cache: HashMap<(String, usize, usize), optimizer::Target> = HashMap::new();
    let mut scored = Vec::with_capacity(views.len());
    for v in &views {
        let aovs = pathtracer::film::read_aovs(&v.exr)
            .map_err(|e| anyhow::anyhow!("{}: {e}", v.exr.display()))?;
        let target_path = if v.view == "direct" { front } else { mirror };
        let key = (v.view.clone(), aovs.width, aovs.height);
        if !cache.contains_key(&key) {
            let t = optimizer::load_target_with(
                target_path,
                aovs.width as u32,
                aovs.height as u32,
                targets,
            )?;
            cache.insert(key.clone(), t);
        }
        let t = &cache[&key];
        let tag = if v.view == "direct" {
            &aovs.tag_direct
        } else {
            &aovs.tag_mirror
        };
        let s = metrics::evaluate_view(
            tag,
            &aovs.albedo,
            &t.mask,
            &t.colour,
            aovs.width,
            aovs.height,
        )
        .map_err(|e| anyhow::anyhow!("{}: {e}", v.exr.display()))?;
        let mut m = s.to_view_metrics(v.angle, v.elevation_deg, v.azimuth_deg, &v.view);
        if !coloured {
            m.cs = None;
        }
        scored.push(m);
    }
    scored.sort_by(|a, b| (a.angle_index, &a.view).cmp(&(b.angle_index, &b.view)));
    Ok(scored)
}

/// The views of an `evaluate` without its mesh metrics (SL, printability): what a second
/// render of the same mesh (the nominal view beside the range) needs.
pub fn evaluate_views_only(
    renders_dir: &Path,
    coloured: bool,
    (front, mirror): (&Path, &Path),
    targets: &TargetConfig,
) -> Result<ViewScores> {
    let views = score_rendered_views(renders_dir, coloured, (front, mirror), targets)?;
    Ok(ViewScores {
        ss: mean(views.iter().map(|m| m.ss)).unwrap_or(0.0),
        cs: mean(views.iter().filter_map(|m| m.cs)),
        views,
    })
}

/// What `evaluate_views_only` measured: the means over the views, and each view.
#[derive(Debug, Clone)]
pub struct ViewScores {
    pub ss: f64,
    pub cs: Option<f64>,
    pub views: Vec<ViewMetrics>,
}

impl ViewScores {
    /// Mean SS of one view kind (`direct`, `mirror`); 0 when it was not rendered.
    pub fn view_ss(&self, name: &str) -> f64 {
        mean(self.views.iter().filter(|m| m.view == name).map(|m| m.ss)).unwrap_or(0.0)
    }
}

/// `mia eval --design DIR --renders RDIR`: reads the targets, mesh and target config from the
/// design's `design.json`.
pub fn evaluate_design(design_dir: &Path, renders_dir: &Path) -> Result<Evaluation> {
    let json = read_design_json(design_dir)?;
    let path_of = |key: &str| -> Result<PathBuf> {
        json["inputs"][key]["path"]
            .as_str()
            .map(PathBuf::from)
            .with_context(|| {
                format!(
                    "{}: `inputs.{key}.path` is missing",
                    design_dir.join("design.json").display()
                )
            })
    };
    let targets: TargetConfig =
        serde_json::from_value(json["config"]["targets"].clone()).unwrap_or_default();
    let mesh = design_dir.join("design.ply");
    evaluate(
        renders_dir,
        &mesh,
        &path_of("front")?,
        &path_of("mirror")?,
        &targets,
        Some(design_facts(&json)),
        &sl_config_of_design(design_dir, &json)?,
    )
}

/// The SL scale of a design: from the design cube of the scene it was made in (design.json's
/// `scene`; the README's default scene when it was made in the built-in one).
fn sl_config_of_design(design_dir: &Path, json: &serde_json::Value) -> Result<SlConfig> {
    let scene = match json["scene"].as_str() {
        Some(path) => scenes::Scene::load(Path::new(path)).with_context(|| {
            format!(
                "{}: the scene it names (needed for the scale of SL)",
                design_dir.join("design.json").display()
            )
        })?,
        None => scenes::Scene::parse(
            include_str!("../../scenes/desk_mirror.toml"),
            Path::new("desk_mirror.toml"),
        )
        .context("the built-in scene")?,
    };
    Ok(SlConfig::for_extent(f64::from(scene.object.extent)))
}

impl Evaluation {
    /// A short table for the terminal.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let shown = self.colour_designed;
        let cs = |c: Option<f64>| {
            c.filter(|_| shown)
                .map_or("–".to_string(), |c| format!("{c:.3}"))
        };
        s.push_str(&format!(
            "{:<8} {:>6} {:>6} {:>6} {:>8}\n",
            "view", "SS ↑", "CS ↓", "NL ↓", "worst SS"
        ));
        for name in ["direct", "mirror"] {
            if let Some(v) = self.per_view.get(name) {
                s.push_str(&format!(
                    "{:<8} {:>6.3} {:>6} {:>6.3} {:>5.3} at {:.1}°\n",
                    name,
                    v.ss,
                    cs(v.cs),
                    v.nl,
                    v.worst_ss,
                    v.worst_elevation_deg
                ));
            }
        }
        s.push_str(&format!(
            "{:<8} {:>6.3} {:>6} {:>6.3}   SL {:.3}\n",
            "mean",
            self.ss,
            cs(self.cs),
            self.nl,
            self.sl
        ));
        if let Some(d) = &self.design {
            s.push_str(&format!(
                "design-time (optimizer's renderer): SS {}  CS {}   design time {:.1} s, peak memory {:.0} MB\n",
                d.design_ss.map_or("–".into(), |x| format!("{x:.3}")),
                cs(d.design_cs),
                d.time_s,
                d.peak_rss_bytes as f64 / 1e6
            ));
        }
        if !self.colour_designed {
            let method = self
                .design
                .as_ref()
                .map_or("the method", |d| d.method.as_str());
            s.push_str(&format!(
                "CS –: {method} designs no colour (its mesh carries the targets projected onto it, for the renders only; metrics.json keeps that projection's CS)\n"
            ));
        }
        let p = &self.printability;
        s.push_str(&format!(
            "printability: {} component(s), {}, {} non-manifold edge(s), volume {:.2} cm³, area {:.2} cm², thinnest wall ≈ {:.2} mm\n",
            p.components,
            if p.watertight { "watertight" } else { "NOT watertight" },
            p.non_manifold_edges,
            p.volume_cm3,
            p.area_cm2,
            p.thinnest_wall_mm
        ));
        s
    }
}
