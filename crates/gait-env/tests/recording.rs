//! `Recorder` writes an MCAP file that reads back with the expected channels, schemas and message
//! counts, and a `.mot` that musculo's OpenSim-motion reader accepts.

mod common;

use gait_env::record::{Recorder, SCENE_TOPIC, STATE_TOPIC};
use gait_env::rollout::run_episodes;
use gait_env::{GaitEnv, ZeroPolicy};

#[test]
fn mcap_and_mot_round_trip() {
    let spec = common::spec_with(|c| c.episode.max_episode_steps = 6);
    let dir = std::env::temp_dir().join(format!("gait-env-recording-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mcap_path, mot_path) = (dir.join("run.mcap"), dir.join("run.mot"));
    let mut env = GaitEnv::new(spec.clone(), 0);
    let config = spec.config().to_toml();
    let mut recorder = Recorder::create(&mcap_path, &env, &config, true).unwrap();
    let stats = run_episodes(&mut env, &mut ZeroPolicy, 2, |env, episode, outcome| {
        recorder.record(env, episode, outcome)
    })
    .unwrap();
    let (counts, mots) = recorder
        .finish(
            &env,
            gait_env::record::RecordPaths {
                mot: Some(&mot_path),
                ..Default::default()
            },
            Vec::new(),
        )
        .unwrap();
    // One continuous motion per file: `run.0.mot`, `run.1.mot`.
    assert_eq!(mots, [dir.join("run.0.mot"), dir.join("run.1.mot")]);
    assert!(!mot_path.exists());
    // 2 episodes × (1 reset + 6 steps) instants, one message per channel each.
    assert_eq!(stats.steps, 12);
    assert_eq!((counts.scene, counts.state), (14, 14));
    assert!(!dir.join("run.mcap.tmp").exists());

    let bytes = std::fs::read(&mcap_path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    assert_eq!(summary.stats.as_ref().unwrap().message_count, 28);
    let mut topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("schema");
            (
                c.topic.clone(),
                c.message_encoding.clone(),
                s.name.clone(),
                s.encoding.clone(),
            )
        })
        .collect();
    topics.sort();
    assert_eq!(
        topics,
        [
            (
                SCENE_TOPIC.into(),
                "json".into(),
                "foxglove.SceneUpdate".into(),
                "jsonschema".into()
            ),
            (
                STATE_TOPIC.into(),
                "json".into(),
                "tfa.EnvStep".into(),
                "jsonschema".into()
            ),
        ]
    );
    let metadata: Vec<&str> = summary
        .metadata_indexes
        .iter()
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(metadata, ["tfa.config"]);
    for s in summary.schemas.values() {
        let schema: serde_json::Value = serde_json::from_slice(&s.data).expect("schema is JSON");
        assert_eq!(schema["title"], s.name.as_str());
    }

    let (mut scene, mut state, mut last_time) = (0, 0, None);
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if m.channel.topic == SCENE_TOPIC {
            scene += 1;
            let ids: Vec<&str> = v["entities"]
                .as_array()
                .unwrap()
                .iter()
                .map(|e| e["id"].as_str().unwrap())
                .collect();
            assert_eq!(ids, ["ground", "skeleton", "muscles", "contacts"]);
            let entities = v["entities"].as_array().unwrap();
            assert_eq!(
                entities[2]["lines"].as_array().unwrap().len(),
                15,
                "one line per muscle"
            );
            assert_eq!(
                entities[3]["spheres"].as_array().unwrap().len(),
                6,
                "contact spheres"
            );
            let skeleton = entities[1]["lines"][0]["points"].as_array().unwrap();
            assert!(
                skeleton.len() >= 20 && skeleton.len().is_multiple_of(2),
                "LINE_LIST point pairs"
            );
            // Z-up: the pelvis region is ~0.9 m above the ground in Foxglove's z.
            assert!(skeleton.iter().any(|p| p["z"].as_f64().unwrap() > 0.8));
            assert!(
                last_time.is_none_or(|t| m.log_time > t),
                "log times increase"
            );
            last_time = Some(m.log_time);
        } else {
            state += 1;
            assert!(v["coordinates"]["knee_angle_l"].is_number());
            assert!(v["activations"]["soleus_r"].is_number());
            assert!(v["actuators"]["knee_actuator"]["torque"].is_number());
            assert!(v["grf"]["foot_l"]["y"].is_number());
            let step = v["step"].as_u64().unwrap();
            assert_eq!(v["reward"]["total"].is_number(), step > 0);
        }
    }
    assert_eq!((scene, state), (14, 14));
    assert_eq!(last_time, Some(13 * 10_000_000));

    for mot in &mots {
        let motion = musculo::motion::Motion::read(mot, spec.model()).unwrap();
        assert_eq!(motion.n_frames(), 7);
        assert_eq!((motion.time[0], motion.time[6]), (0.0, 0.06));
    }
    let motion = musculo::motion::Motion::read(&mots[0], spec.model()).unwrap();
    assert!(motion.defaulted.is_empty());
    let q0 = env.spec().imitation().coordinates(0);
    let tx = spec.model().coordinate_index("pelvis_tx").unwrap();
    assert!((motion.frame(0)[tx] - q0[tx]).abs() < 1e-12);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// With `start_at_origin` an episode from a later frame has its pelvis moved to the origin; the
/// recorded imitation pose is moved the same way, so at the reset both read alike.
#[test]
fn recorded_imitation_pelvis_follows_the_episode_origin() {
    let spec = common::spec_with(|c| {
        c.episode.random_start = true;
        c.episode.start_at_origin = true;
    });
    let mut env = GaitEnv::new(spec, 3);
    env.reset().unwrap();
    while env.frame() == 0 {
        env.reset().unwrap();
    }
    assert!(
        env.origin()[0] != 0.0,
        "a later frame has a non-zero origin"
    );
    let message = gait_env::record::state_message(&env, 0, None);
    for c in ["pelvis_tx", "pelvis_ty", "pelvis_tz"] {
        let (model, imitation) = (
            message["coordinates"][c].as_f64().unwrap(),
            message["imitation"][c].as_f64().unwrap(),
        );
        assert!(
            (model - imitation).abs() < 1e-12,
            "{c}: {model} vs {imitation}"
        );
    }
}
