//! Cut files: one drawing per panel type in `cut/` — `T001.dxf` for CAD and cutting tables,
//! `T001.svg` for a browser — of the mother panel as it is cut, in mm, seen from outside the
//! surface: its outline, its corners A, B, C (the nodes `node_a`, `node_b`, `node_c` of
//! panels.csv take them), its edge lengths along the edges (a = BC the shortest, b = CA, c = AB the
//! longest), its corner angles, and the type's id, count, hands and how many slots take it
//! turned over.

use std::io::Write;
use std::path::{Path, PathBuf};

use dxf::entities::{Entity, EntityType, LwPolyline, Text};
use dxf::enums::{AcadVersion, DrawingUnits, HorizontalTextJustification, Units, VerticalTextJustification};
use dxf::tables::Layer;
use dxf::{Color, Drawing, LwPolylineVertex, Point};
use glam::DVec2;
use rayon::prelude::*;

use super::atomic::{write_atomic, WriteError};
use crate::panels::PanelLayout;

/// The folder of the cut files inside the output folder.
pub const CUT_FOLDER: &str = "cut";

/// One type's cut drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct CutSheet {
    /// The type id, `T001`…
    pub label: String,
    /// Corners A, B, C in the drawing's plane, mm: the long edge AB (or BA, mirrored) on the
    /// x axis, C above it; the face towards the viewer faces outside in the slots "as drawn".
    pub corners: [DVec2; 3],
    /// Whether the drawing is the mirror image of the mother's outline (a left-handed type).
    pub mirrored: bool,
    pub count: usize,
    /// Members per hand (`R`, `L`, `S`).
    pub hands: [usize; 3],
    /// Slots that take the panel as drawn, and turned over.
    pub as_drawn: usize,
    pub turned_over: usize,
    pub area_mm2: f64,
}

impl CutSheet {
    /// Edge lengths a = BC, b = CA, c = AB, mm.
    pub fn edges(&self) -> [f64; 3] {
        let [a, b, c] = self.corners;
        [b.distance(c), c.distance(a), a.distance(b)]
    }

    /// Corner angles at A, B, C, degrees.
    pub fn angles_deg(&self) -> [f64; 3] {
        let c = self.corners;
        [0, 1, 2].map(|k| (c[(k + 1) % 3] - c[k]).angle_to(c[(k + 2) % 3] - c[k]).abs().to_degrees())
    }
}

/// The cut sheet of every type.
///
/// # Complexity
/// O(panels + types).
pub fn cut_sheets(layout: &PanelLayout) -> Vec<CutSheet> {
    let mirrored = layout.drawn_mirrored();
    let mut turned = vec![0usize; layout.types.len()];
    for p in 0..layout.panel_count() {
        turned[layout.panel_type[p] as usize] += usize::from(layout.turned_over(p, &mirrored));
    }
    layout
        .types
        .iter()
        .zip(mirrored)
        .zip(turned)
        .map(|((t, mirrored), turned_over)| {
            let o = t.mother.outline;
            let l = t.mother.edges_mm[2];
            // mirrored in the perpendicular bisector of the long edge: A and B change places
            let corners = if mirrored { o.map(|p| DVec2::new(l - p.x, p.y)) } else { o };
            CutSheet {
                label: t.label.clone(),
                corners,
                mirrored,
                count: t.count,
                hands: t.hands,
                as_drawn: t.count - turned_over,
                turned_over,
                area_mm2: t.mother.area_mm2,
            }
        })
        .collect()
}

/// What every drawing states besides its own type.
#[derive(Debug, Clone)]
pub struct CutContext {
    /// The design's name (the input file).
    pub project: String,
    pub tolerance_mm: f64,
    /// `same` or `distinct`.
    pub handedness: &'static str,
}

/// A text placed in the drawing: position (mm), height (mm), rotation (degrees), centred.
struct Label {
    at: DVec2,
    height: f64,
    rotation_deg: f64,
    text: String,
}

