//! The MCAP file: two JSON channels with JSON-schema schemas, written atomically.
//!
//! | topic | schema | content |
//! |---|---|---|
//! | [`SCENE_TOPIC`] | `foxglove.SceneUpdate` | skeleton, muscle paths, contact spheres (3D panel) |
//! | [`STATE_TOPIC`] | [`STATE_SCHEMA_NAME`] | coordinates, activations, actuator torques, GRFs, reward terms (Plot panel) |
//!
//! The resolved environment config is stored as MCAP metadata record [`CONFIG_METADATA`] (key `toml`).
//! Uncompressed (mcap built without its C compression libraries).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::EnvError;

/// Topic of the 3-D scene.
pub const SCENE_TOPIC: &str = "/tfa/scene";
/// Topic of the per-step numbers.
pub const STATE_TOPIC: &str = "/tfa/state";
/// Schema name of the scene channel (Foxglove's well-known schema).
pub const SCENE_SCHEMA_NAME: &str = "foxglove.SceneUpdate";
/// Schema name of the state channel.
pub const STATE_SCHEMA_NAME: &str = "tfa.EnvStep";
/// Name of the metadata record holding the resolved config.
pub const CONFIG_METADATA: &str = "tfa.config";

/// JSON Schema of the parts of `foxglove.SceneUpdate` this recorder writes (field names and types as
/// Foxglove's published schema, `foxglove-sdk/schemas/jsonschema/SceneUpdate.json`).
pub const SCENE_SCHEMA: &str = r##"{
  "title": "foxglove.SceneUpdate",
  "type": "object",
  "$defs": {
    "time": {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}},
    "vector3": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}, "required": ["x", "y", "z"]},
    "quaternion": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}, "required": ["x", "y", "z", "w"]},
    "pose": {"type": "object", "properties": {"position": {"$ref": "#/$defs/vector3"}, "orientation": {"$ref": "#/$defs/quaternion"}}, "required": ["position", "orientation"]},
    "color": {"type": "object", "properties": {"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}, "required": ["r", "g", "b", "a"]},
    "shape": {"type": "object", "properties": {"pose": {"$ref": "#/$defs/pose"}, "size": {"$ref": "#/$defs/vector3"}, "color": {"$ref": "#/$defs/color"}}, "required": ["pose", "size", "color"]},
    "line": {"type": "object", "properties": {
      "type": {"title": "foxglove.LineType", "oneOf": [{"title": "LINE_STRIP", "const": 0}, {"title": "LINE_LOOP", "const": 1}, {"title": "LINE_LIST", "const": 2}]},
      "pose": {"$ref": "#/$defs/pose"}, "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"},
      "points": {"type": "array", "items": {"$ref": "#/$defs/vector3"}}, "color": {"$ref": "#/$defs/color"},
      "colors": {"type": "array", "items": {"$ref": "#/$defs/color"}}, "indices": {"type": "array", "items": {"type": "integer", "minimum": 0}}},
      "required": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"]}
  },
  "properties": {
    "deletions": {"type": "array", "items": {"type": "object", "properties": {"timestamp": {"$ref": "#/$defs/time"}, "type": {"type": "integer"}, "id": {"type": "string"}}}},
    "entities": {"type": "array", "items": {"title": "foxglove.SceneEntity", "type": "object", "properties": {
      "timestamp": {"$ref": "#/$defs/time"}, "frame_id": {"type": "string"}, "id": {"type": "string"},
      "lifetime": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
      "frame_locked": {"type": "boolean"},
      "metadata": {"type": "array", "items": {"type": "object", "properties": {"key": {"type": "string"}, "value": {"type": "string"}}}},
      "arrows": {"type": "array"}, "cubes": {"type": "array", "items": {"$ref": "#/$defs/shape"}},
      "spheres": {"type": "array", "items": {"$ref": "#/$defs/shape"}}, "cylinders": {"type": "array"},
      "lines": {"type": "array", "items": {"$ref": "#/$defs/line"}}, "triangles": {"type": "array"},
      "texts": {"type": "array"}, "models": {"type": "array"}}}}
  }
}"##;

/// JSON Schema of the state channel (maps are keyed by OpenSim names).
pub const STATE_SCHEMA: &str = r##"{
  "title": "tfa.EnvStep",
  "type": "object",
  "$defs": {"numbers": {"type": "object", "additionalProperties": {"type": "number"}}},
  "properties": {
    "episode": {"type": "integer", "description": "episode number (0-based)"},
    "step": {"type": "integer", "description": "steps taken in the episode"},
    "time": {"type": "number", "description": "simulated time since reset (s)"},
    "frame": {"type": "integer", "description": "imitation frame compared with"},
    "status": {"type": "string", "description": "reset (first state of an episode), running, terminated:<reason> or truncated"},
    "coordinates": {"$ref": "#/$defs/numbers", "description": "coordinate values (rad, m)"},
    "speeds": {"$ref": "#/$defs/numbers", "description": "coordinate speeds (rad/s, m/s)"},
    "imitation": {"$ref": "#/$defs/numbers", "description": "imitation coordinate values at this step (rad, m; pelvis_tx and pelvis_tz shifted by the episode's origin like the model's)"},
    "excitations": {"$ref": "#/$defs/numbers", "description": "muscle excitations (clamped controls)"},
    "activations": {"$ref": "#/$defs/numbers", "description": "muscle activations"},
    "actuators": {"type": "object", "additionalProperties": {"type": "object", "properties": {
      "control": {"type": "number"}, "activation": {"type": "number"}, "torque": {"type": "number", "description": "N·m"},
      "speed": {"type": "number", "description": "rad/s"}, "power": {"type": "number", "description": "W"}}}},
    "grf": {"type": "object", "additionalProperties": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}}, "description": "ground reaction force on each foot (N, OpenSim ground frame)"},
    "reward": {"type": "object", "properties": {"goal": {"type": "number"}, "position": {"type": "number"}, "velocity": {"type": "number"}, "imitation": {"type": "number"}, "effort": {"type": "number"}, "total": {"type": "number"}}}
  }
}"##;

