//! DXF drawings, read by the `dxf` crate: LWPOLYLINE and POLYLINE (with bulges), ARC, CIRCLE and
//! LINE entities become pieces; annotation (text, dimensions, hatches, points, blocks' inserts) is
//! ignored; ELLIPSE and SPLINE are refused by name.
//!
//! Scale: the header's `$INSUNITS` when it names a unit, else [`Options::units`]. Entities whose
//! extrusion direction points down (-Z, a mirrored object coordinate system) are mirrored in x.

use crate::{Drawing, Options, OutlineError, Piece, Scale, arc_points, flattening_tolerance};
use dxf::entities::EntityType;
use dxf::enums::Units;

/// The pieces of every supported entity of a DXF document.
pub fn read(bytes: &[u8], options: &Options) -> Result<Drawing, OutlineError> {
    let drawing = dxf::Drawing::load(&mut std::io::Cursor::new(bytes))
        .map_err(|e| OutlineError::Unreadable(format!("not a readable DXF: {e}")))?;
    let (metres, scale) = match drawing.header.default_drawing_units {
        Units::Unitless => (options.units.metres(), Scale::Assumed(options.units)),
        Units::Millimeters => (1e-3, Scale::Drawing),
        Units::Centimeters => (1e-2, Scale::Drawing),
        Units::Decimeters => (1e-1, Scale::Drawing),
        Units::Meters => (1.0, Scale::Drawing),
        Units::Microns => (1e-6, Scale::Drawing),
        Units::Inches => (0.0254, Scale::Drawing),
        Units::Feet => (0.3048, Scale::Drawing),
        Units::Mils => (0.0254e-3, Scale::Drawing),
        other => return Err(OutlineError::UnsupportedUnit(format!("{other:?}"))),
    };
    // Flattening happens in drawing units.
    let tolerance = flattening_tolerance(options) / metres;
    let mut pieces = Vec::new();
    for entity in drawing.entities() {
        let piece = match &entity.specific {
            EntityType::Line(l) => {
                Some(Piece { points: vec![[l.p1.x, l.p1.y], [l.p2.x, l.p2.y]], closed: false, curved: false })
            }
            EntityType::Arc(a) => {
                let start = a.start_angle.to_radians();
                let mut sweep = (a.end_angle - a.start_angle).rem_euclid(360.0).to_radians();
                if sweep <= 0.0 {
                    sweep = std::f64::consts::TAU;
                }
                let points = arc_points([a.center.x, a.center.y], a.radius, start, sweep, tolerance);
                Some(mirrored(Piece { points, closed: false, curved: true }, a.normal.z))
            }
            EntityType::Circle(c) => {
                let mut points = arc_points([c.center.x, c.center.y], c.radius, 0.0, std::f64::consts::TAU, tolerance);
                points.pop();
                Some(Piece { points, closed: true, curved: true })
            }
            EntityType::LwPolyline(p) => {
                let vertices: Vec<([f64; 2], f64)> = p.vertices.iter().map(|v| ([v.x, v.y], v.bulge)).collect();
                Some(mirrored(bulged(&vertices, p.is_closed(), tolerance), p.extrusion_direction.z))
            }
            EntityType::Polyline(p) => {
                let vertices: Vec<([f64; 2], f64)> =
                    p.vertices().map(|v| ([v.location.x, v.location.y], v.bulge)).collect();
                Some(mirrored(bulged(&vertices, p.is_closed(), tolerance), p.normal.z))
            }
            EntityType::Ellipse(_) => return Err(OutlineError::Unsupported("an ELLIPSE".into())),
            EntityType::Spline(_) => return Err(OutlineError::Unsupported("a SPLINE".into())),
            _ => None,
        };
        pieces.extend(piece.filter(|p| !p.points.is_empty()));
    }
    for p in &mut pieces {
        for q in &mut p.points {
            *q = [q[0] * metres, q[1] * metres];
        }
    }
    Ok(Drawing { pieces, scale })
}

/// A piece of an entity whose object coordinate system is mirrored (extrusion -Z): x flips.
fn mirrored(mut piece: Piece, extrusion_z: f64) -> Piece {
    if extrusion_z < 0.0 {
        for p in &mut piece.points {
            p[0] = -p[0];
        }
    }
    piece
}

/// Bulges smaller than this are straight segments (a bulge is tan(theta / 4), theta the arc's
/// included angle: 1e-12 is a sagitta of a quarter of a picometre on a metre's chord).
const STRAIGHT_BULGE: f64 = 1e-12;

/// The points of a polyline whose vertex `i` carries the bulge of the segment to vertex `i + 1`.
fn bulged(vertices: &[([f64; 2], f64)], closed: bool, tolerance: f64) -> Piece {
    let n = vertices.len();
    let mut points = Vec::new();
    let mut curved = false;
    let segments = if closed { n } else { n.saturating_sub(1) };
    if let Some(first) = vertices.first() {
        points.push(first.0);
    }
    for i in 0..segments {
        let (p, bulge) = vertices[i];
        let q = vertices[(i + 1) % n].0;
        if bulge.abs() <= STRAIGHT_BULGE {
            points.push(q);
            continue;
        }
        curved = true;
        let theta = 4.0 * bulge.atan();
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let chord = dx.hypot(dy);
        if chord <= 0.0 {
            continue;
        }
        let r = chord / (2.0 * (theta / 2.0).sin().abs());
        // The centre lies on the chord's left normal at (chord / 2) cot(theta / 2), signed.
        let offset = 0.5 / (theta / 2.0).tan();
        let c = [0.5 * (p[0] + q[0]) - dy * offset, 0.5 * (p[1] + q[1]) + dx * offset];
        let start = (p[1] - c[1]).atan2(p[0] - c[0]);
        let arc = arc_points(c, r, start, theta, tolerance);
        points.extend_from_slice(&arc[1..arc.len() - 1]);
        points.push(q);
    }
    if closed && points.len() > 1 {
        points.pop();
    }
    Piece { points, closed, curved }
}
