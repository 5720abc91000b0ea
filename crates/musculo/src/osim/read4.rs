//! OpenSim 4.x mapping: `Ground`, `BodySet`, `JointSet` (joints with `PhysicalOffsetFrame`s in
//! `frames` and `socket_parent_frame`/`socket_child_frame`), `ForceSet`, `ContactGeometrySet`.

use crate::model::{Body, JointKind, Model, ModelError, OffsetFrame};

use super::parts::{self, Dialect};
use super::xml::Element;
use super::{AXIS_NAMES, AxisDraft, Cx, JointDraft, assemble, read_coordinate, unit_axis};

/// Maps an OpenSim 4 `<Model>` element.
pub(crate) fn read(cx: &Cx, m: &Element) -> Result<Model, ModelError> {
    cx.check_children(
        m,
        &[
            "Ground",
            "gravity",
            "length_units",
            "force_units",
            "BodySet",
            "JointSet",
            "ControllerSet",
            "ConstraintSet",
            "ForceSet",
            "ContactGeometrySet",
            "ProbeSet",
            "ComponentSet",
            "components",
        ],
    )?;
    check_units(cx, m)?;
    for set in ["ControllerSet", "ConstraintSet", "ProbeSet", "ComponentSet"] {
        if let Some(s) = cx.opt(m, set)? {
            cx.require_empty_set(s)?;
        }
    }
    if let Some(c) = cx.opt(m, "components")?
        && let Some(first) = c.children.first()
    {
        return Err(cx.err(
            first,
            "unsupported model component (expected <components> to be empty)",
        ));
    }
    let gravity = cx.opt_vec3(m, "gravity")?.unwrap_or([0.0, -9.80665, 0.0]);
    let mut bodies = vec![Body {
        name: "ground".into(),
        mass: 0.0,
        mass_center: [0.0; 3],
        inertia: [0.0; 6],
    }];
    if let Some(g) = cx.opt(m, "Ground")? {
        cx.check_children(g, &["WrapObjectSet", "components"])?;
        check_wrap(cx, g)?;
        if !g.name().is_empty() && g.name() != "ground" {
            return Err(cx.err(g, "the ground must be named `ground`"));
        }
    }
    if let Some(set) = cx.opt(m, "BodySet")? {
        for b in cx.objects(set)? {
            if b.tag != "Body" {
                return Err(cx.err(b, "unsupported element in BodySet (expected Body)"));
            }
            cx.check_children(
                b,
                &[
                    "WrapObjectSet",
                    "mass",
                    "mass_center",
                    "inertia",
                    "components",
                ],
            )?;
            check_wrap(cx, b)?;
            bodies.push(Body {
                name: b.name().to_string(),
                mass: cx.req_f64(b, "mass")?,
                mass_center: cx.opt_vec3(b, "mass_center")?.unwrap_or([0.0; 3]),
                inertia: match cx.opt(b, "inertia")? {
                    Some(i) => cx.array::<6>(i)?,
                    None => [0.0; 6],
                },
            });
        }
    }
    let mut drafts = Vec::new();
    if let Some(set) = cx.opt(m, "JointSet")? {
        for j in cx.objects(set)? {
            drafts.push(read_joint(cx, j)?);
        }
    }
    let mut model = assemble(cx, m, m.name().to_string(), gravity, bodies, drafts)?;
    if let Some(set) = cx.opt(m, "ContactGeometrySet")? {
        parts::read_contact_geometry(cx, &mut model, set, Dialect::V4)?;
    }
    if let Some(set) = cx.opt(m, "ForceSet")? {
        parts::read_force_set(cx, &mut model, set, Dialect::V4)?;
        parts::read_hunt_crossley(cx, &mut model, set)?;
    }
    Ok(model)
}

/// `length_units`/`force_units`, when given, must be meters and N.
pub(crate) fn check_units(cx: &Cx, m: &Element) -> Result<(), ModelError> {
    if let Some(u) = cx.opt(m, "length_units")?
        && u.text.trim() != "meters"
    {
        return Err(cx.err(u, "only meters are supported"));
    }
    if let Some(u) = cx.opt(m, "force_units")?
        && u.text.trim() != "N"
    {
        return Err(cx.err(u, "only N is supported"));
    }
    Ok(())
}

/// A `WrapObjectSet` must be empty.
pub(crate) fn check_wrap(cx: &Cx, el: &Element) -> Result<(), ModelError> {
    if let Some(w) = cx.opt(el, "WrapObjectSet")? {
        cx.require_empty_set(w)?;
    }
    Ok(())
}