/// Messages written, per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RecordingCounts {
    /// `foxglove.SceneUpdate` messages.
    pub scene: u64,
    /// State messages.
    pub state: u64,
}

/// An MCAP file being written (to an [`atomic_io::PendingFile`], committed on
/// [`McapRecorder::finish`]; no partial or temporary file is left if it is dropped unfinished).
pub struct McapRecorder {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    pending: atomic_io::PendingFile,
    scene_channel: u16,
    state_channel: u16,
    counts: RecordingCounts,
}

impl McapRecorder {
    /// Creates the file, its schemas and channels, and the config metadata (`config_toml`).
    pub fn create(path: &Path, config_toml: &str) -> Result<McapRecorder, EnvError> {
        let err = |e: &dyn std::fmt::Display| EnvError::Record {
            file: path.to_path_buf(),
            problem: e.to_string(),
        };
        let pending = atomic_io::PendingFile::create(path).map_err(|e| err(&e.reason()))?;
        let file = pending.open().map_err(|e| err(&e.reason()))?;
        let mut writer = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library("tfa gait-env")
            .create(BufWriter::new(file))
            .map_err(|e| err(&e))?;
        let scene_schema = writer
            .add_schema(SCENE_SCHEMA_NAME, "jsonschema", SCENE_SCHEMA.as_bytes())
            .map_err(|e| err(&e))?;
        let state_schema = writer
            .add_schema(STATE_SCHEMA_NAME, "jsonschema", STATE_SCHEMA.as_bytes())
            .map_err(|e| err(&e))?;
        let none = BTreeMap::new();
        let scene_channel = writer
            .add_channel(scene_schema, SCENE_TOPIC, "json", &none)
            .map_err(|e| err(&e))?;
        let state_channel = writer
            .add_channel(state_schema, STATE_TOPIC, "json", &none)
            .map_err(|e| err(&e))?;
        let metadata = mcap::records::Metadata {
            name: CONFIG_METADATA.to_string(),
            metadata: BTreeMap::from([("toml".to_string(), config_toml.to_string())]),
        };
        writer.write_metadata(&metadata).map_err(|e| err(&e))?;
        Ok(McapRecorder {
            writer,
            path: path.to_path_buf(),
            pending,
            scene_channel,
            state_channel,
            counts: RecordingCounts::default(),
        })
    }

    fn write(
        &mut self,
        channel: u16,
        sequence: u64,
        time_ns: u64,
        message: &serde_json::Value,
    ) -> Result<(), EnvError> {
        let bytes = serde_json::to_vec(message).map_err(|e| EnvError::Record {
            file: self.path.clone(),
            problem: format!("cannot encode JSON: {e}"),
        })?;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: sequence as u32,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer
            .write_to_known_channel(&header, &bytes)
            .map_err(|e| EnvError::Record {
                file: self.path.clone(),
                problem: e.to_string(),
            })
    }

    /// Writes one scene and one state message at `time_ns`.
    pub fn write_step(
        &mut self,
        time_ns: u64,
        scene: &serde_json::Value,
        state: &serde_json::Value,
    ) -> Result<(), EnvError> {
        self.write(self.scene_channel, self.counts.scene, time_ns, scene)?;
        self.counts.scene += 1;
        self.write(self.state_channel, self.counts.state, time_ns, state)?;
        self.counts.state += 1;
        Ok(())
    }

    /// Messages written so far.
    pub fn counts(&self) -> RecordingCounts {
        self.counts
    }

    /// Writes the summary, closes the file and commits it into place.
    pub fn finish(self) -> Result<RecordingCounts, EnvError> {
        let (pending, counts) = self.finish_pending()?;
        let path = pending.target().to_path_buf();
        pending.commit().map_err(|e| EnvError::Record {
            file: path,
            problem: e.reason(),
        })?;
        Ok(counts)
    }

    /// Writes the summary and closes the file, leaving it uncommitted: the caller commits it with
    /// other outputs (`atomic_io::commit_all`).
    pub fn finish_pending(mut self) -> Result<(atomic_io::PendingFile, RecordingCounts), EnvError> {
        let err = |e: &dyn std::fmt::Display| EnvError::Record {
            file: self.path.clone(),
            problem: e.to_string(),
        };
        self.writer.finish().map_err(|e| err(&e))?;
        self.writer
            .into_inner()
            .into_inner()
            .map_err(|e| err(&format!("cannot flush: {}", e.error())))?;
        Ok((self.pending, self.counts))
    }
}