/// The drawing's texts: corner letters outside the corners, edge lengths inside along the
/// edges, corner angles inside the corners, the type's lines below the long edge.
fn labels(sheet: &CutSheet, context: &CutContext, degree: &str) -> Vec<Label> {
    let c = sheet.corners;
    let [a, b, e] = sheet.edges();
    let h = (e / 40.0).max(4.0);
    let centroid = (c[0] + c[1] + c[2]) / 3.0;
    let mut out = Vec::new();
    let angles = sheet.angles_deg();
    for k in 0..3 {
        let away = (c[k] - centroid).normalize_or_zero();
        let letter = ["A", "B", "C"][k];
        out.push(Label { at: c[k] + away * 1.6 * h, height: 1.2 * h, rotation_deg: 0.0, text: letter.into() });
        out.push(Label {
            at: c[k] - away * 4.5 * h,
            height: 0.8 * h,
            rotation_deg: 0.0,
            text: format!("{letter} {:.1}{degree}", angles[k]),
        });
    }
    // edge k joins the corners other than k: a = BC, b = CA, c = AB
    for (k, (name, length)) in [("a", a), ("b", b), ("c", e)].into_iter().enumerate() {
        let (p, q) = (c[(k + 1) % 3], c[(k + 2) % 3]);
        let mid = (p + q) * 0.5;
        let inward = (centroid - mid).normalize_or_zero();
        let d = q - p;
        let mut rotation = d.y.atan2(d.x).to_degrees();
        if rotation > 90.0 {
            rotation -= 180.0;
        } else if rotation <= -90.0 {
            rotation += 180.0;
        }
        out.push(Label {
            at: mid + inward * 1.5 * h,
            height: h,
            rotation_deg: rotation,
            text: format!("{name} {length:.1}"),
        });
    }
    let [r, l, s] = sheet.hands;
    let placing = if sheet.turned_over == 0 {
        "every slot as drawn, this face outside".to_string()
    } else {
        format!("{} slots as drawn (this face outside), {} turned over", sheet.as_drawn, sheet.turned_over)
    };
    let lines = [
        format!("{}  x{}  (hands R {r}, L {l}, S {s}; handedness {})", sheet.label, sheet.count, context.handedness),
        placing,
        format!("a {a:.1}  b {b:.1}  c {e:.1} mm   area {:.4} m2", sheet.area_mm2 / 1e6),
        format!("every slot within {} mm of these edges", context.tolerance_mm),
        format!("{}  (tessera {})", context.project, env!("CARGO_PKG_VERSION")),
    ];
    let left = c.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let right = c.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    for (k, text) in lines.into_iter().enumerate() {
        let at = DVec2::new(0.5 * (left + right), -(3.5 + 1.6 * k as f64) * h);
        out.push(Label { at, height: h, rotation_deg: 0.0, text });
    }
    out
}

/// Writes one type's DXF (AutoCAD 2000, mm): the outline as a closed polyline on layer `CUT`,
/// the texts on layer `TEXT`.
///
/// # Errors
/// Any error of `w` (or of the DXF writer).
pub fn write_dxf(sheet: &CutSheet, context: &CutContext, w: &mut dyn Write) -> std::io::Result<()> {
    let mut drawing = Drawing::new();
    drawing.header.version = AcadVersion::R2000;
    drawing.header.default_drawing_units = Units::Millimeters;
    drawing.header.drawing_units = DrawingUnits::Metric;
    for (name, colour) in [("CUT", 7), ("TEXT", 3)] {
        drawing.add_layer(Layer { name: name.into(), color: Color::from_index(colour), ..Default::default() });
    }
    let mut outline = LwPolyline::default();
    outline.set_is_closed(true);
    outline.vertices =
        sheet.corners.iter().map(|p| LwPolylineVertex { x: p.x, y: p.y, ..Default::default() }).collect();
    let mut entity = Entity::new(EntityType::LwPolyline(outline));
    entity.common.layer = "CUT".into();
    drawing.add_entity(entity);
    for label in labels(sheet, context, "%%d") {
        let at = Point::new(label.at.x, label.at.y, 0.0);
        let text = Text {
            location: at.clone(),
            second_alignment_point: at,
            text_height: label.height,
            rotation: label.rotation_deg,
            value: label.text,
            horizontal_text_justification: HorizontalTextJustification::Center,
            vertical_text_justification: VerticalTextJustification::Middle,
            ..Default::default()
        };
        let mut entity = Entity::new(EntityType::Text(text));
        entity.common.layer = "TEXT".into();
        drawing.add_entity(entity);
    }
    drawing.save(w).map_err(|e| match e {
        dxf::DxfError::IoError(e) => e,
        other => std::io::Error::other(other.to_string()),
    })
}

