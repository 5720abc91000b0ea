//! Reading `<stem>.urdf` (issue 16 part 2): every model the tests load comes out of [`Model::load`]
//! with exactly the numbers it had when the URDF was read by the former in-house XML walk, and
//! malformed URDFs give one-line errors naming the file and the line.

use std::path::{Path, PathBuf};

use musculo::Model;
use musculo::model::{Function, OffsetFrame};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn osim(name: &str) -> PathBuf {
    repo().join("models/osim").join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("musculo-urdf-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// 64-bit FNV-1a of the model's `{:?}` (Rust prints every `f64` in its shortest round-trip form,
/// so equal digests mean bit-identical numbers).
fn digest(m: &Model) -> u64 {
    format!("{m:?}").bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The rotated-frame variant of `import.rs::round_trip_of_rotated_frames_and_other_functions`
/// (fixed stages, a child-frame stage, multi-angle orientations through rotation matrices).
fn rotated() -> Model {
    let mut m =
        Model::from_osim_file(&osim("OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim")).unwrap();
    let hip = m.joint_index("hip_r").unwrap();
    m.joints[hip].parent_frame.orientation = [0.3, -0.2, 0.1];
    m.joints[hip].child_frame = OffsetFrame {
        translation: [0.01, 0.02, 0.03],
        orientation: [0.1, 0.2, -0.3],
    };
    m.joints[hip].transform.translations[0].function = Function::Constant(0.01);
    let knee = m.joint_index("knee_r").unwrap();
    let spline = m.joints[knee].transform.translations[0].function.clone();
    m.joints[knee].transform.translations[0].function = Function::Multiplier {
        scale: 2.0,
        inner: Box::new(spline),
    };
    m.joints[knee].transform.rotations[1].function = Function::Constant(0.05);
    m
}

/// Digests recorded with the in-house XML reader, before reading moved to `urdf-rs`.
const RECORDED: [(&str, u64); 10] = [
    ("models/tfa_amputee", 0x0220_eaec_35ef_8cf9),
    ("models/gait14dof22musc", 0x74a1_f38d_a7d2_c6d9),
    ("JernoBeuker_pros.osim", 0x910f_53c0_a4df_e889),
    ("OS4_gait14dof15musc_2act_LTFP_VR.osim", 0x34f9_da3d_6e8d_e708),
    ("OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim", 0x0220_eaec_35ef_8cf9),
    ("OS4_gait14dof15musc_2act_LTFP_VR_Joint_Fix.osim", 0x5325_9a44_3527_5bc1),
    ("OS4_gait14dof22musc.osim", 0x74a1_f38d_a7d2_c6d9),
    ("gait14dof22musc_20170320.osim", 0x74a1_f38d_a7d2_c6d9),
    ("gait14dof22musc_pros_20180507.osim", 0x9a12_a451_96c6_446e),
    ("rotated", 0x4f8c_95cf_d874_1ea7),
];

#[test]
fn every_loaded_model_is_bit_identical_to_the_former_reader() {
    let mut got: Vec<(String, u64)> = Vec::new();
    for stem in ["tfa_amputee", "gait14dof22musc"] {
        let m = Model::load(repo().join("models").join(stem)).unwrap();
        got.push((format!("models/{stem}"), digest(&m)));
    }
    for f in [
        "JernoBeuker_pros.osim",
        "OS4_gait14dof15musc_2act_LTFP_VR.osim",
        "OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim",
        "OS4_gait14dof15musc_2act_LTFP_VR_Joint_Fix.osim",
        "OS4_gait14dof22musc.osim",
        "gait14dof22musc_20170320.osim",
        "gait14dof22musc_pros_20180507.osim",
    ] {
        let stem = scratch(f.trim_end_matches(".osim"));
        Model::from_osim_file(&osim(f))
            .unwrap()
            .write_files(&stem)
            .unwrap();
        got.push((f.to_string(), digest(&Model::load(&stem).unwrap())));
    }
    let stem = scratch("rotated");
    rotated().write_files(&stem).unwrap();
    got.push(("rotated".into(), digest(&Model::load(&stem).unwrap())));
    for (name, d) in &got {
        println!("(\"{name}\", {d:#018x}),");
    }
    // Loading twice gives the same digest (the digest does not see addresses or hash orders).
    assert_eq!(
        digest(&Model::load(repo().join("models/tfa_amputee")).unwrap()),
        got[0].1
    );
    let got: Vec<(&str, u64)> = got.iter().map(|(n, d)| (n.as_str(), *d)).collect();
    assert_eq!(got, RECORDED);
}
