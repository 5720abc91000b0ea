//! `.osim` import, URDF + TOML round trip, committed-model regeneration and error messages.
//!
//! Inputs are the reference models copied into `models/osim/` (provenance in `models/osim/README.md`);
//! the committed `models/tfa_amputee.{urdf,toml}` and `models/gait14dof22musc.{urdf,toml}` must be
//! byte-identical to a fresh import (regenerate with the command in `models/README.md`).

mod common;

use std::path::{Path, PathBuf};

use musculo::Model;
use musculo::model::{ContactShape, JointKind, MotionType};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const FILES: [&str; 7] = [
    "JernoBeuker_pros.osim",
    "OS4_gait14dof15musc_2act_LTFP_VR.osim",
    "OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim",
    "OS4_gait14dof15musc_2act_LTFP_VR_Joint_Fix.osim",
    "OS4_gait14dof22musc.osim",
    "gait14dof22musc_20170320.osim",
    "gait14dof22musc_pros_20180507.osim",
];

fn osim(name: &str) -> PathBuf {
    repo().join("models/osim").join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("musculo-import-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn all_seven_files_import_and_round_trip() {
    for f in FILES {
        let m = Model::from_osim_file(&osim(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let stem = scratch(f.trim_end_matches(".osim"));
        m.write_files(&stem).unwrap();
        let back = Model::load(&stem).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(m, back, "{f}: load(write(model)) differs");
        // Deterministic bytes.
        let urdf1 = std::fs::read(stem.with_extension("urdf")).unwrap();
        back.write_files(&stem).unwrap();
        assert_eq!(
            urdf1,
            std::fs::read(stem.with_extension("urdf")).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn committed_models_are_a_fresh_import() {
    for (osim_name, stem) in [
        (
            "OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim",
            "tfa_amputee",
        ),
        ("OS4_gait14dof22musc.osim", "gait14dof22musc"),
    ] {
        let m = Model::from_osim_file(&osim(osim_name)).unwrap();
        let fresh = scratch(stem);
        m.write_files(&fresh).unwrap();
        for ext in ["urdf", "toml"] {
            let committed = repo().join("models").join(format!("{stem}.{ext}"));
            let a = std::fs::read(&committed)
                .unwrap_or_else(|e| panic!("{}: {e}", committed.display()));
            let b = std::fs::read(fresh.with_extension(ext)).unwrap();
            assert!(
                a == b,
                "{} is not byte-identical to a fresh import (see models/README.md)",
                committed.display()
            );
        }
        let loaded = Model::load(repo().join("models").join(stem)).unwrap();
        assert_eq!(loaded, m);
    }
}

#[test]
fn thesis_model_facts() {
    let m = Model::load(repo().join("models/tfa_amputee")).unwrap();
    assert_eq!(m.name, "gait14dof15musc2act_3D");
    assert_eq!(m.bodies.len(), 13);
    assert_eq!(m.bodies[0].name, "ground");
    assert!(
        (m.total_mass() - 67.389929).abs() < 1e-6,
        "{}",
        m.total_mass()
    );
    assert_eq!(m.muscles.len(), 15);
    assert_eq!(m.coordinates.len(), 17);
    assert_eq!(m.unlocked_coordinates().count(), 14);
    for name in ["hip_rotation_r", "hip_rotation_l", "lumbar_extension"] {
        assert!(
            m.coordinates[m.coordinate_index(name).unwrap()].locked,
            "{name}"
        );
    }
    let lumbar = &m.coordinates[m.coordinate_index("lumbar_extension").unwrap()];
    assert_eq!(lumbar.default_value, -0.087_266_5);
    assert_eq!(m.actuators.len(), 2);
    for a in &m.actuators {
        let act = a.params.activation.expect("activation dynamics");
        assert_eq!(act.activation_time_constant, 0.02);
        assert_eq!(act.default_activation, 0.01);
        assert_eq!(a.params.optimal_force, 300.0);
        assert_eq!((a.params.min_control, a.params.max_control), (-1.0, 1.0));
    }
    assert_eq!(
        m.coordinates[m.actuators[0].coordinate].name,
        "knee_angle_l"
    );
    assert_eq!(m.limit_forces.len(), 8);
    let hip = &m.limit_forces[0];
    assert_eq!(hip.name, "HipLimit_r");
    let w = std::f64::consts::PI / 180.0;
    assert_eq!(hip.params.upper_limit, 120.0 * w);
    assert_eq!(hip.params.lower_limit, -30.0 * w);
    assert_eq!(hip.params.upper_stiffness, 20.0 / w);
    assert_eq!(hip.params.damping, 0.25 / w);
    assert_eq!(hip.params.transition, 10.0 * w);
    let spheres = m
        .contact_geometry
        .iter()
        .filter(|g| matches!(g.shape, ContactShape::Sphere { .. }))
        .count();
    assert_eq!(spheres, 6);
    assert_eq!(m.contact_forces.len(), 2);
    assert_eq!(m.contact_forces[0].contacts[0].geometry.len(), 4);
    assert_eq!(m.contact_forces[0].contacts[0].params.stiffness, 500000.0);
    assert_eq!(
        m.contact_forces[0].contacts[0].params.transition_velocity,
        0.1
    );
    // Thelen defaults filled in; file values kept.
    let rf = &m.muscles[m.muscle_index("rect_fem_r").unwrap()];
    assert_eq!(rf.params.kshape_passive, 9.0);
    assert_eq!(rf.params.fmax_muscle_strain, 1.0);
    assert_eq!(rf.params.kshape_active, 0.45);
    assert_eq!(rf.params.flen, 1.4);
    assert_eq!(rf.min_control, 0.01);
    assert_eq!(rf.max_control, 1.0);
    // knee_r is the Yamaguchi–Zajac knee: spline translations of a rotational coordinate.
    let knee = &m.joints[m.joint_index("knee_r").unwrap()];
    assert_eq!(knee.kind, JointKind::Custom);
    assert!(matches!(
        knee.transform.translations[0].function,
        musculo::model::Function::SimmSpline { .. }
    ));
    assert_eq!(
        m.coordinates[knee.coordinates[0]].motion_type,
        MotionType::Rotational
    );
    assert_eq!(
        m.coordinates[m.coordinate_index("pelvis_ty").unwrap()].motion_type,
        MotionType::Translational
    );
    let knee_l = &m.joints[m.joint_index("knee_l").unwrap()];
    assert_eq!(knee_l.kind, JointKind::Pin);
    assert_eq!(knee_l.parent_frame.translation, [0.0, -0.205, 0.0]);
}

#[test]
fn opensim3_specifics() {
    let m = Model::from_osim_file(&osim("gait14dof22musc_pros_20180507.osim")).unwrap();
    // Duplicate joint `back` renamed as OpenSim 4 does.
    assert!(m.joint_index("back").is_some() && m.joint_index("back_0").is_some());
    // min_control 0 in a 3.x file falls back to minimum_activation (Muscle::updateFromXMLNode).
    assert!(m.muscles.iter().all(|mu| mu.min_control == 0.01));
    assert_eq!(m.spring_forces.len(), 1);
    let s = &m.spring_forces[0];
    assert_eq!((s.stiffness, s.rest_length, s.viscosity), (225.0, 0.0, 1.0));
    assert_eq!(m.coordinates[s.coordinate].name, "ankle_angle_r");
    assert_eq!(m.bodies.len(), 12);
    // A moving 3.x body without its mass is an error naming it, not a massless body.
    let text = std::fs::read_to_string(osim("gait14dof22musc_pros_20180507.osim")).unwrap();
    let start = text.find("<Body name=\"pelvis\">").unwrap();
    let mass = start + text[start..].find("<mass>").unwrap();
    let end = mass + text[mass..].find("</mass>").unwrap() + "</mass>".len();
    let cut = format!("{}{}", &text[..mass], &text[end..]);
    let e = osim_error(&cut);
    assert!(
        e.starts_with("bad.osim:") && e.contains("pelvis") && e.contains("missing <mass>"),
        "{e}"
    );
}

#[test]
fn urdf_parses_with_urdf_rs() {
    let text = std::fs::read_to_string(repo().join("models/tfa_amputee.urdf")).unwrap();
    let robot = urdf_rs::read_from_string(&text).unwrap();
    let links: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    for b in [
        "ground",
        "pelvis",
        "femur_r",
        "transfemur",
        "tibia_pylon",
        "foot",
        "head",
    ] {
        assert!(links.contains(&b), "{b}");
    }
    let pelvis = robot.links.iter().find(|l| l.name == "pelvis").unwrap();
    assert_eq!(pelvis.inertial.mass.value, 11.777);
    let knee = robot.joints.iter().find(|j| j.name == "knee_l").unwrap();
    assert_eq!(knee.joint_type, urdf_rs::JointType::Revolute);
    assert_eq!(knee.axis.xyz.0, [0.0, 0.0, 1.0]);
    assert_eq!(knee.limit.lower, -2.094_395_1);
    let foot = robot.links.iter().find(|l| l.name == "foot").unwrap();
    assert_eq!(foot.collision.len(), 3);
    // Every body but ground is reached by exactly one joint.
    for b in &links {
        let n = robot.joints.iter().filter(|j| j.child.link == *b).count();
        assert_eq!(n, usize::from(*b != "ground"), "{b}");
    }
}

fn osim_error(text: &str) -> String {
    musculo::osim::read_osim_str(Path::new("bad.osim"), text)
        .unwrap_err()
        .to_string()
}

fn dynact_text() -> String {
    std::fs::read_to_string(osim("OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim")).unwrap()
}

#[test]
fn malformed_osim_inputs_give_one_line_errors() {
    let good = dynact_text();
    // Truncated XML.
    let e = osim_error(&good[..good.len() / 2]);
    assert!(
        e.starts_with("bad.osim:") && e.contains("malformed XML") && !e.contains('\n'),
        "{e}"
    );
    // Unknown element: a wrap object.
    let e = osim_error(&good.replacen(
        "<WrapObjectSet name=\"wrapobjectset\">\n\t\t\t\t\t\t<objects />",
        "<WrapObjectSet name=\"wrapobjectset\">\n\t\t\t\t\t\t<objects><WrapCylinder name=\"cyl\"/></objects>",
        1,
    ));
    assert!(
        e.contains("<WrapCylinder name=\"cyl\">") && e.contains("unsupported"),
        "{e}"
    );
    // An unsupported force type.
    let e = osim_error(
        &good
            .replacen(
                "<CoordinateLimitForce name=\"HipLimit_r\">",
                "<ExpressionBasedCoordinateForce name=\"HipLimit_r\">",
                1,
            )
            .replacen(
                "</CoordinateLimitForce>",
                "</ExpressionBasedCoordinateForce>",
                1,
            ),
    );
    assert!(
        e.contains("ExpressionBasedCoordinateForce name=\"HipLimit_r\"")
            && e.contains("unsupported force"),
        "{e}"
    );
    // Bad number, with its line.
    let bad = good.replacen("<mass>11.776999999999999</mass>", "<mass>11.7x</mass>", 1);
    let line = bad.lines().position(|l| l.contains("11.7x")).unwrap() + 1;
    let e = osim_error(&bad);
    assert!(
        e.starts_with(&format!("bad.osim:{line}: <mass>")) && e.contains("`11.7x` is not a number"),
        "{e}"
    );
    // Missing body reference.
    let e = osim_error(&good.replacen(
        "<socket_parent_frame>/bodyset/pelvis</socket_parent_frame>",
        "<socket_parent_frame>/bodyset/pelvix</socket_parent_frame>",
        1,
    ));
    assert!(e.contains("body `pelvix` does not exist"), "{e}");
    // A joint socket naming a frame the joint does not have: the socket's line is blamed.
    let bad = good.replacen(
        "<socket_parent_frame>pelvis_offset</socket_parent_frame>",
        "<socket_parent_frame>nonexistent_offset</socket_parent_frame>",
        1,
    );
    let line = bad
        .lines()
        .position(|l| l.contains("nonexistent_offset"))
        .unwrap()
        + 1;
    let e = osim_error(&bad);
    assert!(
        e.starts_with(&format!("bad.osim:{line}: "))
            && e.contains("socket_parent_frame `nonexistent_offset` is none of the joint's frames (pelvis_offset, femur_r_offset)"),
        "{e}"
    );
}

#[test]
fn malformed_model_files_give_one_line_errors() {
    let m = Model::from_osim_file(&osim("OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim")).unwrap();
    let stem = scratch("broken");
    m.write_files(&stem).unwrap();
    let toml_path = stem.with_extension("toml");
    let good = std::fs::read_to_string(&toml_path).unwrap();
    // An inertial frame rotated by rpy: the tensor is turned into the link frame (a quarter
    // turn about z swaps the x and y moments).
    let urdf_path = stem.with_extension("urdf");
    let urdf = std::fs::read_to_string(&urdf_path).unwrap();
    let pelvis = urdf.find("<link name=\"pelvis\"").unwrap();
    let origin = pelvis + urdf[pelvis..].find("rpy=\"0 0 0\"").unwrap();
    let turned = format!(
        "{}rpy=\"0 0 1.5707963267948966\"{}",
        &urdf[..origin],
        &urdf[origin + "rpy=\"0 0 0\"".len()..]
    );
    std::fs::write(&urdf_path, turned).unwrap();
    let p = m.body_index("pelvis").unwrap();
    let loaded = Model::load(&stem).unwrap();
    let [xx, yy, zz, ..] = m.bodies[p].inertia;
    let got = loaded.bodies[p].inertia;
    for (a, b) in got.iter().zip([yy, xx, zz, 0.0, 0.0, 0.0]) {
        assert!((a - b).abs() < 1e-12, "{got:?}");
    }
    std::fs::write(&urdf_path, urdf).unwrap();
    // Wrong field name in a parameter table.
    std::fs::write(
        &toml_path,
        good.replacen("kshape_passive", "kshape_pasive", 1),
    )
    .unwrap();
    let e = Model::load(&stem).unwrap_err().to_string();
    assert!(
        e.contains("broken.toml")
            && e.contains("kshape_pasive")
            && e.contains("unknown field")
            && !e.contains('\n'),
        "{e}"
    );
    // Wrong type, with a line number.
    std::fs::write(
        &toml_path,
        good.replacen("clamped = false", "clamped = 3", 1),
    )
    .unwrap();
    let e = Model::load(&stem).unwrap_err().to_string();
    let line = good
        .lines()
        .position(|l| l.contains("clamped = false"))
        .unwrap()
        + 1;
    assert!(e.contains(&format!("broken.toml:{line}")), "{e}");
    // Unknown body.
    std::fs::write(
        &toml_path,
        good.replacen("body = \"pelvis\"", "body = \"pelvix\"", 1),
    )
    .unwrap();
    let e = Model::load(&stem).unwrap_err().to_string();
    assert!(e.contains("body `pelvix` does not exist"), "{e}");
    // Out-of-range parameter is caught by validation and names the field.
    std::fs::write(
        &toml_path,
        good.replacen(
            "optimal_fiber_length = 0.0845",
            "optimal_fiber_length = -1.0",
            1,
        ),
    )
    .unwrap();
    let e = Model::load(&stem).unwrap_err().to_string();
    assert!(
        e.contains("invalid model") && e.contains("optimal_fiber_length"),
        "{e}"
    );
    // URDF and TOML disagree.
    std::fs::write(&toml_path, &good).unwrap();
    let urdf_path = stem.with_extension("urdf");
    let urdf = std::fs::read_to_string(&urdf_path).unwrap();
    std::fs::write(
        &urdf_path,
        urdf.replacen(
            "<joint name=\"knee_l\" type=\"revolute\">",
            "<joint name=\"knee_l\" type=\"prismatic\">",
            1,
        ),
    )
    .unwrap();
    let e = Model::load(&stem).unwrap_err().to_string();
    assert!(
        e.contains("broken.urdf:") && e.contains("disagrees with the TOML"),
        "{e}"
    );
}

/// Compares the import of every reference model with what OpenSim 4.6 itself reports after loading
/// it (`tests/fixtures/model/*.json`, written by `tools/opensim_model_facts.py`): property defaults,
/// OpenSim 3 upgrades, motion types, degree-to-radian conversion of the limit forces.
#[test]
fn import_matches_opensim() {
    use serde_json::Value;
    let f64s = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    for f in FILES {
        let m = Model::from_osim_file(&osim(f)).unwrap();
        let fixture = repo()
            .join("tests/fixtures/model")
            .join(f.replace(".osim", ".json"));
        let o: Value = serde_json::from_str(&std::fs::read_to_string(&fixture).unwrap()).unwrap();
        let ctx = |what: &str| format!("{f}: {what}");
        assert_eq!(m.name, o["name"].as_str().unwrap(), "{}", ctx("name"));
        assert_eq!(
            m.gravity.to_vec(),
            f64s(&o["gravity"]),
            "{}",
            ctx("gravity")
        );
        let bodies = o["bodies"].as_array().unwrap();
        assert_eq!(m.bodies.len(), bodies.len() + 1, "{}", ctx("bodies"));
        for (b, ob) in m.bodies[1..].iter().zip(bodies) {
            assert_eq!(b.name, ob["name"].as_str().unwrap());
            assert_eq!(b.mass, ob["mass"].as_f64().unwrap(), "{}", ctx(&b.name));
            assert_eq!(
                b.mass_center.to_vec(),
                f64s(&ob["mass_center"]),
                "{}",
                ctx(&b.name)
            );
            assert_eq!(b.inertia.to_vec(), f64s(&ob["inertia"]), "{}", ctx(&b.name));
        }
        for oj in o["joints"].as_array().unwrap() {
            let name = oj["name"].as_str().unwrap();
            let j = &m.joints[m
                .joint_index(name)
                .unwrap_or_else(|| panic!("{}", ctx(name)))];
            assert_eq!(
                m.bodies[j.parent].name,
                oj["parent"].as_str().unwrap(),
                "{}",
                ctx(name)
            );
            assert_eq!(
                m.bodies[j.child].name,
                oj["child"].as_str().unwrap(),
                "{}",
                ctx(name)
            );
            assert_eq!(
                j.parent_frame.translation.to_vec(),
                f64s(&oj["parent_translation"]),
                "{}",
                ctx(name)
            );
            assert_eq!(
                j.parent_frame.orientation.to_vec(),
                f64s(&oj["parent_orientation"]),
                "{}",
                ctx(name)
            );
            assert_eq!(
                j.child_frame.translation.to_vec(),
                f64s(&oj["child_translation"]),
                "{}",
                ctx(name)
            );
            assert_eq!(
                j.child_frame.orientation.to_vec(),
                f64s(&oj["child_orientation"]),
                "{}",
                ctx(name)
            );
            let coords: Vec<&str> = j
                .coordinates
                .iter()
                .map(|&c| m.coordinates[c].name.as_str())
                .collect();
            let ocoords: Vec<&str> = oj["coordinates"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_str().unwrap())
                .collect();
            assert_eq!(coords, ocoords, "{}", ctx(name));
        }
        let coords = o["coordinates"].as_array().unwrap();
        assert_eq!(m.coordinates.len(), coords.len());
        for oc in coords {
            let name = oc["name"].as_str().unwrap();
            let c = &m.coordinates[m.coordinate_index(name).unwrap()];
            let mt = match c.motion_type {
                MotionType::Rotational => 1,
                MotionType::Translational => 2,
                MotionType::Coupled => 3,
            };
            assert_eq!(mt, oc["motion_type"].as_i64().unwrap(), "{}", ctx(name));
            assert_eq!(
                c.default_value,
                oc["default_value"].as_f64().unwrap(),
                "{}",
                ctx(name)
            );
            assert_eq!(
                c.default_speed,
                oc["default_speed"].as_f64().unwrap(),
                "{}",
                ctx(name)
            );
            assert_eq!(c.range.to_vec(), f64s(&oc["range"]), "{}", ctx(name));
            assert_eq!(c.clamped, oc["clamped"].as_bool().unwrap(), "{}", ctx(name));
            assert_eq!(c.locked, oc["locked"].as_bool().unwrap(), "{}", ctx(name));
        }
        let muscles = o["muscles"].as_array().unwrap();
        assert_eq!(m.muscles.len(), muscles.len());
        for (mu, om) in m.muscles.iter().zip(muscles) {
            assert_eq!(mu.name, om["name"].as_str().unwrap());
            let p = &mu.params;
            let ours = [
                ("min_control", mu.min_control),
                ("max_control", mu.max_control),
                ("max_isometric_force", p.max_isometric_force),
                ("optimal_fiber_length", p.optimal_fiber_length),
                ("tendon_slack_length", p.tendon_slack_length),
                ("pennation_angle_at_optimal", p.pennation_angle_at_optimal),
                ("max_contraction_velocity", p.max_contraction_velocity),
                ("activation_time_constant", p.activation_time_constant),
                ("deactivation_time_constant", p.deactivation_time_constant),
                ("fmax_tendon_strain", p.fmax_tendon_strain),
                ("fmax_muscle_strain", p.fmax_muscle_strain),
                ("kshape_active", p.kshape_active),
                ("kshape_passive", p.kshape_passive),
                ("af", p.af),
                ("flen", p.flen),
                ("fv_linear_extrap_threshold", p.fv_linear_extrap_threshold),
                ("maximum_pennation_angle", p.maximum_pennation_angle),
                ("minimum_activation", p.minimum_activation),
                ("default_activation", p.default_activation),
            ];
            for (key, v) in ours {
                assert_eq!(
                    v,
                    om[key].as_f64().unwrap(),
                    "{}",
                    ctx(&format!("{}.{key}", mu.name))
                );
            }
            assert_eq!(
                mu.path.len() as u64,
                om["path_points"].as_u64().unwrap(),
                "{}",
                ctx(&mu.name)
            );
        }
        let actuators = o["actuators"].as_array().unwrap();
        assert_eq!(m.actuators.len(), actuators.len());
        for (a, oa) in m.actuators.iter().zip(actuators) {
            assert_eq!(a.name, oa["name"].as_str().unwrap());
            assert_eq!(
                m.coordinates[a.coordinate].name,
                oa["coordinate"].as_str().unwrap()
            );
            assert_eq!(
                a.params.optimal_force,
                oa["optimal_force"].as_f64().unwrap(),
                "{}",
                ctx(&a.name)
            );
            // JSON has no infinity: OpenSim's ±inf defaults arrive as null.
            let bound = |v: &Value, inf: f64| v.as_f64().unwrap_or(inf);
            assert_eq!(
                a.params.min_control,
                bound(&oa["min_control"], f64::NEG_INFINITY),
                "{}",
                ctx(&a.name)
            );
            assert_eq!(
                a.params.max_control,
                bound(&oa["max_control"], f64::INFINITY),
                "{}",
                ctx(&a.name)
            );
            match a.params.activation {
                Some(act) => {
                    assert_eq!(oa["type"], "ActivationCoordinateActuator");
                    assert_eq!(
                        act.activation_time_constant,
                        oa["activation_time_constant"].as_f64().unwrap()
                    );
                    assert_eq!(
                        act.default_activation,
                        oa["default_activation"].as_f64().unwrap()
                    );
                }
                None => assert_eq!(oa["type"], "CoordinateActuator"),
            }
        }
        let limits = o["limit_forces"].as_array().unwrap();
        assert_eq!(m.limit_forces.len(), limits.len());
        for (l, ol) in m.limit_forces.iter().zip(limits) {
            let c = &m.coordinates[l.coordinate];
            assert_eq!(c.name, ol["coordinate"].as_str().unwrap());
            let w = if c.motion_type == MotionType::Rotational {
                std::f64::consts::PI / 180.0
            } else {
                1.0
            };
            let raw = |k: &str| ol[k].as_f64().unwrap();
            assert_eq!(
                l.params.upper_limit,
                w * raw("upper_limit"),
                "{}",
                ctx(&l.name)
            );
            assert_eq!(
                l.params.lower_limit,
                w * raw("lower_limit"),
                "{}",
                ctx(&l.name)
            );
            assert_eq!(
                l.params.upper_stiffness,
                raw("upper_stiffness") / w,
                "{}",
                ctx(&l.name)
            );
            assert_eq!(
                l.params.lower_stiffness,
                raw("lower_stiffness") / w,
                "{}",
                ctx(&l.name)
            );
            assert_eq!(l.params.damping, raw("damping") / w, "{}", ctx(&l.name));
            assert_eq!(
                l.params.transition,
                w * raw("transition"),
                "{}",
                ctx(&l.name)
            );
        }
        let springs = o["springs"].as_array().unwrap();
        assert_eq!(m.spring_forces.len(), springs.len());
        for (s, os) in m.spring_forces.iter().zip(springs) {
            assert_eq!(
                m.coordinates[s.coordinate].name,
                os["coordinate"].as_str().unwrap()
            );
            assert_eq!(s.stiffness, os["stiffness"].as_f64().unwrap());
            assert_eq!(s.rest_length, os["rest_length"].as_f64().unwrap());
            assert_eq!(s.viscosity, os["viscosity"].as_f64().unwrap());
        }
        let hcs = o["hunt_crossley"].as_array().unwrap();
        assert_eq!(m.contact_forces.len(), hcs.len());
        for (h, oh) in m.contact_forces.iter().zip(hcs) {
            assert_eq!(h.name, oh["name"].as_str().unwrap());
            let p = &h.contacts[0].params;
            let op = &oh["contacts"][0];
            assert_eq!(
                p.transition_velocity,
                oh["transition_velocity"].as_f64().unwrap()
            );
            assert_eq!(p.stiffness, op["stiffness"].as_f64().unwrap());
            assert_eq!(p.dissipation, op["dissipation"].as_f64().unwrap());
            assert_eq!(p.static_friction, op["static_friction"].as_f64().unwrap());
            assert_eq!(p.dynamic_friction, op["dynamic_friction"].as_f64().unwrap());
            assert_eq!(p.viscous_friction, op["viscous_friction"].as_f64().unwrap());
        }
        let geometry = o["contact_geometry"].as_array().unwrap();
        assert_eq!(m.contact_geometry.len(), geometry.len());
        for (g, og) in m.contact_geometry.iter().zip(geometry) {
            assert_eq!(g.name, og["name"].as_str().unwrap());
            assert_eq!(
                m.bodies[g.body].name,
                og["body"].as_str().unwrap(),
                "{}",
                ctx(&g.name)
            );
            assert_eq!(
                g.frame.translation.to_vec(),
                f64s(&og["location"]),
                "{}",
                ctx(&g.name)
            );
            assert_eq!(
                g.frame.orientation.to_vec(),
                f64s(&og["orientation"]),
                "{}",
                ctx(&g.name)
            );
            match g.shape {
                ContactShape::Sphere { radius } => {
                    assert_eq!(radius, og["radius"].as_f64().unwrap())
                }
                ContactShape::HalfSpace => assert_eq!(og["type"], "ContactHalfSpace"),
            }
        }
        assert!(
            (m.total_mass() - o["total_mass"].as_f64().unwrap()).abs() < 1e-12,
            "{}",
            ctx("total mass")
        );
    }
}

/// Features the reference files do not exercise survive the round trip: rotated parent and child
/// frames (converted through rotation matrices, so within 1e-12), a `MultiplierFunction`, a non-zero
/// `Constant` translation and rotation (fixed URDF stages).
#[test]
fn round_trip_of_rotated_frames_and_other_functions() {
    let m = common::rotated_thesis_model();
    let hip = m.joint_index("hip_r").unwrap();
    let stem = scratch("rotated");
    m.write_files(&stem).unwrap();
    let back = Model::load(&stem).unwrap();
    let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    let (a, b) = (&m.joints[hip], &back.joints[hip]);
    assert!(
        close(a.parent_frame.orientation, b.parent_frame.orientation),
        "{:?}",
        b.parent_frame
    );
    assert!(
        close(a.child_frame.orientation, b.child_frame.orientation),
        "{:?}",
        b.child_frame
    );
    assert!(
        close(a.child_frame.translation, b.child_frame.translation),
        "{:?}",
        b.child_frame
    );
    assert_eq!(a.parent_frame.translation, b.parent_frame.translation);
    // Everything else is exact.
    let mut fixed = back.clone();
    fixed.joints[hip].parent_frame = m.joints[hip].parent_frame;
    fixed.joints[hip].child_frame = m.joints[hip].child_frame;
    assert_eq!(fixed, m);
    let urdf = std::fs::read_to_string(stem.with_extension("urdf")).unwrap();
    assert!(urdf.contains("<joint name=\"hip_r_child_frame\" type=\"fixed\">"));
    assert!(urdf.contains("<joint name=\"hip_r_translation1\" type=\"fixed\">"));
    assert!(urdf.contains("knee_r translation1: MultiplierFunction of coordinate knee_angle_r"));
    urdf_rs::read_from_string(&urdf).unwrap();
}

/// `Model::validate` names the offending field for each broken invariant.
#[test]
fn validate_rejects_broken_models() {
    use musculo::model::Function;
    let good =
        Model::from_osim_file(&osim("OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim")).unwrap();
    good.validate().unwrap();
    let check = |m: Model, parts: &[&str]| {
        let e = m.validate().unwrap_err().to_string();
        assert!(
            parts.iter().all(|p| e.contains(p)) && !e.contains('\n'),
            "{e}"
        );
    };
    let mut m = good.clone();
    m.bodies[1].mass = -1.0;
    check(m, &["bodies[1] (pelvis).mass", "negative"]);
    let mut m = good.clone();
    m.joints.swap(0, 1);
    check(m, &["joints[0] (hip_r).parent", "earlier joint"]);
    let mut m = good.clone();
    let knee = m.joint_index("knee_r").unwrap();
    m.joints[knee].transform.translations[0].function = Function::SimmSpline {
        x: vec![0.0, 1.0, 1.0],
        y: vec![0.0; 3],
    };
    check(m, &["knee_r", "translation1", "strictly increasing"]);
    let mut m = good.clone();
    m.muscles[0].params.deactivation_time_constant = 0.0;
    check(
        m,
        &[
            "muscles[0] (abd_r).params.deactivation_time_constant",
            "0 (expected > 0 s)",
        ],
    );
    // The muscle model's ranges (Thelen2003Muscle's) name the field too.
    let mut m = good.clone();
    m.muscles[0].params.minimum_activation = 0.001;
    check(
        m,
        &[
            "muscles[0] (abd_r).params.minimum_activation",
            "0.001 (expected in [0.01, 1)",
        ],
    );
    let mut m = good.clone();
    m.muscles[2].params.maximum_pennation_angle = 2.0;
    check(
        m,
        &[
            "muscles[2]",
            "params.maximum_pennation_angle",
            "2 (expected in [0, pi/2]",
        ],
    );
    let mut m = good.clone();
    m.actuators[0].params.min_control = 2.0;
    check(m, &["actuators[0] (knee_actuator)", "not ordered"]);
    let mut m = good.clone();
    m.muscles[0].path[0].body = 99;
    check(m, &["muscles[0] (abd_r).path[0]", "out of range"]);
    // Unit moments with a product of 2: the tensor is indefinite (eigenvalues -1, 1, 3).
    let mut m = good.clone();
    m.bodies[1].inertia = [1.0, 1.0, 1.0, 2.0, 0.0, 0.0];
    check(m, &["bodies[1] (pelvis).inertia", "triangle inequality"]);
    let mut m = good.clone();
    m.bodies[1].inertia = [1.0, 1.0, 1.5, 0.1, 0.0, 0.0];
    m.validate().unwrap();
    // A coordinate its joint owns but no transform axis reads.
    let mut m = good.clone();
    let knee = m.joint_index("knee_r").unwrap();
    let transform = &mut m.joints[knee].transform;
    for axis in transform
        .rotations
        .iter_mut()
        .chain(transform.translations.iter_mut())
    {
        if !axis.coordinates.is_empty() {
            axis.coordinates.clear();
            axis.function = Function::Constant(0.0);
        }
    }
    check(
        m,
        &[
            "joints[",
            "(knee_r).coordinates",
            "`knee_angle_r` moves no transform axis",
        ],
    );
}
