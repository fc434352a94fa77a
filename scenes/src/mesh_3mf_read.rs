//! Reading 3MF files written by `mia export` back into scene coordinates ([`read_3mf`]): the
//! model part named by `_rels/.rels`, parsed with `quick-xml`; every build item (with its
//! transform, through components); colours from colour groups and base materials (per
//! triangle corner: `pid`/`p1`–`p3`, or the object's default); the `mia:export` frame. A file
//! without that frame is refused: its units are known but not where it stands in the scene.

use crate::mesh::TriangleMesh;
use crate::mesh_3mf::FRAME_METADATA;
use crate::mesh_io::MeshError;
use crate::print_frame::{PrintFrame, PRINT_FRAME_MARKER};
use glam::{DAffine3, DMat3, DVec3, Vec3};
use quick_xml::events::{BytesStart, Event};
use std::collections::HashMap;
use std::io::{self, Read, Seek};
use std::path::Path;
fn malformed(path: &Path, message: impl Into<String>) -> MeshError {
    MeshError::Malformed {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// One mesh object of the model part, with the colour of each triangle corner.
#[derive(Default)]
struct Object {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    corner_colours: Vec<Option<[[f32; 3]; 3]>>,
    /// Components (object id, transform) for a component object.
    components: Vec<(u32, DAffine3)>,
}

/// What the model part holds.
#[derive(Default)]
struct Model {
    unit: Option<String>,
    frame_line: Option<String>,
    groups: HashMap<u32, Vec<[f32; 3]>>,
    objects: HashMap<u32, Object>,
    items: Vec<(u32, DAffine3)>,
}

fn parse_hex_colour(s: &str) -> Option<[f32; 3]> {
    let h = s.strip_prefix('#')?;
    if h.len() != 6 && h.len() != 8 {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(h.get(i..i + 2)?, 16).ok();
    Some([byte(0)?, byte(2)?, byte(4)?].map(|b| b as f32 / 255.0))
}

/// A 3MF transform: 12 numbers, row-vector convention (`[x y z 1] · M`).
fn parse_transform(s: &str) -> Option<DAffine3> {
    let v: Vec<f64> = s
        .split_whitespace()
        .map(|x| x.parse().ok())
        .collect::<Option<_>>()?;
    if v.len() != 12 || v.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let m = DMat3::from_cols(
        DVec3::new(v[0], v[1], v[2]),
        DVec3::new(v[3], v[4], v[5]),
        DVec3::new(v[6], v[7], v[8]),
    );
    Some(DAffine3::from_mat3_translation(
        m,
        DVec3::new(v[9], v[10], v[11]),
    ))
}

fn attributes(e: &BytesStart, path: &Path) -> Result<HashMap<String, String>, MeshError> {
    let mut out = HashMap::new();
    for a in e.attributes() {
        let a = a.map_err(|err| malformed(path, format!("malformed XML attribute: {err}")))?;
        let key = a.key.local_name().as_ref().to_string();
        let value = a
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|err| malformed(path, format!("malformed XML attribute value: {err}")))?;
        out.insert(key, value.into_owned());
    }
    Ok(out)
}

fn parse_model(xml: &str, path: &Path) -> Result<Model, MeshError> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut model = Model::default();
    let mut group: Option<(u32, Vec<[f32; 3]>)> = None;
    let mut object: Option<(u32, Object, Option<u32>, Option<u32>)> = None;
    let mut metadata_name: Option<String> = None;
    let num = |attrs: &HashMap<String, String>, key: &str| -> Result<Option<u32>, MeshError> {
        attrs
            .get(key)
            .map(|v| {
                v.trim().parse::<u32>().map_err(|_| {
                    malformed(path, format!("attribute {key}=\"{v}\" is not an index"))
                })
            })
            .transpose()
    };
    loop {
        let event = reader
            .read_event()
            .map_err(|e| malformed(path, format!("malformed 3MF model XML: {e}")))?;
        match event {
            Event::Start(e) | Event::Empty(e) => {
                let name = e.local_name().as_ref().to_string();
                let attrs = attributes(&e, path)?;
                match name.as_str() {
                    "model" => model.unit = attrs.get("unit").cloned(),
                    "metadata" => metadata_name = attrs.get("name").cloned(),
                    "colorgroup" | "basematerials" => {
                        group = Some((num(&attrs, "id")?.unwrap_or(0), Vec::new()))
                    }
                    "color" | "base" => {
                        let key = if name == "color" {
                            "color"
                        } else {
                            "displaycolor"
                        };
                        if let (Some((_, g)), Some(v)) = (&mut group, attrs.get(key)) {
                            let c = parse_hex_colour(v).ok_or_else(|| {
                                malformed(path, format!("colour `{v}` is not #RRGGBB"))
                            })?;
                            g.push(c);
                        }
                    }
                    "object" => {
                        let id = num(&attrs, "id")?.unwrap_or(0);
                        object = Some((
                            id,
                            Object::default(),
                            num(&attrs, "pid")?,
                            num(&attrs, "pindex")?,
                        ));
                    }
                    "vertex" => {
                        let (_, o, _, _) = object
                            .as_mut()
                            .ok_or_else(|| malformed(path, "a vertex outside an object"))?;
                        let mut p = [0f32; 3];
                        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                            p[k] = attrs
                                .get(*axis)
                                .and_then(|v| v.trim().parse::<f32>().ok())
                                .ok_or_else(|| {
                                    malformed(
                                        path,
                                        format!(
                                            "vertex {} lacks a numeric `{axis}`",
                                            o.positions.len()
                                        ),
                                    )
                                })?;
                        }
                        o.positions.push(Vec3::from_array(p));
                    }
                    "triangle" => {
                        let (_, o, obj_pid, obj_pindex) = object
                            .as_mut()
                            .ok_or_else(|| malformed(path, "a triangle outside an object"))?;
                        let i = o.triangles.len();
                        let mut v = [0u32; 3];
                        for (k, key) in ["v1", "v2", "v3"].iter().enumerate() {
                            v[k] = num(&attrs, key)?.ok_or_else(|| {
                                malformed(path, format!("triangle {i} lacks `{key}`"))
                            })?;
                        }
                        o.triangles.push(v);
                        let pid = num(&attrs, "pid")?.or(*obj_pid);
                        let p1 = num(&attrs, "p1")?.or(*obj_pindex);
                        let colours = match (pid, p1) {
                            (Some(pid), Some(p1)) => {
                                let g = model.groups.get(&pid).ok_or_else(|| {
                                    malformed(
                                        path,
                                        format!("triangle {i} names property group {pid}, which is not defined before it"),
                                    )
                                })?;
                                let p2 = num(&attrs, "p2")?.unwrap_or(p1);
                                let p3 = num(&attrs, "p3")?.unwrap_or(p1);
                                let get = |p: u32| {
                                    g.get(p as usize).copied().ok_or_else(|| {
                                        malformed(
                                            path,
                                            format!("triangle {i} names colour {p} of group {pid}, which has {}", g.len()),
                                        )
                                    })
                                };
                                Some([get(p1)?, get(p2)?, get(p3)?])
                            }
                            _ => None,
                        };
                        o.corner_colours.push(colours);
                    }
                    "component" => {
                        let (_, o, _, _) = object
                            .as_mut()
                            .ok_or_else(|| malformed(path, "a component outside an object"))?;
                        let id = num(&attrs, "objectid")?
                            .ok_or_else(|| malformed(path, "a component lacks `objectid`"))?;
                        o.components.push((id, transform_of(&attrs, path)?));
                    }
                    "item" => {
                        let id = num(&attrs, "objectid")?
                            .ok_or_else(|| malformed(path, "a build item lacks `objectid`"))?;
                        model.items.push((id, transform_of(&attrs, path)?));
                    }
                    _ => {}
                }
            }
            Event::Text(t) => {
                if let Some(name) = &metadata_name {
                    if name == FRAME_METADATA {
                        // The frame line holds no entity references, so one text event.
                        let text = t.xml10_content();
                        model.frame_line = Some(text.trim().to_string());
                    }
                }
            }
            Event::End(e) => match e.local_name().as_ref() {
                "metadata" => metadata_name = None,
                "colorgroup" | "basematerials" => {
                    if let Some((id, g)) = group.take() {
                        model.groups.insert(id, g);
                    }
                }
                "object" => {
                    if let Some((id, o, _, _)) = object.take() {
                        model.objects.insert(id, o);
                    }
                }
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    Ok(model)
}

fn transform_of(attrs: &HashMap<String, String>, path: &Path) -> Result<DAffine3, MeshError> {
    match attrs.get("transform") {
        None => Ok(DAffine3::IDENTITY),
        Some(t) => parse_transform(t)
            .ok_or_else(|| malformed(path, format!("transform `{t}` needs 12 numbers"))),
    }
}

/// Flattened build: positions, triangles and each triangle's corner colours.
type Flat = (Vec<Vec3>, Vec<[u32; 3]>, Vec<Option<[[f32; 3]; 3]>>);

/// Appends object `id` (and its components), transformed by `m`, to the output lists.
fn flatten(
    model: &Model,
    id: u32,
    m: DAffine3,
    depth: usize,
    out: &mut Flat,
    path: &Path,
) -> Result<(), MeshError> {
    if depth > 16 {
        return Err(malformed(path, "components nest deeper than 16 levels"));
    }
    let o = model
        .objects
        .get(&id)
        .ok_or_else(|| malformed(path, format!("object {id} is referenced but not defined")))?;
    let offset = out.0.len() as u32;
    let n = o.positions.len() as u32;
    out.0.extend(
        o.positions
            .iter()
            .map(|p| m.transform_point3(p.as_dvec3()).as_vec3()),
    );
    for (i, t) in o.triangles.iter().enumerate() {
        if let Some(&bad) = t.iter().find(|&&v| v >= n) {
            return Err(MeshError::Invalid {
                path: path.to_path_buf(),
                message: format!(
                    "object {id} triangle {i} refers to vertex {bad} but the object has only {n} vertices"
                ),
            });
        }
        out.1.push(t.map(|v| v + offset));
    }
    out.2.extend(o.corner_colours.iter().copied());
    for &(child, cm) in &o.components {
        flatten(model, child, m * cm, depth + 1, out, path)?;
    }
    Ok(())
}

/// The part name of the 3D model, from `_rels/.rels` (default `3D/3dmodel.model`).
fn model_part<R: Read + Seek>(zip: &mut zip::ZipArchive<R>) -> String {
    let mut rels = String::new();
    let found = zip
        .by_name("_rels/.rels")
        .ok()
        .and_then(|mut f| f.read_to_string(&mut rels).ok());
    if found.is_some() {
        let mut reader = quick_xml::Reader::from_str(&rels);
        while let Ok(event) = reader.read_event() {
            match event {
                Event::Start(e) | Event::Empty(e) if e.local_name().as_ref() == "Relationship" => {
                    let mut target = None;
                    let mut is_model = false;
                    for a in e.attributes().flatten() {
                        let v = a.value.to_string();
                        match a.key.local_name().as_ref() {
                            "Target" => target = Some(v),
                            "Type" => is_model = v.ends_with("/3dmodel"),
                            _ => {}
                        }
                    }
                    if let (true, Some(t)) = (is_model, target) {
                        return t.trim_start_matches('/').to_string();
                    }
                }
                Event::Eof => break,
                _ => {}
            }
        }
    }
    "3D/3dmodel.model".to_string()
}

/// Reads a 3MF file written by `mia export` (or any 3MF that carries the `mia:export` frame)
/// and returns the mesh in scene coordinates, with per-vertex colours where the file has
/// colours (vertices are split where neighbouring triangles give a corner different colours).
pub fn read_3mf(path: &Path) -> Result<TriangleMesh, MeshError> {
    let file = std::fs::File::open(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut zip = zip::ZipArchive::new(io::BufReader::new(file))
        .map_err(|e| malformed(path, format!("not a 3MF package (ZIP): {e}")))?;
    let part = model_part(&mut zip);
    let mut xml = String::new();
    zip.by_name(&part)
        .map_err(|e| {
            malformed(
                path,
                format!("3MF package lacks its model part `{part}`: {e}"),
            )
        })?
        .read_to_string(&mut xml)
        .map_err(|e| malformed(path, format!("cannot read the model part `{part}`: {e}")))?;
    let model = parse_model(&xml, path)?;
    let frame_line = model.frame_line.as_deref().ok_or_else(|| {
        malformed(
            path,
            format!(
                "no `{FRAME_METADATA}` metadata: the file's units are known but not where it stands in the scene; \
                 render the design's scene-coordinate design.ply, or a file written by `mia export`"
            ),
        )
    })?;
    let frame = PrintFrame::parse_line(frame_line).map_err(|e| malformed(path, e.to_string()))?;
    let unit = model.unit.as_deref().unwrap_or("millimeter");
    if unit != frame.unit.three_mf_name() {
        return Err(malformed(
            path,
            format!(
                "the model's unit is `{unit}` but its {PRINT_FRAME_MARKER} frame says {}: the file was changed after export",
                frame.unit.name()
            ),
        ));
    }
    if model.items.is_empty() {
        return Err(malformed(path, "the 3MF build has no items"));
    }
    let mut out = (Vec::new(), Vec::new(), Vec::new());
    for &(id, m) in &model.items {
        flatten(&model, id, m, 0, &mut out, path)?;
    }
    let (positions, triangles, corner_colours) = out;
    let positions: Vec<Vec3> = positions.into_iter().map(|q| frame.to_scene(q)).collect();
    let any = corner_colours.iter().any(|c| c.is_some());
    if !any {
        return Ok(TriangleMesh {
            positions,
            colours: None,
            triangles,
        });
    }
    if let Some(i) = corner_colours.iter().position(|c| c.is_none()) {
        return Err(malformed(
            path,
            format!("triangle {i} has no colour while others have"),
        ));
    }
    // One vertex per (position, colour) pair.
    let mut index: HashMap<(u32, [u8; 3]), u32> = HashMap::new();
    let mut mesh = TriangleMesh::default();
    let mut colours = Vec::new();
    for (t, c) in triangles.iter().zip(&corner_colours) {
        let c = c.expect("checked above");
        let mut tri = [0u32; 3];
        for k in 0..3 {
            let key = (t[k], c[k].map(|x| (x * 255.0).round() as u8));
            tri[k] = *index.entry(key).or_insert_with(|| {
                mesh.positions.push(positions[t[k] as usize]);
                colours.push(c[k]);
                mesh.positions.len() as u32 - 1
            });
        }
        mesh.triangles.push(tri);
    }
    mesh.colours = Some(colours);
    Ok(mesh)
}