/// Writes one type's SVG, sized in mm so that it prints to scale.
///
/// # Errors
/// Any error of `w`.
pub fn write_svg(sheet: &CutSheet, context: &CutContext, w: &mut dyn Write) -> std::io::Result<()> {
    let labels = labels(sheet, context, "°");
    let c = sheet.corners;
    let h = labels[0].height;
    // the page: the outline, its labels and the text lines, with a margin (SVG's y runs down)
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for l in &labels {
        let half = DVec2::new(0.3 * l.height * l.text.chars().count() as f64, l.height);
        lo = lo.min(l.at - half);
        hi = hi.max(l.at + half);
    }
    for p in c {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    lo -= DVec2::splat(2.0 * h);
    hi += DVec2::splat(2.0 * h);
    let size = hi - lo;
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#)?;
    writeln!(
        w,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.1}mm" height="{:.1}mm" viewBox="{:.3} {:.3} {:.3} {:.3}">"#,
        size.x, size.y, lo.x, -hi.y, size.x, size.y
    )?;
    writeln!(w, "<title>{} cut panel (mm, seen from outside)</title>", escape(&sheet.label))?;
    let points: Vec<String> = c.iter().map(|p| format!("{:.3},{:.3}", p.x, -p.y)).collect();
    writeln!(
        w,
        r#"<polygon id="cut" points="{}" fill="none" stroke="black" stroke-width="{:.2}"/>"#,
        points.join(" "),
        0.15 * h
    )?;
    for l in &labels {
        writeln!(
            w,
            r#"<text x="{:.3}" y="{:.3}" font-family="sans-serif" font-size="{:.2}" text-anchor="middle" dominant-baseline="central" transform="rotate({:.3} {:.3} {:.3})">{}</text>"#,
            l.at.x,
            -l.at.y,
            l.height,
            -l.rotation_deg,
            l.at.x,
            -l.at.y,
            escape(&l.text)
        )?;
    }
    writeln!(w, "</svg>")
}

/// Text for XML.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Whether `name` is a file of the cut folder (`T001.dxf`, `T0001.svg`, …).
pub fn is_cut_file(name: &str) -> bool {
    let Some((stem, extension)) = name.rsplit_once('.') else { return false };
    matches!(extension, "dxf" | "svg")
        && stem.len() > 1
        && stem.starts_with('T')
        && stem[1..].bytes().all(|b| b.is_ascii_digit())
}