/// Reads a `CustomJoint`, `PinJoint` or `WeldJoint`.
fn read_joint(cx: &Cx, j: &Element) -> Result<JointDraft, ModelError> {
    let kind = match j.tag.as_str() {
        "CustomJoint" => JointKind::Custom,
        "PinJoint" => JointKind::Pin,
        "WeldJoint" => JointKind::Weld,
        _ => {
            return Err(cx.err(
                j,
                "unsupported joint type (expected CustomJoint, PinJoint or WeldJoint)",
            ));
        }
    };
    let mut allowed = vec![
        "socket_parent_frame",
        "socket_child_frame",
        "coordinates",
        "frames",
        "components",
    ];
    if kind == JointKind::Custom {
        allowed.push("SpatialTransform");
    }
    cx.check_children(j, &allowed)?;
    let mut coordinates = Vec::new();
    if let Some(cs) = cx.opt(j, "coordinates")? {
        for c in &cs.children {
            if c.tag != "Coordinate" {
                return Err(cx.err(
                    c,
                    "unsupported element in coordinates (expected Coordinate)",
                ));
            }
            coordinates.push(read_coordinate(cx, c)?);
        }
    }
    let frames: Vec<&Element> = match cx.opt(j, "frames")? {
        Some(f) => f.children.iter().collect(),
        None => Vec::new(),
    };
    let frame = |socket: &str| -> Result<(String, OffsetFrame), ModelError> {
        let target = cx.req_text(j, socket)?;
        if let Some(f) = frames.iter().find(|f| f.name() == target) {
            if f.tag != "PhysicalOffsetFrame" {
                return Err(cx.err(f, "unsupported frame type (expected PhysicalOffsetFrame)"));
            }
            cx.check_children(
                f,
                &[
                    "socket_parent",
                    "translation",
                    "orientation",
                    "WrapObjectSet",
                    "components",
                ],
            )?;
            let parent = cx.req_text(f, "socket_parent")?;
            let body = frame_body(cx, f, parent)?;
            return Ok((
                body,
                OffsetFrame {
                    translation: cx.opt_vec3(f, "translation")?.unwrap_or([0.0; 3]),
                    orientation: cx.opt_vec3(f, "orientation")?.unwrap_or([0.0; 3]),
                },
            ));
        }
        if !target.starts_with('/') {
            let names: Vec<&str> = frames.iter().map(|f| f.name()).collect();
            return Err(cx.err(
                j.child(socket).unwrap_or(j),
                &format!(
                    "{socket} `{target}` is none of the joint's frames ({}) nor /ground or /bodyset/<body>",
                    if names.is_empty() { "it has none".to_string() } else { names.join(", ") }
                ),
            ));
        }
        Ok((frame_body(cx, j, target)?, OffsetFrame::default()))
    };
    // The sockets first: a socket naming a missing frame is the fault, not the frame it left out.
    let (parent, parent_frame) = frame("socket_parent_frame")?;
    let (child, child_frame) = frame("socket_child_frame")?;
    for f in &frames {
        if !(j
            .child("socket_parent_frame")
            .is_some_and(|s| s.text.trim() == f.name())
            || j.child("socket_child_frame")
                .is_some_and(|s| s.text.trim() == f.name()))
        {
            return Err(cx.err(
                f,
                "frame is not the joint's parent or child frame (extra frames are not supported)",
            ));
        }
    }
    let axes = if kind == JointKind::Custom {
        let st = cx.req(j, "SpatialTransform")?;
        cx.check_children(st, &["TransformAxis"])?;
        let mut axes = Vec::with_capacity(6);
        for (k, name) in AXIS_NAMES.iter().enumerate() {
            let a = st
                .children
                .iter()
                .find(|a| a.name() == *name)
                .ok_or_else(|| cx.err(st, &format!("missing <TransformAxis name=\"{name}\">")))?;
            let _ = k;
            axes.push(read_axis(cx, a)?);
        }
        if st.children.len() != 6 {
            return Err(cx.err(
                st,
                &format!(
                    "expected 6 TransformAxis elements, found {}",
                    st.children.len()
                ),
            ));
        }
        Some(axes)
    } else {
        None
    };
    Ok(JointDraft {
        name: j.name().to_string(),
        tag: j.tag.clone(),
        line: j.line,
        kind,
        parent,
        child,
        parent_frame,
        child_frame,
        coordinates,
        axes,
    })
}

/// The body name of a frame path `/ground` or `/bodyset/<body>`.
fn frame_body(cx: &Cx, el: &Element, path: &str) -> Result<String, ModelError> {
    if path == "/ground" {
        Ok("ground".into())
    } else if let Some(b) = path.strip_prefix("/bodyset/") {
        Ok(b.to_string())
    } else {
        Err(cx.err(
            el,
            &format!("frame `{path}` is not supported (expected /ground or /bodyset/<body>)"),
        ))
    }
}

/// Reads a `TransformAxis` (OpenSim 4: the function is a child with `name="function"`; OpenSim 3: it is
/// wrapped in `<function>`).
pub(crate) fn read_axis(cx: &Cx, a: &Element) -> Result<AxisDraft, ModelError> {
    let mut allowed = vec!["coordinates", "axis", "function"];
    allowed.extend([
        "LinearFunction",
        "Constant",
        "SimmSpline",
        "MultiplierFunction",
    ]);
    cx.check_children(a, &allowed)?;
    let axis_el = cx.req(a, "axis")?;
    let axis = unit_axis(cx, axis_el, cx.array::<3>(axis_el)?)?;
    let coordinates = cx
        .opt_text(a, "coordinates")?
        .unwrap_or("")
        .split_whitespace()
        .map(String::from)
        .collect();
    let function = match cx.opt(a, "function")? {
        Some(w)
            if w.tag == "function" && w.attribute("name").is_none() && !w.children.is_empty() =>
        {
            parts::read_wrapped_function(cx, w)?
        }
        _ => parts::read_named_function(cx, a)?,
    };
    Ok(AxisDraft {
        axis,
        coordinates,
        function,
        line: a.line,
    })
}