/// Writes `dir/cut/T….dxf` and `T….svg` for every type of `layout`, several at once; returns
/// their paths in type order.
///
/// # Errors
/// [`WriteError`] naming the folder or the first file, in type order, that failed.
pub fn write_cut_files(layout: &PanelLayout, context: &CutContext, dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let folder = dir.join(CUT_FOLDER);
    std::fs::create_dir_all(&folder).map_err(|source| WriteError { file: folder.clone(), source })?;
    let sheets = cut_sheets(layout);
    let written: Vec<Result<[PathBuf; 2], WriteError>> = sheets
        .par_iter()
        .map(|sheet| {
            let dxf = folder.join(format!("{}.dxf", sheet.label));
            write_atomic(&dxf, |w| write_dxf(sheet, context, w))?;
            let svg = folder.join(format!("{}.svg", sheet.label));
            write_atomic(&svg, |w| write_svg(sheet, context, w))?;
            Ok([dxf, svg])
        })
        .collect();
    let mut paths = Vec::with_capacity(2 * sheets.len());
    for pair in written {
        paths.extend(pair?);
    }
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes;
    use crate::panels::Handedness;
    use crate::tessellation::{grid, GridOptions};

    fn saddle_layout(handedness: Handedness) -> PanelLayout {
        let m = grid(&shapes::saddle(), &GridOptions::default()).unwrap();
        PanelLayout::build(m, 1.0, handedness).unwrap()
    }

    #[test]
    fn sheets_keep_the_mother_edges_and_turn_left_hands_over() {
        for handedness in [Handedness::Same, Handedness::Distinct] {
            let layout = saddle_layout(handedness);
            let sheets = cut_sheets(&layout);
            assert_eq!(sheets.len(), layout.types.len());
            for (s, t) in sheets.iter().zip(&layout.types) {
                let e = s.edges();
                for k in 0..3 {
                    assert!((e[k] - t.mother.edges_mm[k]).abs() < 1e-9, "{}: {e:?} {:?}", s.label, t.mother.edges_mm);
                }
                let angles = s.angles_deg();
                assert!((angles.iter().sum::<f64>() - 180.0).abs() < 1e-9);
                assert_eq!(s.as_drawn + s.turned_over, s.count);
                assert!(s.as_drawn >= s.turned_over, "{}: the drawing shows what most slots see", s.label);
                // seen from outside, a right-handed drawing runs A, B, C counter-clockwise
                let [a, b, c] = s.corners;
                assert_eq!((b - a).perp_dot(c - a) > 0.0, !s.mirrored);
                if handedness == Handedness::Distinct && s.hands[2] == 0 {
                    assert_eq!(s.turned_over, 0, "{}: a type of one hand is never turned over", s.label);
                    assert_eq!(s.mirrored, s.hands[1] > 0, "{}", s.label);
                }
            }
        }
    }

    #[test]
    fn cut_file_names_are_recognised() {
        assert!(is_cut_file("T001.dxf") && is_cut_file("T0100.svg"));
        assert!(
            !is_cut_file("T.dxf") && !is_cut_file("notes.svg") && !is_cut_file("T01a.dxf") && !is_cut_file("T001.png")
        );
    }

    #[test]
    fn a_dxf_reads_back_with_its_outline_and_texts() {
        let layout = saddle_layout(Handedness::Same);
        let sheet = &cut_sheets(&layout)[0];
        let context = CutContext { project: "saddle & co".into(), tolerance_mm: 1.0, handedness: "same" };
        let mut bytes = Vec::new();
        write_dxf(sheet, &context, &mut bytes).unwrap();
        let drawing = Drawing::load(&mut bytes.as_slice()).unwrap();
        assert_eq!(drawing.header.default_drawing_units, Units::Millimeters);
        let mut outlines = 0;
        let mut texts = Vec::new();
        for e in drawing.entities() {
            match &e.specific {
                EntityType::LwPolyline(p) => {
                    outlines += 1;
                    assert!(p.is_closed());
                    assert_eq!(e.common.layer, "CUT");
                    for (v, c) in p.vertices.iter().zip(sheet.corners) {
                        assert!((v.x - c.x).abs() < 1e-9 && (v.y - c.y).abs() < 1e-9);
                    }
                }
                EntityType::Text(t) => texts.push(t.value.clone()),
                _ => {}
            }
        }
        assert_eq!(outlines, 1);
        assert!(texts.iter().any(|t| t.starts_with(&format!("{}  x{}", sheet.label, sheet.count))), "{texts:?}");
        let mut svg = Vec::new();
        write_svg(sheet, &context, &mut svg).unwrap();
        let svg = String::from_utf8(svg).unwrap();
        assert!(svg.contains("saddle &amp; co") && svg.contains("mm\" height="), "{svg}");
    }
}
